//! The environments' error.

/// Why an environment could not be built or stepped.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A setting, an action or a call out of order; the message says which.
    #[error("{0}")]
    Invalid(String),
    /// The match underneath could not be built.
    #[error(transparent)]
    Runtime(#[from] robosoc_runtime::Error),
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Invalid(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::Invalid(message.into())
    }
}

/// The result of an environment call.
pub type Result<T, E = Error> = std::result::Result<T, E>;
