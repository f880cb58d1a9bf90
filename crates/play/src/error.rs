//! The strategy crate's error type.

/// Errors from the strategy crate: unknown team names and unusable parameter sets.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A name that is not in a registry (e.g. a team).
    #[error("unknown {kind} '{name}' (expected one of: {expected})")]
    UnknownName {
        /// What was being looked up (e.g. `team`).
        kind: &'static str,
        /// The name given.
        name: String,
        /// The accepted names, comma separated.
        expected: String,
    },
    /// The team has no tunable parameters to replace.
    #[error("team '{team}' has no tunable parameters")]
    NoTunableParameters {
        /// The team's name.
        team: String,
    },
    /// A parameter set that is not valid TOML for the team.
    #[error("parameter set: {0}")]
    Toml(#[source] toml::de::Error),
    /// A parameter that must be a finite (and, unless signed, non-negative) number.
    #[error(
        "parameter {name} must be a finite{} number, got {value}",
        if *non_negative { " non-negative" } else { "" }
    )]
    InvalidNumber {
        /// The offending parameter (e.g. `roles.overlap_pct`).
        name: &'static str,
        /// Whether the parameter must also be non-negative.
        non_negative: bool,
        /// The value given.
        value: f64,
    },
    /// A setting outside its valid range; `name` is the offending setting (e.g.
    /// `roles.attack_line_pct`).
    #[error("{name} {reason}")]
    InvalidParameter {
        /// The offending setting.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The DD line does not lie below the attack line on some field preset.
    #[error(
        "the DD line ({dd_line} cm) must lie below the attack line ({attack_line} cm) on a \
         {field_length} cm field"
    )]
    RoleLinesOutOfOrder {
        /// The DD line (cm).
        dd_line: f64,
        /// The attack line (cm).
        attack_line: f64,
        /// The field length (cm) it fails on.
        field_length: f64,
    },
    /// A zone's L1L2 line does not lie below its U1U2 line on some field preset.
    #[error(
        "{zone}: L1L2 ({low} cm) must lie below U1U2 ({high} cm) on a {field_length} cm field"
    )]
    ZoneLinesOutOfOrder {
        /// The zone (`defence` or `offence`).
        zone: &'static str,
        /// The L1L2 line (cm).
        low: f64,
        /// The U1U2 line (cm).
        high: f64,
        /// The field length (cm) it fails on.
        field_length: f64,
    },
    /// A zone's back-off distances or margins are negative or not finite.
    #[error("{zone}: distances and margins must be finite and non-negative")]
    InvalidZoneDistances {
        /// The zone (`defence` or `offence`).
        zone: &'static str,
    },
}

impl From<Error> for String {
    fn from(e: Error) -> String {
        e.to_string()
    }
}
