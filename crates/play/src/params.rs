//! The `stbc` team's tunables as a named parameter set [Fig 4.20, spec `behaviour.md` §13]:
//! every control of the thesis's run-time tuning GUI (goalie mode, attack line %, DD-line
//! limit, overlap %, back-off distances, L1L2 / U1U2 lines) plus the hysteresis margins, loaded
//! from TOML and replaceable while a match runs. Lengths in cm and angles in degrees, as the GUI
//! shows them; a line left out takes the field's proposed default.

use crate::avoid::AvoidParams;
use crate::formation::FormationParams;
use crate::goalie::GoalieParams;
use crate::roles::RoleParams;
use crate::zones::ZoneParams;
use crate::Error;
use serde::{Deserialize, Serialize};

/// CRoleSelection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoleSettings {
    /// Attackline (%): xA = % × L from the home goal line.
    pub attack_line_pct: f64,
    /// DDline Limit (cm): xD; the field's default (35 / 40 cm) when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dd_line_cm: Option<f64>,
    /// Overlap (%): o = % × W on each side of C1C2.
    pub overlap_pct: f64,
    /// Sensor hysteresis on the D1D2 / A1A2 crossings (cm).
    pub sensor_hysteresis_cm: f64,
    /// Behavioural hysteresis on leaving DD or AA (cm).
    pub behavioural_hysteresis_cm: f64,
    /// Hysteresis on which field robot covers the upper half (cm; 0 = the thesis's y order;
    /// 10 by default).
    /// On FIRASim's slow robots the plain order swapped attacker and defender ~38 times a
    /// minute.
    pub swap_hysteresis_cm: f64,
    /// Least time (s) a field robot keeps a role before it may change again (0 = change at
    /// once, the thesis; 3 by default): bounds role flips at 60 / `min_role_s` a minute.
    pub min_role_s: f64,
}

impl Default for RoleSettings {
    fn default() -> Self {
        // robosoc's stbc, tuned (`experiment tune`, BENCHMARKS.md): the thesis's GUI default
        // for the attack line is 60 %.
        RoleSettings {
            attack_line_pct: 48.6,
            dd_line_cm: None,
            overlap_pct: 5.0,
            sensor_hysteresis_cm: 3.0,
            behavioural_hysteresis_cm: 5.0,
            swap_hysteresis_cm: 8.0,
            min_role_s: 4.8,
        }
    }
}

/// CDefenseAction / CAttackAction.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZoneSettings {
    /// Back-off distance from the ball (cm); 20 when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub back_off_cm: Option<f64>,
    /// x of L1L2 (cm from the home goal line); the field's default when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub low_line_cm: Option<f64>,
    /// x of U1U2 (cm); the field's default when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high_line_cm: Option<f64>,
    /// Sensor hysteresis on the lines (cm); 3 when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensor_hysteresis_cm: Option<f64>,
    /// Behavioural hysteresis on leaving back-off (cm of position cost); 5 when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub back_off_margin_cm: Option<f64>,
}

impl ZoneSettings {
    fn resolve(&self, base: ZoneParams) -> ZoneParams {
        ZoneParams {
            x_low: self.low_line_cm.unwrap_or(base.x_low),
            x_high: self.high_line_cm.unwrap_or(base.x_high),
            sensor: self.sensor_hysteresis_cm.unwrap_or(base.sensor),
            back_off_margin: self.back_off_margin_cm.unwrap_or(base.back_off_margin),
            back_off: self.back_off_cm.unwrap_or(base.back_off),
        }
    }
}

/// Formation and placement thresholds (θ_MAX, hysteresis, d_MAX).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FormationSettings {
    /// θ_MAX (degrees).
    pub theta_max_deg: f64,
    /// Travel-angle hysteresis (degrees).
    pub hysteresis_deg: f64,
    /// d_MAX (cm).
    pub d_max_cm: f64,
}

impl Default for FormationSettings {
    fn default() -> Self {
        let p = FormationParams::default();
        FormationSettings {
            theta_max_deg: p.theta_max,
            hysteresis_deg: p.hysteresis,
            d_max_cm: p.d_max,
        }
    }
}

