//! The thesis's controllers and the baselines behind one [`MotionController`]: TTA + PPA with
//! velocity profiling (`tta`, `tta-long`), PD with tiered gains (`pd`) [§6.1–6.2],
//! turn-move-turn (`turn-move-turn`) [Fig 6.16], and Astolfi's polar move-to-pose controller
//! (`polar`), the common textbook peer. Every one also answers `face`, `shoot` and `stop`.

use crate::profile::{profiled_go_to, ProfileParams, ProfileState};
use crate::tiered::TieredGain;
use crate::{Error, Intent, MotionController};
use robosoc_geom::{angle_diff, normalize_angle, RobotId, Vec2, WheelSpeeds};
use robosoc_types::TrackedRobot;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// PD orientation and position control [eqs 6.3–6.12].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PdParams {
    /// Tiered angle gain on |θ_e| in degrees, output in Table 6.1 units.
    pub ka: TieredGain,
    /// scaleFactor of [eq 6.7].
    pub ka_scale: f64,
    /// m/s of wheel speed per Table 6.1 unit (spec §12: 2.2 cm/s).
    pub k_u: f64,
    /// Derivative gain Ka_d, units per degree per frame [eq 6.4] (thesis best: 0).
    pub ka_d: f64,
    /// Tiered derivative gain [Fig 6.7]: one Ka_d per tier of `ka` (empty: the constant
    /// `ka_d`), interpolated linearly between tier starts so a tier change causes no step in
    /// the output (spec §3.7).
    pub ka_d_tiers: Vec<f64>,
    /// Tiered position gain on d_e in cm, output in cm/s [eq 6.12].
    pub kd: TieredGain,
    /// Speed-error gain Kd_d [eq 6.10] ((cm/s) per (cm/s)).
    pub kd_d: f64,
    /// Φm: largest angle error with linear motion [eq 6.11] (rad).
    pub phi_m: f64,
    /// Distance at which the robot counts as arrived and turns to the final heading (m).
    pub arrive: f64,
    /// Wheel command limit (m/s).
    pub v_wmax: f64,
}

impl Default for PdParams {
    fn default() -> Self {
        PdParams {
            ka: TieredGain::table_6_1(),
            ka_scale: 0.85,
            k_u: 0.022,
            ka_d: 0.0,
            ka_d_tiers: Vec::new(),
            kd: TieredGain::distance(3.0, 4.0, 1.0),
            kd_d: 0.0,
            phi_m: 45f64.to_radians(),
            arrive: 0.005,
            v_wmax: 1.6,
        }
    }
}

impl PdParams {
    /// Wheel-speed difference half (m/s) turning the robot towards an error `e` (rad, positive =
    /// CCW) with derivative damping on the heading rate `rate` (rad per frame) [eqs 6.4–6.7].
    pub fn turn(&self, e: f64, rate: f64) -> f64 {
        let deg = e.to_degrees().clamp(-90.0, 90.0);
        let u = self.ka.output(deg) * self.ka_scale;
        (u - self.derivative_gain(deg) * rate.to_degrees()) * self.k_u
    }

    /// Ka_d at an error of `deg` degrees: the constant, or the tiered values interpolated.
    pub fn derivative_gain(&self, deg: f64) -> f64 {
        let g = &self.ka_d_tiers;
        if g.len() != self.ka.bounds.len() || g.is_empty() {
            return self.ka_d;
        }
        let a = deg.abs();
        let b = &self.ka.bounds;
        let k = self.ka.tier(a);
        if k + 1 >= b.len() {
            return g[k];
        }
        let t = (a - b[k]) / (b[k + 1] - b[k]);
        g[k] + (g[k + 1] - g[k]) * t
    }

    /// The direction factor d [eq 6.11] for an angle error `e` (rad).
    pub fn direction(&self, e: f64) -> f64 {
        let a = normalize_angle(e);
        // The thesis's inequalities are strict on the positive side and inclusive on the
        // negative one; the epsilon keeps −180° + Φm inclusive despite rounding.
        if a.abs() < self.phi_m {
            1.0
        } else if a > PI - self.phi_m || a <= -PI + self.phi_m + 1e-12 {
            -1.0
        } else {
            0.0
        }
    }
}

