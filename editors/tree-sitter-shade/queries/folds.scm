; Folds for shade: bodies, long parameter and argument lists, and block
; comments.

[
  (block)
  (parameter_list)
  (argument_list)
] @fold

((comment) @fold
  (#match? @fold "^/[*]"))
