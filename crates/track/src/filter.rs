//! The thesis's tracking filters [§5.2–5.4, App. B]: the g-h (alpha-beta) filter, its angle
//! variant that wraps to ±π, and the g-h-k (constant-acceleration) filter, generic over the
//! quantity filtered (a scalar or a 2-D vector), plus the classical gain formulas.
//!
//! Naming follows the spec (`tracking.md` §1.4): after `update(y)` the filter holds the
//! *filtered* state (xf, vf, af); [`GhFilter::prior`] is the prediction the residual was formed
//! against (xp, from data up to the previous frame) and [`GhFilter::prediction`] the one-step
//! look-ahead xf + T·vf (the "predicted value" of the thesis's class).

use robosoc_geom::{normalize_angle, Vec2};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::ops::{Add, Mul, Sub};

use crate::Error;

/// A quantity the filters can track: a vector space over `f64`.
pub trait FilterValue:
    Copy + Debug + PartialEq + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self>
{
    /// The zero of the space.
    const ZERO: Self;
}

impl FilterValue for f64 {
    const ZERO: f64 = 0.0;
}

impl FilterValue for Vec2 {
    const ZERO: Vec2 = Vec2::ZERO;
}

/// Gains of one filter. `k = 0` makes the g-h-k filter exactly a g-h filter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterParams {
    /// Position gain g (0 < g ≤ 1 for smoothing).
    pub g: f64,
    /// Velocity gain h.
    pub h: f64,
    /// Acceleration gain k, in the thesis's 2k/T² convention [eq 5.18]; 0 for a g-h filter.
    #[serde(default)]
    pub k: f64,
}

impl FilterParams {
    /// A g-h filter's gains.
    pub const fn gh(g: f64, h: f64) -> Self {
        FilterParams { g, h, k: 0.0 }
    }

    /// A g-h-k filter's gains.
    pub const fn ghk(g: f64, h: f64, k: f64) -> Self {
        FilterParams { g, h, k }
    }

    /// Rejects gains outside the stable region (spec §5.2: g > 0, h ≥ 0, 4 − 2g − h > 0;
    /// h = 0 is allowed because the thesis's sweep uses it: plain exponential smoothing).
    pub fn validate(&self, what: &str) -> Result<(), Error> {
        let ok = self.g.is_finite()
            && self.h.is_finite()
            && self.k.is_finite()
            && self.g > 0.0
            && self.g <= 2.0
            && self.h >= 0.0
            && self.k >= 0.0
            && 4.0 - 2.0 * self.g - self.h > 0.0;
        if ok {
            Ok(())
        } else {
            Err(Error::UnstableGains {
                what: what.to_string(),
                g: self.g,
                h: self.h,
                k: self.k,
            })
        }
    }
}

/// The Benedict–Bordner velocity gain for a position gain g: h = g²/(2 − g), the g-h pair that
/// minimises the transient error for a given noise reduction.
pub fn benedict_bordner(g: f64) -> f64 {
    g * g / (2.0 - g)
}

/// Critically damped g-h gains for a damping parameter θ in [0, 1): g = 1 − θ², h = (1 − θ)²
/// (the error dynamics have a double pole at θ).
pub fn critical_damping(theta: f64) -> (f64, f64) {
    (1.0 - theta * theta, (1.0 - theta) * (1.0 - theta))
}

/// Critically damped g-h-k gains (triple pole at θ), in the 2k/T² convention:
/// g = 1 − θ³, h = 1.5·(1 − θ²)·(1 − θ), k = 0.5·(1 − θ)³ (spec KAT 11.5).
pub fn critical_damping_ghk(theta: f64) -> (f64, f64, f64) {
    let u = 1.0 - theta;
    (
        1.0 - theta * theta * theta,
        1.5 * (1.0 - theta * theta) * u,
        0.5 * u * u * u,
    )
}

