//! The complete match configuration: every parameter of every stage, loadable from TOML and
//! logged with each match so a run can be reproduced from its log alone.

use robosoc_geom::{FieldGeometry, FieldPreset, Side};
use robosoc_league::nodes::NodesConfig;
use robosoc_league::ssl_vision::SslVisionConfig;

use crate::Error;
use robosoc_motion::ProportionalParams;
use robosoc_play::STRATEGY_NAMES;
use robosoc_sim::{CameraConfig, PhysicsParams, RefereeConfig, RobotProfile};
use robosoc_vision::IdealVisionConfig;
use serde::{Deserialize, Serialize};

/// The longest match played (s): a day.
pub const MAX_MATCH_S: f64 = 86_400.0;

/// Which vision stage runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VisionKind {
    /// Ground truth plus noise; no image is rendered.
    Ideal,
    /// The synthetic camera renders every frame and the image-based vision finds the objects.
    Camera,
    /// A real SSL-Vision over UDP (`vision.ssl_vision`).
    #[serde(rename = "ssl-vision")]
    SslVision,
    /// Two vision nodes, one per half of the field, merged by the strategy server [§3.8]
    /// (`vision.nodes`).
    Nodes,
}

impl VisionKind {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            VisionKind::Ideal => "ideal",
            VisionKind::Camera => "camera",
            VisionKind::SslVision => "ssl-vision",
            VisionKind::Nodes => "nodes",
        }
    }
}

/// Vision settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VisionConfig {
    /// The stage to run.
    pub kind: VisionKind,
    /// Settings of the ideal baseline.
    pub ideal: IdealVisionConfig,
    /// Settings of the image-based vision.
    pub camera: robosoc_vision::CameraVisionConfig,
    /// Settings of the SSL-Vision source.
    pub ssl_vision: SslVisionConfig,
    /// Settings of the distributed two-camera vision.
    pub nodes: NodesConfig,
}

impl Default for VisionConfig {
    fn default() -> Self {
        VisionConfig {
            kind: VisionKind::Ideal,
            ideal: IdealVisionConfig::default(),
            camera: robosoc_vision::CameraVisionConfig::default(),
            ssl_vision: SslVisionConfig::default(),
            nodes: NodesConfig::default(),
        }
    }
}

/// One team's own settings: its strategy, its parameter set and its motion controller.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamConfig {
    /// Strategy name (`stbc`, `chaser`, `idle`).
    pub strategy: String,
    /// The team's own motion controller, overriding the match's `controller`.
    pub controller: Option<String>,
    /// The team's parameter set (`stbc` only; see `robosoc_play::StbcParams`).
    pub params: Option<robosoc_play::StbcParams>,
}

impl TeamConfig {
    /// A team playing `strategy` with the match's controller and no parameter set.
    pub fn new(strategy: &str) -> Self {
        TeamConfig {
            strategy: strategy.into(),
            controller: None,
            params: None,
        }
    }
}

/// Every setting of a match.
///
/// In TOML the teams keep the flat keys of earlier versions (`home`, `away`,
/// `home_controller`, `away_params`, …), so existing files and logged configurations load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "MatchConfigFile", into = "MatchConfigFile")]
pub struct MatchConfig {
    /// Seed of every random source (noise, flicker); the same seed replays the same match.
    pub seed: u64,
    /// Field preset name (`vsss-3v3`, `vsss-5v5`, `thesis`).
    pub field_preset: String,
    /// Custom geometry that replaces the preset's, when given.
    pub field: Option<FieldGeometry>,
    /// Robots per team; the preset's number when absent.
    pub robots_per_team: Option<usize>,
    /// The two teams, home then away (index with [`MatchConfig::team`]).
    pub teams: [TeamConfig; 2],
    /// Simulated seconds to play; the full match (all halves) when absent.
    pub duration: Option<f64>,
    /// Pace the loop at 60 Hz of wall-clock time instead of running as fast as possible.
    pub realtime: bool,
    /// Tracking stage name: `gh` (the thesis's filters) or `raw` (no filter, the baseline).
    pub tracking: String,
    /// Settings of the `gh` tracker: per-class gains, coasting, gates.
    pub tracker: robosoc_track::TrackConfig,
    /// Vision settings.
    pub vision: VisionConfig,
    /// Motion controller of both teams unless a team names its own: `proportional` (the
    /// chaser's simple go-to) or one of the thesis's (`tta`, `tta-long`, `pd`,
    /// `turn-move-turn`, `polar`).
    pub controller: String,
    /// Gains of the proportional controller.
    pub motion: ProportionalParams,
    /// Parameters of the thesis's controllers ([controllers.profile], .pd, .shoot, .polar).
    pub controllers: robosoc_motion::ThesisParams,
    /// Physics.
    pub physics: PhysicsParams,
    /// Referee.
    pub referee: RefereeConfig,
    /// Synthetic camera.
    pub camera: CameraConfig,
}

