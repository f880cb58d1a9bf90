//! Runnable formation scenarios on the physics simulator (spec `behaviour.md` §8–12): a moving
//! contingent (Table 4.9), the synchronised about-turn (Table 4.10), auto placement (Table 4.7)
//! and obstacle avoidance (Fig 4.17). Each robot's pose comes from the simulator every frame
//! (no vision: the scenarios test the behaviours, not the sensors) and its intent goes through
//! a motion controller, so the errors include the real plant.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robosoc_geom::{normalize_angle, Pose, RobotId, Side, Vec2, FRAME_DT};
use robosoc_motion::{make_controller, Intent, MotionController};
use robosoc_play::avoid::{self, AvoidCtx};
use robosoc_play::formation::{self, norm180, ContingentCtx, TurnCtx};
use robosoc_play::placement::AutoPlacement;
use robosoc_sim::{PhysicsParams, Simulator};
use robosoc_track::TrackedRobot;
use serde::Serialize;

/// Which scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioKind {
    /// N robots in a column move as a contingent and turn to a final heading.
    Formation,
    /// N robots turn about (≈180°) with the two-step machine.
    AboutTurn,
    /// N robots scattered at random are placed at preset poses.
    Placement,
    /// One robot crosses the field past N − 1 standing robots.
    Obstacles,
}

impl ScenarioKind {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Formation => "formation",
            ScenarioKind::AboutTurn => "about-turn",
            ScenarioKind::Placement => "placement",
            ScenarioKind::Obstacles => "obstacles",
        }
    }
}

/// One robot's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct RobotOutcome {
    /// Robot number.
    pub id: u8,
    /// Final position error (cm).
    pub position_error_cm: f64,
    /// Final heading error (degrees).
    pub heading_error_deg: f64,
    /// Net direction it turned (+1 anticlockwise, −1 clockwise, 0 none) — about-turn only.
    pub turn_direction: i8,
    /// Closest approach to any other robot, centre to centre (cm).
    pub min_clearance_cm: f64,
}

/// What a scenario reports.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioReport {
    /// Scenario name.
    pub scenario: String,
    /// Robots.
    pub robots: usize,
    /// Seed (placement start poses).
    pub seed: u64,
    /// Motion controller.
    pub controller: String,
    /// True when every robot's machine reached its stable state.
    pub completed: bool,
    /// Time until then (s), or the time limit.
    pub time_s: f64,
    /// Largest final position error (cm).
    pub max_position_error_cm: f64,
    /// Largest final heading error (degrees).
    pub max_heading_error_deg: f64,
    /// Per robot.
    pub per_robot: Vec<RobotOutcome>,
}