/// Least-squares (expanding-memory) g-h gains after n samples:
/// g = 2(2n + 1)/((n + 1)(n + 2)), h = 6/((n + 1)(n + 2)). Using these for n = 0, 1, 2, … makes
/// the filter an exact least-squares line fit of everything seen so far.
pub fn least_squares(n: u32) -> (f64, f64) {
    let n = n as f64;
    let den = (n + 1.0) * (n + 2.0);
    (2.0 * (2.0 * n + 1.0) / den, 6.0 / den)
}

/// The g-h (alpha-beta) filter: constant-velocity model [eqs 5.4–5.9].
#[derive(Debug, Clone, PartialEq)]
pub struct GhFilter<T: FilterValue> {
    g: f64,
    h: f64,
    dt: f64,
    x: T,
    v: T,
    xp: T,
    residual: T,
    initialised: bool,
}

impl<T: FilterValue> GhFilter<T> {
    /// A filter that starts on its first measurement (xf = y, vf = 0; spec §5.3), with sample
    /// time `dt` seconds.
    pub fn new(g: f64, h: f64, dt: f64) -> Self {
        GhFilter {
            g,
            h,
            dt,
            x: T::ZERO,
            v: T::ZERO,
            xp: T::ZERO,
            residual: T::ZERO,
            initialised: false,
        }
    }

    /// A filter with an explicit initial state, which the first measurement corrects like any
    /// other (the thesis's class and filterpy's `GHFilter(x, dx, dt, g, h)` start this way).
    pub fn with_state(x0: T, v0: T, g: f64, h: f64, dt: f64) -> Self {
        GhFilter {
            x: x0,
            v: v0,
            xp: x0,
            initialised: true,
            ..Self::new(g, h, dt)
        }
    }

    /// Takes one measurement and returns the filtered value.
    pub fn update(&mut self, y: T) -> T {
        if !self.initialised {
            self.x = y;
            self.v = T::ZERO;
            self.xp = y;
            self.residual = T::ZERO;
            self.initialised = true;
            return y;
        }
        // Transition [eqs 5.6, 5.7].
        let vp = self.v;
        self.xp = self.x + vp * self.dt;
        // Update [eqs 5.4, 5.5]. Appendix B's listing subtracts (h/T)·r for the predicted
        // velocity; the equations add it, and so do we (spec §8.3: the minus pushes the
        // prediction against the residual).
        let r = y - self.xp;
        self.residual = r;
        self.v = vp + r * (self.h / self.dt);
        self.x = self.xp + r * self.g;
        self.x
    }

    /// No measurement this frame: the state moves on along the model (xf ← xp, vf ← vp), so a
    /// missing detection coasts on the prediction.
    pub fn coast(&mut self) {
        if self.initialised {
            self.xp = self.x + self.v * self.dt;
            self.x = self.xp;
            self.residual = T::ZERO;
        }
    }

    /// Filtered value xf after the latest measurement.
    pub fn value(&self) -> T {
        self.x
    }

    /// Filtered velocity vf (units per second).
    pub fn velocity(&self) -> T {
        self.v
    }

    /// Acceleration: always zero under the constant-velocity model.
    pub fn acceleration(&self) -> T {
        T::ZERO
    }

    /// The prior xp the latest residual was formed against (data up to the previous frame).
    pub fn prior(&self) -> T {
        self.xp
    }

    /// The latest residual y − xp.
    pub fn residual(&self) -> T {
        self.residual
    }

    /// One-step-ahead prediction xf + T·vf.
    pub fn prediction(&self) -> T {
        self.x + self.v * self.dt
    }

    /// The up-to-date prediction `t` seconds ahead, xf + t·vf (spec §7.1).
    pub fn predict(&self, t: f64) -> T {
        self.x + self.v * t
    }

    /// True once a measurement (or an explicit state) has been taken.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// Gains (g, h).
    pub fn gains(&self) -> (f64, f64) {
        (self.g, self.h)
    }

