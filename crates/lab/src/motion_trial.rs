//! `robosoc motion …`: the thesis's chapter 6 experiments in the simulator — a robot driven from
//! one posture to another by a chosen controller, its pose coming through the camera, the
//! vision and the tracking stage (never from ground truth). Postures are given in the thesis's
//! field coordinates (cm from a field corner, degrees) and converted here, at the edge.

use image::RgbImage;
use robosoc_analysis::{mean, panels_svg, sample_std, Panel, Series};
use robosoc_geom::{angle_diff, normalize_angle, Pose, RobotId, Side, Vec2, FRAME_DT};
use robosoc_motion::{make_controller, Intent, MotionController, ThesisParams};
use robosoc_sim::Simulator;
use robosoc_track::{GhTracker, TrackConfig, Tracker};
use robosoc_vision::{DetectionFrame, Prediction};
use serde::Serialize;
use std::path::Path;

use robosoc_runtime::config::MatchConfig;

/// A posture in thesis coordinates: x, y in cm from the corner, heading in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Posture {
    /// x (cm).
    pub x: f64,
    /// y (cm).
    pub y: f64,
    /// Heading (degrees).
    pub deg: f64,
}

impl Posture {
    /// Parses `X,Y,DEG`.
    pub fn parse(s: &str) -> crate::Result<Self> {
        let v: Vec<f64> = s
            .split(',')
            .map(|t| t.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| format!("posture '{s}' must be X,Y,DEG (cm, cm, degrees)"))?;
        match v.as_slice() {
            [x, y, d] => Ok(Posture {
                x: *x,
                y: *y,
                deg: *d,
            }),
            _ => Err(format!("posture '{s}' must be X,Y,DEG (cm, cm, degrees)").into()),
        }
    }

    fn new(x: f64, y: f64, deg: f64) -> Self {
        Posture { x, y, deg }
    }
}

/// What the robot is asked to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Task {
    /// Go to the end posture.
    GoToPose,
    /// Turn on the spot to the end heading.
    Face,
}

/// One trial's settings.
#[derive(Debug, Clone)]
pub struct TrialSpec {
    /// Start.
    pub from: Posture,
    /// End.
    pub to: Posture,
    /// Controller name.
    pub controller: String,
    /// Controller parameters.
    pub params: ThesisParams,
    /// Task.
    pub task: Task,
    /// Frames before giving up.
    pub max_frames: u32,
}

/// One trial's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct Trial {
    /// Distance travelled along the true path [eq 5.17] (cm).
    pub distance: f64,
    /// Final position error (cm).
    pub position_error: f64,
    /// Final heading error, signed (degrees).
    pub heading_error: f64,
    /// Frames until the controller reported arrival (or the limit).
    pub frames: u32,
    /// The controller reported arrival.
    pub arrived: bool,
    /// First frame within 1 cm of the end position (or 1° of the heading for a turn).
    pub frames_to_within: Option<u32>,
    /// Largest heading beyond the end heading in the turn's direction (degrees; turns only).
    pub overshoot_deg: f64,
    /// Heading error when the robot first came within 3 cm of the end position (degrees): how
    /// well it arrived lined up, before any final turn on the spot.
    pub approach_error: Option<f64>,
    /// True path (thesis cm), one point per frame.
    #[serde(skip)]
    pub path: Vec<(f64, f64)>,
    /// Virtual targets (thesis cm), when the controller has them.
    #[serde(skip)]
    pub virtual_path: Vec<(f64, f64)>,
    /// True heading per frame (degrees).
    #[serde(skip)]
    pub headings: Vec<f64>,
}

