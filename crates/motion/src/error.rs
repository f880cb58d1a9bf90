//! The motion crate's error type.

/// Errors from the motion crate: unknown controller names and unusable profile or gain
/// settings.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A name that is not in a registry (e.g. a controller).
    #[error("unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownName {
        /// What was being looked up (e.g. `controller`).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names, comma separated.
        expected: String,
    },
    /// A motion-profile value outside its valid range; `name` is the offending value (e.g.
    /// `rac`).
    #[error("motion profile: {name} {reason}")]
    InvalidProfile {
        /// The offending value.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A univector-field parameter outside its valid range (e.g. `de`).
    #[error("univector.{name} {reason}")]
    InvalidUnivector {
        /// The offending value.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The profile's turn thresholds are out of order (need 0 <= theta_a < theta_b).
    #[error("motion profile: need 0 <= theta_a < theta_b")]
    ProfileThetaOrder,
    /// A tiered gain whose bounds do not start at 0 and increase, or whose gains are not one
    /// non-negative value per tier.
    #[error("{what}: tiers need bounds starting at 0 and increasing, one non-negative gain each")]
    InvalidTiers {
        /// The gain set (e.g. `kd`).
        what: String,
    },
}

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}