    /// Changes the gains; the state is kept.
    pub fn set_gains(&mut self, g: f64, h: f64) {
        self.g = g;
        self.h = h;
    }

    /// Sample time (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Forgets the state; the next measurement starts the filter again.
    pub fn reset(&mut self) {
        *self = Self::new(self.g, self.h, self.dt);
    }
}

/// The g-h filter on a heading (radians): the residual is wrapped so the filter always corrects
/// the short way round, and the filtered angle is wrapped to (−π, π] [§5.4, App. B]. The
/// velocity (rad/s) and the prior are not wrapped; the prediction is (spec §8.2 fixes the
/// listing, which never sets it).
#[derive(Debug, Clone, PartialEq)]
pub struct AngleFilter {
    inner: GhFilter<f64>,
}

impl AngleFilter {
    /// Starts on the first measurement.
    pub fn new(g: f64, h: f64, dt: f64) -> Self {
        AngleFilter {
            inner: GhFilter::new(g, h, dt),
        }
    }

    /// Explicit initial state (angle in rad, rate in rad/s).
    pub fn with_state(theta0: f64, omega0: f64, g: f64, h: f64, dt: f64) -> Self {
        AngleFilter {
            inner: GhFilter::with_state(theta0, omega0, g, h, dt),
        }
    }

    /// Takes one heading measurement (rad) and returns the filtered heading.
    pub fn update(&mut self, theta: f64) -> f64 {
        let f = &mut self.inner;
        if !f.initialised {
            return normalize_angle(f.update(normalize_angle(theta)));
        }
        f.xp = f.x + f.v * f.dt;
        let r = normalize_angle(theta - f.xp);
        f.residual = r;
        f.v += r * (f.h / f.dt);
        f.x = normalize_angle(f.xp + r * f.g);
        f.x
    }

    /// No measurement: coast on the angular rate.
    pub fn coast(&mut self) {
        self.inner.coast();
        self.inner.x = normalize_angle(self.inner.x);
    }

    /// Filtered heading (rad, in (−π, π]).
    pub fn value(&self) -> f64 {
        self.inner.x
    }

    /// Filtered angular rate (rad/s).
    pub fn velocity(&self) -> f64 {
        self.inner.v
    }

    /// The (unwrapped) prior of the latest update.
    pub fn prior(&self) -> f64 {
        self.inner.xp
    }

    /// The latest wrapped residual.
    pub fn residual(&self) -> f64 {
        self.inner.residual
    }

    /// One-step-ahead heading, wrapped.
    pub fn prediction(&self) -> f64 {
        normalize_angle(self.inner.prediction())
    }

    /// Heading `t` seconds ahead, wrapped.
    pub fn predict(&self, t: f64) -> f64 {
        normalize_angle(self.inner.predict(t))
    }

    /// True once started.
    pub fn is_initialised(&self) -> bool {
        self.inner.initialised
    }

    /// Gains (g, h).
    pub fn gains(&self) -> (f64, f64) {
        self.inner.gains()
    }

    /// Changes the gains.
    pub fn set_gains(&mut self, g: f64, h: f64) {
        self.inner.set_gains(g, h);
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}

/// The g-h-k filter: constant-acceleration model [eqs 5.18–5.21], acceleration gain 2k/T².
#[derive(Debug, Clone, PartialEq)]
pub struct GhkFilter<T: FilterValue> {
    p: FilterParams,
    dt: f64,
    x: T,
    v: T,
    a: T,
    xp: T,
    residual: T,
    initialised: bool,
}

impl<T: FilterValue> GhkFilter<T> {
    /// Starts on the first measurement (xf = y, vf = af = 0).
    pub fn new(p: FilterParams, dt: f64) -> Self {
        GhkFilter {
            p,
            dt,
            x: T::ZERO,
            v: T::ZERO,
            a: T::ZERO,
            xp: T::ZERO,
            residual: T::ZERO,
            initialised: false,
        }
    }

