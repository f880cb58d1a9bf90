//! The task statistics calculator [App. C, spec `system.md` §2.6]: per robot, for a whole
//! recording or a window of it — active time, time on ball, linear / rotational / total work
//! (joules), distance, maximum and average speeds, average acceleration — plus what tracking-data
//! users expect (distance per speed zone, sprints, accelerations). Speeds come from smoothed
//! positions; the smoothing is selectable and always reported with the figures.

use crate::Error;
use serde::Serialize;
use std::ops::Range;

/// How positions are differentiated (spec §2.6.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Smoothing {
    /// Consecutive-frame differences (no smoothing: the odd/even field offset shows).
    None,
    /// Centred difference over 2k frames (same field parity at both ends).
    Centred {
        /// Half-width k_v for velocities (k_a = 2 k_v for accelerations).
        half_width: usize,
    },
    /// The thesis's g-h filter (eqs 5.8, 5.9) on position and angle; its velocity estimate.
    Gh {
        /// Position gain.
        g: f64,
        /// Velocity gain.
        h: f64,
    },
    /// Savitzky–Golay first derivative (quadratic fit) over 2k + 1 frames.
    SavitzkyGolay {
        /// Half-width k.
        half_width: usize,
    },
}

impl Smoothing {
    /// Parses `none`, `centred[:K]`, `gh[:G,H]`, `savgol[:K]`.
    pub fn parse(s: &str) -> Result<Smoothing, Error> {
        let (name, arg) = s.split_once(':').unwrap_or((s, ""));
        let k = |d: usize| -> Result<usize, Error> {
            if arg.is_empty() {
                Ok(d)
            } else {
                match arg.parse::<usize>() {
                    Ok(k) if (1..=120).contains(&k) => Ok(k),
                    _ => Err(Error::InvalidHalfWidth {
                        arg: arg.to_string(),
                    }),
                }
            }
        };
        match name {
            "none" => Ok(Smoothing::None),
            "centred" | "centered" => Ok(Smoothing::Centred { half_width: k(5)? }),
            "savgol" | "savitzky-golay" => Ok(Smoothing::SavitzkyGolay { half_width: k(5)? }),
            "gh" => {
                let (g, h) = if arg.is_empty() {
                    (0.6, 0.4)
                } else {
                    let v: Vec<f64> = arg.split(',').filter_map(|x| x.parse().ok()).collect();
                    match v[..] {
                        [g, h] if g > 0.0 && g < 1.0 && h > 0.0 && h < 2.0 => (g, h),
                        _ => {
                            return Err(Error::InvalidGhGains {
                                arg: arg.to_string(),
                            })
                        }
                    }
                };
                Ok(Smoothing::Gh { g, h })
            }
            other => Err(Error::UnknownSmoothing {
                name: other.to_string(),
            }),
        }
    }

    /// A short label shown with the statistics.
    pub fn label(&self) -> String {
        match *self {
            Smoothing::None => "none (consecutive frames)".into(),
            Smoothing::Centred { half_width } => format!("centred difference, k = {half_width}"),
            Smoothing::Gh { g, h } => format!("g-h filter, g = {g}, h = {h}"),
            Smoothing::SavitzkyGolay { half_width } => {
                format!("Savitzky–Golay, {} frames", 2 * half_width + 1)
            }
        }
    }
}

/// Parameters of the calculator (spec §2.6.2 proposed defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StatsParams {
    /// Frame period T (s).
    pub dt: f64,
    /// Robot mass (kg).
    pub mass: f64,
    /// Moment of inertia about the vertical axis (kg·m²).
    pub inertia: f64,
    /// Velocity smoothing.
    pub smoothing: Smoothing,
    /// Linear speed gate and activity threshold (m/s).
    pub v_min: f64,
    /// Angular speed gate and activity threshold (rad/s).
    pub w_min: f64,
    /// Shortest run of candidate frames that counts as activity.
    pub n_min: usize,
    /// Time-on-ball distance, centre to centre (m).
    pub d_ball: f64,
    /// Speeds above this are tracking glitches (m/s).
    pub v_plaus: f64,
    /// Longest gap filled by interpolation (frames).
    pub n_gap: usize,
    /// Upper edges of the speed zones (m/s); the last zone is open.
    pub zones: [f64; 4],
    /// A sprint: speed at least this (m/s)...
    pub sprint_speed: f64,
    /// ...for at least this long (s).
    pub sprint_time: f64,
    /// An acceleration: |tangential acceleration| at least this (m/s²)...
    pub accel_threshold: f64,
    /// ...for at least this long (s).
    pub accel_time: f64,
}