/// The targeting (shoot) law [eqs 5.1–5.3, 5.10–5.11, 5.23–5.24].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShootParams {
    /// VC: forward wheel speed (m/s).
    pub vc: f64,
    /// Ka_p: wheel speed per radian of angle error (m/s per rad).
    pub kap: f64,
    /// k_sf: scale of the ball-target angle [eqs 5.10, 5.11] (1 gives eq 5.3).
    pub ksf: f64,
    /// Ka_d: wheel speed per radian per frame of heading rate [eq 5.23].
    pub kad: f64,
}

impl Default for ShootParams {
    fn default() -> Self {
        ShootParams {
            vc: 0.8,
            kap: 0.6,
            ksf: 1.0,
            kad: 0.0,
        }
    }
}

/// Wheel speeds of the targeting law for a robot at `r` with heading `theta` (previous heading
/// `prev_theta`), ball at `ball`, aiming at `target`: φ3 = φ2 + k_sf·(φ2 − φ1), θ_e = φ3 − θ_r,
/// V_L = V_C − Ka_p·θ_e + Ka_d·θ̇_r, V_R = V_C + Ka_p·θ_e − Ka_d·θ̇_r (angles wrapped).
pub fn targeting_law(
    p: &ShootParams,
    r: Vec2,
    theta: f64,
    prev_theta: f64,
    ball: Vec2,
    target: Vec2,
) -> WheelSpeeds {
    let rb = ball - r;
    let bt = target - ball;
    let phi2 = rb.y.atan2(rb.x);
    let phi1 = bt.y.atan2(bt.x);
    let phi3 = normalize_angle(phi2 + p.ksf * normalize_angle(phi2 - phi1));
    let e = normalize_angle(phi3 - theta);
    let rate = angle_diff(theta, prev_theta);
    WheelSpeeds::new(
        p.vc - p.kap * e + p.kad * rate,
        p.vc + p.kap * e - p.kad * rate,
    )
}

/// Astolfi's polar controller (ρ, α, β) with reverse driving.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PolarParams {
    /// k_ρ (1/s).
    pub k_rho: f64,
    /// k_α (1/s).
    pub k_alpha: f64,
    /// k_β (1/s, negative).
    pub k_beta: f64,
    /// Top forward speed (m/s).
    pub v_max: f64,
    /// Inside this distance only the heading is controlled (m).
    pub arrive: f64,
    /// Wheel base (m).
    pub wheel_base: f64,
    /// Wheel command limit (m/s).
    pub v_wmax: f64,
}

impl Default for PolarParams {
    fn default() -> Self {
        PolarParams {
            k_rho: 3.0,
            k_alpha: 8.0,
            k_beta: -2.0,
            v_max: 1.5,
            arrive: 0.004,
            wheel_base: 0.065,
            v_wmax: 1.6,
        }
    }
}

/// Which controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// TTA + PPA with velocity profiling, TTA-Short parameters.
    Tta,
    /// The same with TTA-Long parameters.
    TtaLong,
    /// PD position control with tiered gains, then a turn to the final heading.
    Pd,
    /// Turn to face the target, drive, turn to the final heading (PD in each phase).
    TurnMoveTurn,
    /// Astolfi's polar move-to-pose controller.
    Polar,
}

impl ControllerKind {
    /// Every kind, with its command-line name.
    pub const ALL: [(&'static str, ControllerKind); 5] = [
        ("tta", ControllerKind::Tta),
        ("tta-long", ControllerKind::TtaLong),
        ("pd", ControllerKind::Pd),
        ("turn-move-turn", ControllerKind::TurnMoveTurn),
        ("polar", ControllerKind::Polar),
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k)| *k == self)
            .map_or("?", |(n, _)| n)
    }

    /// Parses a name.
    pub fn from_name(s: &str) -> Result<Self, Error> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, k)| *k)
            .ok_or_else(|| Error::UnknownName {
                kind: "controller",
                name: s.to_string(),
                expected: Self::ALL.map(|(n, _)| n).join(", "),
            })
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct PerRobot {
    profile: ProfileState,
    prev_theta: Option<f64>,
    /// Turn-move-turn phase: 0 turn, 1 move, 2 final turn.
    phase: u8,
    arrived: bool,
}

