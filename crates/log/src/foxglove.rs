//! The match as Foxglove's well-known messages, so a log (or the live match) opens in the
//! field's viewer with a moving field and no robosoc-specific panel: a scene of the field,
//! the robots and the ball (`foxglove.SceneUpdate`), one coordinate frame per object
//! (`foxglove.FrameTransforms`) and the referee's events (`foxglove.Log`).
//!
//! The robots and the ball are drawn once, locked to their own coordinate frames, and move with
//! the transforms written every frame; the scene is repeated every second so a viewer that
//! seeks finds it. Poses are the tracker's (what the team believed), else the simulator's
//! ground truth. Coordinates are the field's: metres, origin at the centre, +x towards the away
//! goal, z up.

use foxglove::messages::{
    line_primitive, log, ArrowPrimitive, Color, CubePrimitive, FrameTransform, FrameTransforms,
    LinePrimitive, Log, Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive,
    TextPrimitive, Timestamp, Vector3,
};
use foxglove::Encode;

use crate::proto::{Frame, Metadata, RobotState, Team};

/// Topic of the per-frame coordinate frames.
pub const TOPIC_TRANSFORMS: &str = "/foxglove/transforms";
/// Topic of the field scene.
pub const TOPIC_SCENE: &str = "/foxglove/scene";
/// Topic of the referee's events.
pub const TOPIC_REFEREE: &str = "/foxglove/referee";
/// The root coordinate frame: the field.
pub const FIELD_FRAME: &str = "field";

/// The scene is repeated this often (frames) so a viewer seeking into the log finds it.
const SCENE_EVERY: u64 = 60;

/// One frame as Foxglove messages.
#[derive(Debug, Clone, Default)]
pub struct FoxgloveFrame {
    /// Field → each robot and the ball.
    pub transforms: FrameTransforms,
    /// The scene, on the first frame, every second and when an object first appears.
    pub scene: Option<SceneUpdate>,
    /// The frame's referee events.
    pub events: Vec<Log>,
}

/// Turns frames into [`FoxgloveFrame`]s; it remembers which objects the last scene drew.
#[derive(Debug, Clone)]
pub struct FoxgloveView {
    meta: Metadata,
    drawn: Vec<(i32, u32)>,
    ball_drawn: bool,
    last_scene: Option<u64>,
}

/// The schema name, encoding and data of a Foxglove message type (its protobuf descriptor).
pub fn schema<T: Encode>() -> (String, String, Vec<u8>) {
    let s = T::get_schema().expect("Foxglove's well-known messages carry their schema");
    (s.name, s.encoding, s.data.into_owned())
}

/// A message encoded as protobuf.
pub fn encode<T: Encode>(msg: &T) -> Vec<u8> {
    let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
    // Encoding into a growable Vec cannot run out of room.
    let _ = msg.encode(&mut buf);
    buf
}

/// The frame name of a robot (`home_3`) or the ball.
pub fn object_frame(team: i32, id: u32) -> String {
    format!("{}_{id}", team_label(team))
}

fn team_label(team: i32) -> &'static str {
    if team == Team::Away as i32 {
        "away"
    } else {
        "home"
    }
}

/// Simulated seconds as a Foxglove timestamp (a negative or NaN time reads as 0).
pub fn timestamp(seconds: f64) -> Timestamp {
    let s = if seconds.is_finite() {
        seconds.max(0.0)
    } else {
        0.0
    };
    let sec = s.floor().min(u32::MAX as f64);
    let nsec = ((s - sec) * 1e9).round().min(999_999_999.0);
    Timestamp::new(sec as u32, nsec as u32)
}

fn colour(name: &str, fallback: [f64; 3]) -> Color {
    let [r, g, b] = match name {
        "blue" => [0.15, 0.35, 0.95],
        "yellow" => [0.98, 0.85, 0.10],
        "red" => [0.90, 0.15, 0.15],
        "green" => [0.15, 0.75, 0.25],
        "orange" => [1.0, 0.5, 0.0],
        "pink" | "magenta" => [0.95, 0.3, 0.7],
        _ => fallback,
    };
    Color { r, g, b, a: 1.0 }
}

fn v3(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn yaw(theta: f64) -> Quaternion {
    let h = if theta.is_finite() { theta / 2.0 } else { 0.0 };
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: h.sin(),
        w: h.cos(),
    }
}

fn pose(x: f64, y: f64, z: f64, theta: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(v3(x, y, z)),
        orientation: Some(yaw(theta)),
    })
}

fn finite(x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite()
}

impl FoxgloveView {
    /// A view of a match described by `meta`.
    pub fn new(meta: &Metadata) -> Self {
        FoxgloveView {
            meta: meta.clone(),
            drawn: Vec::new(),
            ball_drawn: false,
            last_scene: None,
        }
    }

