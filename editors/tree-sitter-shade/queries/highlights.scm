; Highlights for shade, with the capture names of nvim-treesitter (also
; understood by Zed and by `tree-sitter highlight`). Later patterns take
; precedence over earlier ones in Neovim, so the general ones come first.
; Helix uses other names: see helix/highlights.scm.

(identifier) @variable

; The shading point's inputs and the predefined constants (section 5 of
; docs/language.md).
((identifier) @variable.builtin
  (#any-of? @variable.builtin
    "P" "Po" "N" "Ng" "uv" "T" "B" "I" "time"
    "dPdx" "dPdy" "duvdx" "duvdy" "dPdu" "dPdv"))

((identifier) @constant.builtin
  (#any-of? @constant.builtin "PI" "repeat" "clamp" "mirror"))

(parameter
  name: (identifier) @variable.parameter)

(field_expression
  field: (field_identifier) @variable.member)

(named_argument
  name: (identifier) @variable.parameter)

; ------------------------------------------------------------ definitions

(function_definition
  name: (identifier) @function)

(surface_definition
  name: (identifier) @function)

; ------------------------------------------------------------ calls

(call_expression
  function: (identifier) @function.call)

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

(method_call_expression
  method: (field_identifier) @function.method.call)

(constructor_expression
  type: (primitive_type) @constructor)

; ------------------------------------------------------------ types

(primitive_type) @type.builtin

; ------------------------------------------------------------ keywords

"surface" @keyword.function

"import" @keyword.import

[
  "if"
  "else"
] @keyword.conditional

"return" @keyword.return

"for" @keyword.repeat

[
  "break"
  "continue"
] @keyword.repeat

; ------------------------------------------------------------ literals

(integer) @number

(float) @number.float

(boolean) @boolean

(string) @string

(escape_sequence) @string.escape

(import_declaration
  path: (string) @string.special.path)

; ------------------------------------------------------------ comments

(comment) @comment

[
  (doc_comment)
  (inner_doc_comment)
] @comment.documentation

; ------------------------------------------------------------ punctuation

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

(ternary_expression
  [
    "?"
    ":"
  ] @keyword.conditional.ternary)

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

(named_argument
  ":" @punctuation.delimiter)

; ------------------------------------------------------------ metadata

(metadata_entry
  key: (identifier) @property)

(metadata_entry
  value: (identifier) @constant)
