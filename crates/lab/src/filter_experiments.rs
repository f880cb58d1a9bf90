//! The thesis's closed-loop filter experiments [§5.5]: the goalkeeper's computed position for a
//! still ball on the penalty spot (§5.5.1, Figs 5.17–5.19), and a robot driven to a point with
//! its pose fed back unfiltered or through the g-h filters (§5.5.2, Tables 5.5–5.8).
//!
//! Both run on the thesis field with the synthetic camera and the colour vision, one field
//! (alternate image rows, 60 Hz) per control step as in the thesis's odd/even mode.

use robosoc_analysis::{mean, sample_std};
use robosoc_geom::{Pose, RobotId, Side, Vec2, WheelSpeeds, FRAME_DT};
use robosoc_motion::{ControllerKind, Intent, MotionController, ThesisController, ThesisParams};
use robosoc_sim::{Camera, Simulator};
use robosoc_track::intercept::{frame_correction, keeper_target, KeeperLine};
use robosoc_track::{AngleFilter, GhFilter, TrackedRobot};
use robosoc_vision::{CameraVision, DetectionFrame};
use serde::Serialize;

use robosoc_runtime::config::MatchConfig;

/// The feedback variants compared: `None` is unfiltered.
pub const FILTERS: [Option<(f64, f64)>; 3] = [None, Some((0.6, 0.4)), Some((0.8, 0.2))];

fn label(f: Option<(f64, f64)>) -> String {
    match f {
        None => "Without filter".into(),
        Some((g, h)) => format!("g={g:.1}, h={h:.1}"),
    }
}

struct Rig {
    cfg: MatchConfig,
    sim: Simulator,
    camera: Camera,
    vision: CameraVision,
    image: image::RgbImage,
}

impl Rig {
    fn new(seed: u64, robots: &[RobotId]) -> crate::Result<Self> {
        let mut cfg = MatchConfig {
            seed,
            field_preset: "thesis".into(),
            robots_per_team: Some(1),
            ..MatchConfig::default()
        };
        cfg.vision.camera.incremental = false;
        let camera = robosoc_runtime::camera::camera(&cfg)?;
        let vision = robosoc_runtime::camera::camera_vision(&cfg)?;
        let sim = Simulator::new(cfg.field_geometry()?, cfg.physics.clone(), robots);
        let image = image::RgbImage::new(cfg.camera.width, cfg.camera.height);
        Ok(Rig {
            cfg,
            sim,
            camera,
            vision,
            image,
        })
    }

    /// Renders the current state and processes field `k mod 2` (alternate rows), so that
    /// successive samples alternate between the odd and even line sets like the thesis's
    /// 60 Hz field stream.
    fn observe(&mut self, k: u64) -> DetectionFrame {
        let s = self.sim.state();
        self.camera.render_into(&s, Some(&s), &mut self.image);
        let model = *self.camera.model();
        let mut det = DetectionFrame {
            frame_number: k,
            ..Default::default()
        };
        let (w, h) = (self.cfg.camera.width, self.cfg.camera.height);
        self.vision.detect_field(
            self.image.as_raw(),
            w,
            h,
            (k % 2) as u32,
            &model,
            &[],
            &mut det,
        );
        det
    }
}

/// Max frame-to-frame change of the keeper's computed target (cm).
#[derive(Debug, Clone, Serialize)]
pub struct PenaltyRow {
    /// Feedback.
    pub filter: String,
    /// Max |dx| of the eq 5.15 target (cm).
    pub max_dx: f64,
    /// Max |dy| of the eq 5.15 target (cm).
    pub max_dy: f64,
    /// Max |dy| of the Fig 5.2 "track ball" target (cm).
    pub max_dy_flow: f64,
}

/// The penalty experiment's result.
#[derive(Debug, Clone, Serialize)]
pub struct PenaltyReport {
    /// Samples.
    pub frames: usize,
    /// Rows: unfiltered, g=0.6/h=0.4.
    pub rows: Vec<PenaltyRow>,
}