    /// Explicit initial state, corrected by the first measurement like filterpy's
    /// `GHKFilter(x, dx, ddx, dt, g, h, k)`.
    pub fn with_state(x0: T, v0: T, a0: T, p: FilterParams, dt: f64) -> Self {
        GhkFilter {
            x: x0,
            v: v0,
            a: a0,
            xp: x0,
            initialised: true,
            ..Self::new(p, dt)
        }
    }

    /// Takes one measurement and returns the filtered value.
    pub fn update(&mut self, y: T) -> T {
        if !self.initialised {
            self.x = y;
            self.v = T::ZERO;
            self.a = T::ZERO;
            self.xp = y;
            self.residual = T::ZERO;
            self.initialised = true;
            return y;
        }
        let dt = self.dt;
        // Transition [eqs 5.19–5.21].
        let ap = self.a;
        let vp = self.v + self.a * dt;
        self.xp = self.x + self.v * dt + self.a * (0.5 * dt * dt);
        // Update [eq 5.18].
        let r = y - self.xp;
        self.residual = r;
        self.a = ap + r * (2.0 * self.p.k / (dt * dt));
        self.v = vp + r * (self.p.h / dt);
        self.x = self.xp + r * self.p.g;
        self.x
    }

    /// No measurement: the state moves on along the model.
    pub fn coast(&mut self) {
        if self.initialised {
            let dt = self.dt;
            self.xp = self.x + self.v * dt + self.a * (0.5 * dt * dt);
            self.v = self.v + self.a * dt;
            self.x = self.xp;
            self.residual = T::ZERO;
        }
    }

    /// Filtered value.
    pub fn value(&self) -> T {
        self.x
    }

    /// Filtered velocity (per second).
    pub fn velocity(&self) -> T {
        self.v
    }

    /// Filtered acceleration (per second²).
    pub fn acceleration(&self) -> T {
        self.a
    }

    /// The prior of the latest update.
    pub fn prior(&self) -> T {
        self.xp
    }

    /// The latest residual.
    pub fn residual(&self) -> T {
        self.residual
    }

    /// One-step-ahead prediction xf + T·vf + T²·af/2.
    pub fn prediction(&self) -> T {
        self.predict(self.dt)
    }

    /// Up-to-date prediction `t` seconds ahead [eq 5.22 in its up-to-date form, spec §7.1].
    pub fn predict(&self, t: f64) -> T {
        self.x + self.v * t + self.a * (0.5 * t * t)
    }

    /// True once started.
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }

    /// Gains.
    pub fn params(&self) -> FilterParams {
        self.p
    }

    /// Changes the gains; the state is kept.
    pub fn set_params(&mut self, p: FilterParams) {
        self.p = p;
    }

