//! The tracking crate's error type.

/// Errors from the tracking crate: unknown tracker names and unusable gains or limits.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A name that is not in a registry (e.g. a tracking stage).
    #[error("unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownName {
        /// What was being looked up (e.g. `tracking`).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names, comma separated.
        expected: String,
    },
    /// Filter gains outside the stable region (g > 0, h >= 0, k >= 0, 4 - 2g - h > 0).
    #[error(
        "{what}: gains g={g}, h={h}, k={k} are outside the stable region \
         (need g > 0, h >= 0, k >= 0, 4 - 2g - h > 0)"
    )]
    UnstableGains {
        /// The filter the gains belong to (e.g. `tracking.ball`).
        what: String,
        /// Position gain.
        g: f64,
        /// Velocity gain.
        h: f64,
        /// Acceleration gain.
        k: f64,
    },
    /// A setting outside its valid range; `name` is the offending setting (e.g.
    /// `tracking.max_ball_speed`).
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