impl PenaltyReport {
    /// Markdown, with the thesis's figures.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Penalty [§5.5.1]: still ball on the penalty spot, keeper on its line; {} fields \
             through camera + vision (after a 30-field warm-up).\nKeeper target by eq 5.15 (fc = 4 frames) and by the \
             Fig 5.2 track-ball flow. Max frame-to-frame change (cm), ours (thesis).\n\n\
             | Feedback | max dx (eq 5.15) | max dy (eq 5.15) | max dy (Fig 5.2 flow) |\n|---|---|---|---|\n",
            self.frames
        );
        for r in &self.rows {
            let (tx, ty) = if r.filter.starts_with("Without") {
                ("0.44", "1.40")
            } else {
                ("0.19", "0.94")
            };
            s.push_str(&format!(
                "| {} | {:.2} ({tx}) | {:.2} ({ty}) | {:.2} |\n",
                r.filter, r.max_dx, r.max_dy, r.max_dy_flow
            ));
        }
        s
    }
}

/// Runs the penalty experiment for `frames` fields.
pub fn penalty(frames: usize, seed: u64) -> crate::Result<PenaltyReport> {
    if frames < 3 {
        return Err(format!("--frames must be at least 3, got {frames}").into());
    }
    let keeper = RobotId::new(Side::Home, 0);
    let mut rig = Rig::new(seed, &[keeper])?;
    let field = rig.cfg.field_geometry()?;
    let goal_x = -0.5 * field.length;
    let spot = Vec2::new(goal_x + field.penalty_mark_distance, 0.0);
    let line = KeeperLine::for_goal(goal_x, field.goal_width);
    rig.sim.place_ball(spot, Vec2::ZERO);
    rig.sim.place_robot(
        keeper,
        Pose::new(line.keeper_x, 0.0, std::f64::consts::FRAC_PI_2),
    );
    // Record once; every feedback variant sees the same measurements.
    let warmup = crate::filter_sweep::WARMUP;
    let mut meas: Vec<Option<(Vec2, Vec2)>> = Vec::with_capacity(frames + warmup);
    for k in 0..(frames + warmup) as u64 {
        let det = rig.observe(k);
        let ball = det.balls.first().map(|b| Vec2::new(b.x, b.y));
        let kp = det
            .robots_home
            .iter()
            .find(|r| r.robot_id == Some(0))
            .map(|r| Vec2::new(r.x, r.y));
        meas.push(ball.zip(kp));
    }
    let fc = frame_correction(4.0);
    let mut rows = Vec::new();
    for f in [None, Some((0.6, 0.4))] {
        let mut bf = f.map(|(g, h)| GhFilter::<Vec2>::new(g, h, FRAME_DT));
        let mut kf = f.map(|(g, h)| GhFilter::<Vec2>::new(g, h, FRAME_DT));
        let mut prev_ball: Option<Vec2> = None;
        let mut targets: Vec<(Vec2, f64)> = Vec::new();
        for m in meas.iter().flatten() {
            let (ball, vel, kx) = match (&mut bf, &mut kf) {
                (Some(b), Some(kp)) => {
                    b.update(m.0);
                    kp.update(m.1);
                    (b.value(), b.velocity(), kp.value().x)
                }
                _ => {
                    let v = prev_ball.map_or(Vec2::ZERO, |p| (m.0 - p) * (1.0 / FRAME_DT));
                    prev_ball = Some(m.0);
                    (m.0, v, m.1.x)
                }
            };
            let t = keeper_target(kx, ball, vel, fc);
            targets.push((t, line.target(ball, vel).y));
        }
        let mut row = PenaltyRow {
            filter: label(f),
            max_dx: 0.0,
            max_dy: 0.0,
            max_dy_flow: 0.0,
        };
        // The filter (and the finite difference) run over a warm-up first, as the thesis's ran
        // continuously in the control loop.
        for w in targets.windows(2).skip(warmup) {
            row.max_dx = row.max_dx.max((w[1].0.x - w[0].0.x).abs() * 100.0);
            row.max_dy = row.max_dy.max((w[1].0.y - w[0].0.y).abs() * 100.0);
            row.max_dy_flow = row.max_dy_flow.max((w[1].1 - w[0].1).abs() * 100.0);
        }
        rows.push(row);
    }
    Ok(PenaltyReport { frames, rows })
}

