//! The vision crate's error type.

/// Errors from the vision crate: unusable settings, colour tables, calibration and stereo
/// design.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A settings file (thresholds, landmarks) could not be read, parsed or written.
    #[error("{what} {}: {message}", path.display())]
    File {
        /// What was being done (`cannot read thresholds`, `landmarks`, …).
        what: &'static str,
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        message: String,
    },
    /// A file could not be read or written (an I/O failure, not a usage error).
    #[error("{what} {}: {message}", path.display())]
    Unreadable {
        /// What was being done (`cannot read thresholds`, `cannot write`, …).
        what: &'static str,
        /// The file.
        path: std::path::PathBuf,
        /// The system's reason.
        message: String,
    },
    /// A malformed argument or image region; the message says which.
    #[error("{0}")]
    BadInput(String),
    /// A setting outside its valid range; `name` is the offending setting (e.g.
    /// `vision.ideal.position_sigma`).
    #[error("{name} {reason}")]
    InvalidParameter {
        /// The offending setting.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A robot or ball search window below 4 px a side.
    #[error("vision.camera window sides must be at least 4 px")]
    WindowTooSmall {
        /// The robot window side (px).
        robot_window: u32,
        /// The ball window side (px).
        ball_window: u32,
    },
    /// Camera vision needs between 1 and 13 id colours.
    #[error("camera vision needs 1..=13 id colours")]
    IdColourCount(
        /// The number of id colours given.
        usize,
    ),
    /// More colour classes than the look-up table's cells have bits.
    #[error("{classes} colour classes do not fit {bits}-bit cells")]
    TooManyClasses {
        /// The number of classes given.
        classes: usize,
        /// Bits per cell.
        bits: u32,
    },
    /// Live threshold changes may not add, remove or rename colour classes.
    #[error("the colour classes cannot be added, removed or renamed live")]
    ClassesChangedLive,
    /// A class whose minimum exceeds its maximum in some channel.
    #[error("class {class}: each minimum must be at most its maximum")]
    InvertedThresholds {
        /// The class's name.
        class: String,
    },
    /// The vision stage has no colour classes to tune.
    #[error("the {stage} vision stage has no colour thresholds (use --vision camera)")]
    NoColourThresholds {
        /// The stage's name.
        stage: String,
    },
    /// The noise distribution could not be built.
    #[error(transparent)]
    Noise(#[from] rand_distr::NormalError),
    /// Fewer than 4 point pairs (or unequal numbers of points) for a homography.
    #[error("a homography needs at least 4 point pairs, got {0}")]
    TooFewPoints(
        /// The number of usable pairs.
        usize,
    ),
    /// The singular value decomposition gave no result.
    #[error("SVD failed")]
    SvdFailed,
    /// The landmarks do not determine a homography; `detail` says why, when known (e.g.
    /// ` (collinear points?)`).
    #[error("degenerate landmarks{detail}")]
    DegenerateLandmarks {
        /// The reason in parentheses with a leading space, or empty.
        detail: &'static str,
    },
    /// No outer mirror angle puts the crossing of the two views at the working distance.
    #[error(
        "no outer mirror angle puts the views' crossing at the working distance; give --alpha"
    )]
    NoOuterMirrorAngle,
}

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}

/// An [`Error::InvalidParameter`] for the setting `name`.
pub(crate) fn invalid(name: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidParameter {
        name: name.into(),
        reason: reason.into(),
    }
}

impl Error {
    /// An I/O failure while doing `what` on `path`.
    pub fn unreadable(
        what: &'static str,
        path: &std::path::Path,
        e: impl std::fmt::Display,
    ) -> Self {
        Error::Unreadable {
            what,
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    /// True when a file could not be read or written (the rest are bad settings or input).
    pub fn is_io(&self) -> bool {
        matches!(self, Error::Unreadable { .. })
    }

    /// A file error while doing `what` on `path`.
    pub fn file(what: &'static str, path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Error::File {
            what,
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}