/// The TOML layout of [`MatchConfig`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct MatchConfigFile {
    seed: u64,
    field_preset: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    field: Option<FieldGeometry>,
    #[serde(skip_serializing_if = "Option::is_none")]
    robots_per_team: Option<usize>,
    home: String,
    away: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    duration: Option<f64>,
    realtime: bool,
    tracking: String,
    tracker: robosoc_track::TrackConfig,
    vision: VisionConfig,
    controller: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    home_controller: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    away_controller: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    home_params: Option<robosoc_play::StbcParams>,
    #[serde(skip_serializing_if = "Option::is_none")]
    away_params: Option<robosoc_play::StbcParams>,
    motion: ProportionalParams,
    controllers: robosoc_motion::ThesisParams,
    physics: PhysicsParams,
    referee: RefereeConfig,
    camera: CameraConfig,
}

impl Default for MatchConfigFile {
    fn default() -> Self {
        MatchConfig::default().into()
    }
}

impl From<MatchConfigFile> for MatchConfig {
    fn from(f: MatchConfigFile) -> Self {
        MatchConfig {
            seed: f.seed,
            field_preset: f.field_preset,
            field: f.field,
            robots_per_team: f.robots_per_team,
            teams: [
                TeamConfig {
                    strategy: f.home,
                    controller: f.home_controller,
                    params: f.home_params,
                },
                TeamConfig {
                    strategy: f.away,
                    controller: f.away_controller,
                    params: f.away_params,
                },
            ],
            duration: f.duration,
            realtime: f.realtime,
            tracking: f.tracking,
            tracker: f.tracker,
            vision: f.vision,
            controller: f.controller,
            motion: f.motion,
            controllers: f.controllers,
            physics: f.physics,
            referee: f.referee,
            camera: f.camera,
        }
    }
}

impl From<MatchConfig> for MatchConfigFile {
    fn from(c: MatchConfig) -> Self {
        let [home, away] = c.teams;
        MatchConfigFile {
            seed: c.seed,
            field_preset: c.field_preset,
            field: c.field,
            robots_per_team: c.robots_per_team,
            home: home.strategy,
            away: away.strategy,
            duration: c.duration,
            realtime: c.realtime,
            tracking: c.tracking,
            tracker: c.tracker,
            vision: c.vision,
            controller: c.controller,
            home_controller: home.controller,
            away_controller: away.controller,
            home_params: home.params,
            away_params: away.params,
            motion: c.motion,
            controllers: c.controllers,
            physics: c.physics,
            referee: c.referee,
            camera: c.camera,
        }
    }
}

impl Default for MatchConfig {
    fn default() -> Self {
        MatchConfig {
            seed: 0,
            field_preset: "vsss-3v3".into(),
            field: None,
            robots_per_team: None,
            teams: [TeamConfig::new("chaser"), TeamConfig::new("chaser")],
            duration: None,
            realtime: false,
            tracking: "gh".into(),
            tracker: robosoc_track::TrackConfig::default(),
            vision: VisionConfig::default(),
            controller: "proportional".into(),
            motion: ProportionalParams::default(),
            controllers: robosoc_motion::ThesisParams::default(),
            physics: PhysicsParams::default(),
            referee: RefereeConfig::default(),
            camera: CameraConfig::default(),
        }
    }
}

/// The robot profile `arg` names: a built-in one (`thesis`, `firasim`) or a TOML file. A file
/// that cannot be read is an I/O failure, one that does not parse a usage error.
pub fn robot_profile(arg: &str) -> crate::Result<RobotProfile> {
    let path = std::path::Path::new(arg);
    if arg.ends_with(".toml") || path.is_file() {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io(format!("cannot read robot profile {arg}"), e))?;
        return RobotProfile::from_toml(&text)
            .map_err(|e| Error::Invalid(format!("robot profile {arg}: {e}")));
    }
    RobotProfile::preset(arg).map_err(|e| Error::Invalid(e.to_string()))
}

/// Tracking stages that can be chosen by name.
pub const TRACKING_NAMES: [&str; 2] = robosoc_track::TRACKER_NAMES;