/// All settings of the thesis controllers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ThesisParams {
    /// Profiling, TTA and PPA.
    pub profile: ProfileParams,
    /// PD gains.
    pub pd: PdParams,
    /// Targeting law.
    pub shoot: ShootParams,
    /// Polar controller.
    pub polar: PolarParams,
}

/// One controller kind serving any number of robots (state is kept per robot).
#[derive(Debug, Clone)]
pub struct ThesisController {
    kind: ControllerKind,
    params: ThesisParams,
    robots: Vec<(RobotId, PerRobot)>,
    obstacles: Vec<crate::univector::Obstacle>,
}

impl ThesisController {
    /// A controller of `kind`; TTA-Long replaces the profile's triangle parameters.
    pub fn new(kind: ControllerKind, mut params: ThesisParams) -> Self {
        if kind == ControllerKind::TtaLong {
            let l = ProfileParams::tta_long();
            params.profile.tri_max = l.tri_max;
            params.profile.tri_off = l.tri_off;
            params.profile.tri_cur = l.tri_cur;
        }
        ThesisController {
            kind,
            params,
            robots: Vec::new(),
            obstacles: Vec::new(),
        }
    }

    /// Its parameters.
    pub fn params(&self) -> &ThesisParams {
        &self.params
    }

    fn state(&mut self, id: RobotId) -> &mut PerRobot {
        let k = match self.robots.iter().position(|(r, _)| *r == id) {
            Some(k) => k,
            None => {
                self.robots.push((id, PerRobot::default()));
                self.robots.len() - 1
            }
        };
        &mut self.robots[k].1
    }

    fn face(&self, e: f64, rate: f64, omega: f64) -> WheelSpeeds {
        match self.kind {
            ControllerKind::Tta | ControllerKind::TtaLong => {
                let p = &self.params.profile;
                let e = normalize_angle(e - omega * p.lead);
                let va = p.v_angular(e).copysign(e);
                WheelSpeeds::new(-va, va)
            }
            ControllerKind::Polar => {
                let p = &self.params.polar;
                let w = (p.k_alpha * e).clamp(-10.0, 10.0);
                WheelSpeeds::from_unicycle(0.0, w, p.wheel_base).saturated(p.v_wmax)
            }
            _ => {
                let t = self.params.pd.turn(e, rate);
                WheelSpeeds::new(-t, t).saturated(self.params.pd.v_wmax)
            }
        }
    }

    fn pd_drive(&self, r: &TrackedRobot, target: Vec2, rate: f64, final_speed: f64) -> WheelSpeeds {
        let p = &self.params.pd;
        let d = target - r.pose.position();
        let bearing = d.y.atan2(d.x);
        let e = normalize_angle(bearing - r.pose.theta);
        let dir = p.direction(e);
        // Turn the end of the robot that leads (the rear when reversing).
        let e_turn = if dir < 0.0 || (dir == 0.0 && e.abs() > FRAC_PI_2) {
            normalize_angle(e - PI.copysign(e))
        } else {
            e
        };
        let speed_along = r.vel.dot(Vec2::new(r.pose.theta.cos(), r.pose.theta.sin()));
        let s_e = (final_speed - speed_along * dir) * 100.0;
        let lin = (p.kd.output(d.norm() * 100.0) + p.kd_d * s_e) / 100.0 * dir;
        let t = p.turn(e_turn, rate);
        WheelSpeeds::new(lin - t, lin + t).saturated(p.v_wmax)
    }