/// Runs one trial with camera-noise seed `seed`.
pub fn run_trial(spec: &TrialSpec, seed: u64) -> crate::Result<Trial> {
    let cfg = MatchConfig {
        seed,
        field_preset: "thesis".into(),
        robots_per_team: Some(1),
        ..MatchConfig::default()
    };
    let field = cfg.field_geometry()?;
    let (hl, hw) = (field.length / 2.0, field.width / 2.0);
    let to_world = |p: Posture| Pose::new(p.x / 100.0 - hl, p.y / 100.0 - hw, p.deg.to_radians());
    let to_cm = |v: Vec2| ((v.x + hl) * 100.0, (v.y + hw) * 100.0);
    let id = RobotId::new(Side::Home, 0);
    let mut sim = Simulator::new(field.clone(), cfg.physics.clone(), &[id]);
    let start = to_world(spec.from);
    let goal = to_world(spec.to);
    sim.place_robot(id, start);
    sim.place_ball(Vec2::new(hl - 0.10, hw - 0.10), Vec2::ZERO);
    let mut camera = robosoc_runtime::camera::camera(&cfg)?;
    let mut vision = robosoc_runtime::camera::camera_vision(&cfg)?;
    let mut tracker = GhTracker::new(TrackConfig::default());
    let mut ctl: Box<dyn MotionController> =
        make_controller(&spec.controller, &cfg.motion, &spec.params)?;
    let model = *camera.model();
    let mut img = RgbImage::new(cfg.camera.width, cfg.camera.height);
    let mut predictions: Vec<Prediction> = Vec::new();
    let intent = match spec.task {
        Task::GoToPose => Intent::GoToPose {
            target: goal.position(),
            heading: goal.theta,
            final_speed: 0.0,
        },
        Task::Face => Intent::Face { angle: goal.theta },
    };
    let mut out = Trial {
        distance: 0.0,
        position_error: 0.0,
        heading_error: 0.0,
        frames: 0,
        arrived: false,
        frames_to_within: None,
        overshoot_deg: 0.0,
        approach_error: None,
        path: vec![to_cm(start.position())],
        virtual_path: Vec::new(),
        headings: vec![spec.from.deg],
    };
    let turn_dir = angle_diff(goal.theta, start.theta).signum();
    let mut last = start.position();
    let mut arrived_for = 0;
    let mut prev_state = sim.state();
    for k in 0..spec.max_frames {
        let state = sim.state();
        camera.render_into(&state, Some(&prev_state), &mut img);
        prev_state = state.clone();
        let mut det = DetectionFrame {
            frame_number: k as u64,
            t_capture: k as f64 * FRAME_DT,
            ..Default::default()
        };
        vision.detect(
            img.as_raw(),
            cfg.camera.width,
            cfg.camera.height,
            &model,
            &predictions,
            &mut det,
        );
        let world = tracker.update(&det);
        predictions.clear();
        for r in &world.robots {
            predictions.push(Prediction {
                robot: Some((r.id.side, r.id.number as u32)),
                pos: r.pose.position() + r.vel * FRAME_DT,
                speed: r.vel.norm(),
            });
        }
        let w = match world.robot(id) {
            Some(r) => ctl.wheels(r, &intent),
            None => robosoc_geom::WheelSpeeds::new(0.0, 0.0),
        };
        if let Some(v) = ctl.virtual_target(id) {
            out.virtual_path.push(to_cm(v));
        }
        sim.set_command(id, w);
        sim.step();
        let s = sim.state();
        let r = s.robot(id).ok_or("robot vanished")?;
        let p = r.pose.position();
        out.distance += (p - last).norm() * 100.0;
        last = p;
        out.path.push(to_cm(p));
        let heading_err = angle_diff(r.pose.theta, goal.theta).to_degrees();
        out.headings
            .push(normalize_angle(r.pose.theta).to_degrees());
        let within = match spec.task {
            Task::GoToPose => (p - goal.position()).norm() < 0.01,
            Task::Face => heading_err.abs() < 1.0,
        };
        if out.approach_error.is_none() && (p - goal.position()).norm() < 0.03 {
            out.approach_error = Some(heading_err);
        }
        if within && out.frames_to_within.is_none() {
            out.frames_to_within = Some(k + 1);
        }
        if spec.task == Task::Face {
            out.overshoot_deg = out.overshoot_deg.max(heading_err * turn_dir);
        }
        out.frames = k + 1;
        let done = match spec.task {
            Task::GoToPose => ctl.arrived(id),
            Task::Face => heading_err.abs() < 1.0 && r.omega.abs() < 0.05,
        };
        arrived_for = if done && r.vel.norm() < 0.01 {
            arrived_for + 1
        } else {
            0
        };
        if arrived_for >= 10 {
            out.arrived = true;
            break;
        }
    }
    let s = sim.state();
    let r = s.robot(id).ok_or("robot vanished")?;
    out.position_error = (r.pose.position() - goal.position()).norm() * 100.0;
    out.heading_error = angle_diff(r.pose.theta, goal.theta).to_degrees();
    Ok(out)
}

/// Summary of a set of runs (max, mean of moduli, sample SD of moduli), as Tables 6.2/6.3.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Controller.
    pub controller: String,
    /// Runs.
    pub runs: Vec<Trial>,
    /// [max, mean, sd] of distance (cm).
    pub distance: [f64; 3],
    /// [max, mean, sd] of |position error| (cm).
    pub position_error: [f64; 3],
    /// [max, mean, sd] of |heading error| (degrees).
    pub heading_error: [f64; 3],
    /// [max, mean, sd] of |approach heading error| (degrees).
    pub approach_error: [f64; 3],
    /// Runs in which the controller reported arrival.
    pub arrived: usize,
    /// Mean frames.
    pub frames: f64,
}

