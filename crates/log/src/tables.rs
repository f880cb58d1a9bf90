//! A log as tidy columnar tables (one row per object per frame), for data frames: the same
//! tables and column names as `robosoc export --csv`, with numbers kept as numbers.
//!
//! A cell an object does not have (a ball's heading, a robot's blob area) is NaN in a float
//! column and -1 in an integer column, so every column stays one type.

use crate::proto::{BallState, Frame, RobotState, Team, TrackHealth};

/// One column's values.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Floats (NaN where a row has no value).
    F64(Vec<f64>),
    /// Integers (-1 where a row has no value).
    I64(Vec<i64>),
    /// Booleans.
    Bool(Vec<bool>),
    /// Text.
    Str(Vec<String>),
}

impl Column {
    /// Rows in it.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(v) => v.len(),
            Column::I64(v) => v.len(),
            Column::Bool(v) => v.len(),
            Column::Str(v) => v.len(),
        }
    }

    /// True when it has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One table: a name and its columns, all of one length.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// `frames`, `objects`, `detections`, `commands`, `events` or `changes`.
    pub name: &'static str,
    /// Columns in order.
    pub columns: Vec<(&'static str, Column)>,
}

impl Table {
    /// Rows in the table.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| c)
    }
}

/// `home`, `away` or empty.
pub fn team_name(t: i32) -> &'static str {
    match Team::try_from(t) {
        Ok(Team::Home) => "home",
        Ok(Team::Away) => "away",
        _ => "",
    }
}

/// The tracker's health label (empty for ground truth and detections).
pub(crate) fn health_name(h: i32) -> &'static str {
    match TrackHealth::try_from(h) {
        Ok(TrackHealth::Tentative) => "tentative",
        Ok(TrackHealth::Tracking) => "tracking",
        Ok(TrackHealth::Coasting) => "coasting",
        Ok(TrackHealth::Lost) => "lost",
        _ => "",
    }
}

macro_rules! columns {
    ($name:ident { $($col:ident : $kind:ident),* $(,)? }) => {
        #[derive(Default)]
        struct $name { $($col: Vec<columns!(@ty $kind)>),* }
        impl $name {
            fn table(self, name: &'static str) -> Table {
                Table { name, columns: vec![$((stringify!($col), Column::$kind(self.$col))),*] }
            }
        }
    };
    (@ty F64) => { f64 };
    (@ty I64) => { i64 };
    (@ty Bool) => { bool };
    (@ty Str) => { String };
}

columns!(FrameCols {
    frame: I64,
    time: F64,
    capture_time: F64,
    half: I64,
    score_home: I64,
    score_away: I64,
    repositioned: Bool,
    commands: I64,
    events: I64,
    pixels_processed: I64,
    total_s: F64,
});
columns!(ObjectCols {
    frame: I64,
    time: F64,
    source: Str,
    object: Str,
    team: Str,
    id: I64,
    x: F64,
    y: F64,
    theta: F64,
    vx: F64,
    vy: F64,
    omega: F64,
    visible: Bool,
    missing_frames: I64,
    health: Str,
});
columns!(DetectionCols {
    frame: I64,
    t_capture: F64,
    object: Str,
    team: Str,
    robot_id: I64,
    x: F64,
    y: F64,
    orientation: F64,
    confidence: F64,
    pixel_x: F64,
    pixel_y: F64,
    area: I64,
});
columns!(CommandCols {
    frame: I64,
    time: F64,
    team: Str,
    id: I64,
    state_path: Str,
    intent: Str,
    wheel_left: F64,
    wheel_right: F64,
});
columns!(EventCols {
    frame: I64,
    time: F64,
    kind: Str,
    team: Str,
    half: I64,
    score_home: I64,
    score_away: I64,
    x: F64,
    y: F64,
    description: Str,
});
columns!(ChangeCols {
    frame: I64,
    kind: Str,
    team: Str,
    name: Str,
    value: Str,
    request_id: I64,
});