    /// Sample time (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        *self = Self::new(self.p, self.dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WEIGHTS: [f64; 12] = [
        158.0, 164.2, 160.3, 159.9, 162.1, 164.6, 169.6, 167.4, 166.4, 171.0, 171.2, 172.6,
    ];

    #[test]
    fn kat_11_1_weight_series() {
        let mut f = GhFilter::with_state(160.0, 1.0, 0.6, 2.0 / 3.0, 1.0);
        let mut rows = Vec::new();
        for y in WEIGHTS {
            f.update(y);
            rows.push((f.prior(), f.residual(), f.value(), f.velocity()));
        }
        let close = |a: f64, b: f64| (a - b).abs() < 5e-6;
        // Spot rows of the spec's table (n = 1, 5, 8).
        assert!(close(rows[0].0, 161.0) && close(rows[0].2, 159.2) && close(rows[0].3, -1.0));
        assert!(close(rows[4].0, 159.31333) && close(rows[4].1, 2.78667));
        assert!(close(rows[7].2, 169.69598) && close(rows[7].3, 1.21303));
        assert!((f.value() - 172.6286839929).abs() < 1e-9);
        assert!((f.velocity() - 1.7315614651).abs() < 1e-9);
        // The equations' one-step prediction, not the listing's 174.45586.
        assert!((f.prediction() - 174.36025).abs() < 1e-5);
    }

    #[test]
    fn kat_11_2_ramp() {
        let mut f = GhFilter::with_state(0.0, 0.0, 0.8, 0.2, 1.0);
        for i in 1..=9 {
            f.update(i as f64);
            if i == 3 {
                assert!((f.value() - 2.84).abs() < 1e-12 && (f.velocity() - 0.56).abs() < 1e-12);
            }
        }
        assert!((f.value() - 8.97568).abs() < 1e-12);
        assert!((f.velocity() - 0.93632).abs() < 1e-12);
        assert!((f.prediction() - 9.912).abs() < 1e-12);
    }

    #[test]
    fn kat_11_3_angle_crossing_180() {
        let d = f64::to_radians;
        let mut f = AngleFilter::with_state(d(170.0), 0.0, 0.6, 0.4, 1.0);
        let expect = [
            (175.0, 173.0, 2.0),
            (179.0, 177.4, 3.6),
            (-178.0, -178.4, 4.0),
            (-174.0, -174.16, 4.16),
            (-170.0, -170.0, 4.16),
        ];
        for (m, xf, vf) in expect {
            f.update(d(m));
            assert!(
                (f.value().to_degrees() - xf).abs() < 1e-9,
                "{m}: {}",
                f.value()
            );
            assert!((f.velocity().to_degrees() - vf).abs() < 1e-9);
        }
        // The third residual was +1°, not −359°.
        let mut g = AngleFilter::with_state(d(170.0), 0.0, 0.6, 0.4, 1.0);
        g.update(d(175.0));
        g.update(d(179.0));
        g.update(d(-178.0));
        assert!((g.residual().to_degrees() - 1.0).abs() < 1e-9);
        assert!(g.prediction() <= std::f64::consts::PI && g.prediction() > -std::f64::consts::PI);
    }

    #[test]
    fn kat_11_5_ghk_constant_acceleration() {
        let (g, h, k) = critical_damping_ghk(0.5);
        assert_eq!((g, h, k), (0.875, 0.5625, 0.0625));
        let mut f = GhkFilter::with_state(0.0, 0.0, 0.0, FilterParams::ghk(g, h, k), 1.0);
        for i in 1..=20 {
            f.update(0.5 * (i * i) as f64);
            match i {
                1 => assert!(
                    (f.value() - 0.4375).abs() < 1e-12 && (f.acceleration() - 0.0625).abs() < 1e-12
                ),
                3 => assert!(
                    (f.prior() - 3.0).abs() < 1e-12 && (f.velocity() - 2.109375).abs() < 1e-12
                ),
                10 => assert!(
                    (f.value() - 49.98230).abs() < 5e-6
                        && (f.acceleration() - 0.97400).abs() < 5e-6
                ),
                _ => {}
            }
        }
        assert!((f.value() - 199.99993).abs() < 5e-6);
        assert!((f.velocity() - 19.99980).abs() < 5e-6);
        assert!((f.acceleration() - 0.99991).abs() < 5e-6);
        assert!(f.residual().abs() < 1e-3);
    }

    #[test]
    fn kat_11_6_gh_lag_on_acceleration() {
        let mut f = GhFilter::with_state(0.0, 0.0, 0.8, 0.2, 1.0);
        for i in 1..=60 {
            let z = 0.5 * (i * i) as f64;
            f.update(z);
            if i >= 40 {
                assert!((f.residual() - 5.0).abs() < 5e-5, "{i}: {}", f.residual());
                assert!((z - f.value() - 1.0).abs() < 1e-5);
                assert!((i as f64 - f.velocity() - 3.5).abs() < 1e-5);
            }
        }
        assert!((f.value() - 1799.0).abs() < 1e-6 && (f.velocity() - 56.5).abs() < 1e-6);
    }

    #[test]
    fn ghk_with_zero_k_is_the_gh_filter() {
        let mut a = GhFilter::with_state(160.0, 1.0, 0.6, 0.4, 0.25);
        let mut b = GhkFilter::with_state(160.0, 1.0, 0.0, FilterParams::gh(0.6, 0.4), 0.25);
        for y in WEIGHTS {
            assert_eq!(a.update(y), b.update(y));
            assert_eq!(a.velocity(), b.velocity());
        }
    }

    #[test]
    fn starts_on_first_measurement_without_transient() {
        // KAT 11.10: a zero-state start jumps to vf = 2399.52 cm/s; starting on the measurement
        // gives a clean prediction of 100.
        let mut z = GhFilter::with_state(0.0, 0.0, 0.6, 0.4, 0.01667);
        z.update(100.0);
        assert!((z.value() - 60.0).abs() < 1e-12);
        assert!((z.velocity() - 2399.52).abs() < 0.01);
        assert!((z.prediction() - 100.0).abs() < 1e-9);
        let mut f = GhFilter::new(0.6, 0.4, 0.01667);
        f.update(100.0);
        assert_eq!(
            (f.value(), f.velocity(), f.prediction()),
            (100.0, 0.0, 100.0)
        );
    }

    #[test]
    fn vector_filter_matches_per_axis_scalars() {
        let mut v = GhFilter::new(0.8, 0.2, 1.0 / 60.0);
        let mut fx = GhFilter::new(0.8, 0.2, 1.0 / 60.0);
        let mut fy = GhFilter::new(0.8, 0.2, 1.0 / 60.0);
        for (i, y) in WEIGHTS.iter().enumerate() {
            let p = Vec2::new(*y, -0.5 * i as f64);
            let out = v.update(p);
            assert_eq!(out.x, fx.update(p.x));
            assert_eq!(out.y, fy.update(p.y));
        }
    }

    #[test]
    fn coasting_follows_the_model() {
        let mut f = GhFilter::with_state(0.0, 2.0, 0.5, 0.3, 0.5);
        f.coast();
        f.coast();
        assert_eq!((f.value(), f.velocity()), (2.0, 2.0));
        let mut k = GhkFilter::with_state(0.0, 1.0, 2.0, FilterParams::ghk(0.5, 0.3, 0.1), 1.0);
        k.coast();
        assert_eq!((k.value(), k.velocity(), k.acceleration()), (2.0, 3.0, 2.0));
    }

    #[test]
    fn gain_helpers() {
        assert!((benedict_bordner(0.6) - 0.36 / 1.4).abs() < 1e-15);
        assert_eq!(critical_damping(0.5), (0.75, 0.25));
        assert_eq!(least_squares(0), (1.0, 3.0));
        // n = 4: g = 18/30, h = 6/30.
        let (g, h) = least_squares(4);
        assert!((g - 0.6).abs() < 1e-15 && (h - 0.2).abs() < 1e-15);
        assert!(FilterParams::gh(0.6, 0.4).validate("x").is_ok());
        assert!(FilterParams::gh(0.6, 0.0).validate("x").is_ok());
        let e = FilterParams::gh(1.9, 0.5)
            .validate("ball")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ball") && e.contains("stable"), "{e}");
        assert!(FilterParams::gh(f64::NAN, 0.5).validate("x").is_err());
    }

    #[test]
    fn least_squares_gains_fit_a_line_exactly() {
        // With the expanding-memory gains the estimate after n samples is the least-squares
        // line through them; on an exact line it is exact from the second sample on.
        let mut f = GhFilter::with_state(0.0, 0.0, 1.0, 0.0, 1.0);
        for n in 0..10u32 {
            let (g, h) = least_squares(n);
            f.set_gains(g, h);
            f.update(3.0 + 2.0 * n as f64);
            if n >= 1 {
                assert!((f.value() - (3.0 + 2.0 * n as f64)).abs() < 1e-9);
                assert!((f.velocity() - 2.0).abs() < 1e-9);
            }
        }
    }
}