impl StatsParams {
    /// The spec's defaults for a robot of `mass` kg and body side `side` m (I = m s²/6).
    pub fn robot(mass: f64, side: f64) -> Self {
        StatsParams {
            dt: 1.0 / 60.0,
            mass,
            inertia: mass * side * side / 6.0,
            smoothing: Smoothing::Centred { half_width: 5 },
            v_min: 0.05,
            w_min: 30f64.to_radians(),
            n_min: 15,
            d_ball: 0.10,
            v_plaus: 3.0,
            n_gap: 6,
            zones: [0.25, 0.5, 1.0, 1.5],
            sprint_speed: 1.0,
            sprint_time: 0.5,
            accel_threshold: 1.0,
            accel_time: 0.25,
        }
    }
}

/// A position and angle (m, m, rad).
pub type Sample = (f64, f64, f64);

impl StatsParams {
    /// Thresholds for football players (tracking data of the human game): gates and zones in
    /// the usual walking / jogging / running / high-speed / sprint bands (2, 4, 5.5, 7 m/s),
    /// sprints ≥ 7 m/s for 1 s, accelerations ≥ 2 m/s² for 0.5 s, time on ball within 1 m,
    /// glitches above 12 m/s.
    pub fn human(mass: f64) -> Self {
        StatsParams {
            v_min: 0.2,
            d_ball: 1.0,
            v_plaus: 12.0,
            zones: [2.0, 4.0, 5.5, 7.0],
            sprint_speed: 7.0,
            sprint_time: 1.0,
            accel_threshold: 2.0,
            accel_time: 0.5,
            ..StatsParams::robot(mass, 0.5)
        }
    }
}

/// One object's samples, one per frame of the recording (None where it was not seen).
pub type Samples = [Option<(f64, f64, f64)>];

/// Every statistic of one robot over a window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotStats {
    /// Monitoring time (s): the window's frames × T.
    pub monitoring_s: f64,
    /// Frames without usable data (s).
    pub untracked_s: f64,
    /// Active time (s).
    pub active_s: f64,
    /// Active time (% of monitoring).
    pub active_pct: f64,
    /// Time within d_ball of the ball (s).
    pub on_ball_s: f64,
    /// Time on ball (%).
    pub on_ball_pct: f64,
    /// Distance travelled (m).
    pub distance_m: f64,
    /// Linear work (J).
    pub linear_work_j: f64,
    /// Rotational work (J).
    pub rotational_work_j: f64,
    /// Total work (J).
    pub total_work_j: f64,
    /// Largest speed (m/s).
    pub max_speed: f64,
    /// Frame (index in the recording) of the largest speed.
    pub max_speed_frame: usize,
    /// Distance / monitoring time (m/s).
    pub avg_speed: f64,
    /// Σ|ω_g| T / monitoring time (°/s).
    pub avg_angular_speed_deg: f64,
    /// Mean |a| over active frames (m/s²).
    pub avg_acceleration: f64,
    /// Distance per speed zone (m), zones from `StatsParams::zones`.
    pub zone_distance_m: [f64; 5],
    /// Sprints started in the window.
    pub sprints: u32,
    /// Accelerations started in the window.
    pub accelerations: u32,
}

