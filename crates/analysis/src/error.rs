//! The analysis crate's error type.

use std::path::PathBuf;

/// Errors from the analysis crate: smoothing specifications that do not parse and charts that
/// cannot be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A statistics or chart request that is invalid (a window, an option, a variable); the
    /// message names it.
    #[error("{0}")]
    InvalidQuery(String),
    /// A log that cannot be read or holds nothing to analyse.
    #[error("{0}")]
    Log(String),
    /// A smoothing half-width that is not a number in 1..=120.
    #[error("smoothing half-width must be 1..=120, got '{arg}'")]
    InvalidHalfWidth {
        /// The argument given.
        arg: String,
    },
    /// g-h smoothing gains that do not parse or lie outside 0<G<1, 0<H<2.
    #[error("g-h smoothing needs gh:G,H with 0<G<1, 0<H<2, got '{arg}'")]
    InvalidGhGains {
        /// The argument given.
        arg: String,
    },
    /// A smoothing method that does not exist.
    #[error("unknown smoothing '{name}' (expected none, centred[:K], gh[:G,H], savgol[:K])")]
    UnknownSmoothing {
        /// The name given.
        name: String,
    },
    /// The plotting library failed to draw a chart.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The chart file.
        path: PathBuf,
        /// The plotting library's message.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The chart's SVG could not be parsed for rendering.
    #[error("chart SVG: {0}")]
    Svg(#[source] resvg::usvg::Error),
    /// The chart has zero width or height.
    #[error("chart has no area")]
    EmptyChart,
    /// The rendered image could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
}

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}

impl Error {
    /// True for errors in what was asked (a usage error), false for failures while reading or
    /// drawing.
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Error::InvalidQuery(_)
                | Error::InvalidHalfWidth { .. }
                | Error::InvalidGhGains { .. }
                | Error::UnknownSmoothing { .. }
        )
    }
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::InvalidQuery(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::InvalidQuery(message.into())
    }
}