fn stats(v: &[f64]) -> [f64; 3] {
    let a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    [
        a.iter().cloned().fold(f64::NAN, f64::max),
        mean(&a),
        sample_std(&a),
    ]
}

/// Runs `runs` trials with seeds `seed`, `seed + 1`, …
pub fn summarise(spec: &TrialSpec, runs: usize, seed: u64) -> crate::Result<Summary> {
    let trials = (0..runs)
        .map(|k| run_trial(spec, seed + k as u64))
        .collect::<Result<Vec<_>, _>>()?;
    let pick = |f: &dyn Fn(&Trial) -> f64| trials.iter().map(f).collect::<Vec<f64>>();
    Ok(Summary {
        controller: spec.controller.clone(),
        distance: stats(&pick(&|t| t.distance)),
        position_error: stats(&pick(&|t| t.position_error)),
        heading_error: stats(&pick(&|t| t.heading_error)),
        approach_error: stats(&pick(&|t| t.approach_error.unwrap_or(f64::NAN))),
        arrived: trials.iter().filter(|t| t.arrived).count(),
        frames: mean(&pick(&|t| t.frames as f64)),
        runs: trials,
    })
}

/// The thesis's Table 6.2 (Fig 6.40 case): per run (distance, position error, angle error) and
/// the published max / average / SD rows.
pub const THESIS_6_2: ([[f64; 3]; 10], [[f64; 3]; 3]) = (
    [
        [79.54, 1.67, -2.37],
        [78.11, 2.08, -2.22],
        [80.08, 1.81, 1.63],
        [78.67, 0.79, 1.40],
        [79.60, 1.55, -0.92],
        [78.01, 1.39, 2.77],
        [79.82, 1.68, 2.48],
        [79.66, 1.09, 1.84],
        [78.83, 1.11, -1.18],
        [79.17, 1.45, -1.29],
    ],
    [
        [80.08, 2.08, 2.77],
        [78.98, 1.46, 1.81],
        [0.78786, 0.383081, 0.624767],
    ],
);
/// Table 6.3 (Fig 6.41 case).
pub const THESIS_6_3: ([[f64; 3]; 10], [[f64; 3]; 3]) = (
    [
        [153.43, 1.22, -1.73],
        [153.36, 1.87, -2.22],
        [154.12, 0.89, 1.89],
        [153.70, 1.88, 1.04],
        [153.12, 1.26, 0.84],
        [154.78, 1.55, -2.63],
        [152.61, 1.66, -1.88],
        [153.66, 1.12, 2.33],
        [152.20, 1.80, -2.40],
        [153.72, 0.90, -1.62],
    ],
    [
        [154.78, 1.88, 2.63],
        [153.47, 1.42, 1.89],
        [0.728682, 0.385811, 0.579613],
    ],
);

/// The start/end postures of Figs 6.33–6.43.
pub const FIGURE_POSTURES: [(&str, [f64; 3], [f64; 3]); 11] = [
    ("6.33", [20.0, 25.0, 90.0], [115.0, 65.0, 0.0]),
    ("6.34", [75.0, 25.0, 90.0], [115.0, 65.0, 0.0]),
    ("6.35", [115.0, 25.0, 90.0], [110.0, 65.0, 0.0]),
    ("6.36", [135.0, 25.0, 90.0], [110.0, 65.0, 0.0]),
    ("6.37", [20.0, 105.0, 90.0], [115.0, 65.0, 0.0]),
    ("6.38", [75.0, 105.0, 90.0], [115.0, 65.0, 0.0]),
    ("6.39", [115.0, 105.0, 90.0], [110.0, 65.0, 0.0]),
    ("6.40", [135.0, 105.0, 90.0], [110.0, 65.0, 0.0]),
    ("6.41", [20.0, 25.0, 90.0], [130.0, 110.0, 0.0]),
    ("6.42", [115.0, 25.0, 90.0], [130.0, 110.0, 0.0]),
    ("6.43", [20.0, 110.0, 0.0], [130.0, 110.0, 0.0]),
];

/// Controllers compared in the tables.
pub const COMPARED: [&str; 5] = ["tta", "tta-long", "pd", "turn-move-turn", "polar"];

fn spec(
    from: [f64; 3],
    to: [f64; 3],
    controller: &str,
    params: &ThesisParams,
    task: Task,
) -> TrialSpec {
    TrialSpec {
        from: Posture::new(from[0], from[1], from[2]),
        to: Posture::new(to[0], to[1], to[2]),
        controller: controller.into(),
        params: params.clone(),
        task,
        max_frames: 900,
    }
}

