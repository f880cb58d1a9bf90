//! The thesis's advanced positioning [§6.3–6.6, Fig 6.14]: input pre-processing [eq 6.13], the
//! Triangular Targeting Algorithm [eqs 6.14–6.18], the Proximity Positioning Algorithm inside a
//! small circle with hysteresis, and velocity profiling — angular [eq 6.20], linear [eq 6.21]
//! and cross-effect [eqs 6.22, 6.23] — with the optimised cross-effect curve and the
//! linear-velocity clamp (spec `motion.md` §8.5, §8.6 forms).
//!
//! SI inside: metres, radians, m/s of wheel rim speed. The spec's defaults (cm, degrees, cm/s)
//! are converted in [`ProfileParams::tta_short`].

use robosoc_geom::{normalize_angle, Vec2, WheelSpeeds};
use serde::{Deserialize, Serialize};

use crate::Error;

/// Which cross-effect curve V_F(|θ_e|) is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CrossEffect {
    /// exp(−|θ_e|/RCEC) [eq 6.22], the thesis's first, non-optimised curve.
    Exponential,
    /// The optimised "fuzzy" curve [Fig 6.31]: 1 up to θ_A, a smoothstep down to 0 at θ_B.
    Fuzzy,
}

/// Every parameter of the profiled controller, named as in the thesis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProfileParams {
    /// RAO: angle error below which no turning is commanded (rad).
    pub rao: f64,
    /// RAC: angular curvature (rad).
    pub rac: f64,
    /// RAM: top turning speed per wheel (m/s).
    pub ram: f64,
    /// RLM: top linear speed (m/s).
    pub rlm: f64,
    /// RLC: linear curvature (m).
    pub rlc: f64,
    /// RCEC: cross-effect curvature of the exponential curve (rad).
    pub rcec: f64,
    /// Cross-effect curve.
    pub cross_effect: CrossEffect,
    /// θ_A of the fuzzy curve (rad).
    pub theta_a: f64,
    /// θ_B of the fuzzy curve (rad).
    pub theta_b: f64,
    /// Clamp the linear velocity by the angular one [Fig 6.32].
    pub clamp: bool,
    /// V_Ak of the clamp (m/s).
    pub v_ak: f64,
    /// V_min of the clamp (m/s).
    pub v_min: f64,
    /// Wheel command limit (m/s).
    pub v_wmax: f64,
    /// Use the Triangular Targeting Algorithm (off: head straight for the target).
    pub tta: bool,
    /// triCur: curvature of the triangle height against alignment error (rad).
    pub tri_cur: f64,
    /// triMax: largest triangle height (m).
    pub tri_max: f64,
    /// triOff: distance up to which the height grows with the distance (m).
    pub tri_off: f64,
    /// Diameter of the circle inside which PPA takes over (m).
    pub circle: f64,
    /// Hysteresis on leaving the circle (m).
    pub hysteresis: f64,
    /// PPA is done when the along-heading error is below this (m).
    pub ppa_tolerance: f64,
    /// Heading lead (s): the controller steers on θ + ω·lead, the heading the robot will have
    /// once the motors (first-order lag) have followed the command — beyond the thesis; 0 turns
    /// it off.
    pub lead: f64,
}

impl Default for ProfileParams {
    fn default() -> Self {
        Self::tta_short()
    }
}

impl ProfileParams {
    /// TTA-Short, the set normally used: the spec's proposed defaults with triCur, triOff and
    /// RAC from `robosoc motion tune` (coordinate descent over four postures with camera noise
    /// in the loop: mean frames to pose 223 → 117 with every final and approach error bound
    /// met; see REPRODUCTION.md).
    pub fn tta_short() -> Self {
        let d = f64::to_radians;
        ProfileParams {
            rac: d(27.5),
            tri_cur: d(42.5),
            tri_off: 0.40,
            ..Self::spec_proposed()
        }
    }

    /// The spec's proposed defaults (`motion.md` §12), which its known-answer tests use.
    pub fn spec_proposed() -> Self {
        let d = f64::to_radians;
        ProfileParams {
            rao: d(1.5),
            rac: d(30.0),
            ram: 0.30,
            rlm: 1.50,
            rlc: 0.20,
            rcec: d(30.0),
            cross_effect: CrossEffect::Fuzzy,
            theta_a: d(10.0),
            theta_b: d(60.0),
            clamp: true,
            v_ak: 0.05,
            v_min: 0.20,
            v_wmax: 1.60,
            tta: true,
            tri_cur: d(30.0),
            tri_max: 0.25,
            tri_off: 0.30,
            circle: 0.02,
            hysteresis: 0.01,
            ppa_tolerance: 0.0025,
            lead: 0.0,
        }
    }