/// Derived per-frame series of one object over the whole recording.
#[derive(Debug, Clone)]
pub struct Derived {
    /// Cleaned positions (interpolated over short gaps).
    pub pos: Vec<Option<(f64, f64, f64)>>,
    /// Speed S (m/s), None where untracked.
    pub speed: Vec<Option<f64>>,
    /// Angular velocity ω (rad/s).
    pub omega: Vec<Option<f64>>,
    /// Tangential acceleration a (m/s²).
    pub accel: Vec<Option<f64>>,
    /// Angular acceleration α (rad/s²).
    pub alpha: Vec<Option<f64>>,
}

fn wrap(a: f64) -> f64 {
    let r =
        (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    if r == -std::f64::consts::PI {
        std::f64::consts::PI
    } else {
        r
    }
}

/// Drops implausible jumps (against the last valid sample of the same field parity), fills
/// gaps of up to `n_gap` frames by linear interpolation (angles along the shorter arc) and
/// unwraps the angle.
pub fn clean(samples: &Samples, p: &StatsParams) -> Vec<Option<(f64, f64, f64)>> {
    let n = samples.len();
    let mut s: Vec<Option<(f64, f64, f64)>> = samples.to_vec();
    let mut last: [Option<(usize, Sample)>; 2] = [None, None];
    for (i, v) in s.iter_mut().enumerate() {
        if let Some(q) = *v {
            if let Some((j, r)) = last[i % 2] {
                let (dx, dy) = (q.0 - r.0, q.1 - r.1);
                let d = (dx * dx + dy * dy).sqrt();
                // Compared only with a recent sample: after a longer run of rejections the
                // object has really moved (a set-piece placement) and tracking restarts.
                if d > p.v_plaus * (i - j) as f64 * p.dt && i - j <= p.n_gap + 2 {
                    *v = None;
                    continue;
                }
            }
            last[i % 2] = Some((i, q));
        }
    }
    // Interpolate short gaps.
    let mut i = 0;
    while i < n {
        if s[i].is_none() {
            let start = i;
            while i < n && s[i].is_none() {
                i += 1;
            }
            let len = i - start;
            if start > 0 && i < n && len <= p.n_gap {
                let (a, b) = (s[start - 1].unwrap_or_default(), s[i].unwrap_or_default());
                let dth = wrap(b.2 - a.2);
                for (k, slot) in s.iter_mut().enumerate().take(i).skip(start) {
                    let t = (k - start + 1) as f64 / (len + 1) as f64;
                    *slot = Some((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1), a.2 + t * dth));
                }
            }
        } else {
            i += 1;
        }
    }
    // Unwrap angles along each tracked run.
    let mut prev: Option<f64> = None;
    for v in s.iter_mut() {
        match v {
            Some(q) => {
                if let Some(pt) = prev {
                    q.2 = pt + wrap(q.2 - pt);
                }
                prev = Some(q.2);
            }
            None => prev = None,
        }
    }
    s
}

/// Derivative of a series by the chosen method; None where the span touches missing data.
fn derive(x: &[Option<f64>], method: Smoothing, half: usize, dt: f64) -> Vec<Option<f64>> {
    let n = x.len();
    // Valid samples before each index, so "is every sample in a..=b valid" is O(1).
    let mut valid_before = Vec::with_capacity(n + 1);
    valid_before.push(0usize);
    for v in x {
        valid_before.push(valid_before.last().unwrap() + v.is_some() as usize);
    }
    let all = |a: usize, b: usize| valid_before[b + 1] - valid_before[a] == b + 1 - a;
    let mut out = vec![None; n];
    match method {
        Smoothing::None => {
            for i in 1..n {
                if let (Some(a), Some(b)) = (x[i - 1], x[i]) {
                    out[i] = Some((b - a) / dt);
                }
            }
            if n > 1 {
                out[0] = out[1];
            }
        }
        Smoothing::Centred { .. } | Smoothing::Gh { .. } => {
            let k = half.max(1);
            if n <= 2 * k {
                return out;
            }
            for (i, o) in out.iter_mut().enumerate() {
                // Nearest full 2k span inside the recording (one-sided at the ends).
                let c = i.clamp(k, n - 1 - k);
                if all(c - k, c + k) {
                    *o = Some(
                        (x[c + k].unwrap_or(0.0) - x[c - k].unwrap_or(0.0)) / (2 * k) as f64 / dt,
                    );
                }
            }
        }
        Smoothing::SavitzkyGolay { .. } => {
            let k = half.max(1);
            if n <= 2 * k {
                return out;
            }
            let norm: f64 = (1..=k).map(|j| 2.0 * (j * j) as f64).sum();
            for (i, o) in out.iter_mut().enumerate() {
                let c = i.clamp(k, n - 1 - k);
                if all(c - k, c + k) {
                    let mut acc = 0.0;
                    for j in 1..=k {
                        acc += j as f64 * (x[c + j].unwrap_or(0.0) - x[c - j].unwrap_or(0.0));
                    }
                    *o = Some(acc / norm / dt);
                }
            }
        }
    }
    out
}