impl ObjectCols {
    fn robot(&mut self, f: &Frame, source: &str, r: &RobotState) {
        self.head(f, source, "robot", team_name(r.team), r.id as i64);
        self.x.push(r.x);
        self.y.push(r.y);
        self.theta.push(r.theta);
        self.vx.push(r.vx);
        self.vy.push(r.vy);
        self.omega.push(r.omega);
        self.visible.push(r.visible);
        self.missing_frames.push(r.missing_frames as i64);
        self.health.push(health_name(r.health).into());
    }

    fn ball(&mut self, f: &Frame, source: &str, b: &BallState) {
        self.head(f, source, "ball", "", -1);
        self.x.push(b.x);
        self.y.push(b.y);
        self.theta.push(f64::NAN);
        self.vx.push(b.vx);
        self.vy.push(b.vy);
        self.omega.push(f64::NAN);
        self.visible.push(b.visible);
        self.missing_frames.push(b.missing_frames as i64);
        self.health.push(health_name(b.health).into());
    }

    fn head(&mut self, f: &Frame, source: &str, object: &str, team: &str, id: i64) {
        self.frame.push(f.frame_number as i64);
        self.time.push(f.sim_time);
        self.source.push(source.into());
        self.object.push(object.into());
        self.team.push(team.into());
        self.id.push(id);
    }
}