/// Obstacle-avoidance thresholds (cm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AvoidSettings {
    /// An obstacle nearer the path than this is in the way.
    pub in_way_cm: f64,
    /// Hysteresis: avoided until farther than this.
    pub clear_cm: f64,
    /// Side position distance from the obstacle.
    pub side_offset_cm: f64,
}

impl Default for AvoidSettings {
    fn default() -> Self {
        let p = AvoidParams::default();
        AvoidSettings {
            in_way_cm: p.in_way,
            clear_cm: p.clear,
            side_offset_cm: p.side_offset,
        }
    }
}

/// How a kicker comes round to the ball before its shot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Approach {
    /// The thesis's CShoot: drive to the behind position, stop, turn an end to the ball, then
    /// the targeting law [§4.5].
    #[default]
    Thesis,
    /// Follow the univector field to the ball with the guide ball → target, arriving aligned
    /// and driving through it (`motion::univector`); CShoot's states still decide when.
    Univector,
}

/// The kicker's approach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShootSettings {
    /// `thesis` or `univector`.
    pub approach: Approach,
    /// Cruise speed of the univector approach (m/s).
    pub speed: f64,
}

impl Default for ShootSettings {
    fn default() -> Self {
        Self {
            approach: Approach::Thesis,
            speed: 1.0,
        }
    }
}

/// The plays robosoc adds to the thesis's team (issue 18), each switched on its own so its
/// effect can be measured; all off is the thesis's team.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlaySettings {
    /// Wall play: a kicker at a ball on a wall spins it free towards its target (CShoot's
    /// WallSpin state) instead of dribbling beside it.
    pub wall_play: bool,
    /// A field robot in back-off supports instead: it waits close behind the ball on the
    /// field-centre side, ready to take over, rather than 20 cm out on the line to its goal.
    pub support: bool,
    /// The keeper spins a slow ball at its body out to the side and upfield, so it never
    /// pushes the ball towards its own goal.
    pub keeper_clear: bool,
    /// Rim speed of a spin (m/s).
    pub spin_speed: f64,
    /// A ball this close to a wall is a wall ball (cm, from the ball's centre).
    pub wall_margin_cm: f64,
    /// A kicker spins a wall ball when within this distance of it (cm, centre to centre).
    pub spin_reach_cm: f64,
    /// The supporter's distance behind the ball (cm).
    pub support_distance_cm: f64,
    /// Unstick: a ball slower than VSSReferee's 0.1 m/s for this long (s) is played by the
    /// nearest field robot whatever its zone, before the stuck-ball rule stops play (0 = off).
    pub unstick_s: f64,
    /// Press: once the ball has been that slow this long (s), the unsticking robot stops
    /// going round it and drives into it, spinning it free (0 = never).
    pub unstick_press_s: f64,
    /// A robot on its way to a point beyond the ball goes round the ball first, so it never
    /// sweeps the ball towards where it is going (towards its own goal, when it runs back).
    pub ball_detour: bool,
    /// Unjam: a field robot that has been told to move but has stood still this long (s)
    /// pushing into a teammate drives away from it for a moment (0 = never).
    pub unjam_s: f64,
    /// ... and this long (s) pushing into anything else: an opponent, the ball, a wall
    /// (0 = never).
    pub unjam_other_s: f64,
    /// Set-piece plans ([`crate::restart`]): a first action for each restart (else normal
    /// play from the first frame).
    pub set_pieces: bool,
    /// Our penalty is aimed to the side of the goal away from their keeper, not at its centre.
    pub penalty_corner: bool,
    /// How far from the goal centre (cm) that aim is (at most 6 cm inside the post).
    pub penalty_aim_cm: f64,
}

impl Default for PlaySettings {
    fn default() -> Self {
        PlaySettings {
            wall_play: true,
            support: false,
            keeper_clear: true,
            spin_speed: 1.6,
            wall_margin_cm: 7.7,
            spin_reach_cm: 7.8,
            support_distance_cm: 30.0,
            unstick_s: 0.3,
            unstick_press_s: 1.5,
            ball_detour: true,
            unjam_s: 0.5,
            unjam_other_s: 1.5,
            // Measured: no better on the firasim plant, worse on the thesis's (restart.rs).
            set_pieces: false,
            penalty_corner: true,
            penalty_aim_cm: 5.0,
        }
    }
}