impl MatchConfig {
    /// Parses a TOML configuration (unknown keys are errors, missing keys take defaults).
    pub fn from_toml(text: &str) -> crate::Result<Self> {
        toml::from_str(text).map_err(|e| Error::Invalid(e.to_string().trim().replace('\n', " ")))
    }

    /// Reads a configuration file: a file that cannot be read is an I/O failure (exit code 1
    /// on the command line), one that does not parse a usage error (exit code 2) — the same in
    /// every command.
    pub fn load(path: &std::path::Path) -> crate::Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io(format!("cannot read config {}", path.display()), e))?;
        Self::from_toml(&text)
            .map_err(|e| Error::Invalid(format!("config {}: {e}", path.display())))
    }

    /// Puts a robot profile into the match: the simulator's robot and ball, and the
    /// controllers' wheel-speed caps and wheel base, so commands stay within what the robot
    /// can do and turn commands use its track.
    pub fn apply_robot(&mut self, profile: &RobotProfile) {
        profile.apply(&mut self.physics);
        let cap = profile.robot.max_rim_speed;
        let base = profile.robot.wheel_base;
        self.motion.max_wheel_speed = self.motion.max_wheel_speed.min(cap);
        self.motion.wheel_base = base;
        let c = &mut self.controllers;
        c.profile.v_wmax = c.profile.v_wmax.min(cap);
        c.profile.rlm = c.profile.rlm.min(cap);
        c.pd.v_wmax = c.pd.v_wmax.min(cap);
        c.polar.v_wmax = c.polar.v_wmax.min(cap);
        c.polar.v_max = c.polar.v_max.min(cap);
        c.polar.wheel_base = base;
    }

    /// The configuration as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// A team's settings.
    pub fn team(&self, side: Side) -> &TeamConfig {
        &self.teams[side_index(side)]
    }

    /// A team's settings, to change.
    pub fn team_mut(&mut self, side: Side) -> &mut TeamConfig {
        &mut self.teams[side_index(side)]
    }

    /// The motion controller a team plays with (its own, else the match's).
    pub fn controller_of(&self, side: Side) -> &str {
        self.controller_for(self.team(side))
    }

    /// The motion controller `team` plays with: its own, else the match's.
    pub fn controller_for<'a>(&'a self, team: &'a TeamConfig) -> &'a str {
        team.controller.as_deref().unwrap_or(&self.controller)
    }

    /// The field geometry in use.
    pub fn field_geometry(&self) -> crate::Result<FieldGeometry> {
        match &self.field {
            Some(g) => Ok(g.clone()),
            None => FieldPreset::from_name(&self.field_preset)
                .map(FieldPreset::geometry)
                .map_err(|e| Error::Invalid(e.to_string())),
        }
    }

    /// Robots per team in use.
    pub fn team_size(&self) -> usize {
        self.robots_per_team.unwrap_or_else(|| {
            FieldPreset::from_name(&self.field_preset)
                .map(FieldPreset::robots_per_team)
                .unwrap_or(3)
        })
    }

    /// Frames to play.
    pub fn frames(&self) -> u64 {
        let secs = self.duration.unwrap_or(self.full_time()).min(MAX_MATCH_S);
        (secs * robosoc_geom::FRAME_RATE).round() as u64
    }

    /// The match's full time: every half (s).
    pub fn full_time(&self) -> f64 {
        self.referee.half_duration * self.referee.halves as f64
    }

    /// A note when `duration` asks for more than the match lasts: the referee ends it at full
    /// time (a match of 2 halves of 300 s stops at 600 s whatever the duration).
    pub fn duration_note(&self) -> Option<String> {
        let d = self.duration?;
        let full = self.full_time();
        (d > full + 1e-9).then(|| {
            format!(
                "the match ends at full time, {full} s ({} half/halves of {} s), before the {d} s \
                 asked for; set referee.halves or referee.half_duration (in --config) to play longer",
                self.referee.halves, self.referee.half_duration
            )
        })
    }

    /// Checks every part; the error names the offending setting.
    pub fn validate(&self) -> crate::Result<()> {
        self.field_geometry()?.validate()?;
        let n = self.team_size();
        let ids = self.camera.colours.ids.len();
        if n == 0 || n > ids {
            return Err(format!(
                "robots_per_team must be 1..={ids} (one id colour per robot in camera.colours.ids), got {n}"
            ).into());
        }
        for name in self.teams.iter().map(|t| &t.strategy) {
            if !STRATEGY_NAMES.contains(&name.as_str()) {
                return Err(format!(
                    "unknown team '{name}' (expected one of: {})",
                    STRATEGY_NAMES.join(", ")
                )
                .into());
            }
        }
        if !TRACKING_NAMES.contains(&self.tracking.as_str()) {
            return Err(format!(
                "unknown tracking '{}' (expected one of: {})",
                self.tracking,
                TRACKING_NAMES.join(", ")
            )
            .into());
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0 && d <= MAX_MATCH_S) {
                return Err(format!("duration must be between 0 and 86400 s, got {d}").into());
            }
        } else {
            // Without a duration the match runs to full time: bound it like a duration (a
            // half of 1e300 s or 4294967295 halves used to run without end).
            let full = self.full_time();
            if full.is_nan() || full > MAX_MATCH_S {
                return Err(format!(
                    "referee.half_duration × referee.halves is {full} s: a match is at most \
                     86400 s (set duration to play part of a longer one)"
                )
                .into());
            }
        }
        for p in self.teams.iter().filter_map(|t| t.params.as_ref()) {
            p.validate()?;
        }
        for c in self.teams.iter().filter_map(|t| t.controller.as_ref()) {
            if !robosoc_motion::CONTROLLER_NAMES.contains(&c.as_str()) {
                return Err(format!(
                    "unknown controller '{c}' (expected one of: {})",
                    robosoc_motion::CONTROLLER_NAMES.join(", ")
                )
                .into());
            }
        }
        if !robosoc_motion::CONTROLLER_NAMES.contains(&self.controller.as_str()) {
            return Err(format!(
                "unknown controller '{}' (expected one of: {})",
                self.controller,
                robosoc_motion::CONTROLLER_NAMES.join(", ")
            )
            .into());
        }
        self.controllers.profile.validate()?;
        self.tracker.validate()?;
        self.physics.validate()?;
        self.referee.validate()?;
        self.camera.validate()?;
        self.vision.ideal.validate()?;
        self.vision.camera.validate()?;
        Ok(())
    }
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Home => 0,
        Side::Away => 1,
    }
}