/// Runs a scenario with `n` robots.
pub fn run(
    kind: ScenarioKind,
    n: usize,
    seed: u64,
    controller: &str,
) -> crate::Result<ScenarioReport> {
    if n == 0 || n > 11 {
        return Err(format!("--robots must be 1..=11, got {n}").into());
    }
    if kind == ScenarioKind::Obstacles && n < 2 {
        return Err("the obstacles scenario needs at least 2 robots (1 mover + obstacles)".into());
    }
    let field = robosoc_geom::FieldPreset::Vsss5v5.geometry();
    let ids: Vec<RobotId> = (0..n as u8).map(|k| RobotId::new(Side::Home, k)).collect();
    let mut sim = Simulator::new(field.clone(), PhysicsParams::default(), &ids);
    let mut ctl: Box<dyn MotionController> = make_controller(
        controller,
        &Default::default(),
        &robosoc_motion::ThesisParams::default(),
    )?;
    let hl = field.half_length() - 0.1;
    let hw = field.width / 2.0 - 0.1;
    sim.place_ball(Vec2::new(hl, hw), Vec2::ZERO);
    let spacing = 0.15;
    let col = |k: usize| (k as f64 - (n as f64 - 1.0) / 2.0) * spacing;
    // Start and target poses.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (starts, targets): (Vec<Pose>, Vec<Pose>) = match kind {
        ScenarioKind::Formation => (0..n)
            .map(|k| {
                (
                    Pose::new(-0.5, col(k), 0.0),
                    Pose::new(0.3, col(k) + 0.1, std::f64::consts::FRAC_PI_2),
                )
            })
            .unzip(),
        ScenarioKind::AboutTurn => (0..n)
            .map(|k| {
                // Headings spread about 90° (the spec's 92° / 87° case and its neighbours).
                let h = (90.0f64 + [2.0, -3.0, 5.0, -6.0, 1.0][k % 5]).to_radians();
                let p = Pose::new(0.0, col(k), h);
                (p, Pose::new(0.0, col(k), -std::f64::consts::FRAC_PI_2))
            })
            .unzip(),
        ScenarioKind::Placement => (0..n)
            .map(|k| {
                let s = Pose::new(
                    rng.random_range(-hl..hl),
                    rng.random_range(-hw..hw),
                    rng.random_range(-3.1..3.1),
                );
                (s, Pose::new(-0.3 + 0.2 * (k % 2) as f64, col(k), 0.0))
            })
            .unzip(),
        ScenarioKind::Obstacles => (0..n)
            .map(|k| {
                if k == 0 {
                    (Pose::new(-0.8, 0.0, 0.0), Pose::new(0.8, 0.0, 0.0))
                } else {
                    // Standing robots on and near the path.
                    let x = -0.6 + 1.2 * k as f64 / n as f64;
                    let y = if k % 2 == 0 { 0.03 } else { -0.02 };
                    let p = Pose::new(x, y, std::f64::consts::FRAC_PI_2);
                    (p, p)
                }
            })
            .unzip(),
    };
    // Keep starts apart (placement draws at random).
    for (k, &p) in starts.iter().enumerate() {
        sim.place_robot(ids[k], p);
    }
    let limit = 20.0;
    let frames = (limit / FRAME_DT) as u64;
    let mut placer = AutoPlacement::default();
    let mut turns: Vec<_> = (0..n).map(|_| formation::about_turn()).collect();
    let mut conts: Vec<_> = (0..n).map(|_| formation::contingent()).collect();
    let mut avoid_m = avoid::machine();
    let mut avoid_passed = Vec::new();
    let mut turned = vec![0.0f64; n];
    let mut last_theta: Vec<f64> = starts.iter().map(|p| p.theta).collect();
    let mut min_clear = vec![f64::INFINITY; n];
    let mut done_at = None;
    for _ in 0..frames {
        let poses: Vec<Pose> = ids
            .iter()
            .map(|&id| sim.robot_state(id).map(|s| s.pose).unwrap_or_default())
            .collect();
        for k in 0..n {
            turned[k] += normalize_angle(poses[k].theta - last_theta[k]);
            last_theta[k] = poses[k].theta;
            for j in 0..n {
                if j != k {
                    let d = poses[k].position().distance(poses[j].position()) * 100.0;
                    min_clear[k] = min_clear[k].min(d);
                }
            }
        }
        let intents: Vec<Intent> = match kind {
            ScenarioKind::Placement => {
                let robots: Vec<(RobotId, Pose)> = ids.iter().copied().zip(poses.clone()).collect();
                let t: Vec<(RobotId, Pose)> = ids.iter().copied().zip(targets.clone()).collect();
                let d = placer.step(&robots, &t, &[]);
                let all = placer.done();
                if all && done_at.is_none() {
                    done_at = Some(sim.frame());
                }
                d.into_iter().map(|d| d.intent).collect()
            }
            ScenarioKind::AboutTurn => {
                let mut v = Vec::with_capacity(n);
                for k in 0..n {
                    let mut c =
                        TurnCtx::new(poses[k].theta.to_degrees(), targets[k].theta.to_degrees());
                    turns[k].step(&mut c);
                    v.push(match c.turn {
                        // Turn the way the machine says, never more than 80° ahead so the
                        // controller cannot take the other way round.
                        Some(e) => Intent::Face {
                            angle: poses[k].theta + e.clamp(-80.0, 80.0).to_radians(),
                        },
                        None => Intent::Stop,
                    });
                }
                if turns.iter().all(|m| m.state() == 3) && done_at.is_none() {
                    done_at = Some(sim.frame());
                }
                v
            }
            ScenarioKind::Formation => {
                let mut v = Vec::with_capacity(n);
                for k in 0..n {
                    let d = targets[k].position() - poses[k].position();
                    let travel = d.angle();
                    let mut c = ContingentCtx {
                        p: Default::default(),
                        travel_error: norm180((travel - poses[k].theta).to_degrees()).abs(),
                        position_error: d.norm() * 100.0,
                        final_error: norm180((targets[k].theta - poses[k].theta).to_degrees())
                            .abs(),
                    };
                    conts[k].step(&mut c);
                    v.push(match conts[k].state() {
                        1 => Intent::Face { angle: travel },
                        2 => Intent::GoTo {
                            target: targets[k].position(),
                            speed: 1.0,
                        },
                        3 => Intent::Face {
                            angle: targets[k].theta,
                        },
                        _ => Intent::Stop,
                    });
                }
                if conts.iter().all(|m| m.state() == 4) && done_at.is_none() {
                    done_at = Some(sim.frame());
                }
                v
            }
            ScenarioKind::Obstacles => {
                let cm = |p: Vec2| (p.x * 100.0, p.y * 100.0);
                let mut c = AvoidCtx::new(
                    cm(poses[0].position()),
                    cm(targets[0].position()),
                    poses[1..].iter().map(|p| cm(p.position())).collect(),
                );
                c.passed = std::mem::take(&mut avoid_passed);
                avoid_m.step(&mut c);
                avoid_passed = c.passed.clone();
                let arrived = poses[0].position().distance(targets[0].position()) < 0.02;
                if arrived && done_at.is_none() {
                    done_at = Some(sim.frame());
                }
                let mut v = vec![if arrived {
                    Intent::Stop
                } else {
                    Intent::GoTo {
                        target: Vec2::new(c.waypoint.0 / 100.0, c.waypoint.1 / 100.0),
                        speed: 1.0,
                    }
                }];
                v.extend((1..n).map(|_| Intent::Stop));
                v
            }
        };
        if done_at.is_some() {
            break;
        }
        for (k, intent) in intents.iter().enumerate() {
            let r = TrackedRobot {
                id: ids[k],
                pose: poses[k],
                vel: sim.robot_state(ids[k]).map(|s| s.vel).unwrap_or(Vec2::ZERO),
                omega: sim.robot_state(ids[k]).map(|s| s.omega).unwrap_or(0.0),
                visible: true,
                missing_frames: 0,
                health: Default::default(),
            };
            sim.set_command(ids[k], ctl.wheels(&r, intent));
        }
        sim.step();
    }
    let per_robot: Vec<RobotOutcome> = (0..n)
        .map(|k| {
            let p = sim.robot_state(ids[k]).map(|s| s.pose).unwrap_or_default();
            RobotOutcome {
                id: k as u8,
                position_error_cm: p.position().distance(targets[k].position()) * 100.0,
                heading_error_deg: normalize_angle(targets[k].theta - p.theta)
                    .to_degrees()
                    .abs(),
                turn_direction: if kind == ScenarioKind::AboutTurn {
                    if turned[k] > 0.5 {
                        1
                    } else if turned[k] < -0.5 {
                        -1
                    } else {
                        0
                    }
                } else {
                    0
                },
                min_clearance_cm: min_clear[k],
            }
        })
        .collect();
    // The obstacles scenario only places the mover; heading is free there.
    let scored: Vec<&RobotOutcome> = match kind {
        ScenarioKind::Obstacles => per_robot.iter().take(1).collect(),
        _ => per_robot.iter().collect(),
    };
    Ok(ScenarioReport {
        scenario: kind.name().into(),
        robots: n,
        seed,
        controller: ctl.name().to_string(),
        completed: done_at.is_some(),
        time_s: done_at.map_or(limit, |f| f as f64 * FRAME_DT),
        max_position_error_cm: scored
            .iter()
            .map(|r| r.position_error_cm)
            .fold(0.0, f64::max),
        max_heading_error_deg: if kind == ScenarioKind::Obstacles {
            0.0
        } else {
            scored
                .iter()
                .map(|r| r.heading_error_deg)
                .fold(0.0, f64::max)
        },
        per_robot,
    })
}

