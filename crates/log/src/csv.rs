use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::proto::{BallState, Frame, RobotState};
use crate::tables::{health_name, team_name};
use crate::LogError;

/// Quotes a CSV field when it needs it (RFC 4180).
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

struct Csv {
    out: BufWriter<File>,
    path: String,
}

impl Csv {
    fn create(dir: &Path, name: &str, header: &str) -> Result<Self, LogError> {
        let path = dir.join(name);
        let file = File::create(&path)
            .map_err(|e| LogError::Io(format!("cannot write {}", path.display()), e))?;
        let mut c = Csv {
            out: BufWriter::new(file),
            path: path.display().to_string(),
        };
        c.line(header)?;
        Ok(c)
    }

    fn line(&mut self, s: &str) -> Result<(), LogError> {
        writeln!(self.out, "{s}")
            .map_err(|e| LogError::Io(format!("cannot write {}", self.path), e))
    }

    fn finish(mut self) -> Result<(), LogError> {
        self.out
            .flush()
            .map_err(|e| LogError::Io(format!("cannot write {}", self.path), e))
    }
}

fn robot_row(f: &Frame, r: &RobotState) -> String {
    format!(
        "{},{},robot,{},{},{},{},{},{},{},{},{},{},{}",
        f.frame_number,
        f.sim_time,
        team_name(r.team),
        r.id,
        r.x,
        r.y,
        r.theta,
        r.vx,
        r.vy,
        r.omega,
        r.visible as u8,
        r.missing_frames,
        health_name(r.health)
    )
}

fn ball_row(f: &Frame, b: &BallState) -> String {
    format!(
        "{},{},ball,,,{},{},,{},{},,{},{},{}",
        f.frame_number,
        f.sim_time,
        b.x,
        b.y,
        b.vx,
        b.vy,
        b.visible as u8,
        b.missing_frames,
        health_name(b.health)
    )
}

/// The columns of `detections.csv` (also what `robosoc vision detect --csv` writes): one row per
/// object per frame, empty cells for what an object does not have (a ball's team, a robot's
/// area, a robot seen without its id patch's id and orientation).
pub const DETECTIONS_HEADER: &str =
    "frame,t_capture,object,team,robot_id,x,y,orientation,confidence,pixel_x,pixel_y,area";

/// One row of `detections.csv`: a ball (no team) or a robot.
#[derive(Debug, Clone, Copy)]
pub struct DetectionRow<'a> {
    /// Frame number.
    pub frame: u64,
    /// Capture time (s).
    pub t: f64,
    /// `home` or `away` for a robot; `None` for the ball.
    pub team: Option<&'a str>,
    /// The robot's id, if its id patch was seen.
    pub robot_id: Option<u32>,
    /// Field position (m).
    pub x: f64,
    /// Field position (m).
    pub y: f64,
    /// Heading (rad), if known.
    pub orientation: Option<f64>,
    /// Detection confidence.
    pub confidence: f32,
    /// Image position (px).
    pub pixel: [f32; 2],
    /// Blob area (px), for a ball.
    pub area: Option<u32>,
}

impl std::fmt::Display for DetectionRow<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            self.frame,
            self.t,
            if self.team.is_some() { "robot" } else { "ball" },
            self.team.unwrap_or(""),
            opt(self.robot_id),
            self.x,
            self.y,
            opt(self.orientation),
            self.confidence,
            self.pixel[0],
            self.pixel[1],
            opt(self.area)
        )
    }
}

