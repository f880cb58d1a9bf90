//! The lab's error: why an experiment or a reproduction could not run.

/// Why an experiment could not run or did not finish.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A setting or an argument is invalid; the message names it (a usage error).
    #[error("{0}")]
    Invalid(String),
    /// The experiment started but failed (a process, a socket, a file, a recording).
    #[error("{0}")]
    Failed(String),
    /// The match or pipeline it runs on failed.
    #[error(transparent)]
    Runtime(#[from] robosoc_runtime::Error),
    /// A frame source failed.
    #[error(transparent)]
    Capture(#[from] robosoc_capture::Error),
}

impl Error {
    /// True for errors in what the user asked for (exit code 2).
    pub fn is_usage(&self) -> bool {
        match self {
            Error::Invalid(_) => true,
            Error::Runtime(e) => e.is_usage(),
            _ => false,
        }
    }
}

// The stages report invalid settings as messages that name the setting.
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

/// The result of an experiment.
pub type Result<T, E = Error> = std::result::Result<T, E>;

// A stage's error reaches the lab as the runtime classifies it (a bad setting is a usage error).
macro_rules! via_runtime {
    ($($t:ty),*) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Error::Runtime(e.into())
            }
        }
    )*};
}

via_runtime!(
    robosoc_geom::Error,
    robosoc_sim::Error,
    robosoc_vision::Error,
    robosoc_track::Error,
    robosoc_motion::Error,
    robosoc_play::Error,
    robosoc_analysis::Error
);