/// One trajectory run.
#[derive(Debug, Clone, Serialize)]
pub struct Run {
    /// Distance travelled along the measured (fed-back) path [eq 5.17] (cm).
    pub distance_measured: f64,
    /// Distance travelled along the true path (cm).
    pub distance_true: f64,
    /// Distance of the final true position from the destination (cm).
    pub error: f64,
    /// Frames until the robot stopped at the destination (or the time limit).
    pub frames: u64,
    /// True x at frame 60, in the thesis's field coordinates (cm from the corner; Figs 5.34,
    /// 5.35).
    pub x_at_60: f64,
    /// The true path, thesis field coordinates (cm), one point per frame.
    #[serde(skip)]
    pub path: Vec<(f64, f64)>,
}

/// Runs of one feedback variant.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectorySet {
    /// Phase (1: straight line, 2: diagonal with a turn).
    pub phase: u32,
    /// Wheel-speed scale factor.
    pub scale: f64,
    /// Feedback.
    pub filter: String,
    /// The runs.
    pub runs: Vec<Run>,
}

/// The trajectory experiments' result.
#[derive(Debug, Clone, Serialize)]
pub struct TrajectoryReport {
    /// The controller used.
    pub controller: String,
    /// Every set.
    pub sets: Vec<TrajectorySet>,
}

/// Thesis field coordinates (cm from the corner) to ours (m from the centre).
fn at(p: Vec2, theta: f64) -> Pose {
    Pose::new(p.x, p.y, theta)
}

fn thesis_point(x_cm: f64, y_cm: f64, field_len: f64, field_wid: f64) -> Vec2 {
    Vec2::new(
        x_cm / 100.0 - 0.5 * field_len,
        y_cm / 100.0 - 0.5 * field_wid,
    )
}

fn drive(
    seed: u64,
    start: Pose,
    target: Vec2,
    filter: Option<(f64, f64)>,
    scale: f64,
) -> crate::Result<Run> {
    let id = RobotId::new(Side::Home, 0);
    let mut rig = Rig::new(seed, &[id])?;
    rig.sim.place_robot(id, start);
    rig.sim.place_ball(Vec2::new(0.7, 0.6), Vec2::ZERO);
    // The motion stage's PD position controller [eqs 6.8-6.12] with Table 6.1 turning gains.
    let mut ctl = ThesisController::new(ControllerKind::Pd, ThesisParams::default());
    let mut pf = filter.map(|(g, h)| GhFilter::<Vec2>::new(g, h, FRAME_DT));
    let mut af = filter.map(|(g, h)| AngleFilter::new(g, h, FRAME_DT));
    let mut last_meas: Option<Vec2> = None;
    let mut last_true = start.position();
    let mut last_pose = start;
    let (mut d_meas, mut d_true) = (0.0, 0.0);
    let mut still = 0u32;
    let limit = 8 * 60;
    let mut k = 0u64;
    let (hl, hw) = (
        0.5 * rig.cfg.field_geometry()?.length,
        0.5 * rig.cfg.field_geometry()?.width,
    );
    let cm = |p: Vec2| ((p.x + hl) * 100.0, (p.y + hw) * 100.0);
    let mut path = vec![cm(start.position())];
    let mut x_at_60 = f64::NAN;
    while k < limit {
        let det = rig.observe(k);
        let seen = det
            .robots_home
            .iter()
            .find(|r| r.robot_id == Some(0))
            .and_then(|r| r.orientation.map(|t| Pose::new(r.x, r.y, t)));
        let pose = match seen {
            Some(m) => {
                if let Some(p) = last_meas {
                    d_meas += (m.position() - p).norm();
                }
                last_meas = Some(m.position());
                match (&mut pf, &mut af) {
                    (Some(p), Some(a)) => {
                        let q = p.update(m.position());
                        Pose::new(q.x, q.y, a.update(m.theta))
                    }
                    _ => m,
                }
            }
            None => last_pose,
        };
        last_pose = pose;
        let tracked = TrackedRobot {
            id,
            pose,
            vel: Vec2::ZERO,
            omega: 0.0,
            visible: seen.is_some(),
            missing_frames: 0,
            health: Default::default(),
        };
        let w = ctl.wheels(
            &tracked,
            &Intent::GoToPose {
                target,
                heading: 0.0,
                final_speed: 0.0,
            },
        );
        rig.sim.set_command(
            id,
            WheelSpeeds {
                left: w.left * scale,
                right: w.right * scale,
            },
        );
        rig.sim.step();
        let s = rig.sim.state();
        let r = s.robot(id).ok_or("robot vanished")?;
        d_true += (r.pose.position() - last_true).norm();
        last_true = r.pose.position();
        path.push(cm(last_true));
        if k + 1 == 60 {
            x_at_60 = cm(last_true).0;
        }
        // Tables 5.5-5.8 measure the way to the destination: the run ends once the fed-back
        // position is there and the robot has stopped, before any final turn on the spot.
        let arrived = (pose.position() - target).norm() < 0.0075;
        still = if arrived && r.vel.norm() < 0.01 {
            still + 1
        } else {
            0
        };
        k += 1;
        if still >= 10 {
            break;
        }
    }
    Ok(Run {
        distance_measured: d_meas * 100.0,
        distance_true: d_true * 100.0,
        error: (last_true - target).norm() * 100.0,
        frames: k,
        x_at_60: if x_at_60.is_nan() {
            path.last().map_or(f64::NAN, |p| p.0)
        } else {
            x_at_60
        },
        path,
    })
}

