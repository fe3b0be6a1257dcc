//! The pendant's one error type: a refused or failed action.

/// A refused or failed action: what is wrong and what would be valid.
#[derive(Debug, Clone, PartialEq)]
pub struct TeachError(pub String);

impl std::fmt::Display for TeachError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

pub(super) fn err<T>(m: impl Into<String>) -> Result<T, TeachError> {
    Err(TeachError(m.into()))
}