/// Markdown of a Tables 6.2/6.3-style comparison.
pub fn table_markdown(
    title: &str,
    thesis: &([[f64; 3]; 10], [[f64; 3]; 3]),
    sums: &[Summary],
) -> String {
    let mut s = format!(
        "{title}\n\n| Controller | arrived | frames | distance max / mean / SD (cm) | position error max / mean / SD (cm) | heading error max / mean / SD (°) | approach heading error, mean (°) |\n|---|---|---|---|---|---|---|\n"
    );
    let t = &thesis.1;
    s.push_str(&format!(
        "| thesis TTA | 10/10 | – | {:.2} / {:.2} / {:.3} | {:.2} / {:.2} / {:.3} | {:.2} / {:.2} / {:.3} | – |\n",
        t[0][0], t[1][0], t[2][0], t[0][1], t[1][1], t[2][1], t[0][2], t[1][2], t[2][2]
    ));
    for m in sums {
        s.push_str(&format!(
            "| {} | {}/{} | {:.0} | {:.2} / {:.2} / {:.3} | {:.2} / {:.2} / {:.3} | {:.2} / {:.2} / {:.3} | {:.1} |\n",
            m.controller,
            m.arrived,
            m.runs.len(),
            m.frames,
            m.distance[0],
            m.distance[1],
            m.distance[2],
            m.position_error[0],
            m.position_error[1],
            m.position_error[2],
            m.heading_error[0],
            m.heading_error[1],
            m.heading_error[2],
            m.approach_error[1]
        ));
    }
    if let Some(tta) = sums.iter().find(|m| m.controller == "tta") {
        s.push_str("\nPer run, TTA: ours (thesis)\n\n| Run | distance (cm) | position error (cm) | angle error (°) |\n|---|---|---|---|\n");
        for (i, (r, th)) in tta.runs.iter().zip(&thesis.0).enumerate() {
            s.push_str(&format!(
                "| {} | {:.2} ({}) | {:.2} ({}) | {:.2} ({}) |\n",
                i + 1,
                r.distance,
                th[0],
                r.position_error,
                th[1],
                r.heading_error,
                th[2]
            ));
        }
    }
    s.push('\n');
    s
}

/// Everything `robosoc motion reproduce` measures.
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// 90° turn: (controller, frames to within 1°, overshoot °, frames to settle).
    pub turn: Vec<(String, Option<u32>, f64, u32)>,
    /// Straight run: (controller, frames to within 1 cm, frames to arrive, position error cm).
    pub straight: Vec<(String, Option<u32>, u32, f64)>,
    /// Diagonal: (variant, start heading, distance cm, frames, position error cm, heading error °).
    pub diagonal: Vec<(String, f64, f64, u32, f64, f64)>,
    /// Figs 6.33–6.43: (figure, controller, distance, position error, heading error, frames, arrived).
    pub figures: Vec<(String, String, f64, f64, f64, u32, bool)>,
    /// Table 6.2 per controller.
    pub table_6_2: Vec<Summary>,
    /// Table 6.3 per controller.
    pub table_6_3: Vec<Summary>,
}