/// The velocity series of a g-h filter run over each tracked stretch.
fn gh_velocity(x: &[Option<f64>], g: f64, h: f64, dt: f64) -> Vec<Option<f64>> {
    let mut out = vec![None; x.len()];
    let mut state: Option<(f64, f64)> = None;
    for (i, v) in x.iter().enumerate() {
        match *v {
            Some(y) => {
                let (xe, ve) = match state {
                    None => (y, 0.0),
                    Some((xp, vp)) => {
                        let pred = xp + vp * dt;
                        let r = y - pred;
                        (pred + g * r, vp + h * r / dt)
                    }
                };
                state = Some((xe, ve));
                out[i] = Some(ve);
            }
            None => state = None,
        }
    }
    out
}

/// Speeds, angular velocities and accelerations of one object over the whole recording.
pub fn derive_all(samples: &Samples, p: &StatsParams) -> Derived {
    let pos = clean(samples, p);
    let col = |f: fn(&(f64, f64, f64)) -> f64| -> Vec<Option<f64>> {
        pos.iter().map(|v| v.as_ref().map(f)).collect()
    };
    let (xs, ys, ts) = (col(|q| q.0), col(|q| q.1), col(|q| q.2));
    let (kv, ka) = match p.smoothing {
        Smoothing::Centred { half_width } | Smoothing::SavitzkyGolay { half_width } => {
            (half_width, 2 * half_width)
        }
        Smoothing::Gh { .. } => (5, 10),
        Smoothing::None => (1, 1),
    };
    let (vx, vy, w) = match p.smoothing {
        Smoothing::Gh { g, h } => (
            gh_velocity(&xs, g, h, p.dt),
            gh_velocity(&ys, g, h, p.dt),
            gh_velocity(&ts, g, h, p.dt),
        ),
        m => (
            derive(&xs, m, kv, p.dt),
            derive(&ys, m, kv, p.dt),
            derive(&ts, m, kv, p.dt),
        ),
    };
    let speed: Vec<Option<f64>> = vx
        .iter()
        .zip(&vy)
        .map(|(a, b)| match (a, b) {
            // sqrt of the sum of squares: libm's overflow-safe hypot is several times slower
            // and speeds are nowhere near overflow.
            (Some(a), Some(b)) => Some((a * a + b * b).sqrt()),
            _ => None,
        })
        .collect();
    let acc_method = match p.smoothing {
        Smoothing::Gh { .. } => Smoothing::Centred { half_width: ka },
        m => m,
    };
    let accel = derive(&speed, acc_method, ka, p.dt);
    let alpha = derive(&w, acc_method, ka, p.dt);
    Derived {
        pos,
        speed,
        omega: w,
        accel,
        alpha,
    }
}

/// Frames inside runs of at least `n_min` consecutive candidates, over the whole recording.
fn active_frames(d: &Derived, p: &StatsParams) -> Vec<bool> {
    let n = d.speed.len();
    let cand: Vec<bool> = (0..n)
        .map(|i| {
            d.speed[i].is_some_and(|s| s >= p.v_min)
                || d.omega[i].is_some_and(|w| w.abs() >= p.w_min)
        })
        .collect();
    runs(&cand, p.n_min)
}