impl PlaySettings {
    /// Every play off: the thesis's team.
    pub fn off() -> Self {
        PlaySettings {
            wall_play: false,
            support: false,
            keeper_clear: false,
            unstick_s: 0.0,
            unstick_press_s: 0.0,
            ball_detour: false,
            unjam_s: 0.0,
            unjam_other_s: 0.0,
            set_pieces: false,
            penalty_corner: false,
            // The hand-set values before tuning (unused while the plays are off).
            spin_speed: 1.2,
            wall_margin_cm: 8.0,
            spin_reach_cm: 9.0,
            ..PlaySettings::default()
        }
    }
}

/// A named parameter set of the `stbc` team.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StbcParams {
    /// The set's name (shown in logs).
    pub name: String,
    /// CGoalieAction.
    pub goalie: GoalieParams,
    /// CRoleSelection.
    pub roles: RoleSettings,
    /// CDefenseAction.
    pub defence: ZoneSettings,
    /// CAttackAction.
    pub offence: ZoneSettings,
    /// Formation thresholds.
    pub formation: FormationSettings,
    /// Obstacle avoidance.
    pub avoid: AvoidSettings,
    /// The kicker's approach to the ball.
    pub shoot: ShootSettings,
    /// robosoc's plays beyond the thesis.
    pub plays: PlaySettings,
}

/// robosoc's `stbc`: the thesis's team with the additions that measured better (BENCHMARKS.md,
/// issue 18) — wall play, the keeper's spin clear, unstick, the penalty plan, role hysteresis —
/// and the values `experiment tune` found (examples/stbc-tuned.toml). A line left out of a TOML
/// set takes these values, except a back-off distance left out of a [defence] or [offence]
/// table given in the file, which is the thesis's 20 cm; [`StbcParams::thesis`] is the thesis's
/// team.
impl Default for StbcParams {
    fn default() -> Self {
        StbcParams {
            name: "default".into(),
            goalie: GoalieParams::default(),
            roles: RoleSettings::default(),
            // Tuned: the back-off robot stays close (the thesis's 20 cm when a [defence] or
            // [offence] table leaves the line out).
            defence: ZoneSettings {
                back_off_cm: Some(8.0),
                ..ZoneSettings::default()
            },
            offence: ZoneSettings {
                back_off_cm: Some(12.2),
                ..ZoneSettings::default()
            },
            formation: FormationSettings::default(),
            avoid: AvoidSettings::default(),
            shoot: ShootSettings::default(),
            plays: PlaySettings::default(),
        }
    }
}

impl StbcParams {
    /// The parameter set a registered stbc team starts with (`stbc`, `stbc-thesis`).
    pub fn for_strategy(name: &str) -> Option<Self> {
        match name {
            "stbc" => Some(StbcParams::default()),
            "stbc-thesis" => Some(StbcParams::thesis()),
            _ => None,
        }
    }

    /// The thesis's team as Chapter 4 and Appendix A describe it, with none of robosoc's
    /// additions (the `stbc-thesis` team; REPRODUCTION.md's figures).
    pub fn thesis() -> Self {
        StbcParams {
            name: "thesis".into(),
            roles: RoleSettings {
                attack_line_pct: 60.0,
                swap_hysteresis_cm: 0.0,
                min_role_s: 0.0,
                ..RoleSettings::default()
            },
            defence: ZoneSettings::default(),
            offence: ZoneSettings::default(),
            plays: PlaySettings::off(),
            ..StbcParams::default()
        }
    }
}

/// The parameter set resolved for one field (cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    /// Role selection.
    pub roles: RoleParams,
    /// Defence zone machine.
    pub defence: ZoneParams,
    /// Offence zone machine.
    pub offence: ZoneParams,
    /// Formation thresholds.
    pub formation: FormationParams,
    /// Avoidance thresholds.
    pub avoid: AvoidParams,
}

impl StbcParams {
    /// Parses and validates a TOML parameter set.
    pub fn from_toml(text: &str) -> Result<Self, Error> {
        let p: StbcParams = toml::from_str(text).map_err(Error::Toml)?;
        p.validate()?;
        Ok(p)
    }

