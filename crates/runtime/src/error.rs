//! The runtime's error: what can stop a match, a league loop or a vision node.

use std::io;

/// Why a pipeline could not be built or could not go on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A setting or an argument is invalid; the message names it (a usage error).
    #[error("{0}")]
    Invalid(String),
    /// A file or socket operation failed.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// The system's reason.
        source: io::Error,
    },
    /// A frame source failed.
    #[error(transparent)]
    Capture(#[from] robosoc_capture::Error),
    /// A geometry setting is invalid.
    #[error(transparent)]
    Geom(#[from] robosoc_geom::Error),
    /// A physics, referee or camera setting is invalid.
    #[error(transparent)]
    Sim(#[from] robosoc_sim::Error),
    /// A vision setting, thresholds or landmarks file is invalid.
    #[error(transparent)]
    Vision(#[from] robosoc_vision::Error),
    /// A tracking setting is invalid.
    #[error(transparent)]
    Track(#[from] robosoc_track::Error),
    /// A motion setting is invalid.
    #[error(transparent)]
    Motion(#[from] robosoc_motion::Error),
    /// A strategy or its parameter set is invalid.
    #[error(transparent)]
    Play(#[from] robosoc_play::Error),
    /// A league message, address or socket.
    #[error(transparent)]
    League(#[from] robosoc_league::Error),
    /// A radio format or link.
    #[error(transparent)]
    Radio(#[from] robosoc_radio::Error),
    /// The web server.
    #[cfg(feature = "web")]
    #[error(transparent)]
    Web(#[from] robosoc_web::Error),
    /// Statistics or a chart could not be computed.
    #[cfg(feature = "web")]
    #[error(transparent)]
    Analysis(#[from] robosoc_analysis::Error),
    /// The match log could not be written; the frames before were saved.
    #[error("{0} (the frames before were saved)")]
    Log(String),
}

impl Error {
    /// An I/O failure while doing `what`.
    pub fn io(what: impl Into<String>, source: io::Error) -> Self {
        Error::Io {
            what: what.into(),
            source,
        }
    }

    /// True for errors in what the user asked for (exit code 2), false for failures while
    /// running (exit code 1).
    pub fn is_usage(&self) -> bool {
        match self {
            Error::Invalid(_)
            | Error::Geom(_)
            | Error::Sim(_)
            | Error::Track(_)
            | Error::Motion(_)
            | Error::Play(_) => true,
            Error::Vision(e) => !e.is_io(),
            #[cfg(feature = "web")]
            Error::Analysis(e) => e.is_usage(),
            Error::League(e) => e.is_usage(),
            Error::Radio(e) => e.is_usage(),
            #[cfg(feature = "web")]
            Error::Web(e) => e.is_usage(),
            Error::Io { .. } | Error::Capture(_) | Error::Log(_) => false,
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

/// The result of a runtime operation.
pub type Result<T, E = Error> = std::result::Result<T, E>;