/// Runs both phases with every feedback variant, `runs` seeds each, at scale 1.0, and phase 2
/// at scale 1.2 (Table 5.8).
pub fn trajectories(
    runs: usize,
    seed: u64,
    plots: Option<&std::path::Path>,
    mut progress: impl FnMut(usize),
) -> crate::Result<TrajectoryReport> {
    let base = MatchConfig {
        field_preset: "thesis".into(),
        ..MatchConfig::default()
    };
    let f = base.field_geometry()?;
    let (l, w) = (f.length, f.width);
    let phases = [
        (
            1u32,
            at(thesis_point(15.0, 65.0, l, w), 0.0),
            thesis_point(130.0, 65.0, l, w),
            1.0,
        ),
        (
            1u32,
            at(thesis_point(15.0, 65.0, l, w), 0.0),
            thesis_point(130.0, 65.0, l, w),
            0.8,
        ),
        (
            2,
            at(thesis_point(20.0, 20.0, l, w), std::f64::consts::FRAC_PI_2),
            thesis_point(130.0, 110.0, l, w),
            1.0,
        ),
        (
            2,
            at(thesis_point(20.0, 20.0, l, w), std::f64::consts::FRAC_PI_2),
            thesis_point(130.0, 110.0, l, w),
            1.2,
        ),
    ];
    let mut sets = Vec::new();
    let mut done = 0;
    for (phase, start, target, scale) in phases {
        for filter in FILTERS {
            let mut set = TrajectorySet {
                phase,
                scale,
                filter: label(filter),
                runs: Vec::new(),
            };
            for r in 0..runs {
                set.runs
                    .push(drive(seed + r as u64, start, target, filter, scale)?);
                done += 1;
                progress(done);
            }
            sets.push(set);
        }
    }
    if let Some(dir) = plots {
        write_trajectory_plots(dir, &sets)?;
    }
    Ok(TrajectoryReport {
        controller: "the motion stage's PD position controller (tiered Kd_p 3/4/1, Table 6.1 \
                     turning gains x 0.85, final heading 0°)"
            .into(),
        sets,
    })
}