/// Writes the frames as tidy CSV files in `dir` (one row per object per frame):
/// `detections.csv`, `tracked.csv`, `truth.csv`, `commands.csv`, `events.csv`, `changes.csv`,
/// `timings.csv`, `repositioned.csv`.
/// Returns the paths written.
pub fn export_csv(frames: &[Frame], dir: &Path) -> Result<Vec<String>, LogError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| LogError::Io(format!("cannot create {}", dir.display()), e))?;
    let state_header =
        "frame,time,object,team,id,x,y,theta,vx,vy,omega,visible,missing_frames,health";
    let mut det = Csv::create(dir, "detections.csv", DETECTIONS_HEADER)?;
    let mut tracked = Csv::create(dir, "tracked.csv", state_header)?;
    let mut truth = Csv::create(dir, "truth.csv", state_header)?;
    let mut cmds = Csv::create(
        dir,
        "commands.csv",
        "frame,time,team,id,state_path,intent,wheel_left,wheel_right",
    )?;
    let mut events = Csv::create(
        dir,
        "events.csv",
        "frame,time,kind,team,half,score_home,score_away,x,y,description",
    )?;
    let mut changes = Csv::create(dir, "changes.csv", "frame,kind,team,name,value,request_id")?;
    let mut timings = Csv::create(
        dir,
        "timings.csv",
        "frame,render,vision,tracking,strategy,motion,physics,referee,total",
    )?;
    // Frames where robots or ball were moved by hand (set pieces, replacements): statistics
    // leave out `positions::PLACEMENT_GAP` frames from each, and an outside tool needs the
    // same list to compare like with like.
    let mut moved = Csv::create(dir, "repositioned.csv", "frame")?;
    for f in frames {
        if f.repositioned {
            moved.line(&f.frame_number.to_string())?;
        }
        if let Some(d) = &f.detection {
            for b in &d.balls {
                det.line(
                    &DetectionRow {
                        frame: f.frame_number,
                        t: d.t_capture,
                        team: None,
                        robot_id: None,
                        x: b.x,
                        y: b.y,
                        orientation: None,
                        confidence: b.confidence,
                        pixel: [b.pixel_x, b.pixel_y],
                        area: Some(b.area),
                    }
                    .to_string(),
                )?;
            }
            for (team, robots) in [("home", &d.robots_blue), ("away", &d.robots_yellow)] {
                for r in robots {
                    det.line(
                        &DetectionRow {
                            frame: f.frame_number,
                            t: d.t_capture,
                            team: Some(team),
                            robot_id: r.robot_id,
                            x: r.x,
                            y: r.y,
                            orientation: r.orientation,
                            confidence: r.confidence,
                            pixel: [r.pixel_x, r.pixel_y],
                            area: None,
                        }
                        .to_string(),
                    )?;
                }
            }
        }
        for r in &f.tracked_robots {
            tracked.line(&robot_row(f, r))?;
        }
        if let Some(b) = &f.tracked_ball {
            tracked.line(&ball_row(f, b))?;
        }
        for r in &f.truth_robots {
            truth.line(&robot_row(f, r))?;
        }
        if let Some(b) = &f.truth_ball {
            truth.line(&ball_row(f, b))?;
        }
        for c in &f.commands {
            cmds.line(&format!(
                "{},{},{},{},{},{},{},{}",
                f.frame_number,
                f.sim_time,
                team_name(c.team),
                c.id,
                field(&c.state_path),
                field(&c.intent),
                c.wheel_left,
                c.wheel_right
            ))?;
        }
        for e in &f.events {
            events.line(&format!(
                "{},{},{},{},{},{},{},{},{},{}",
                e.frame,
                e.time,
                field(&e.kind),
                team_name(e.team),
                e.half,
                e.score_home,
                e.score_away,
                e.x,
                e.y,
                field(&e.description)
            ))?;
        }
        for c in &f.changes {
            changes.line(&format!(
                "{},{},{},{},{},{}",
                f.frame_number,
                field(&c.kind),
                if c.team == 0 { "" } else { team_name(c.team) },
                field(&c.name),
                field(&c.value),
                c.request_id
            ))?;
        }
        if let Some(t) = &f.timings {
            timings.line(&format!(
                "{},{},{},{},{},{},{},{},{}",
                f.frame_number,
                t.render,
                t.vision,
                t.tracking,
                t.strategy,
                t.motion,
                t.physics,
                t.referee,
                t.total
            ))?;
        }
    }
    let mut written = Vec::new();
    for c in [det, tracked, truth, cmds, events, changes, timings, moved] {
        written.push(c.path.clone());
        c.finish()?;
    }
    Ok(written)
}
