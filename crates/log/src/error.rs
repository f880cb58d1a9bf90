//! The log crate's error type.

/// Errors reading or writing a log.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be opened, read or written: what was being done, and the I/O error.
    #[error("{0}: {1}")]
    Io(String, #[source] std::io::Error),
    /// The file is not a robosoc MCAP log, or nothing usable could be recovered from it.
    #[error("{0}")]
    Format(String),
    /// Tracking data that cannot be imported: a malformed row, metadata or pitch.
    #[error("{0}")]
    Import(String),
    /// A positions-index attachment that cannot be decoded.
    #[error("positions index: {0}")]
    PositionIndex(&'static str),
}

/// The former name of [`Error`], kept so existing code keeps compiling.
pub type LogError = Error;

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Import(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::Import(message.into())
    }
}