/// Runs every chapter 6 experiment; `progress` gets a label per step.
pub fn reproduce(
    runs: usize,
    seed: u64,
    plots: Option<&Path>,
    mut progress: impl FnMut(&str),
) -> crate::Result<Reproduction> {
    let base = ThesisParams::default();
    let mut rep = Reproduction {
        turn: Vec::new(),
        straight: Vec::new(),
        diagonal: Vec::new(),
        figures: Vec::new(),
        table_6_2: Vec::new(),
        table_6_3: Vec::new(),
    };
    progress("90° turn");
    let mut turn_series = Vec::new();
    for c in ["tta", "pd"] {
        let t = run_trial(
            &spec([75.0, 65.0, 0.0], [75.0, 65.0, 90.0], c, &base, Task::Face),
            seed,
        )?;
        let label = if c == "tta" {
            "angular profiling"
        } else {
            "PD (Table 6.1, ×0.85)"
        };
        turn_series.push(Series::indexed(label, 0.0, &t.headings));
        rep.turn
            .push((label.into(), t.frames_to_within, t.overshoot_deg, t.frames));
    }
    progress("straight run");
    let no_tta = ThesisParams {
        profile: robosoc_motion::ProfileParams {
            tta: false,
            ..base.profile.clone()
        },
        ..base.clone()
    };
    let mut straight_series = Vec::new();
    for (label, c, p) in [
        ("linear profiling", "tta", &no_tta),
        ("PD (tiered Kd)", "pd", &base),
    ] {
        let t = run_trial(
            &spec([15.0, 65.0, 0.0], [130.0, 65.0, 0.0], c, p, Task::GoToPose),
            seed,
        )?;
        straight_series.push(Series {
            name: label.into(),
            points: t
                .path
                .iter()
                .enumerate()
                .map(|(i, p)| (i as f64, p.0))
                .collect(),
        });
        rep.straight
            .push((label.into(), t.frames_to_within, t.frames, t.position_error));
    }
    progress("diagonal");
    let mut diag_series = Vec::new();
    for start in [0.0, -50.71] {
        for (label, ce, clamp) in [
            (
                "non-optimised (exp)",
                robosoc_motion::CrossEffect::Exponential,
                false,
            ),
            (
                "optimised (fuzzy + clamp)",
                robosoc_motion::CrossEffect::Fuzzy,
                true,
            ),
        ] {
            let p = ThesisParams {
                profile: robosoc_motion::ProfileParams {
                    tta: false,
                    cross_effect: ce,
                    clamp,
                    ..base.profile.clone()
                },
                ..base.clone()
            };
            let t = run_trial(
                &spec(
                    [20.0, 20.0, start],
                    [130.0, 110.0, 90.0],
                    "tta",
                    &p,
                    Task::GoToPose,
                ),
                seed,
            )?;
            if start == 0.0 {
                diag_series.push(Series {
                    name: label.into(),
                    points: t.path.clone(),
                });
            }
            rep.diagonal.push((
                label.into(),
                start,
                t.distance,
                t.frames,
                t.position_error,
                t.heading_error,
            ));
        }
    }
    for (fig, from, to) in FIGURE_POSTURES {
        progress(&format!("Fig {fig}"));
        let mut series = Vec::new();
        for c in COMPARED {
            let t = run_trial(&spec(from, to, c, &base, Task::GoToPose), seed)?;
            series.push(Series {
                name: c.into(),
                points: t.path.clone(),
            });
            if c == "tta" {
                series.push(Series {
                    name: "tta virtual target".into(),
                    points: t.virtual_path.clone(),
                });
            }
            rep.figures.push((
                fig.into(),
                c.into(),
                t.distance,
                t.position_error,
                t.heading_error,
                t.frames,
                t.arrived,
            ));
        }
        if let Some(dir) = plots {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            panels_svg(
                &dir.join(format!("fig{}.svg", fig.replace('.', "_"))),
                "x (cm)",
                &[Panel {
                    title: format!(
                        "Fig {fig}: ({}, {}, {}°) → ({}, {}, {}°)",
                        from[0], from[1], from[2], to[0], to[1], to[2]
                    ),
                    y_label: "y (cm)".into(),
                    series,
                }],
            )?;
        }
    }
    for (which, from, to) in [
        (2, [135.0, 105.0, 90.0], [110.0, 65.0, 0.0]),
        (3, [20.0, 25.0, 90.0], [130.0, 110.0, 0.0]),
    ] {
        for c in COMPARED {
            progress(&format!("Table 6.{which}, {c}"));
            let s = summarise(&spec(from, to, c, &base, Task::GoToPose), runs, seed)?;
            if which == 2 {
                rep.table_6_2.push(s);
            } else {
                rep.table_6_3.push(s);
            }
        }
    }
    if let Some(dir) = plots {
        panels_svg(
            &dir.join("turn_90.svg"),
            "frame",
            &[Panel {
                title: "90° turn on the spot [Fig 6.28]".into(),
                y_label: "heading (°)".into(),
                series: turn_series,
            }],
        )?;
        panels_svg(
            &dir.join("straight.svg"),
            "frame",
            &[Panel {
                title: "Straight run (15, 65) → (130, 65) [Fig 6.29]".into(),
                y_label: "x (cm)".into(),
                series: straight_series,
            }],
        )?;
        panels_svg(
            &dir.join("diagonal.svg"),
            "x (cm)",
            &[Panel {
                title: "Diagonal (20, 20, 0°) → (130, 110, 90°), TTA off [Fig 6.30]".into(),
                y_label: "y (cm)".into(),
                series: diag_series,
            }],
        )?;
    }
    Ok(rep)
}