    fn go_to_pose(
        &mut self,
        r: &TrackedRobot,
        target: Vec2,
        heading: f64,
        final_speed: f64,
    ) -> WheelSpeeds {
        let pos = r.pose.position();
        let theta = r.pose.theta;
        // Work on a copy of the robot's state so the parameters can be borrowed, not cloned,
        // every frame; it is written back at the end.
        let mut st = *self.state(r.id);
        let params = &self.params;
        let prev = st.prev_theta.unwrap_or(theta);
        let rate = angle_diff(theta, prev);
        let dist = (target - pos).norm();
        let w = match self.kind {
            ControllerKind::Tta | ControllerKind::TtaLong => {
                let ahead = normalize_angle(theta + r.omega * params.profile.lead);
                let w = profiled_go_to(
                    &params.profile,
                    &mut st.profile,
                    pos,
                    ahead,
                    target,
                    heading,
                );
                st.arrived = st.profile.done;
                w
            }
            ControllerKind::Pd => {
                if dist < params.pd.arrive {
                    let e = normalize_angle(heading - theta);
                    st.arrived = e.abs() < 1f64.to_radians();
                    self.face(e, rate, r.omega)
                } else {
                    st.arrived = false;
                    self.pd_drive(r, target, rate, final_speed)
                }
            }
            ControllerKind::TurnMoveTurn => {
                let d = target - pos;
                let bearing = d.y.atan2(d.x);
                let mut phase = st.phase;
                if dist < params.pd.arrive {
                    phase = 2;
                } else if phase == 2 && dist > 3.0 * params.pd.arrive {
                    phase = 0;
                }
                let e = normalize_angle(bearing - theta);
                let w = match phase {
                    0 => {
                        if e.abs() < 3f64.to_radians() {
                            phase = 1;
                        }
                        self.face(e, rate, r.omega)
                    }
                    1 => {
                        if e.abs() > 20f64.to_radians() && dist > 0.05 {
                            phase = 0;
                        }
                        // Forward only: the robot was turned to face the target.
                        let p = &params.pd;
                        let lin = p.kd.output(dist * 100.0) / 100.0;
                        let t = p.turn(e, rate);
                        WheelSpeeds::new(lin - t, lin + t).saturated(p.v_wmax)
                    }
                    _ => self.face(normalize_angle(heading - theta), rate, r.omega),
                };
                st.phase = phase;
                st.arrived =
                    phase == 2 && normalize_angle(heading - theta).abs() < 1f64.to_radians();
                w
            }
            ControllerKind::Polar => {
                let p = &params.polar;
                let d = target - pos;
                let rho = d.norm();
                if rho < p.arrive {
                    let e = normalize_angle(heading - theta);
                    st.arrived = e.abs() < 1f64.to_radians();
                    self.face(e, rate, r.omega)
                } else {
                    st.arrived = false;
                    let mut alpha = normalize_angle(d.y.atan2(d.x) - theta);
                    let mut sign = 1.0;
                    // Reverse when the goal is behind: the robot is symmetric.
                    if alpha.abs() > FRAC_PI_2 {
                        alpha = normalize_angle(alpha + PI);
                        sign = -1.0;
                    }
                    let theta_dir = if sign > 0.0 {
                        theta
                    } else {
                        normalize_angle(theta + PI)
                    };
                    let beta = normalize_angle(heading - theta_dir - alpha);
                    let v = (p.k_rho * rho).min(p.v_max) * sign;
                    let omega = p.k_alpha * alpha + p.k_beta * beta;
                    WheelSpeeds::from_unicycle(v, omega, p.wheel_base).saturated(p.v_wmax)
                }
            }
        };
        st.prev_theta = Some(theta);
        *self.state(r.id) = st;
        w
    }
}

impl MotionController for ThesisController {
    fn name(&self) -> &str {
        self.kind.name()
    }

    fn set_obstacles(&mut self, obstacles: &[crate::univector::Obstacle]) {
        self.obstacles.clear();
        self.obstacles.extend_from_slice(obstacles);
    }