fn runs(flags: &[bool], min_len: usize) -> Vec<bool> {
    let mut out = vec![false; flags.len()];
    let mut i = 0;
    while i < flags.len() {
        if flags[i] {
            let s = i;
            while i < flags.len() && flags[i] {
                i += 1;
            }
            if i - s >= min_len.max(1) {
                out[s..i].iter_mut().for_each(|f| *f = true);
            }
        } else {
            i += 1;
        }
    }
    out
}

fn run_starts(flags: &[bool], window: &Range<usize>) -> u32 {
    window
        .clone()
        .filter(|&i| flags[i] && (i == 0 || !flags[i - 1]))
        .count() as u32
}

/// Every statistic of one robot over `window` (frame indices into the recording).
pub fn robot_stats(
    robot: &Samples,
    ball: Option<&Samples>,
    p: &StatsParams,
    window: Range<usize>,
) -> RobotStats {
    let d = derive_all(robot, p);
    let n = d.speed.len();
    let w = window.start.min(n)..window.end.min(n);
    let frames = w.len();
    let t = p.dt;
    let monitoring = frames as f64 * t;
    let active = active_frames(&d, p);
    let gated = |i: usize| d.speed[i].filter(|s| *s >= p.v_min).unwrap_or(0.0);
    let gated_w = |i: usize| d.omega[i].filter(|x| x.abs() >= p.w_min).unwrap_or(0.0);
    let mut st = RobotStats {
        monitoring_s: monitoring,
        untracked_s: 0.0,
        active_s: 0.0,
        active_pct: 0.0,
        on_ball_s: 0.0,
        on_ball_pct: 0.0,
        distance_m: 0.0,
        linear_work_j: 0.0,
        rotational_work_j: 0.0,
        total_work_j: 0.0,
        max_speed: 0.0,
        max_speed_frame: w.start,
        avg_speed: 0.0,
        avg_angular_speed_deg: 0.0,
        avg_acceleration: 0.0,
        zone_distance_m: [0.0; 5],
        sprints: 0,
        accelerations: 0,
    };
    let (mut acc_sum, mut acc_n, mut turned) = (0.0, 0usize, 0.0);
    // Frame counts, so that times are exact multiples of T.
    let (mut untracked, mut active_n, mut on_ball) = (0usize, 0usize, 0usize);
    for i in w.clone() {
        let Some(s) = d.speed[i] else {
            untracked += 1;
            continue;
        };
        let sg = gated(i);
        st.distance_m += sg * t;
        let zone = p.zones.iter().position(|z| s < *z).unwrap_or(4);
        st.zone_distance_m[zone] += sg * t;
        if let Some(a) = d.accel[i] {
            st.linear_work_j += p.mass * a.abs() * sg * t;
            if active[i] {
                acc_sum += a.abs();
                acc_n += 1;
            }
        }
        if let Some(al) = d.alpha[i] {
            st.rotational_work_j += p.inertia * al.abs() * gated_w(i).abs() * t;
        }
        turned += gated_w(i).abs() * t;
        if active[i] {
            active_n += 1;
        }
        if s > st.max_speed {
            st.max_speed = s;
            st.max_speed_frame = i;
        }
        if let (Some(b), Some(r)) = (ball.and_then(|b| b.get(i).copied().flatten()), d.pos[i]) {
            let (dx, dy) = (b.0 - r.0, b.1 - r.1);
            if (dx * dx + dy * dy).sqrt() <= p.d_ball {
                on_ball += 1;
            }
        }
    }
    st.total_work_j = st.linear_work_j + st.rotational_work_j;
    st.untracked_s = untracked as f64 * t;
    st.active_s = active_n as f64 * t;
    st.on_ball_s = on_ball as f64 * t;
    if frames > 0 {
        st.active_pct = 100.0 * active_n as f64 / frames as f64;
        st.on_ball_pct = 100.0 * on_ball as f64 / frames as f64;
        st.avg_speed = st.distance_m / monitoring;
        st.avg_angular_speed_deg = turned.to_degrees() / monitoring;
    }
    if acc_n > 0 {
        st.avg_acceleration = acc_sum / acc_n as f64;
    }
    let sprint: Vec<bool> = d
        .speed
        .iter()
        .map(|s| s.is_some_and(|s| s >= p.sprint_speed))
        .collect();
    let sprint = runs(&sprint, (p.sprint_time / t).round() as usize);
    let accel: Vec<bool> = d
        .accel
        .iter()
        .map(|a| a.is_some_and(|a| a >= p.accel_threshold))
        .collect();
    let accel = runs(&accel, (p.accel_time / t).round() as usize);
    st.sprints = run_starts(&sprint, &w);
    st.accelerations = run_starts(&accel, &w);
    st
}