impl Reproduction {
    /// Every table, beside the thesis's figures.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "Chapter 6 experiments: thesis field, pose through camera + vision + g-h tracking.\n\n",
        );
        s.push_str("90° turn on the spot [§6.7.1] (thesis: both reach 90° in 16 frames, no overshoot)\n\n| Controller | frames to within 1° | overshoot (°) | frames to settle |\n|---|---|---|---|\n");
        for (c, f, o, n) in &self.turn {
            s.push_str(&format!(
                "| {c} | {} | {o:.2} | {n} |\n",
                f.map_or("–".into(), |v| v.to_string())
            ));
        }
        s.push_str("\nStraight run (15, 65) → (130, 65) [§6.7.2] (thesis: 80 frames profiled, 120 PD)\n\n| Controller | frames to within 1 cm | frames to stop | final error (cm) |\n|---|---|---|---|\n");
        for (c, f, n, e) in &self.straight {
            s.push_str(&format!(
                "| {c} | {} | {n} | {e:.2} |\n",
                f.map_or("–".into(), |v| v.to_string())
            ));
        }
        s.push_str("\nDiagonal (20, 20) → (130, 110, 90°), TTA off [§6.7.3] (thesis: the optimised curve's path is much shorter; straight line 142.13 cm)\n\n| Curve | start heading (°) | distance (cm) | frames | position error (cm) | heading error (°) |\n|---|---|---|---|---|---|\n");
        for (c, h, d, f, e, he) in &self.diagonal {
            s.push_str(&format!(
                "| {c} | {h} | {d:.2} | {f} | {e:.2} | {he:.2} |\n"
            ));
        }
        s.push_str("\nFigs 6.33–6.43: distance (cm) / position error (cm) / heading error (°) / frames, one run each\n\n| Fig |");
        for c in COMPARED {
            s.push_str(&format!(" {c} |"));
        }
        s.push_str("\n|---|");
        for _ in COMPARED {
            s.push_str("---|");
        }
        s.push('\n');
        for (fig, ..) in FIGURE_POSTURES {
            s.push_str(&format!("| {fig} |"));
            for c in COMPARED {
                if let Some(r) = self.figures.iter().find(|r| r.0 == fig && r.1 == c) {
                    s.push_str(&format!(
                        " {:.1} / {:.2} / {:.2} / {}{} |",
                        r.2,
                        r.3,
                        r.4,
                        r.5,
                        if r.6 { "" } else { " ✗" }
                    ));
                }
            }
            s.push('\n');
        }
        s.push('\n');
        s.push_str(&table_markdown(
            "Table 6.2 — start (135, 105, 90°), end (110, 65, 0°) [Fig 6.40]",
            &THESIS_6_2,
            &self.table_6_2,
        ));
        s.push_str(&table_markdown(
            "Table 6.3 — start (20, 25, 90°), end (130, 110, 0°) [Fig 6.41]",
            &THESIS_6_3,
            &self.table_6_3,
        ));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn postures_parse() {
        assert_eq!(
            Posture::parse("20, 25,90").unwrap(),
            Posture::new(20.0, 25.0, 90.0)
        );
        assert!(Posture::parse("20,25")
            .unwrap_err()
            .to_string()
            .contains("X,Y,DEG"));
        assert!(Posture::parse("a,b,c").is_err());
    }

    #[test]
    fn tta_reaches_the_table_6_2_posture_through_the_camera() {
        let s = spec(
            [135.0, 105.0, 90.0],
            [110.0, 65.0, 0.0],
            "tta",
            &ThesisParams::default(),
            Task::GoToPose,
        );
        let t = run_trial(&s, 4).unwrap();
        assert!(t.arrived, "{t:?}");
        assert!(
            t.position_error < 1.5 && t.heading_error.abs() < 2.5,
            "{t:?}"
        );
        assert!(t.distance < 95.0, "{t:?}");
    }
}

/// One value of a tuning sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// Parameter value (degrees or cm, as the thesis states it).
    pub value: f64,
    /// Overshoot (degrees for the turn, cm for the straight run, 0 for the diagonal).
    pub overshoot: f64,
    /// Frames until arrival.
    pub frames: u32,
    /// Distance travelled (cm).
    pub distance: f64,
}

/// What `robosoc motion tune` reports.
#[derive(Debug, Clone, Serialize)]
pub struct TuneReport {
    /// RAC sweep on the 90° turn (degrees).
    pub rac: Vec<SweepPoint>,
    /// RAC where overshoot (> 0.5°) begins.
    pub rac_onset: Option<f64>,
    /// RLC sweep on the straight run (cm).
    pub rlc: Vec<SweepPoint>,
    /// RLC where overshoot (> 0.5 cm) begins.
    pub rlc_onset: Option<f64>,
    /// RCEC sweep on the diagonal (degrees; exponential curve).
    pub rcec: Vec<SweepPoint>,
    /// Automatic search: (name, hand default, tuned) in thesis units.
    pub tuned: Vec<(String, f64, f64)>,
    /// Objective (mean frames to pose, with penalties) before and after.
    pub objective: (f64, f64),
    /// The tuned parameter set.
    pub params: robosoc_motion::ProfileParams,
}

