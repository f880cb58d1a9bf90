//! The geometry crate's error type.

/// Errors from the geometry crate: unknown preset names and invalid field geometry.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A name that is not in a registry (e.g. a field preset).
    #[error("unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownName {
        /// What was being looked up (e.g. `field preset`).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names, comma separated.
        expected: String,
    },
    /// A setting outside its valid range; `name` is the offending setting (e.g. `field.width`).
    #[error("{name} {reason}")]
    InvalidParameter {
        /// The offending setting.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}
