; Scopes, definitions and references for shade: functions and surfaces
; open a scope for their parameters, blocks one for their declarations.

[
  (function_definition)
  (surface_definition)
  (block)
  (for_statement)
] @local.scope

(parameter
  name: (identifier) @local.definition.parameter)

(declaration
  name: (identifier) @local.definition.var)

(for_statement
  counter: (identifier) @local.definition.var)

(function_definition
  name: (identifier) @local.definition.function)

(surface_definition
  name: (identifier) @local.definition.function)

(identifier) @local.reference