/// The report as text.
pub fn text(r: &ScenarioReport) -> String {
    let mut s = format!(
        "scenario {} with {} robots ({} controller): {} in {:.2} s; max errors {:.2} cm, {:.2}°\n",
        r.scenario,
        r.robots,
        r.controller,
        if r.completed {
            "completed"
        } else {
            "NOT completed"
        },
        r.time_s,
        r.max_position_error_cm,
        r.max_heading_error_deg
    );
    s.push_str("  robot  pos err cm  heading err °  turned  min clearance cm\n");
    for o in &r.per_robot {
        s.push_str(&format!(
            "  {:>5}  {:>10.2}  {:>13.2}  {:>6}  {:>16.1}\n",
            o.id, o.position_error_cm, o.heading_error_deg, o.turn_direction, o.min_clearance_cm
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn about_turn_turns_every_robot_the_same_way() {
        let r = run(ScenarioKind::AboutTurn, 5, 1, "proportional").unwrap();
        assert!(r.completed, "{}", text(&r));
        let dirs: Vec<i8> = r.per_robot.iter().map(|o| o.turn_direction).collect();
        assert!(dirs.iter().all(|&d| d == dirs[0] && d != 0), "{dirs:?}");
        assert!(r.max_heading_error_deg <= 6.0, "{}", text(&r));
    }

    #[test]
    fn formation_placement_and_obstacles_complete_within_the_thresholds() {
        for kind in [
            ScenarioKind::Formation,
            ScenarioKind::Placement,
            ScenarioKind::Obstacles,
        ] {
            let r = run(kind, 3, 2, "proportional").unwrap();
            assert!(r.completed, "{}", text(&r));
            assert!(r.max_position_error_cm < 2.5, "{}", text(&r));
            assert!(r.max_heading_error_deg < 6.5, "{}", text(&r));
        }
        let r = run(ScenarioKind::Obstacles, 4, 0, "proportional").unwrap();
        // The mover keeps clear of the standing robots (bodies 7.5 cm: centres ≥ 7.5 cm apart).
        assert!(r.per_robot[0].min_clearance_cm > 8.0, "{}", text(&r));
    }

    #[test]
    fn bad_robot_counts_are_refused() {
        assert!(run(ScenarioKind::Formation, 0, 0, "proportional").is_err());
        assert!(run(ScenarioKind::Obstacles, 1, 0, "proportional").is_err());
        assert!(run(ScenarioKind::Formation, 2, 0, "warp").is_err());
    }
}