    /// TTA-Long: wider arcs, near-optimal at long range (spec §12: triCur 30°, triMax 40 cm,
    /// triOff 40 cm).
    pub fn tta_long() -> Self {
        ProfileParams {
            tri_max: 0.40,
            tri_off: 0.40,
            tri_cur: 30f64.to_radians(),
            ..Self::tta_short()
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), Error> {
        let pos = [
            ("rac", self.rac),
            ("ram", self.ram),
            ("rlm", self.rlm),
            ("rlc", self.rlc),
            ("rcec", self.rcec),
            ("v_wmax", self.v_wmax),
            ("tri_cur", self.tri_cur),
            ("tri_off", self.tri_off),
            ("circle", self.circle),
        ];
        for (n, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidProfile {
                    name: n,
                    reason: format!("must be positive, got {v}"),
                });
            }
        }
        let nonneg = [
            ("rao", self.rao),
            ("tri_max", self.tri_max),
            ("hysteresis", self.hysteresis),
            ("ppa_tolerance", self.ppa_tolerance),
            ("lead", self.lead),
            ("v_ak", self.v_ak),
            ("v_min", self.v_min),
        ];
        for (n, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidProfile {
                    name: n,
                    reason: format!("must be >= 0, got {v}"),
                });
            }
        }
        if !(self.theta_b > self.theta_a && self.theta_a >= 0.0) {
            return Err(Error::ProfileThetaOrder);
        }
        if self.v_ak >= self.ram {
            return Err(Error::InvalidProfile {
                name: "v_ak",
                reason: "must be below ram".into(),
            });
        }
        Ok(())
    }

    /// Angular profile V_A(|e|) [eq 6.20].
    pub fn v_angular(&self, e: f64) -> f64 {
        let a = e.abs();
        if a < self.rao {
            0.0
        } else {
            (1.0 - (-(a - self.rao) / self.rac).exp()) * self.ram
        }
    }

    /// Linear profile V_LIN(|d|) [eq 6.21].
    pub fn v_linear(&self, d: f64) -> f64 {
        (1.0 - (-d.abs() / self.rlc).exp()) * self.rlm
    }

    /// Cross-effect factor V_F(|e|) [eq 6.22 or Fig 6.31].
    pub fn v_cross(&self, e: f64) -> f64 {
        let a = e.abs();
        match self.cross_effect {
            CrossEffect::Exponential => (-a / self.rcec).exp(),
            CrossEffect::Fuzzy => {
                if a <= self.theta_a {
                    1.0
                } else if a >= self.theta_b {
                    0.0
                } else {
                    let x = (a - self.theta_a) / (self.theta_b - self.theta_a);
                    1.0 - (3.0 * x * x - 2.0 * x * x * x)
                }
            }
        }
    }

    /// The linear-velocity clamp V_clamp(|V_A|) [Fig 6.32].
    pub fn v_clamp(&self, va: f64) -> f64 {
        let a = va.abs();
        if a <= self.v_ak {
            self.rlm
        } else {
            let t = ((a - self.v_ak) / (self.ram - self.v_ak)).min(1.0);
            self.rlm - (self.rlm - self.v_min) * t
        }
    }

    /// Wheel speeds for heading error `e` = wrap(μ − θ_r) (positive: turn CCW) and distance
    /// `d` [eq 6.23 with spec §8.4's two-wheel form]: turning takes priority over driving.
    pub fn wheels(&self, e: f64, d: f64) -> WheelSpeeds {
        let va = self.v_angular(e);
        let mut lin = self.v_linear(d) * self.v_cross(e);
        if self.clamp {
            lin = lin.min(self.v_clamp(va));
        }
        lin = lin.min(self.v_wmax - va).max(0.0);
        let s = if e >= 0.0 { 1.0 } else { -1.0 };
        WheelSpeeds::new(lin - s * va, lin + s * va)
    }
}