fn write_trajectory_plots(dir: &std::path::Path, sets: &[TrajectorySet]) -> crate::Result<()> {
    use robosoc_analysis::{panels_svg, Panel, Series};
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    for (phase, scale, file, title) in [
        (
            1,
            1.0,
            "trajectory_x_scale1.0.svg",
            "Phase 1, X against frame, scaleFactor 1.0 [Fig 5.35]",
        ),
        (
            1,
            0.8,
            "trajectory_x_scale0.8.svg",
            "Phase 1, X against frame, scaleFactor 0.8 [Fig 5.34]",
        ),
    ] {
        let series = sets
            .iter()
            .filter(|s| s.phase == phase && (s.scale - scale).abs() < 1e-9)
            .filter_map(|s| {
                s.runs.first().map(|r| Series {
                    name: s.filter.clone(),
                    points: r
                        .path
                        .iter()
                        .enumerate()
                        .map(|(i, p)| (i as f64, p.0))
                        .collect(),
                })
            })
            .collect();
        panels_svg(
            &dir.join(file),
            "frame",
            &[Panel {
                title: title.into(),
                y_label: "X (cm)".into(),
                series,
            }],
        )?;
    }
    for (scale, file, title) in [
        (
            1.0,
            "trajectory_path_scale1.0.svg",
            "Phase 2 path, scaleFactor 1.0 [Fig 5.36]",
        ),
        (
            1.2,
            "trajectory_path_scale1.2.svg",
            "Phase 2 path, scaleFactor 1.2 [Fig 5.37]",
        ),
    ] {
        let series = sets
            .iter()
            .filter(|s| s.phase == 2 && (s.scale - scale).abs() < 1e-9)
            .filter_map(|s| {
                s.runs.first().map(|r| Series {
                    name: s.filter.clone(),
                    points: r.path.clone(),
                })
            })
            .collect();
        panels_svg(
            &dir.join(file),
            "X (cm)",
            &[Panel {
                title: title.into(),
                y_label: "Y (cm)".into(),
                series,
            }],
        )?;
    }
    Ok(())
}

