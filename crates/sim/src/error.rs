//! The simulator crate's error type.

/// Errors from the simulator crate: settings the physics, referee or camera cannot run with.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A setting outside its valid range; `name` is the offending setting (e.g.
    /// `physics.substeps`).
    #[error("{name} {reason}")]
    InvalidParameter {
        /// The offending setting.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A camera resolution outside 16..=8192 pixels per side.
    #[error("camera resolution {width}x{height} is out of range (16..=8192 per side)")]
    InvalidResolution {
        /// Image width (px).
        width: u32,
        /// Image height (px).
        height: u32,
    },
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