/// The triangle of one TTA frame [eqs 6.13–6.18].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// λ: robot-to-target angle (rad).
    pub lambda: f64,
    /// β: alignment error (rad).
    pub beta: f64,
    /// d_RT (m).
    pub d_rt: f64,
    /// h: signed height, positive to the left of R→T (m).
    pub h: f64,
    /// d_RV (m).
    pub d_rv: f64,
    /// μ: robot-to-virtual-target angle (rad).
    pub mu: f64,
    /// The virtual target V.
    pub virtual_target: Vec2,
}

/// Builds the triangle for robot `r`, target `t`, final angle `delta`. `prev_side` keeps the
/// protrusion side while |β| > 170°, where it would otherwise flip every frame.
pub fn triangle(p: &ProfileParams, r: Vec2, t: Vec2, delta: f64, prev_side: f64) -> Triangle {
    let d = t - r;
    let d_rt = d.norm();
    let lambda = d.y.atan2(d.x);
    let beta = normalize_angle(lambda - delta);
    if d_rt == 0.0 {
        return Triangle {
            lambda,
            beta,
            d_rt,
            h: 0.0,
            d_rv: 0.0,
            mu: lambda,
            virtual_target: t,
        };
    }
    let side = if beta.abs() > 170f64.to_radians() && prev_side != 0.0 {
        prev_side
    } else if beta >= 0.0 {
        1.0
    } else {
        -1.0
    };
    // The adopted sign (spec §6): the triangle bulges towards +β, so the robot leaves on the
    // circular-arc heading side and arrives behind the target facing δ.
    let h_max = (p.tri_max / p.tri_off * d_rt).min(p.tri_max);
    let h = side * (1.0 - (-beta.abs() / p.tri_cur).exp()) * h_max;
    let half = d_rt / 2.0;
    let d_rv = (h * h + half * half).sqrt();
    let mu = normalize_angle(lambda + h.atan2(half));
    let n = Vec2::new(-lambda.sin(), lambda.cos());
    let virtual_target = r + d * 0.5 + n * h;
    Triangle {
        lambda,
        beta,
        d_rt,
        h,
        d_rv,
        mu,
        virtual_target,
    }
}

/// TTA or PPA, with hysteresis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Triangular targeting outside the circle.
    #[default]
    Tta,
    /// Proximity positioning inside it.
    Ppa,
}

/// Per-robot state of the profiled controller.
#[derive(Debug, Clone, Copy, Default)]
pub struct ProfileState {
    /// Current mode.
    pub mode: Mode,
    /// Protrusion side kept near |β| = 180°.
    pub side: f64,
    /// The latest virtual target.
    pub virtual_target: Option<Vec2>,
    /// PPA has removed the along-heading and heading errors.
    pub done: bool,
    /// TTA→PPA switches so far.
    pub switches: u32,
}