    /// The set as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Every line and margin for a field of `length` × `width` cm.
    pub fn resolve(&self, length: f64, width: f64) -> Resolved {
        let base = RoleParams::for_field(length, width);
        let r = &self.roles;
        Resolved {
            roles: RoleParams {
                x_d: r.dd_line_cm.unwrap_or(base.x_d),
                x_a: r.attack_line_pct / 100.0 * length,
                overlap: r.overlap_pct / 100.0 * width,
                sensor: r.sensor_hysteresis_cm,
                behavioural: r.behavioural_hysteresis_cm,
                y_half: width / 2.0,
                swap_margin: r.swap_hysteresis_cm,
            },
            defence: self.defence.resolve(ZoneParams::defence(length)),
            offence: self.offence.resolve(ZoneParams::offence(length)),
            formation: FormationParams {
                theta_max: self.formation.theta_max_deg,
                hysteresis: self.formation.hysteresis_deg,
                d_max: self.formation.d_max_cm,
            },
            avoid: AvoidParams {
                in_way: self.avoid.in_way_cm,
                clear: self.avoid.clear_cm,
                side_offset: self.avoid.side_offset_cm,
            },
        }
    }

    /// The spec's validation (xD < xA, xL < xU, o ≥ 0) plus finite, non-negative values;
    /// checked on both field presets so a set that loads is valid on either.
    pub fn validate(&self) -> Result<(), Error> {
        let nums = [
            ("goalie.gx_compensation", self.goalie.gx_compensation, true),
            ("goalie.ball_clear_time", self.goalie.ball_clear_time, false),
            ("roles.attack_line_pct", self.roles.attack_line_pct, false),
            ("roles.overlap_pct", self.roles.overlap_pct, false),
            (
                "roles.sensor_hysteresis_cm",
                self.roles.sensor_hysteresis_cm,
                false,
            ),
            (
                "roles.behavioural_hysteresis_cm",
                self.roles.behavioural_hysteresis_cm,
                false,
            ),
            (
                "formation.theta_max_deg",
                self.formation.theta_max_deg,
                false,
            ),
            (
                "formation.hysteresis_deg",
                self.formation.hysteresis_deg,
                false,
            ),
            ("formation.d_max_cm", self.formation.d_max_cm, false),
            ("avoid.in_way_cm", self.avoid.in_way_cm, false),
            ("avoid.clear_cm", self.avoid.clear_cm, false),
            ("avoid.side_offset_cm", self.avoid.side_offset_cm, false),
            ("shoot.speed", self.shoot.speed, false),
            ("roles.min_role_s", self.roles.min_role_s, false),
            ("plays.spin_speed", self.plays.spin_speed, false),
            ("plays.wall_margin_cm", self.plays.wall_margin_cm, false),
            ("plays.spin_reach_cm", self.plays.spin_reach_cm, false),
            ("plays.unstick_s", self.plays.unstick_s, false),
            ("plays.unstick_press_s", self.plays.unstick_press_s, false),
            ("plays.unjam_s", self.plays.unjam_s, false),
            ("plays.unjam_other_s", self.plays.unjam_other_s, false),
            ("plays.penalty_aim_cm", self.plays.penalty_aim_cm, false),
            (
                "plays.support_distance_cm",
                self.plays.support_distance_cm,
                false,
            ),
        ];
        for (name, v, signed) in nums {
            if !v.is_finite() || (!signed && v < 0.0) {
                return Err(Error::InvalidNumber {
                    name,
                    non_negative: !signed,
                    value: v,
                });
            }
        }
        if self.roles.attack_line_pct > 100.0 {
            return Err(Error::InvalidParameter {
                name: "roles.attack_line_pct",
                reason: format!("must be at most 100, got {}", self.roles.attack_line_pct),
            });
        }
        if self.avoid.clear_cm < self.avoid.in_way_cm {
            return Err(Error::InvalidParameter {
                name: "avoid.clear_cm",
                reason: "must not be below avoid.in_way_cm".into(),
            });
        }
        for (length, width) in [(150.0, 130.0), (170.0, 150.0), (220.0, 180.0)] {
            let r = self.resolve(length, width);
            if r.roles.x_d >= r.roles.x_a {
                return Err(Error::RoleLinesOutOfOrder {
                    dd_line: r.roles.x_d,
                    attack_line: r.roles.x_a,
                    field_length: length,
                });
            }
            for (zone, z) in [("defence", r.defence), ("offence", r.offence)] {
                if z.x_low >= z.x_high {
                    return Err(Error::ZoneLinesOutOfOrder {
                        zone,
                        low: z.x_low,
                        high: z.x_high,
                        field_length: length,
                    });
                }
                let ok = |v: f64| v.is_finite() && v >= 0.0;
                if ![z.back_off, z.sensor, z.back_off_margin]
                    .into_iter()
                    .all(ok)
                {
                    return Err(Error::InvalidZoneDistances { zone });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_set_resolves_to_the_specs_gui_defaults_on_both_presets() {
        let p = StbcParams::thesis();
        let a = p.resolve(150.0, 130.0);
        assert!((a.roles.x_a - 90.0).abs() < 1e-9);
        assert!((a.roles.x_d - 35.0).abs() < 1e-9);
        assert!((a.roles.overlap - 6.5).abs() < 1e-9);
        assert_eq!((a.defence.x_low, a.defence.x_high), (25.0, 75.0));
        assert_eq!((a.offence.x_low, a.offence.x_high), (45.0, 135.0));
        assert_eq!(a.defence.back_off, 20.0);
        let b = p.resolve(170.0, 150.0);
        assert!((b.roles.x_a - 102.0).abs() < 1e-9 && (b.roles.x_d - 40.0).abs() < 1e-9);
        assert!((b.roles.overlap - 7.5).abs() < 1e-9);
        assert_eq!((b.offence.x_low, b.offence.x_high), (50.0, 155.0));
    }

    #[test]
    fn toml_round_trip_and_partial_sets() {
        for p in [StbcParams::default(), StbcParams::thesis()] {
            assert_eq!(StbcParams::from_toml(&p.to_toml()).unwrap(), p);
        }
        // A set that says nothing is robosoc's stbc.
        assert_eq!(
            StbcParams::from_toml("").unwrap().plays,
            StbcParams::default().plays
        );
        let q = StbcParams::from_toml(
            "name = \"aggressive\"\n[goalie]\nmode = \"aggressive\"\n[roles]\nattack_line_pct = 50\n[offence]\nback_off_cm = 30\n",
        )
        .unwrap();
        assert_eq!(q.goalie.mode, crate::goalie::GoalieMode::Aggressive);
        let r = q.resolve(150.0, 130.0);
        assert_eq!((r.roles.x_a, r.offence.back_off), (75.0, 30.0));
        // No [defence] table: robosoc's tuned 8 cm; the thesis's is 20.
        assert_eq!(r.defence.back_off, 8.0);
        assert_eq!(
            StbcParams::thesis().resolve(150.0, 130.0).defence.back_off,
            20.0
        );
    }

    /// examples/stbc-params.toml plays the thesis's team (every GUI control at its thesis
    /// value, robosoc's additions off).
    #[test]
    fn the_example_set_is_the_thesis_team() {
        let p = StbcParams::from_toml(include_str!("../../../examples/stbc-params.toml")).unwrap();
        let t = StbcParams::thesis();
        for (l, w) in [(150.0, 130.0), (220.0, 180.0)] {
            assert_eq!(p.resolve(l, w), t.resolve(l, w));
        }
        assert_eq!((p.plays, p.shoot, &p.goalie), (t.plays, t.shoot, &t.goalie));
        StbcParams::from_toml(include_str!("../../../examples/stbc-tuned.toml")).unwrap();
    }

    #[test]
    fn invalid_sets_are_refused_with_the_reason() {
        for (text, needle) in [
            ("[roles]\ndd_line_cm = 95\n", "DD line"),
            ("[defence]\nlow_line_cm = 80\n", "L1L2"),
            ("[roles]\noverlap_pct = -1\n", "overlap_pct"),
            ("[plays]\nunjam_s = -1\n", "plays.unjam_s"),
            ("[plays]\nunstick_press_s = -0.5\n", "plays.unstick_press_s"),
            ("[roles]\nspeed = 3\n", "unknown field"),
            ("[goalie]\nmode = \"reckless\"\n", "unknown variant"),
            ("[avoid]\nclear_cm = 5\n", "clear_cm"),
        ] {
            let e = StbcParams::from_toml(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