impl TrajectoryReport {
    /// Tables 5.5–5.8 in the thesis's layout, with the thesis's numbers.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Trajectory experiments [§5.5.2], controller: {}.\nDistances [eq 5.17] in cm along the \
             measured (fed-back) path and the true path; error = final true position to the \
             destination (cm).\n\n",
            self.controller
        );
        let thesis_5_5 = [
            ("g=0.8, h=0.2", 155.14, 1.478),
            ("g=0.6, h=0.4", 158.42, 1.919),
            ("Without filter", 158.43, 2.197),
        ];
        let thesis_5_8 = [
            ("g=0.8, h=0.2", 171.12, 1.62),
            ("g=0.6, h=0.4", 171.38, 2.43),
            ("Without filter", 169.91, 1.75),
        ];
        let thesis_avg = [
            ("Without filter", 158.19, 0.424913, 2.321, 0.137635),
            ("g=0.6, h=0.4", 157.97, 0.255308, 1.896, 0.070111),
            ("g=0.8, h=0.2", 154.98, 0.126179, 1.512, 0.046857),
        ];
        let phase1: Vec<&TrajectorySet> = self.sets.iter().filter(|x| x.phase == 1).collect();
        if !phase1.is_empty() {
            s.push_str("Phase 1 — straight line (15, 65) → (130, 65) cm. Thesis [Figs 5.34, 5.35]: at frame 60, X ≈ 120 cm at scaleFactor 1.0 and ≈ 100 cm at 0.8, filtered 6.77 cm ahead of unfiltered at 0.8.\n\n| scaleFactor | Filter | X at frame 60 (cm) | d measured (cm) | d true (cm) | error (cm) | frames |\n|---|---|---|---|---|---|---|\n");
            for set in phase1 {
                let x60: Vec<f64> = set.runs.iter().map(|r| r.x_at_60).collect();
                let d: Vec<f64> = set.runs.iter().map(|r| r.distance_measured).collect();
                let dt: Vec<f64> = set.runs.iter().map(|r| r.distance_true).collect();
                let e: Vec<f64> = set.runs.iter().map(|r| r.error).collect();
                let fr: Vec<f64> = set.runs.iter().map(|r| r.frames as f64).collect();
                s.push_str(&format!(
                    "| {:.1} | {} | {:.2} | {:.2} | {:.2} | {:.3} | {:.0} |\n",
                    set.scale,
                    set.filter,
                    mean(&x60),
                    mean(&d),
                    mean(&dt),
                    mean(&e),
                    mean(&fr)
                ));
            }
            s.push('\n');
        }
        let p2 = |scale: f64| -> Vec<&TrajectorySet> {
            self.sets
                .iter()
                .filter(|x| x.phase == 2 && (x.scale - scale).abs() < 1e-9)
                .collect()
        };
        let run1 = |title: &str, sets: &[&TrajectorySet], thesis: &[(&str, f64, f64)]| {
            let mut t = format!(
                "{title}\n\n| Filter | d measured (cm) | d true (cm) | error (cm) |\n|---|---|---|---|\n"
            );
            for (name, td, te) in thesis {
                if let Some(set) = sets.iter().find(|x| x.filter == *name) {
                    let r = &set.runs[0];
                    t.push_str(&format!(
                        "| {name} | {:.2} ({td}) | {:.2} | {:.3} ({te}) |\n",
                        r.distance_measured, r.distance_true, r.error
                    ));
                }
            }
            t.push('\n');
            t
        };
        let sets1 = p2(1.0);
        if !sets1.is_empty() {
            s.push_str(&run1(
                "Table 5.5 — phase 2, (20, 20, 90°) → (130, 110) cm, scaleFactor 1.0, run 1, ours (thesis)",
                &sets1,
                &thesis_5_5,
            ));
            let n = sets1[0].runs.len();
            for (title, pick, ti) in [
                (
                    "Table 5.6 — distance travelled (measured path, cm)",
                    0usize,
                    (1usize, 2usize),
                ),
                ("Table 5.7 — position error at destination (cm)", 1, (3, 4)),
            ] {
                s.push_str(&format!("{title}, ours (thesis average / SD)\n\n| Run |"));
                for (name, ..) in &thesis_avg {
                    s.push_str(&format!(" {name} |"));
                }
                s.push_str("\n|---|---|---|---|\n");
                let col = |name: &str| -> Vec<f64> {
                    sets1
                        .iter()
                        .find(|x| x.filter == name)
                        .map(|x| {
                            x.runs
                                .iter()
                                .map(|r| {
                                    if pick == 0 {
                                        r.distance_measured
                                    } else {
                                        r.error
                                    }
                                })
                                .collect()
                        })
                        .unwrap_or_default()
                };
                for i in 0..n {
                    s.push_str(&format!("| {} |", i + 1));
                    for (name, ..) in &thesis_avg {
                        s.push_str(&format!(
                            " {:.2} |",
                            col(name).get(i).copied().unwrap_or(f64::NAN)
                        ));
                    }
                    s.push('\n');
                }
                s.push_str("| Average |");
                for t in &thesis_avg {
                    let th = if ti.0 == 1 { t.1 } else { t.3 };
                    s.push_str(&format!(" {:.3} ({th}) |", mean(&col(t.0))));
                }
                s.push_str("\n| Standard deviation |");
                for t in &thesis_avg {
                    let th = if ti.1 == 2 { t.2 } else { t.4 };
                    s.push_str(&format!(" {:.4} ({th}) |", sample_std(&col(t.0))));
                }
                s.push_str("\n\n");
            }
        }
        let sets12 = p2(1.2);
        if !sets12.is_empty() {
            s.push_str(&run1(
                "Table 5.8 — phase 2 at scaleFactor 1.2, run 1, ours (thesis)",
                &sets12,
                &thesis_5_8,
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filtered_keeper_target_moves_less_for_a_still_ball() {
        let r = penalty(120, 2).unwrap();
        let (raw, filt) = (&r.rows[0], &r.rows[1]);
        assert!(raw.max_dy > 0.0);
        assert!(filt.max_dy < raw.max_dy, "{raw:?} {filt:?}");
        assert!(filt.max_dx <= raw.max_dx, "{raw:?} {filt:?}");
    }

    #[test]
    fn robot_reaches_the_destination_with_filtered_feedback() {
        let l = 1.70;
        let w = 1.50;
        let start = at(thesis_point(15.0, 65.0, l, w), 0.0);
        let target = thesis_point(130.0, 65.0, l, w);
        let r = drive(3, start, target, Some((0.8, 0.2)), 1.0).unwrap();
        // 115 cm straight: the true path is barely longer, the robot stops within 3 cm.
        assert!(r.distance_true > 110.0 && r.distance_true < 125.0, "{r:?}");
        assert!(r.error < 3.0, "{r:?}");
        assert!(r.frames < 8 * 60, "{r:?}");
    }
}

/// Tracking error against ground truth over a match, for one tracking stage.
#[derive(Debug, Clone, Serialize)]
pub struct TrackingError {
    /// Tracking stage.
    pub tracking: String,
    /// Frames compared.
    pub frames: u64,
    /// RMS robot position error (mm).
    pub robot_pos_mm: f64,
    /// RMS robot heading error (degrees).
    pub robot_heading_deg: f64,
    /// RMS robot velocity error (m/s).
    pub robot_vel: f64,
    /// RMS ball position error (mm).
    pub ball_pos_mm: f64,
    /// RMS ball velocity error (m/s).
    pub ball_vel: f64,
}

/// Plays `seconds` of a chaser match with the camera vision and measures how far each
/// tracking stage's estimates are from the truth (same seed, so the same camera noise; the
/// matches diverge once the estimates steer the robots differently).
pub fn tracking_error(
    tracking: &str,
    tracker: &robosoc_track::TrackConfig,
    seconds: f64,
    seed: u64,
) -> crate::Result<TrackingError> {
    let mut cfg = MatchConfig {
        seed,
        duration: Some(seconds),
        tracking: tracking.into(),
        tracker: tracker.clone(),
        ..MatchConfig::default()
    };
    cfg.vision.kind = robosoc_runtime::config::VisionKind::Camera;
    let mut m = robosoc_runtime::match_loop::Match::new(cfg)?;
    let (mut n_r, mut e_p, mut e_h, mut e_v) = (0usize, 0.0, 0.0, 0.0);
    let (mut n_b, mut b_p, mut b_v) = (0usize, 0.0, 0.0);
    let mut frames = 0;
    while !m.finished() {
        let f = m.step();
        frames += 1;
        // Skip frames right after a referee teleport (the tracker restarts).
        if !f.events.is_empty() {
            continue;
        }
        for t in &f.tracked_robots {
            let Some(truth) = f
                .truth_robots
                .iter()
                .find(|r| r.team == t.team && r.id == t.id)
            else {
                continue;
            };
            if !t.visible {
                continue;
            }
            n_r += 1;
            e_p += (t.x - truth.x).powi(2) + (t.y - truth.y).powi(2);
            e_h += robosoc_geom::angle_diff(t.theta, truth.theta).powi(2);
            e_v += (t.vx - truth.vx).powi(2) + (t.vy - truth.vy).powi(2);
        }
        if let (Some(t), Some(truth)) = (&f.tracked_ball, &f.truth_ball) {
            n_b += 1;
            b_p += (t.x - truth.x).powi(2) + (t.y - truth.y).powi(2);
            b_v += (t.vx - truth.vx).powi(2) + (t.vy - truth.vy).powi(2);
        }
    }
    let rms = |s: f64, n: usize| (s / n.max(1) as f64).sqrt();
    Ok(TrackingError {
        tracking: tracking.into(),
        frames,
        robot_pos_mm: rms(e_p, n_r) * 1000.0,
        robot_heading_deg: rms(e_h, n_r).to_degrees(),
        robot_vel: rms(e_v, n_r),
        ball_pos_mm: rms(b_p, n_b) * 1000.0,
        ball_vel: rms(b_v, n_b),
    })
}