/// One frame of the profiled go-to-pose controller for a robot at `r` facing `theta`, to target
/// `t` with final heading `delta` (spec §9's per-frame algorithm).
pub fn profiled_go_to(
    p: &ProfileParams,
    st: &mut ProfileState,
    r: Vec2,
    theta: f64,
    t: Vec2,
    delta: f64,
) -> WheelSpeeds {
    let d_rt = (t - r).norm();
    match st.mode {
        Mode::Tta if d_rt < p.circle / 2.0 => {
            st.mode = Mode::Ppa;
            st.switches += 1;
        }
        Mode::Ppa if d_rt > p.circle / 2.0 + p.hysteresis => {
            st.mode = Mode::Tta;
            st.done = false;
        }
        _ => {}
    }
    match st.mode {
        Mode::Ppa => {
            // Heading locked to δ; drive along it (forwards or backwards) to the line through
            // the target at right angles to δ.
            st.virtual_target = Some(t);
            let f = Vec2::new(delta.cos(), delta.sin());
            let x_err = (t - r).dot(f);
            let e = normalize_angle(delta - theta);
            let va = p.v_angular(e);
            let mut lin = x_err.signum() * p.v_linear(x_err) * p.v_cross(e);
            if x_err.abs() < p.ppa_tolerance {
                lin = 0.0;
            }
            st.done = lin == 0.0 && e.abs() < p.rao.max(1e-9);
            let lin = lin.clamp(-(p.v_wmax - va), p.v_wmax - va);
            let s = if e >= 0.0 { 1.0 } else { -1.0 };
            WheelSpeeds::new(lin - s * va, lin + s * va)
        }
        Mode::Tta => {
            st.done = false;
            let (mu, d_e) = if p.tta {
                let tri = triangle(p, r, t, delta, st.side);
                st.side = if tri.h != 0.0 {
                    tri.h.signum()
                } else {
                    st.side
                };
                st.virtual_target = Some(tri.virtual_target);
                (tri.mu, tri.d_rv)
            } else {
                st.virtual_target = Some(t);
                let d = t - r;
                (d.y.atan2(d.x), d_rt)
            };
            p.wheels(normalize_angle(mu - theta), d_e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cm(x: f64, y: f64) -> Vec2 {
        Vec2::new(x / 100.0, y / 100.0)
    }

    #[test]
    fn tc_9_profiles() {
        let p = ProfileParams::spec_proposed();
        let d = f64::to_radians;
        for (a, va) in [
            (0.0, 0.0),
            (1.0, 0.0),
            (2.0, 0.496),
            (5.0, 3.304),
            (10.0, 7.402),
            (20.0, 13.808),
            (30.0, 18.398),
            (45.0, 22.963),
            (90.0, 28.430),
        ] {
            assert!((p.v_angular(d(a)) * 100.0 - va).abs() < 1e-3, "{a}");
        }
        for (x, v) in [
            (1.0, 7.316),
            (5.0, 33.180),
            (10.0, 59.020),
            (20.0, 94.818),
            (60.0, 142.532),
            (100.0, 148.989),
            (2.5, 17.625),
            (40.0, 129.700),
        ] {
            assert!((p.v_linear(x / 100.0) * 100.0 - v).abs() < 1e-3, "{x}");
        }
        let e = ProfileParams {
            cross_effect: CrossEffect::Exponential,
            ..p.clone()
        };
        for (a, f, z) in [
            (5.0, 0.8465, 1.0),
            (20.0, 0.5134, 0.896),
            (30.0, 0.3679, 0.648),
            (45.0, 0.2231, 0.216),
            (60.0, 0.1353, 0.0),
            (90.0, 0.0498, 0.0),
        ] {
            assert!((e.v_cross(d(a)) - f).abs() < 1e-4, "{a}");
            assert!((p.v_cross(d(a)) - z).abs() < 1e-3, "{a}");
        }
        assert!(
            (p.v_cross(d(15.0)) - 0.972).abs() < 1e-3 && (p.v_cross(d(35.0)) - 0.5).abs() < 1e-9
        );
        for (va, c) in [
            (0.0, 150.0),
            (5.0, 150.0),
            (10.0, 124.0),
            (20.0, 72.0),
            (30.0, 20.0),
        ] {
            assert!((p.v_clamp(va / 100.0) * 100.0 - c).abs() < 1e-9, "{va}");
        }
    }

    #[test]
    fn tc_10_wheel_mapping() {
        let p = ProfileParams::spec_proposed();
        let w = p.wheels(20f64.to_radians(), 0.50);
        assert!(
            (w.left * 100.0 - 90.392).abs() < 2e-3 && (w.right * 100.0 - 118.007).abs() < 2e-3,
            "{w:?}"
        );
        let m = p.wheels(-20f64.to_radians(), 0.50);
        assert!((m.left - w.right).abs() < 1e-12 && (m.right - w.left).abs() < 1e-12);
        let s = p.wheels(1f64.to_radians(), 0.50);
        assert!((s.left * 100.0 - 137.687).abs() < 2e-3 && s.left == s.right);
    }

    #[test]
    fn tc_6_7_8_triangle() {
        let p = ProfileParams::spec_proposed();
        let d = f64::to_radians;
        // TC-6: heights at d_RT = 10 and 60 cm.
        for (drt, beta, h) in [
            (10.0, 10.0, 2.362),
            (10.0, 90.0, 7.918),
            (60.0, 30.0, 15.803),
            (60.0, 180.0, 24.938),
            (60.0, -30.0, -15.803),
        ] {
            let delta = 0.0;
            // Robot placed so that λ = β with the target at the origin.
            let r = Vec2::new(-drt / 100.0 * d(beta).cos(), -drt / 100.0 * d(beta).sin());
            let tri = triangle(&p, r, Vec2::ZERO, delta, 0.0);
            assert!(
                (tri.h * 100.0 - h).abs() < 2e-3,
                "{drt} {beta}: {}",
                tri.h * 100.0
            );
        }
        // TC-7: the adopted side puts μ above λ (the circular-arc side).
        let tri = triangle(&p, cm(-50.0, -30.0), Vec2::ZERO, 0.0, 0.0);
        assert!((tri.lambda.to_degrees() - 30.964).abs() < 1e-3);
        assert!((tri.mu.to_degrees() - 59.863).abs() < 1e-3);
        assert!((tri.virtual_target - cm(-33.28, -1.20)).norm() < 1e-4);
        // TC-8 rows.
        for (r, h, mu, v) in [
            (cm(-75.0, 40.0), -15.193, -47.74, cm(-44.65, 6.59)),
            (cm(-20.0, 10.0), -10.947, -70.96, cm(-14.90, -4.79)),
            (cm(0.0, 50.0), -23.755, -133.54, cm(-23.76, 25.00)),
            (cm(50.0, 50.0), -24.722, -169.96, cm(7.52, 42.48)),
        ] {
            let tri = triangle(&p, r, Vec2::ZERO, 0.0, 0.0);
            assert!((tri.h * 100.0 - h).abs() < 2e-3, "{r:?}");
            assert!((tri.mu.to_degrees() - mu).abs() < 1e-2, "{r:?}");
            assert!((tri.virtual_target - v).norm() < 1e-4, "{r:?}");
        }
    }

    #[test]
    fn tc_11_full_frames() {
        let p = ProfileParams::spec_proposed();
        let exp = ProfileParams {
            cross_effect: CrossEffect::Exponential,
            clamp: false,
            ..p.clone()
        };
        let mut st = ProfileState::default();
        // (a) Fig 6.41 start.
        let w = profiled_go_to(
            &p,
            &mut st,
            cm(20.0, 25.0),
            90f64.to_radians(),
            cm(130.0, 110.0),
            0.0,
        );
        assert!(
            (w.left * 100.0 - 81.471).abs() < 5e-3 && (w.right * 100.0 - 39.317).abs() < 5e-3,
            "{w:?}"
        );
        let mut st = ProfileState::default();
        let w = profiled_go_to(
            &exp,
            &mut st,
            cm(20.0, 25.0),
            90f64.to_radians(),
            cm(130.0, 110.0),
            0.0,
        );
        assert!(
            (w.left * 100.0 - 62.343).abs() < 5e-3 && (w.right * 100.0 - 20.189).abs() < 5e-3,
            "{w:?}"
        );
        assert!((st.virtual_target.unwrap() - cm(64.065, 81.651)).norm() < 1e-4);
        // (b) Fig 6.40 start: a pure spin with the optimised curve.
        let mut st = ProfileState::default();
        let w = profiled_go_to(
            &p,
            &mut st,
            cm(135.0, 105.0),
            90f64.to_radians(),
            cm(110.0, 65.0),
            0.0,
        );
        assert!(
            (w.left * 100.0 + 28.941).abs() < 5e-3 && (w.right * 100.0 - 28.941).abs() < 5e-3,
            "{w:?}"
        );
        let mut st = ProfileState::default();
        let w = profiled_go_to(
            &exp,
            &mut st,
            cm(135.0, 105.0),
            90f64.to_radians(),
            cm(110.0, 65.0),
            0.0,
        );
        assert!(
            (w.left * 100.0 + 24.822).abs() < 5e-3 && (w.right * 100.0 - 33.060).abs() < 5e-3,
            "{w:?}"
        );
        // (c) Diagonal, TTA off.
        let off = ProfileParams {
            tta: false,
            ..p.clone()
        };
        let mut st = ProfileState::default();
        let w = profiled_go_to(
            &off,
            &mut st,
            cm(20.0, 20.0),
            0.0,
            cm(130.0, 110.0),
            90f64.to_radians(),
        );
        assert!(
            (w.left * 100.0 - 34.354).abs() < 5e-3 && (w.right * 100.0 - 77.329).abs() < 5e-3,
            "{w:?}"
        );
    }

    #[test]
    fn hysteresis_switches_once() {
        let p = ProfileParams::spec_proposed();
        let mut st = ProfileState::default();
        let t = Vec2::ZERO;
        for x in [0.05, 0.009, 0.012, 0.019, 0.012, 0.021, 0.009] {
            profiled_go_to(&p, &mut st, Vec2::new(-x, 0.0), 0.0, t, 0.0);
        }
        // In at 0.9 cm, stays in until beyond 2.0 cm, out at 2.1, in again at 0.9.
        assert_eq!((st.mode, st.switches), (Mode::Ppa, 2));
        assert!(ProfileParams::tta_long().validate().is_ok());
        assert!(ProfileParams { rac: 0.0, ..p }.validate().is_err());
    }
}