/// Postures the automatic search scores on: Tables 6.2 and 6.3 and two more figures.
const TUNE_SET: [([f64; 3], [f64; 3]); 4] = [
    ([135.0, 105.0, 90.0], [110.0, 65.0, 0.0]),
    ([20.0, 25.0, 90.0], [130.0, 110.0, 0.0]),
    ([75.0, 25.0, 90.0], [115.0, 65.0, 0.0]),
    ([20.0, 110.0, 0.0], [130.0, 110.0, 0.0]),
];

/// Mean frames to pose over the tuning set with `p`, plus 100 frames per bound broken (final
/// position error > 1 cm, heading error > 1.5°, approach error > 5°, not arrived).
pub fn objective(p: &robosoc_motion::ProfileParams, seed: u64) -> crate::Result<f64> {
    let params = ThesisParams {
        profile: p.clone(),
        ..ThesisParams::default()
    };
    let mut total = 0.0;
    for (from, to) in TUNE_SET {
        let t = run_trial(&spec(from, to, "tta", &params, Task::GoToPose), seed)?;
        let mut score = t.frames as f64;
        if !t.arrived {
            score += 300.0;
        }
        if t.position_error > 1.0 {
            score += 100.0;
        }
        if t.heading_error.abs() > 1.5 {
            score += 100.0;
        }
        if t.approach_error.is_none_or(|e| e.abs() > 5.0) {
            score += 100.0;
        }
        total += score;
    }
    Ok(total / TUNE_SET.len() as f64)
}