    fn robots<'a>(&self, f: &'a Frame) -> &'a [RobotState] {
        if f.tracked_robots.is_empty() {
            &f.truth_robots
        } else {
            &f.tracked_robots
        }
    }

    fn ball(&self, f: &Frame) -> Option<(f64, f64)> {
        f.tracked_ball
            .as_ref()
            .map(|b| (b.x, b.y))
            .or_else(|| f.truth_ball.as_ref().map(|b| (b.x, b.y)))
            .filter(|(x, y)| finite(*x, *y))
    }

    /// The Foxglove messages of one frame.
    pub fn frame(&mut self, f: &Frame) -> FoxgloveFrame {
        let stamp = timestamp(f.sim_time);
        let mut transforms = Vec::new();
        let mut new_object = false;
        for r in self.robots(f) {
            if !finite(r.x, r.y) {
                continue;
            }
            transforms.push(FrameTransform {
                timestamp: Some(stamp),
                parent_frame_id: FIELD_FRAME.into(),
                child_frame_id: object_frame(r.team, r.id),
                translation: Some(v3(r.x, r.y, 0.0)),
                rotation: Some(yaw(r.theta)),
            });
            if !self.drawn.contains(&(r.team, r.id)) {
                self.drawn.push((r.team, r.id));
                new_object = true;
            }
        }
        if let Some((x, y)) = self.ball(f) {
            transforms.push(FrameTransform {
                timestamp: Some(stamp),
                parent_frame_id: FIELD_FRAME.into(),
                child_frame_id: "ball".into(),
                translation: Some(v3(x, y, 0.0)),
                rotation: Some(yaw(0.0)),
            });
            new_object |= !self.ball_drawn;
            self.ball_drawn = true;
        }
        let due = self
            .last_scene
            .is_none_or(|n| f.frame_number >= n + SCENE_EVERY || f.frame_number < n);
        let scene = (due || new_object).then(|| {
            self.last_scene = Some(f.frame_number);
            self.scene(stamp)
        });
        let events = f
            .events
            .iter()
            .map(|e| Log {
                timestamp: Some(timestamp(if e.time > 0.0 { e.time } else { f.sim_time })),
                level: log::Level::Info as i32,
                message: if e.description.is_empty() {
                    e.kind.clone()
                } else {
                    e.description.clone()
                },
                name: format!("referee/{}", e.kind),
                file: String::new(),
                line: 0,
            })
            .collect();
        FoxgloveFrame {
            transforms: FrameTransforms { transforms },
            scene,
            events,
        }
    }

    /// The whole scene: the field and every object drawn so far.
    fn scene(&self, stamp: Timestamp) -> SceneUpdate {
        let mut entities = vec![self.field(stamp)];
        // A football pitch (imported tracking data) has players, not 7.5 cm robots: drawn at a
        // size that shows on a 105 m field.
        let pitch = self.meta.field.as_ref().is_some_and(|f| f.length > 20.0);
        let default = if pitch { 0.8 } else { 0.075 };
        let size_of = |team: i32, id: u32| {
            self.meta
                .robots
                .iter()
                .find(|r| r.team == team && r.id == id)
                .map_or(default, |r| if r.size > 0.0 { r.size } else { default })
        };
        for &(team, id) in &self.drawn {
            let s = size_of(team, id);
            let (name, fallback) = if team == Team::Away as i32 {
                (&self.meta.away_colour, [0.98, 0.85, 0.10])
            } else {
                (&self.meta.home_colour, [0.15, 0.35, 0.95])
            };
            let body = colour(name, fallback);
            entities.push(SceneEntity {
                timestamp: Some(stamp),
                frame_id: object_frame(team, id),
                id: object_frame(team, id),
                lifetime: None,
                frame_locked: true,
                cubes: vec![CubePrimitive {
                    pose: pose(0.0, 0.0, s / 2.0, 0.0),
                    size: Some(v3(s, s, s)),
                    color: Some(body),
                }],
                // The heading: an arrow from the centre to the front face.
                arrows: vec![ArrowPrimitive {
                    pose: pose(0.0, 0.0, s + 0.005, 0.0),
                    shaft_length: s * 0.45,
                    shaft_diameter: s * 0.12,
                    head_length: s * 0.2,
                    head_diameter: s * 0.3,
                    color: Some(Color {
                        r: 1.0,
                        g: 1.0,
                        b: 1.0,
                        a: 1.0,
                    }),
                }],
                texts: vec![TextPrimitive {
                    pose: pose(0.0, 0.0, s + 0.05, 0.0),
                    billboard: true,
                    font_size: 14.0,
                    scale_invariant: true,
                    color: Some(Color {
                        r: 1.0,
                        g: 1.0,
                        b: 1.0,
                        a: 1.0,
                    }),
                    text: format!("{} {id}", team_label(team)),
                }],
                ..Default::default()
            });
        }
        if self.ball_drawn {
            let r = if self.meta.ball_radius > 0.0 {
                self.meta.ball_radius
            } else if pitch {
                0.3
            } else {
                0.02135
            };
            entities.push(SceneEntity {
                timestamp: Some(stamp),
                frame_id: "ball".into(),
                id: "ball".into(),
                frame_locked: true,
                spheres: vec![SpherePrimitive {
                    pose: pose(0.0, 0.0, r, 0.0),
                    size: Some(v3(2.0 * r, 2.0 * r, 2.0 * r)),
                    color: Some(colour("orange", [1.0, 0.5, 0.0])),
                }],
                ..Default::default()
            });
        }
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    /// The carpet, the lines, the goals and the centre circle.
    fn field(&self, stamp: Timestamp) -> SceneEntity {
        let g = self.meta.field.clone().unwrap_or_default();
        let (l, w) = if g.length > 0.0 && g.width > 0.0 {
            (g.length, g.width)
        } else {
            (1.5, 1.3)
        };
        let (hl, hw) = (l / 2.0, w / 2.0);
        let p = |x: f64, y: f64| Point3 { x, y, z: 0.001 };
        let white = Color {
            r: 1.0,
            g: 1.0,
            b: 1.0,
            a: 1.0,
        };
        let line = |points: Vec<Point3>, kind: line_primitive::Type| LinePrimitive {
            r#type: kind as i32,
            pose: pose(0.0, 0.0, 0.0, 0.0),
            thickness: if g.line_width > 0.0 {
                g.line_width
            } else {
                0.01
            },
            scale_invariant: false,
            points,
            color: Some(white),
            colors: Vec::new(),
            indices: Vec::new(),
        };
        let c = g.corner.max(0.0).min(hw);
        let mut lines = vec![
            // The boundary with its cut corners.
            line(
                vec![
                    p(-hl + c, -hw),
                    p(hl - c, -hw),
                    p(hl, -hw + c),
                    p(hl, hw - c),
                    p(hl - c, hw),
                    p(-hl + c, hw),
                    p(-hl, hw - c),
                    p(-hl, -hw + c),
                ],
                line_primitive::Type::LineLoop,
            ),
            line(
                vec![p(0.0, -hw), p(0.0, hw)],
                line_primitive::Type::LineStrip,
            ),
        ];
        let r = if g.centre_circle_radius > 0.0 {
            g.centre_circle_radius
        } else {
            0.2
        };
        lines.push(line(
            (0..48)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 48.0;
                    p(r * a.cos(), r * a.sin())
                })
                .collect(),
            line_primitive::Type::LineLoop,
        ));
        for sx in [-1.0, 1.0] {
            for (depth, width) in [
                (g.goal_area_depth, g.goal_area_width),
                (g.penalty_area_depth, g.penalty_area_width),
            ] {
                if depth > 0.0 && width > 0.0 {
                    lines.push(line(
                        vec![
                            p(sx * hl, -width / 2.0),
                            p(sx * (hl - depth), -width / 2.0),
                            p(sx * (hl - depth), width / 2.0),
                            p(sx * hl, width / 2.0),
                        ],
                        line_primitive::Type::LineStrip,
                    ));
                }
            }
        }
        let (gw, gd) = (
            if g.goal_width > 0.0 {
                g.goal_width
            } else {
                0.4
            },
            if g.goal_depth > 0.0 {
                g.goal_depth
            } else {
                0.1
            },
        );
        // The goals are grey: which team defends which end changes at half time.
        let goal = |sx: f64| CubePrimitive {
            pose: pose(sx * (hl + gd / 2.0), 0.0, 0.0005, 0.0),
            size: Some(v3(gd, gw, 0.001)),
            color: Some(Color {
                r: 0.6,
                g: 0.6,
                b: 0.6,
                a: 0.8,
            }),
        };
        SceneEntity {
            timestamp: Some(stamp),
            frame_id: FIELD_FRAME.into(),
            id: "field".into(),
            lines,
            cubes: vec![
                CubePrimitive {
                    pose: pose(0.0, 0.0, -0.001, 0.0),
                    size: Some(v3(l + 2.0 * gd, w, 0.002)),
                    color: Some(Color {
                        r: 0.05,
                        g: 0.08,
                        b: 0.05,
                        a: 1.0,
                    }),
                },
                goal(-1.0),
                goal(1.0),
            ],
            ..Default::default()
        }
    }
}