/// Reads and validates an `stbc` parameter set (TOML) from a file, naming the file in errors: a
/// file that cannot be read is an I/O failure, one that does not parse a usage error.
pub fn read_params(path: &std::path::Path) -> crate::Result<robosoc_play::StbcParams> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::io(format!("cannot read {}", path.display()), e))?;
    Ok(robosoc_play::StbcParams::from_toml(&text)
        .map_err(|e| format!("{}: {e}", path.display()))?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trip_and_errors() {
        let c = MatchConfig {
            seed: 42,
            duration: Some(12.5),
            ..Default::default()
        };
        let back = MatchConfig::from_toml(&c.to_toml()).unwrap();
        assert_eq!(back, c);
        let e = MatchConfig::from_toml("sed = 3").unwrap_err();
        assert!(e.to_string().contains("unknown field"), "{e}");
        let c = MatchConfig::from_toml("home = \"zidane\"").unwrap();
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("unknown team 'zidane'"));
        let c = MatchConfig::from_toml("[physics]\nsubsteps = 0").unwrap();
        assert!(c.validate().unwrap_err().to_string().contains("substeps"));
    }

    /// Issue 19's D10: a half of 1e300 s or 4294967295 halves ran without end; a duration past
    /// full time was cut to full time without a word.
    #[test]
    fn a_match_without_end_is_refused_and_a_cut_duration_is_said() {
        for extra in ["half_duration = 1e300", "halves = 4294967295"] {
            let c = MatchConfig::from_toml(&format!("[referee]\n{extra}")).unwrap();
            let e = c.validate().unwrap_err().to_string();
            assert!(
                e.contains("a match is at most 86400 s") || e.contains("within"),
                "{extra}: {e}"
            );
        }
        // A long match is allowed with a duration that plays part of it, and bounded.
        let c = MatchConfig::from_toml("[referee]\nhalf_duration = 80000\nhalves = 4").unwrap();
        assert!(c.validate().is_err());
        let c = MatchConfig {
            duration: Some(30.0),
            ..c
        };
        c.validate().unwrap();
        assert_eq!(c.frames(), 1800);
        let c = MatchConfig {
            duration: Some(3600.0),
            ..Default::default()
        };
        let note = c.duration_note().unwrap();
        assert!(note.contains("600 s") && note.contains("3600 s"), "{note}");
        assert_eq!(MatchConfig::default().duration_note(), None);
    }
}