/// Seconds as MM:SS, seconds rounded down (spec §2.6.4).
pub fn mmss(secs: f64) -> String {
    let s = secs.max(0.0).floor() as u64;
    format!("{:02}:{:02}", s / 60, s % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 1.0 / 60.0;

    fn params() -> StatsParams {
        StatsParams::robot(0.5, 0.075)
    }

    /// Positions from a speed profile along +x: rest 1 s, ramp up over `ramp` s, cruise, ramp
    /// down, rest 1 s.
    fn line(v: f64, cruise_s: f64, ramp_s: f64) -> Vec<Option<(f64, f64, f64)>> {
        let mut out = Vec::new();
        let mut x = 0.0;
        let phases = [(1.0, 0), (ramp_s, 1), (cruise_s, 2), (ramp_s, 3), (1.0, 0)];
        for (dur, kind) in phases {
            let n = (dur / T).round() as usize;
            for k in 0..n {
                let f = (k as f64 + 0.5) / n as f64;
                let s = match kind {
                    1 => v * f,
                    2 => v,
                    3 => v * (1.0 - f),
                    _ => 0.0,
                };
                x += s * T;
                out.push(Some((x, 0.0, 0.0)));
            }
        }
        out
    }

    #[test]
    fn r1_stationary_robot_has_no_distance_work_or_activity() {
        let s = vec![Some((0.3, -0.2, 1.0)); 3600];
        let r = robot_stats(&s, None, &params(), 0..3600);
        assert_eq!(r.distance_m, 0.0);
        assert_eq!(r.total_work_j, 0.0);
        assert_eq!(r.active_s, 0.0);
        assert_eq!(r.max_speed, 0.0);
        assert_eq!((r.avg_speed, r.avg_angular_speed_deg), (0.0, 0.0));
        assert!((r.monitoring_s - 60.0).abs() < 1e-9);
    }

    #[test]
    fn r2_noisy_stationary_robot_stays_still_with_the_centred_difference() {
        // σ 1.5 mm per axis (a deterministic pseudo-random sequence), ±3.1 mm odd/even in y.
        let mut seed = 12345u64;
        let mut rnd = || {
            // Sum of uniforms ≈ normal.
            let mut acc = 0.0;
            for _ in 0..12 {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                acc += (seed >> 11) as f64 / (1u64 << 53) as f64;
            }
            acc - 6.0
        };
        let s: Vec<_> = (0..3600)
            .map(|i| {
                let odd = if i % 2 == 0 { 0.0031 } else { -0.0031 };
                Some((
                    0.0015 * rnd(),
                    odd + 0.0015 * rnd(),
                    1f64.to_radians() * rnd(),
                ))
            })
            .collect();
        let r = robot_stats(&s, None, &params(), 0..3600);
        assert!(r.distance_m < 0.02, "{}", r.distance_m);
        assert!(r.total_work_j < 0.01, "{}", r.total_work_j);
        assert_eq!(r.active_s, 0.0);
        // Raw consecutive differences of the same data add up to metres.
        let raw: f64 = s
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0].unwrap(), w[1].unwrap());
                (a.0 - b.0).hypot(a.1 - b.1)
            })
            .sum();
        assert!(raw > 15.0, "{raw}");
    }

    #[test]
    fn r3_straight_line_at_1_m_per_s_for_10_s() {
        let s = line(1.0, 10.0, 0.5);
        let n = s.len();
        let r = robot_stats(&s, None, &params(), 0..n);
        // 10 s cruise + two 0.5 s ramps at half speed = 10.5 m.
        assert!((r.distance_m - 10.5).abs() < 0.105, "{}", r.distance_m);
        assert!((r.max_speed - 1.0).abs() < 0.01, "{}", r.max_speed);
        assert!((r.linear_work_j - 0.5).abs() < 0.025, "{}", r.linear_work_j);
        assert!(
            (r.active_s - 11.0).abs() <= 10.0 * T + 1e-9,
            "{}",
            r.active_s
        );
    }

    #[test]
    fn r4_circle_work_comes_only_from_starting_and_stopping() {
        let (v, rad) = (0.5, 0.3);
        let mut s = Vec::new();
        let mut ang = 0.0f64;
        let profile: Vec<f64> = (0..60)
            .map(|_| 0.0)
            .chain((0..30).map(|k| v * (k as f64 + 0.5) / 30.0))
            .chain((0..600).map(|_| v))
            .chain((0..30).map(|k| v * (1.0 - (k as f64 + 0.5) / 30.0)))
            .chain((0..60).map(|_| 0.0))
            .collect();
        for sp in &profile {
            ang += sp / rad * T;
            s.push(Some((
                rad * ang.cos(),
                rad * ang.sin(),
                ang + std::f64::consts::FRAC_PI_2,
            )));
        }
        let r = robot_stats(&s, None, &params(), 0..s.len());
        assert!((r.distance_m - 5.25).abs() < 0.0525, "{}", r.distance_m);
        assert!(
            (r.linear_work_j - 0.125).abs() < 0.125 * 0.05,
            "{}",
            r.linear_work_j
        );
    }

    #[test]
    fn r5_spin_on_the_spot() {
        let w = 2.0 * std::f64::consts::PI;
        let mut s = Vec::new();
        let mut th = 0.0f64;
        let profile: Vec<f64> = (0..60)
            .map(|_| 0.0)
            .chain((0..15).map(|k| w * (k as f64 + 0.5) / 15.0))
            .chain((0..300).map(|_| w))
            .chain((0..15).map(|k| w * (1.0 - (k as f64 + 0.5) / 15.0)))
            .chain((0..60).map(|_| 0.0))
            .collect();
        for om in &profile {
            th += om * T;
            s.push(Some((0.1, 0.1, wrap(th))));
        }
        let p = params();
        let r = robot_stats(&s, None, &p, 0..s.len());
        assert_eq!(r.distance_m, 0.0);
        assert_eq!(r.linear_work_j, 0.0);
        let expect = p.inertia * w * w;
        assert!(
            (r.rotational_work_j - expect).abs() < expect * 0.05,
            "{} vs {expect}",
            r.rotational_work_j
        );
        assert!(
            (r.active_s - 5.5).abs() <= 10.0 * T + 1e-9,
            "{}",
            r.active_s
        );
    }

    #[test]
    fn r6_angle_wrap_is_a_small_turn() {
        let s: Vec<_> = (0..120)
            .map(|i| Some((0.0, 0.0, wrap((358.0 + 2.0 * i as f64).to_radians()))))
            .collect();
        let d = derive_all(&s, &params());
        let w = d.omega[60].unwrap().to_degrees();
        assert!((w - 120.0).abs() < 1e-6, "{w}");
    }

    #[test]
    fn r7_time_on_ball_threshold() {
        for (gap, pct) in [(0.08, 100.0), (0.12, 0.0)] {
            let robot = vec![Some((0.0, 0.0, 0.0)); 600];
            let ball = vec![Some((gap, 0.0, 0.0)); 600];
            let r = robot_stats(&robot, Some(&ball), &params(), 0..600);
            assert_eq!(r.on_ball_pct, pct, "{gap}");
        }
    }

    #[test]
    fn r8_formatting() {
        assert_eq!(mmss(90.0), "01:30");
        assert_eq!(mmss(59.99), "00:59");
        assert_eq!(format!("{:.1} %", 100.0 * 90.0 / 180.0), "50.0 %");
    }

    #[test]
    fn r11_windows_add_up() {
        let s = line(0.8, 20.0, 1.0);
        let n = s.len();
        let p = params();
        let whole = robot_stats(&s, None, &p, 0..n);
        let q = n / 4;
        let parts: Vec<RobotStats> = (0..4)
            .map(|k| robot_stats(&s, None, &p, k * q..if k == 3 { n } else { (k + 1) * q }))
            .collect();
        let sum = |f: fn(&RobotStats) -> f64| parts.iter().map(f).sum::<f64>();
        assert!((sum(|r| r.distance_m) - whole.distance_m).abs() < 1e-9);
        assert!((sum(|r| r.total_work_j) - whole.total_work_j).abs() < 1e-9);
        assert!((sum(|r| r.active_s) - whole.active_s).abs() < 1e-9);
    }

    #[test]
    fn gaps_and_glitches() {
        let mut s = line(1.0, 5.0, 0.5);
        // A 4-frame gap is interpolated; a 1 m jump is a mis-identification.
        for v in s.iter_mut().skip(200).take(4) {
            *v = None;
        }
        s[300] = Some((50.0, 0.0, 0.0));
        let p = params();
        let r = robot_stats(&s, None, &p, 0..s.len());
        assert!((r.distance_m - 5.5).abs() < 0.06, "{}", r.distance_m);
        assert!(r.max_speed < 1.02, "{}", r.max_speed);
        // A robot moved by hand (a set piece) is untracked for a few frames, then counts again.
        let mut s3 = line(1.0, 5.0, 0.5);
        let cut = s3.len() / 2;
        for q in s3.iter_mut().skip(cut).flatten() {
            q.1 += 0.5;
        }
        let r3 = robot_stats(&s3, None, &p, 0..s3.len());
        // The frames whose spans touch the gap count nothing: about 20 frames at 1 m/s.
        assert!((r3.distance_m - 5.5).abs() < 0.4, "{}", r3.distance_m);
        assert!(
            r3.untracked_s > 0.0 && r3.untracked_s < 0.5,
            "{}",
            r3.untracked_s
        );
        // A 20-frame gap is untracked.
        let mut s2 = line(1.0, 5.0, 0.5);
        for v in s2.iter_mut().skip(200).take(20) {
            *v = None;
        }
        let r2 = robot_stats(&s2, None, &p, 0..s2.len());
        assert!(r2.untracked_s > 20.0 * T - 1e-9, "{}", r2.untracked_s);
    }

    #[test]
    fn every_smoothing_agrees_on_a_clean_straight_run() {
        let s = line(1.0, 10.0, 0.5);
        for sm in ["none", "centred", "gh", "savgol:7"] {
            let mut p = params();
            p.smoothing = Smoothing::parse(sm).unwrap();
            let r = robot_stats(&s, None, &p, 0..s.len());
            assert!((r.distance_m - 10.5).abs() < 0.11, "{sm}: {}", r.distance_m);
        }
        assert!(Smoothing::parse("spline").is_err());
        assert!(Smoothing::parse("centred:0").is_err());
        assert!(Smoothing::parse("gh:2,1").is_err());
    }

    #[test]
    fn sprints_and_zones() {
        let s = line(1.2, 3.0, 0.5);
        let r = robot_stats(&s, None, &params(), 0..s.len());
        assert_eq!(r.sprints, 1);
        let zsum: f64 = r.zone_distance_m.iter().sum();
        assert!((zsum - r.distance_m).abs() < 1e-9);
        assert!(r.zone_distance_m[3] > 3.0, "{:?}", r.zone_distance_m);
    }
}
