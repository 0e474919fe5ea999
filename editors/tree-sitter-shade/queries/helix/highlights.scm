; Highlights for shade with Helix's capture names. In Helix the first
; pattern that matches a node wins, so the specific ones come first; this is
; queries/highlights.scm in that order and with those names.

; ------------------------------------------------------------ metadata

(metadata_entry
  key: (identifier) @variable.other.member)

(metadata_entry
  value: (identifier) @constant)

; ------------------------------------------------------------ comments

(comment) @comment

[
  (doc_comment)
  (inner_doc_comment)
] @comment.block.documentation

; ------------------------------------------------------------ keywords

"surface" @keyword.function

"import" @keyword.control.import

[
  "if"
  "else"
] @keyword.control.conditional

"return" @keyword.control.return

[
  "for"
  "break"
  "continue"
] @keyword.control.repeat

; ------------------------------------------------------------ types

(constructor_expression
  type: (primitive_type) @constructor)

(primitive_type) @type.builtin

; ------------------------------------------------------------ literals

(integer) @constant.numeric.integer

(float) @constant.numeric.float

(boolean) @constant.builtin.boolean

(escape_sequence) @constant.character.escape

(import_declaration
  path: (string) @string.special.path)

(string) @string

; ------------------------------------------------------------ functions

(function_definition
  name: (identifier) @function)

(surface_definition
  name: (identifier) @function)

; The built-in functions (section 9 of docs/language.md).
(call_expression
  function: (identifier) @function.builtin
  (#any-of? @function.builtin
    "abs" "acos" "asin" "atan" "atan2" "ceil" "clamp" "cos" "degrees" "erf" "erfc" "exp"
    "exp2" "floor" "fract" "inversesqrt" "log" "log2" "max" "min" "mix" "mod"
    "pow" "radians" "saturate" "sign" "sin" "smoothstep" "sqrt" "step" "tan"
    "cross" "distance" "dot" "length" "normalize" "reflect" "luminance"
    "noise" "unoise" "vnoise" "fbm" "turbulence" "filterwidth"
    "checker" "brick_mortar" "brick_id" "spline"
    "sample" "sample_normal"
    "planar" "cylindrical" "spherical" "project" "object_space"
    "tangent_space" "bump"
    "phong" "emission" "layer"))

(call_expression
  function: (identifier) @function)

(method_call_expression
  method: (field_identifier) @function.method)

; ------------------------------------------------------------ variables

(parameter
  name: (identifier) @variable.parameter)

(named_argument
  name: (identifier) @variable.parameter)

(field_expression
  field: (field_identifier) @variable.other.member)

; The shading point's inputs and the predefined constants (section 5 of
; docs/language.md).
((identifier) @variable.builtin
  (#any-of? @variable.builtin
    "P" "Po" "N" "Ng" "uv" "T" "B" "I" "time"
    "dPdx" "dPdy" "duvdx" "duvdy" "dPdu" "dPdv"))

((identifier) @constant.builtin
  (#any-of? @constant.builtin "PI" "repeat" "clamp" "mirror"))

(identifier) @variable

; ------------------------------------------------------------ punctuation

(ternary_expression
  [
    "?"
    ":"
  ] @operator)

(named_argument
  ":" @punctuation.delimiter)

[
  "+"
  "-"
  "*"
  "/"
  "%"
  "="
  "+="
  "-="
  "*="
  "/="
  "=="
  "!="
  "<"
  "<="
  ">"
  ">="
  "&&"
  "||"
  "!"
] @operator

[
  "("
  ")"
  "{"
  "}"
  "["
  "]"
] @punctuation.bracket

[
  ","
  ";"
  "."
] @punctuation.delimiter