/// The thesis's tuning procedure [§6.8] plus a coordinate-descent search.
pub fn tune(seed: u64, mut progress: impl FnMut(&str)) -> crate::Result<TuneReport> {
    // Both start from the hand defaults: the spec's proposed set.
    let base = ThesisParams {
        profile: robosoc_motion::ProfileParams::spec_proposed(),
        ..ThesisParams::default()
    };
    let d = f64::to_radians;
    // Step 2: RAC on the 90° turn, decreasing until overshoot begins.
    let mut rac = Vec::new();
    for v in [60.0, 45.0, 30.0, 20.0, 15.0, 10.0, 7.0, 5.0] {
        progress(&format!("RAC {v}°"));
        let mut p = base.clone();
        p.profile.rac = d(v);
        let t = run_trial(
            &spec([75.0, 65.0, 0.0], [75.0, 65.0, 90.0], "tta", &p, Task::Face),
            seed,
        )?;
        rac.push(SweepPoint {
            value: v,
            overshoot: t.overshoot_deg.max(0.0),
            frames: t.frames_to_within.unwrap_or(t.frames),
            distance: t.distance,
        });
    }
    let rac_onset = rac.iter().find(|s| s.overshoot > 0.5).map(|s| s.value);
    // Step 3: RLC on the straight run.
    let mut rlc = Vec::new();
    for v in [40.0, 30.0, 20.0, 15.0, 10.0, 7.0, 5.0] {
        progress(&format!("RLC {v} cm"));
        let mut p = base.clone();
        p.profile.rlc = v / 100.0;
        p.profile.tta = false;
        let t = run_trial(
            &spec(
                [15.0, 65.0, 0.0],
                [130.0, 65.0, 0.0],
                "tta",
                &p,
                Task::GoToPose,
            ),
            seed,
        )?;
        let over = t.path.iter().map(|q| q.0 - 130.0).fold(0.0, f64::max);
        rlc.push(SweepPoint {
            value: v,
            overshoot: over,
            frames: t.frames_to_within.unwrap_or(t.frames),
            distance: t.distance,
        });
    }
    let rlc_onset = rlc.iter().find(|s| s.overshoot > 0.5).map(|s| s.value);
    // Step 4: RCEC on the diagonal (exponential curve).
    let mut rcec = Vec::new();
    for v in [10.0, 20.0, 30.0, 45.0, 60.0] {
        progress(&format!("RCEC {v}°"));
        let mut p = base.clone();
        p.profile.rcec = d(v);
        p.profile.cross_effect = robosoc_motion::CrossEffect::Exponential;
        p.profile.clamp = false;
        p.profile.tta = false;
        let t = run_trial(
            &spec(
                [20.0, 20.0, 0.0],
                [130.0, 110.0, 90.0],
                "tta",
                &p,
                Task::GoToPose,
            ),
            seed,
        )?;
        rcec.push(SweepPoint {
            value: v,
            overshoot: 0.0,
            frames: t.frames,
            distance: t.distance,
        });
    }
    // Beyond the thesis: coordinate descent on (triCur, triMax, triOff, RAC, RLC).
    type Get = fn(&robosoc_motion::ProfileParams) -> f64;
    type Set = fn(&mut robosoc_motion::ProfileParams, f64);
    let knobs: [(&str, Get, Set, f64, f64, f64); 5] = [
        (
            "triCur (°)",
            |p| p.tri_cur.to_degrees(),
            |p, v| p.tri_cur = v.to_radians(),
            10.0,
            5.0,
            90.0,
        ),
        (
            "triMax (cm)",
            |p| p.tri_max * 100.0,
            |p, v| p.tri_max = v / 100.0,
            5.0,
            2.0,
            40.0,
        ),
        (
            "triOff (cm)",
            |p| p.tri_off * 100.0,
            |p, v| p.tri_off = v / 100.0,
            10.0,
            5.0,
            60.0,
        ),
        (
            "RAC (°)",
            |p| p.rac.to_degrees(),
            |p, v| p.rac = v.to_radians(),
            5.0,
            5.0,
            60.0,
        ),
        (
            "RLC (cm)",
            |p| p.rlc * 100.0,
            |p, v| p.rlc = v / 100.0,
            4.0,
            4.0,
            40.0,
        ),
    ];
    let start = base.profile.clone();
    let mut best = start.clone();
    progress("search: start");
    let f0 = objective(&best, seed)?;
    let mut fbest = f0;
    let mut steps: Vec<f64> = knobs.iter().map(|k| k.3).collect();
    for round in 0..3 {
        for (i, (name, get, set, _, lo, hi)) in knobs.iter().enumerate() {
            for dir in [1.0, -1.0] {
                let v = (get(&best) + dir * steps[i]).clamp(*lo, *hi);
                let mut cand = best.clone();
                set(&mut cand, v);
                progress(&format!("search round {}: {name} = {v:.1}", round + 1));
                let f = objective(&cand, seed)?;
                if f < fbest {
                    fbest = f;
                    best = cand;
                    break;
                }
            }
        }
        for s in &mut steps {
            *s *= 0.5;
        }
    }
    Ok(TuneReport {
        rac,
        rac_onset,
        rlc,
        rlc_onset,
        rcec,
        tuned: knobs
            .iter()
            .map(|(n, get, ..)| (n.to_string(), get(&start), get(&best)))
            .collect(),
        objective: (f0, fbest),
        params: best,
    })
}

impl TuneReport {
    /// Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::from("Tuning [§6.8], steps 2–4: each curvature lowered until overshoot begins.\n\n| RAC (°) | overshoot (°) | frames to within 1° |\n|---|---|---|\n");
        for p in &self.rac {
            s.push_str(&format!(
                "| {} | {:.2} | {} |\n",
                p.value, p.overshoot, p.frames
            ));
        }
        s.push_str(&format!(
            "\nOvershoot begins at RAC = {}.\n\n| RLC (cm) | overshoot (cm) | frames to within 1 cm |\n|---|---|---|\n",
            self.rac_onset.map_or("– (none down to 5°)".into(), |v| format!("{v}°"))
        ));
        for p in &self.rlc {
            s.push_str(&format!(
                "| {} | {:.2} | {} |\n",
                p.value, p.overshoot, p.frames
            ));
        }
        s.push_str(&format!(
            "\nOvershoot begins at RLC = {}.\n\n| RCEC (°), diagonal | distance (cm) | frames |\n|---|---|---|\n",
            self.rlc_onset.map_or("– (none down to 5 cm)".into(), |v| format!("{v} cm"))
        ));
        for p in &self.rcec {
            s.push_str(&format!(
                "| {} | {:.2} | {} |\n",
                p.value, p.distance, p.frames
            ));
        }
        s.push_str(&format!(
            "\nAutomatic search (coordinate descent; objective: mean frames to pose over 4 postures, +100 per broken bound: position ≤ 1 cm, heading ≤ 1.5°, approach ≤ 5°): {:.1} → {:.1}\n\n| parameter | hand default | tuned |\n|---|---|---|\n",
            self.objective.0, self.objective.1
        ));
        for (n, a, b) in &self.tuned {
            s.push_str(&format!("| {n} | {a:.1} | {b:.1} |\n"));
        }
        s
    }
}