/// The frames as six tables:
/// - `frames`: one row per frame (time, half, score, repositioned, counts, total stage time);
/// - `objects`: one row per object per frame and `source` (`truth`, `tracked`);
/// - `detections`: what vision reported;
/// - `commands`: each robot's wheel speeds, intent and state path;
/// - `events`: the referee's calls;
/// - `changes`: the controller's parameter changes.
pub fn tables(frames: &[Frame]) -> Vec<Table> {
    let mut fr = FrameCols::default();
    let mut ob = ObjectCols::default();
    let mut de = DetectionCols::default();
    let mut co = CommandCols::default();
    let mut ev = EventCols::default();
    let mut ch = ChangeCols::default();
    for f in frames {
        let n = f.frame_number as i64;
        fr.frame.push(n);
        fr.time.push(f.sim_time);
        fr.capture_time.push(f.capture_time);
        fr.half.push(f.half as i64);
        fr.score_home.push(f.score_home as i64);
        fr.score_away.push(f.score_away as i64);
        fr.repositioned.push(f.repositioned);
        fr.commands.push(f.commands.len() as i64);
        fr.events.push(f.events.len() as i64);
        fr.pixels_processed.push(
            f.detection
                .as_ref()
                .map_or(-1, |d| d.pixels_processed as i64),
        );
        fr.total_s
            .push(f.timings.as_ref().map_or(f64::NAN, |t| t.total));
        for r in &f.truth_robots {
            ob.robot(f, "truth", r);
        }
        if let Some(b) = &f.truth_ball {
            ob.ball(f, "truth", b);
        }
        for r in &f.tracked_robots {
            ob.robot(f, "tracked", r);
        }
        if let Some(b) = &f.tracked_ball {
            ob.ball(f, "tracked", b);
        }
        if let Some(d) = &f.detection {
            for b in &d.balls {
                de.frame.push(n);
                de.t_capture.push(d.t_capture);
                de.object.push("ball".into());
                de.team.push(String::new());
                de.robot_id.push(-1);
                de.x.push(b.x);
                de.y.push(b.y);
                de.orientation.push(f64::NAN);
                de.confidence.push(b.confidence as f64);
                de.pixel_x.push(b.pixel_x as f64);
                de.pixel_y.push(b.pixel_y as f64);
                de.area.push(b.area as i64);
            }
            for (team, robots) in [("home", &d.robots_blue), ("away", &d.robots_yellow)] {
                for r in robots {
                    de.frame.push(n);
                    de.t_capture.push(d.t_capture);
                    de.object.push("robot".into());
                    de.team.push(team.into());
                    de.robot_id.push(r.robot_id.map_or(-1, |i| i as i64));
                    de.x.push(r.x);
                    de.y.push(r.y);
                    de.orientation.push(r.orientation.unwrap_or(f64::NAN));
                    de.confidence.push(r.confidence as f64);
                    de.pixel_x.push(r.pixel_x as f64);
                    de.pixel_y.push(r.pixel_y as f64);
                    de.area.push(-1);
                }
            }
        }
        for c in &f.commands {
            co.frame.push(n);
            co.time.push(f.sim_time);
            co.team.push(team_name(c.team).into());
            co.id.push(c.id as i64);
            co.state_path.push(c.state_path.clone());
            co.intent.push(c.intent.clone());
            co.wheel_left.push(c.wheel_left);
            co.wheel_right.push(c.wheel_right);
        }
        for e in &f.events {
            ev.frame.push(e.frame as i64);
            ev.time.push(e.time);
            ev.kind.push(e.kind.clone());
            ev.team.push(team_name(e.team).into());
            ev.half.push(e.half as i64);
            ev.score_home.push(e.score_home as i64);
            ev.score_away.push(e.score_away as i64);
            ev.x.push(e.x);
            ev.y.push(e.y);
            ev.description.push(e.description.clone());
        }
        for c in &f.changes {
            ch.frame.push(c.frame as i64);
            ch.kind.push(c.kind.clone());
            ch.team.push(team_name(c.team).into());
            ch.name.push(c.name.clone());
            ch.value.push(c.value.clone());
            ch.request_id.push(c.request_id as i64);
        }
    }
    vec![
        fr.table("frames"),
        ob.table("objects"),
        de.table("detections"),
        co.table("commands"),
        ev.table("events"),
        ch.table("changes"),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto::{RefereeEvent, RobotCommand};

    fn frame(n: u64) -> Frame {
        Frame {
            frame_number: n,
            sim_time: n as f64 / 60.0,
            truth_robots: vec![RobotState {
                team: Team::Away as i32,
                id: 2,
                x: 0.25,
                y: -0.5,
                theta: 1.0,
                ..RobotState::default()
            }],
            truth_ball: Some(BallState {
                x: 0.1,
                ..BallState::default()
            }),
            commands: vec![RobotCommand {
                team: Team::Away as i32,
                id: 2,
                state_path: "Chaser/Go".into(),
                intent: "go".into(),
                wheel_left: 0.5,
                wheel_right: -0.5,
            }],
            events: if n == 1 {
                vec![RefereeEvent {
                    frame: 1,
                    kind: "goal".into(),
                    team: Team::Home as i32,
                    score_home: 1,
                    ..RefereeEvent::default()
                }]
            } else {
                Vec::new()
            },
            score_home: n as u32,
            ..Frame::default()
        }
    }

    #[test]
    fn one_row_per_object_per_frame_with_typed_gaps() {
        let t = tables(&[frame(0), frame(1)]);
        let names: Vec<&str> = t.iter().map(|t| t.name).collect();
        assert_eq!(
            names,
            [
                "frames",
                "objects",
                "detections",
                "commands",
                "events",
                "changes"
            ]
        );
        let objects = &t[1];
        assert_eq!(objects.rows(), 4);
        // Every column has every row.
        assert!(objects.columns.iter().all(|(_, c)| c.len() == 4));
        let Some(Column::Str(object)) = objects.column("object") else {
            panic!("object column")
        };
        assert_eq!(object, &["robot", "ball", "robot", "ball"]);
        let Some(Column::F64(theta)) = objects.column("theta") else {
            panic!("theta column")
        };
        assert_eq!(theta[0], 1.0);
        assert!(theta[1].is_nan(), "a ball has no heading");
        let Some(Column::I64(id)) = objects.column("id") else {
            panic!("id column")
        };
        assert_eq!(id, &[2, -1, 2, -1]);
        let Some(Column::Str(team)) = objects.column("team") else {
            panic!("team column")
        };
        assert_eq!(team, &["away", "", "away", ""]);
        assert_eq!(t[3].rows(), 2);
        assert_eq!(t[4].rows(), 1);
        let Some(Column::Str(kind)) = t[4].column("kind") else {
            panic!("kind column")
        };
        assert_eq!(kind, &["goal"]);
        let Some(Column::I64(score)) = t[0].column("score_home") else {
            panic!("score column")
        };
        assert_eq!(score, &[0, 1]);
        assert_eq!(t[5].rows(), 0);
    }
}