    fn wheels(&mut self, robot: &TrackedRobot, intent: &Intent) -> WheelSpeeds {
        let theta = robot.pose.theta;
        let prev = self.state(robot.id).prev_theta.unwrap_or(theta);
        let rate = angle_diff(theta, prev);
        let w = match *intent {
            Intent::Stop => WheelSpeeds::new(0.0, 0.0),
            Intent::Wheels(w) => w.saturated(self.params.pd.v_wmax),
            Intent::Face { angle } => self.face(angle_diff(angle, theta), rate, robot.omega),
            Intent::GoTo { target, speed } => {
                let d = target - robot.pose.position();
                let heading = d.y.atan2(d.x);
                let w = self.go_to_pose(robot, target, heading, 0.0);
                let m = w.left.abs().max(w.right.abs());
                return if m > speed && m > 0.0 {
                    w.saturated(speed)
                } else {
                    w
                };
            }
            Intent::GoToPose {
                target,
                heading,
                final_speed,
            } => return self.go_to_pose(robot, target, heading, final_speed),
            Intent::Navigate {
                target,
                guide,
                speed,
            } => crate::navigate(
                robot,
                target,
                guide,
                speed,
                self.params.polar.wheel_base,
                self.params.pd.v_wmax,
                &self.obstacles,
            ),
            Intent::Shoot { ball, target } => targeting_law(
                &self.params.shoot,
                robot.pose.position(),
                theta,
                prev,
                ball,
                target,
            )
            .saturated(self.params.pd.v_wmax),
        };
        self.state(robot.id).prev_theta = Some(theta);
        w
    }

    fn arrived(&self, id: RobotId) -> bool {
        self.robots
            .iter()
            .find(|(r, _)| *r == id)
            .is_some_and(|(_, s)| s.arrived)
    }

