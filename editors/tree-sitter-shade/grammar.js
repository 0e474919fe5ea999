/**
 * @file Tree-sitter grammar for the shade shading language (`.shade` files).
 *
 * It follows grammar/shade.lalrpop and the lexer in
 * crates/shade-syntax/src/lexer.rs: the same items, statements, operator
 * levels and associativity, and the same tokens. Doc comments (`///` and
 * `//!`) are extras like the other comments, as they are to the compiler's
 * parser, but they are tokens of their own so that editors can show them
 * apart.
 */

/// <reference types="tree-sitter-cli/dsl" />
// @ts-check

// Binding strength, loosest first; the levels of `Tier` in the lalrpop
// grammar.
const PREC = {
  ternary: 1,
  or: 2,
  and: 3,
  equality: 4,
  comparison: 5,
  sum: 6,
  product: 7,
  unary: 8,
  postfix: 9,
};

const TYPES = ['bool', 'int', 'float', 'vec2', 'vec3', 'vec4', 'color', 'texture', 'material'];

/**
 * `a, b, c` with an optional trailing comma, possibly empty.
 *
 * @param {RuleOrLiteral} rule
 */
function commaSep(rule) {
  return optional(seq(rule, repeat(seq(',', rule)), optional(',')));
}

module.exports = grammar({
  name: 'shade',

  word: $ => $.identifier,

  extras: $ => [
    /[ \t\r\n\f]/,
    $.comment,
    $.doc_comment,
    $.inner_doc_comment,
  ],

  supertypes: $ => [
    $._item,
    $._statement,
    $._expression,
  ],

  rules: {
    source_file: $ => repeat($._item),

    // ------------------------------------------------------------ items

    _item: $ => choice(
      $.import_declaration,
      $.surface_definition,
      $.function_definition,
    ),

    import_declaration: $ => seq('import', field('path', $.string), ';'),

    surface_definition: $ => seq(
      'surface',
      field('name', $.identifier),
      field('parameters', $.parameter_list),
      field('body', $.block),
    ),

    function_definition: $ => seq(
      field('return_type', $._type),
      field('name', $.identifier),
      field('parameters', $.parameter_list),
      field('body', $.block),
    ),

    parameter_list: $ => seq('(', commaSep($.parameter), ')'),

    parameter: $ => seq(
      field('type', $._type),
      field('name', $.identifier),
      optional(seq('=', field('default', $._expression))),
      optional(field('metadata', $.metadata)),
    ),

    // `[[ key = value, ... ]]`: what a user interface needs to know of a
    // surface parameter (range, label, help, widget, units, choices).
    metadata: $ => seq('[', '[', commaSep($.metadata_entry), ']', ']'),

    metadata_entry: $ => seq(field('key', $.identifier), '=', field('value', $._metadata_value)),

    _metadata_value: $ => choice(
      $.integer,
      $.float,
      $.negative_number,
      $.string,
      $.boolean,
      $.identifier,
      alias($.primitive_type, $.identifier),
      $.metadata_list,
    ),

    negative_number: $ => seq('-', choice($.integer, $.float)),

    metadata_list: $ => seq('[', commaSep($._metadata_value), ']'),

    primitive_type: _ => choice(...TYPES),

    // Where a type is declared, `wrap` (a wrap mode) is a type too. It is
    // not a constructor, and elsewhere (`wrap: mirror`) it is a name.
    _type: $ => choice($.primitive_type, alias('wrap', $.primitive_type)),

    // ------------------------------------------------------------ statements

    block: $ => seq('{', repeat($._statement), '}'),

    _statement: $ => choice(
      $.declaration,
      $.assignment_statement,
      $.return_statement,
      $.if_statement,
      $.for_statement,
      $.break_statement,
      $.continue_statement,
      $.block,
      $.expression_statement,
    ),

    declaration: $ => seq(
      field('type', $._type),
      field('name', $.identifier),
      optional(seq('=', field('value', $._expression))),
      ';',
    ),

    // The target is a postfix expression, as in the lalrpop grammar; the
    // checker accepts only a variable or a swizzle of one.
    assignment_statement: $ => seq(
      field('left', $._postfix_expression),
      field('operator', choice('=', '+=', '-=', '*=', '/=')),
      field('right', $._expression),
      ';',
    ),

    return_statement: $ => seq('return', optional(field('value', $._expression)), ';'),

    // An `else` belongs to the nearest `if`.
    if_statement: $ => prec.right(seq(
      'if',
      '(',
      field('condition', $._expression),
      ')',
      field('consequence', $._statement),
      optional(seq('else', field('alternative', $._statement))),
    )),

    // `for (int i = 0; i < n; i += 1) body`: a bounded loop, unrolled by
    // the checker. The step is an assignment, or `i++` / `i--`.
    for_statement: $ => seq(
      'for',
      '(',
      field('type', $.primitive_type),
      field('counter', $.identifier),
      '=',
      field('start', $._expression),
      ';',
      field('condition', $._expression),
      ';',
      field('update', $.update),
      ')',
      field('body', $._statement),
    ),

    update: $ => choice(
      seq(
        field('left', $._postfix_expression),
        field('operator', choice('=', '+=', '-=', '*=', '/=')),
        field('right', $._expression),
      ),
      seq(field('left', $._postfix_expression), '+', '+'),
      seq(field('left', $._postfix_expression), '-', '-'),
    ),

    break_statement: _ => seq('break', ';'),

    continue_statement: _ => seq('continue', ';'),

    expression_statement: $ => seq($._expression, ';'),

    // ------------------------------------------------------------ expressions

    _expression: $ => choice(
      $.ternary_expression,
      $.binary_expression,
      $.unary_expression,
      $._postfix_expression,
    ),

    // `a ? b : c ? d : e` is `a ? b : (c ? d : e)`; the middle is any
    // expression.
    ternary_expression: $ => prec.right(PREC.ternary, seq(
      field('condition', $._expression),
      '?',
      field('consequence', $._expression),
      ':',
      field('alternative', $._expression),
    )),

    binary_expression: $ => choice(
      ...[
        ['||', PREC.or],
        ['&&', PREC.and],
        ['==', PREC.equality],
        ['!=', PREC.equality],
        ['<', PREC.comparison],
        ['<=', PREC.comparison],
        ['>', PREC.comparison],
        ['>=', PREC.comparison],
        ['+', PREC.sum],
        ['-', PREC.sum],
        ['*', PREC.product],
        ['/', PREC.product],
        ['%', PREC.product],
      ].map(([operator, precedence]) => prec.left(/** @type {number} */ (precedence), seq(
        field('left', $._expression),
        field('operator', /** @type {string} */ (operator)),
        field('right', $._expression),
      ))),
    ),

    unary_expression: $ => prec(PREC.unary, seq(
      field('operator', choice('-', '+', '!')),
      field('operand', $._expression),
    )),

    _postfix_expression: $ => choice(
      $.field_expression,
      $.method_call_expression,
      $.call_expression,
      $.constructor_expression,
      $.parenthesized_expression,
      $.identifier,
      $.integer,
      $.float,
      $.string,
      $.boolean,
    ),

    // A field of a value: a swizzle (`p.xz`, `c.rgb`).
    field_expression: $ => prec(PREC.postfix, seq(
      field('value', $._postfix_expression),
      '.',
      field('field', alias($.identifier, $.field_identifier)),
    )),

    method_call_expression: $ => prec(PREC.postfix, seq(
      field('receiver', $._postfix_expression),
      '.',
      field('method', alias($.identifier, $.field_identifier)),
      field('arguments', $.argument_list),
    )),

    call_expression: $ => prec(PREC.postfix, seq(
      field('function', $.identifier),
      field('arguments', $.argument_list),
    )),

    constructor_expression: $ => seq(
      field('type', $.primitive_type),
      field('arguments', $.argument_list),
    ),

    parenthesized_expression: $ => seq('(', $._expression, ')'),

    argument_list: $ => seq('(', commaSep(choice($._expression, $.named_argument)), ')'),

    named_argument: $ => seq(
      field('name', $.identifier),
      ':',
      field('value', $._expression),
    ),

    // ------------------------------------------------------------ tokens

    identifier: _ => /[A-Za-z_][A-Za-z0-9_]*/,

    integer: _ => /[0-9]+/,

    // `1.`, `.5`, `1.5`, `1e5`, `2.E+4`, `1.5e-3`.
    float: _ => token(choice(
      /[0-9]+\.[0-9]*([eE][+-]?[0-9]+)?/,
      /\.[0-9]+([eE][+-]?[0-9]+)?/,
      /[0-9]+[eE][+-]?[0-9]+/,
    )),

    boolean: _ => choice('true', 'false'),

    // On one line, with the escapes `\"`, `\\`, `\n` and `\t`.
    string: $ => seq(
      '"',
      repeat(choice(
        alias($._string_content, $.string_content),
        $.escape_sequence,
      )),
      token.immediate('"'),
    ),

    _string_content: _ => token.immediate(prec(1, /[^"\\\n]+/)),

    escape_sequence: _ => token.immediate(/\\["\\nt]/),

    // `// ...` (but not `///` or `//!`, and `////...` is a plain comment)
    // and `/* ... */` (not nested, ends at the first `*/`).
    comment: _ => token(choice(
      /\/\/([^\/!\n][^\n]*)?/,
      /\/\/\/\/[^\n]*/,
      /\/\*[^*]*\*+([^\/*][^*]*\*+)*\//,
    )),

    // `/// text`: documents the next surface, function or parameter.
    doc_comment: _ => token(/\/\/\/([^\/\n][^\n]*)?/),

    // `//! text`: documents the file.
    inner_doc_comment: _ => token(/\/\/![^\n]*/),
  },
});
