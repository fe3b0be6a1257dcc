//! Stable diagnostic codes of the program language (E05xx). Scripts and
//! documentation refer to them; never renumber, only add.

pub const BAD_CHAR: &str = "E0501";
pub const UNTERMINATED_STRING: &str = "E0502";
pub const UNKNOWN_COMMAND: &str = "E0503";
pub const EXPECTED: &str = "E0504";
pub const UNBALANCED_END: &str = "E0505";
pub const MISSING_END: &str = "E0506";
pub const UNDEFINED_NAME: &str = "E0507";
pub const INDEX_RANGE: &str = "E0508";
pub const NOT_TAUGHT: &str = "E0509";
pub const UNKNOWN_SUB: &str = "E0510";
pub const RECURSION: &str = "E0511";
pub const BAD_SPEED: &str = "E0512";
pub const ARITY: &str = "E0513";
pub const DUPLICATE: &str = "E0514";
pub const INDEX_USE: &str = "E0515";
pub const MISPLACED: &str = "E0516";
pub const UNKNOWN_VARIABLE: &str = "E0518";
pub const OTHER_SCHEME: &str = "E0520";
pub const BAD_NUMBER: &str = "E0521";
pub const JOINT_NUMBER: &str = "E0522";
pub const POSITIONS_FILE: &str = "E0523";
pub const BAD_VALUE: &str = "E0524";
pub const NOT_FINITE: &str = "E0525";
pub const LIMIT: &str = "E0526";