    fn virtual_target(&self, id: RobotId) -> Option<Vec2> {
        self.robots
            .iter()
            .find(|(r, _)| *r == id)
            .and_then(|(_, s)| s.profile.virtual_target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kat_11_9_targeting_law() {
        // Case A, in the spec's units (VC = 50, Kap = 0.2 per degree).
        let p = ShootParams {
            vc: 50.0,
            kap: 0.2 * 180.0 / PI,
            ksf: 1.0,
            kad: 0.0,
        };
        let d = f64::to_radians;
        let w = targeting_law(
            &p,
            Vec2::ZERO,
            d(30.0),
            d(30.0),
            Vec2::new(50.0, 50.0),
            Vec2::new(150.0, 0.0),
        );
        assert!(
            (w.left - 32.6869898).abs() < 1e-6 && (w.right - 67.3130102).abs() < 1e-6,
            "{w:?}"
        );
        let half = ShootParams {
            ksf: 0.5,
            ..p.clone()
        };
        let w = targeting_law(
            &half,
            Vec2::ZERO,
            d(30.0),
            d(30.0),
            Vec2::new(50.0, 50.0),
            Vec2::new(150.0, 0.0),
        );
        assert!((w.left - 39.8434949).abs() < 1e-6 && (w.right - 60.1565051).abs() < 1e-6);
        // Eq 5.23 with θ_r previously 28° (2°/frame) and Kad = 1.0 per degree per frame.
        let damp = ShootParams {
            kad: 180.0 / PI,
            ..p.clone()
        };
        let w = targeting_law(
            &damp,
            Vec2::ZERO,
            d(30.0),
            d(28.0),
            Vec2::new(50.0, 50.0),
            Vec2::new(150.0, 0.0),
        );
        assert!((w.left - 34.6869898).abs() < 1e-6 && (w.right - 65.3130102).abs() < 1e-6);
        // Case B needs the wraps.
        let w = targeting_law(
            &p,
            Vec2::ZERO,
            d(170.0),
            d(170.0),
            Vec2::new(-50.0, 10.0),
            Vec2::new(-150.0, 60.0),
        );
        assert!(
            (w.left - 47.2109628).abs() < 1e-6 && (w.right - 52.7890372).abs() < 1e-6,
            "{w:?}"
        );
    }

    #[test]
    fn tc_4_direction_factor() {
        let p = PdParams::default();
        let d = f64::to_radians;
        for (e, f) in [
            (0.0, 1.0),
            (44.9, 1.0),
            (45.0, 0.0),
            (90.0, 0.0),
            (135.0, 0.0),
            (135.1, -1.0),
            (180.0, -1.0),
            (-135.0, -1.0),
            (-135.1, -1.0),
            (-134.9, 0.0),
            (-179.9, -1.0),
        ] {
            assert_eq!(p.direction(d(e)), f, "{e}");
        }
    }

    #[test]
    fn tiered_derivative_is_continuous() {
        let p = PdParams {
            ka_d_tiers: vec![0.0, 0.1, 0.2, 0.4, 0.4, 0.3, 0.2],
            ..PdParams::default()
        };
        assert_eq!(p.derivative_gain(0.0), 0.0);
        assert!((p.derivative_gain(20.0) - 0.4).abs() < 1e-12);
        assert!((p.derivative_gain(3.5) - 0.15).abs() < 1e-12);
        for b in [2.0, 5.0, 10.0, 30.0, 50.0, 70.0] {
            assert!((p.derivative_gain(b - 1e-9) - p.derivative_gain(b)).abs() < 1e-6);
        }
        // The derivative term brakes a turn in the direction of the rate.
        let rate = 2f64.to_radians();
        assert!(p.turn(0.3, rate) < p.turn(0.3, 0.0));
    }

    fn robot(x: f64, y: f64, theta: f64) -> TrackedRobot {
        TrackedRobot {
            id: RobotId::new(robosoc_geom::Side::Home, 0),
            pose: robosoc_geom::Pose::new(x, y, theta),
            vel: Vec2::ZERO,
            omega: 0.0,
            visible: true,
            missing_frames: 0,
            health: Default::default(),
        }
    }

    proptest::proptest! {
        #[test]
        fn outputs_stay_within_the_wheel_limit(
            x in -0.8f64..0.8, y in -0.7f64..0.7, th in -3.1f64..3.1,
            tx in -0.8f64..0.8, ty in -0.7f64..0.7, d in -3.1f64..3.1, k in 0usize..5,
        ) {
            let (_, kind) = ControllerKind::ALL[k];
            let mut c = ThesisController::new(kind, ThesisParams::default());
            let intent = Intent::GoToPose { target: Vec2::new(tx, ty), heading: d, final_speed: 0.0 };
            for _ in 0..3 {
                let w = c.wheels(&robot(x, y, th), &intent);
                proptest::prop_assert!(w.left.abs() <= 1.6 + 1e-9 && w.right.abs() <= 1.6 + 1e-9, "{kind:?} {w:?}");
                proptest::prop_assert!(w.left.is_finite() && w.right.is_finite());
            }
        }

        #[test]
        fn mirror_symmetry(
            x in -0.8f64..0.8, y in 0.05f64..0.7, th in -3.0f64..3.0, d in -3.0f64..3.0, k in 0usize..5,
        ) {
            // Reflecting the world in the x axis mirrors the command: left and right swap.
            let (_, kind) = ControllerKind::ALL[k];
            let mut a = ThesisController::new(kind, ThesisParams::default());
            let mut b = ThesisController::new(kind, ThesisParams::default());
            let t = Vec2::new(0.2, 0.0);
            let wa = a.wheels(&robot(x, y, th), &Intent::GoToPose { target: t, heading: d, final_speed: 0.0 });
            let wb = b.wheels(&robot(x, -y, -th), &Intent::GoToPose { target: t, heading: -d, final_speed: 0.0 });
            proptest::prop_assert!((wa.left - wb.right).abs() < 1e-9 && (wa.right - wb.left).abs() < 1e-9,
                "{kind:?} {wa:?} {wb:?}");
        }
    }

    #[test]
    fn pd_turn_is_odd_and_bounded() {
        let p = PdParams::default();
        for e in [-3.0, -1.0, -0.1, 0.0, 0.2, 1.5, 3.1] {
            let t = p.turn(e, 0.0);
            assert!((t + p.turn(-e, 0.0)).abs() < 1e-12);
            assert!(t.abs() <= 31.7905 * 0.85 * 0.022 + 1e-9);
        }
        let names: Vec<_> = ControllerKind::ALL.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, ["tta", "tta-long", "pd", "turn-move-turn", "polar"]);
        assert!(ControllerKind::from_name("fuzzy")
            .unwrap_err()
            .to_string()
            .contains("tta-long"));
    }
}
