//! Stable diagnostic codes of the checker (docs/diagnostics.md lists them all).

use shade_diag::Code;

pub const CANNOT_READ_IMPORT: Code = Code("E0201");
pub const IMPORT_CYCLE: Code = Code("E0202");
pub const DUPLICATE_DEFINITION: Code = Code("E0204");
pub const AMBIGUOUS_NAME: Code = Code("E0205");
pub const RESERVED_NAME: Code = Code("E0206");
pub const RECURSION: Code = Code("E0207");
pub const TREE_TOO_LARGE: Code = Code("E0208");

pub const UNKNOWN_NAME: Code = Code("E0301");
pub const UNKNOWN_FUNCTION: Code = Code("E0302");
pub const DUPLICATE_VARIABLE: Code = Code("E0303");
pub const ASSIGN_TO_READ_ONLY: Code = Code("E0304");
pub const USE_BEFORE_ASSIGN: Code = Code("E0305");
pub const INVALID_ASSIGN_TARGET: Code = Code("E0306");
pub const REDECLARED_GLOBAL: Code = Code("E0307");

pub const INT_OUT_OF_RANGE: Code = Code("E0401");
pub const FLOAT_OUT_OF_RANGE: Code = Code("E0402");
pub const MISMATCHED_TYPES: Code = Code("E0403");
pub const BAD_OPERANDS: Code = Code("E0404");
pub const CONDITION_NOT_BOOL: Code = Code("E0405");
pub const NON_FINITE_CONSTANT: Code = Code("E0406");
pub const NO_MATCHING_OVERLOAD: Code = Code("E0407");
pub const WRONG_ARGUMENT_COUNT: Code = Code("E0408");
pub const UNKNOWN_ARGUMENT: Code = Code("E0409");
pub const DUPLICATE_ARGUMENT: Code = Code("E0410");
pub const INVALID_SWIZZLE: Code = Code("E0411");
pub const UNKNOWN_METHOD: Code = Code("E0412");
pub const INCOMPATIBLE_BRANCHES: Code = Code("E0413");
pub const NOT_STATIC: Code = Code("E0414");
pub const DEFAULT_NOT_CONSTANT: Code = Code("E0415");
pub const MISSING_RETURN: Code = Code("E0416");
pub const RETURN_WITHOUT_VALUE: Code = Code("E0417");
pub const INVALID_CONSTRUCTOR: Code = Code("E0418");
pub const POSITIONAL_AFTER_NAMED: Code = Code("E0419");
pub const NOT_A_VALUE: Code = Code("E0420");
/// `break` or `continue` outside a `for` loop.
pub const JUMP_OUTSIDE_LOOP: Code = Code("E0421");
/// A `for` loop whose counter is not an `int`.
pub const LOOP_COUNTER_NOT_INT: Code = Code("E0422");
/// A `for` loop whose condition is not known when checking.
pub const LOOP_BOUND_UNKNOWN: Code = Code("E0423");
/// A `for` loop that runs more than `MAX_LOOP_ITERATIONS` times.
pub const TOO_MANY_ITERATIONS: Code = Code("E0424");

pub const UNUSED_VARIABLE: Code = Code("W0001");
pub const UNUSED_PARAMETER: Code = Code("W0002");
pub const UNREACHABLE: Code = Code("W0003");
pub const NO_EFFECT: Code = Code("W0004");
/// A scene or `--set` value outside a parameter's declared range.
pub const VALUE_OUT_OF_RANGE: Code = Code("W0006");
/// A division of two integer constants that truncates (`1 / 2` is 0).
pub const INTEGER_DIVISION: Code = Code("W0008");
/// Positional arguments to a built-in with more than two optional
/// parameters of one type (`phong`'s `ka`, `kd`, `ks`).
pub const POSITIONAL_EASY_TO_SWAP: Code = Code("W0007");

pub const UNKNOWN_META_KEY: Code = Code("E0801");
pub const META_WRONG_TYPE: Code = Code("E0802");
pub const DUPLICATE_META_KEY: Code = Code("E0803");
pub const INVALID_META_RANGE: Code = Code("E0804");
pub const DEFAULT_OUT_OF_RANGE: Code = Code("E0805");
pub const META_UNFIT: Code = Code("E0806");
pub const META_ON_FUNCTION: Code = Code("E0807");
