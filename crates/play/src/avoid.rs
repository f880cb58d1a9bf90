//! Obstacle avoidance by side positions [Fig 4.17, spec `behaviour.md` §12]: S1 goes to the
//! final destination, S2 to a side position beside the obstacle in the way. Arrival is left to
//! the positioning primitive. Distances in cm (any consistent unit works: the method depends
//! neither on the robot's shape nor on its kinematics).

use crate::stbc::{Arc, StateDef, StateMachine};

/// Thresholds (proposed defaults: in the way below 10 cm, clear above 13 cm, side offset 15 cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidParams {
    /// An obstacle closer than this to the path is in the way.
    pub in_way: f64,
    /// Once avoiding, the obstacle stays in the way until it is farther than this (hysteresis).
    pub clear: f64,
    /// Distance of the side position from the obstacle.
    pub side_offset: f64,
}

impl Default for AvoidParams {
    fn default() -> Self {
        AvoidParams {
            in_way: 10.0,
            clear: 13.0,
            side_offset: 15.0,
        }
    }
}

/// Inputs and output of one robot's avoidance machine.
#[derive(Debug, Clone, PartialEq)]
pub struct AvoidCtx {
    /// Thresholds.
    pub p: AvoidParams,
    /// The robot.
    pub robot: (f64, f64),
    /// Its final destination.
    pub target: (f64, f64),
    /// Obstacles (other robots, the ball).
    pub obstacles: Vec<(f64, f64)>,
    /// Where to go this cycle (the destination or a side position).
    pub waypoint: (f64, f64),
    /// Obstacles whose side position has been reached: the detour round them is complete, so
    /// they no longer count as in the way (keep this between cycles; clear it with a new
    /// destination).
    pub passed: Vec<(f64, f64)>,
    /// Where robots may go (min corner, max corner): a side position outside is taken on the
    /// obstacle's other side instead, and waypoints are kept inside.
    pub bounds: Option<((f64, f64), (f64, f64))>,
}

impl AvoidCtx {
    /// A context with the default thresholds.
    pub fn new(robot: (f64, f64), target: (f64, f64), obstacles: Vec<(f64, f64)>) -> Self {
        AvoidCtx {
            p: AvoidParams::default(),
            robot,
            target,
            obstacles,
            waypoint: target,
            passed: Vec::new(),
            bounds: None,
        }
    }
}

/// Where `o` projects on the segment robot → target: (parameter along it, perpendicular distance).
fn projection(robot: (f64, f64), target: (f64, f64), o: (f64, f64)) -> (f64, f64) {
    let (dx, dy) = (target.0 - robot.0, target.1 - robot.1);
    let len2 = dx * dx + dy * dy;
    if len2 <= 1e-12 {
        return (f64::NAN, f64::INFINITY);
    }
    let t = ((o.0 - robot.0) * dx + (o.1 - robot.1) * dy) / len2;
    let dist = ((o.0 - robot.0) * dy - (o.1 - robot.1) * dx).abs() / len2.sqrt();
    (t, dist)
}

/// The nearest obstacle (along the path) strictly between the ends of the segment and closer
/// to it than `limit`. An obstacle nearer the destination than the side offset is not in the
/// way but at the destination: no side position can get round it, so it is left to the
/// positioning primitive (our addition — without it a robot whose destination is next to the
/// ball stops at the side position for good, the obstacle still inside the 13 cm band).
pub fn blocking(c: &AvoidCtx, limit: f64) -> Option<(f64, f64)> {
    let target = c.target;
    let offset = c.p.side_offset;
    let near = |a: &(f64, f64), b: &(f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
    c.obstacles
        .iter()
        .filter(|o| near(o, &target) >= offset)
        .filter(|o| c.passed.iter().all(|p| near(o, p) >= 3.0))
        .map(|&o| (o, projection(c.robot, c.target, o)))
        .filter(|(_, (t, d))| *t > 0.0 && *t < 1.0 && *d < limit)
        .min_by(|a, b| a.1 .0.total_cmp(&b.1 .0))
        .map(|(o, _)| o)
}

/// The side position: `side_offset` from the obstacle, perpendicular to the line from the
/// obstacle towards the destination, on the robot's side (the left normal when on the line).
pub fn side_position(
    robot: (f64, f64),
    target: (f64, f64),
    obstacle: (f64, f64),
    offset: f64,
) -> (f64, f64) {
    let (ux, uy) = (target.0 - obstacle.0, target.1 - obstacle.1);
    let n = ux.hypot(uy).max(1e-12);
    let left = (-uy / n, ux / n);
    let side = (robot.0 - obstacle.0) * left.0 + (robot.1 - obstacle.1) * left.1;
    let s = if side < 0.0 { -1.0 } else { 1.0 };
    (
        obstacle.0 + offset * s * left.0,
        obstacle.1 + offset * s * left.1,
    )
}

/// A waypoint that keeps the robot off the ball on its way to `target` (cm, any one frame):
/// when the target is on the far side of the ball and the straight path would cross the ball's
/// line closer than `clear`, the robot first drives beside the ball, `clear` out to its own
/// side and `clear` towards the target, so it never sweeps the ball towards where it is going
/// (our addition: field robots running back to a point just goalward of the ball pushed it
/// into their own goal, 9 of 10 own goals credited to the keeper on the thesis's plant).
pub fn ball_detour(
    robot: (f64, f64),
    target: (f64, f64),
    ball: (f64, f64),
    clear: f64,
) -> (f64, f64) {
    let (ux, uy) = (target.0 - ball.0, target.1 - ball.1);
    let n = ux.hypot(uy);
    if n < 1e-6 {
        return target;
    }
    let u = (ux / n, uy / n);
    let left = (-u.1, u.0);
    let rel = (robot.0 - ball.0, robot.1 - ball.1);
    let along = rel.0 * u.0 + rel.1 * u.1;
    let across = rel.0 * left.0 + rel.1 * left.1;
    if along > 0.0 {
        return target;
    }
    // Where the straight path crosses the line through the ball across u (the target is at
    // along = n, across = 0).
    let s = -along / (n - along);
    let crossing = across * (1.0 - s);
    if crossing.abs() >= clear {
        return target;
    }
    let side = if across < 0.0 { -1.0 } else { 1.0 };
    (
        ball.0 + side * clear * left.0 + clear * u.0,
        ball.1 + side * clear * left.1 + clear * u.1,
    )
}

fn in_way(c: &AvoidCtx) -> bool {
    blocking(c, c.p.in_way).is_some()
}

fn still_in_way(c: &AvoidCtx) -> bool {
    blocking(c, c.p.clear).is_some()
}

/// States of the avoidance machine.
pub mod state {
    /// Initialisation.
    pub const S0: usize = 0;
    /// Going to the final destination.
    pub const FINAL: usize = 1;
    /// Going to the side position.
    pub const SIDE: usize = 2;
}

/// The avoidance machine of Fig 4.17 (arcs S0S1, S0S2, S1S2, S2S1).
pub fn machine() -> StateMachine<AvoidCtx> {
    StateMachine::new(
        "Avoid",
        vec![
            StateDef::init(vec![
                Arc::new("S0S2", state::SIDE, in_way),
                Arc::new("S0S1", state::FINAL, |c: &AvoidCtx| !in_way(c)),
            ]),
            StateDef::new(
                "GoToFinal",
                |c: &mut AvoidCtx| c.waypoint = c.target,
                vec![Arc::new("S1S2", state::SIDE, in_way)],
            ),
            StateDef::new(
                "GoToSide",
                |c: &mut AvoidCtx| {
                    c.waypoint = c.target;
                    if let Some(o) = blocking(c, c.p.clear) {
                        let mut s = side_position(c.robot, c.target, o, c.p.side_offset);
                        if let Some((lo, hi)) = c.bounds {
                            let inside = |p: (f64, f64)| {
                                p.0 >= lo.0 && p.0 <= hi.0 && p.1 >= lo.1 && p.1 <= hi.1
                            };
                            if !inside(s) {
                                // The other side of the obstacle, then clamped.
                                let other = (2.0 * o.0 - s.0, 2.0 * o.1 - s.1);
                                let pick = if inside(other) { other } else { s };
                                s = (pick.0.clamp(lo.0, hi.0), pick.1.clamp(lo.1, hi.1));
                            }
                        }
                        // Behavioural hysteresis: with the side position reached (2 cm) the
                        // detour is complete even if the obstacle is still inside the 13 cm
                        // band from here; without this the robot chatters at the side position.
                        if (s.0 - c.robot.0).hypot(s.1 - c.robot.1) < 2.0 {
                            c.passed.push(o);
                        } else {
                            c.waypoint = s;
                        }
                    }
                },
                vec![Arc::new("S2S1", state::FINAL, |c: &AvoidCtx| {
                    !still_in_way(c)
                })],
            ),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ball_detour_goes_beside_a_ball_between_robot_and_target() {
        // Robot 30 cm upfield of the ball, target 8 cm goalward of it (a back-off point).
        let w = ball_detour((60.0, 50.0), (22.0, 50.0), (30.0, 50.0), 12.0);
        // Beside the ball (12 cm out on the left normal of ball→target, which is -y here) and
        // 12 cm towards the target.
        assert!(
            (w.0 - 18.0).abs() < 1e-9 && (w.1 - 38.0).abs() < 1e-9,
            "{w:?}"
        );
        // A path that crosses the ball's line 40 cm out: straight to the target.
        assert_eq!(
            ball_detour((30.0, 90.0), (22.0, 50.0), (30.0, 50.0), 12.0),
            (22.0, 50.0)
        );
        // One that ends 8 cm past the ball but passes 5 cm from it on the way: round it.
        assert_ne!(
            ball_detour((60.0, 80.0), (22.0, 50.0), (30.0, 51.0), 12.0),
            (22.0, 50.0)
        );
        // Already on the target's side of the ball: straight there.
        assert_eq!(
            ball_detour((25.0, 55.0), (22.0, 50.0), (30.0, 50.0), 12.0),
            (22.0, 50.0)
        );
        // The robot's own side is kept (above the ball's line: +y).
        let w = ball_detour((60.0, 52.0), (22.0, 50.0), (30.0, 50.0), 12.0);
        assert!(w.1 > 50.0, "{w:?}");
    }

    const ROBOT: (f64, f64) = (20.0, 65.0);
    const TARGET: (f64, f64) = (100.0, 65.0);

    fn run(m: &mut StateMachine<AvoidCtx>, obstacle: (f64, f64)) -> AvoidCtx {
        let mut c = AvoidCtx::new(ROBOT, TARGET, vec![obstacle]);
        m.step(&mut c);
        c
    }

    #[test]
    fn v1_obstacle_on_the_path_sends_the_robot_to_the_low_side() {
        let mut m = machine();
        let c = run(&mut m, (60.0, 66.0));
        assert_eq!(m.state(), state::SIDE);
        assert!((c.waypoint.0 - 59.6).abs() < 0.05, "{:?}", c.waypoint);
        assert!((c.waypoint.1 - 51.0).abs() < 0.05, "{:?}", c.waypoint);
    }

    #[test]
    fn v2_obstacle_15_cm_off_the_path_is_ignored() {
        let mut m = machine();
        let c = run(&mut m, (60.0, 80.0));
        assert_eq!(m.state(), state::FINAL);
        assert_eq!(c.waypoint, TARGET);
    }

    #[test]
    fn v3_hysteresis_keeps_avoiding_until_13_cm() {
        for (off, expect) in [(12.0, state::SIDE), (13.1, state::FINAL)] {
            let mut m = machine();
            m.set_state(state::SIDE);
            run(&mut m, (60.0, 65.0 + off));
            assert_eq!(m.state(), expect, "offset {off}");
        }
    }

    #[test]
    fn v4_obstacle_behind_the_robot_is_ignored() {
        let mut m = machine();
        m.set_state(state::FINAL);
        run(&mut m, (10.0, 65.0));
        assert_eq!(m.state(), state::FINAL);
    }

    #[test]
    fn reaching_the_side_position_completes_the_detour() {
        // Destination 20 cm past the obstacle: from the side position the obstacle is 12 cm off
        // the new path, inside the 13 cm band, yet the detour is done.
        let mut m = machine();
        m.set_state(state::SIDE);
        let mut c = AvoidCtx::new((60.0, 50.0), (80.0, 65.0), vec![(60.0, 65.0)]);
        m.step(&mut c);
        assert_eq!(c.passed, vec![(60.0, 65.0)]);
        assert_eq!(c.waypoint, (80.0, 65.0));
        // A little nearer the obstacle than the side position, it stays passed.
        c.robot = (61.0, 53.0);
        m.step(&mut c);
        assert_eq!(m.state(), state::FINAL);
        m.step(&mut c);
        assert_eq!(m.state(), state::FINAL);
    }

    #[test]
    fn an_obstacle_at_the_destination_is_left_to_the_positioning_primitive() {
        let c = AvoidCtx::new(ROBOT, TARGET, vec![(90.0, 66.0)]);
        assert_eq!(blocking(&c, 10.0), None);
    }

    #[test]
    fn on_the_line_the_left_normal_is_used() {
        let s = side_position(ROBOT, TARGET, (60.0, 65.0), 15.0);
        assert!(
            (s.0 - 60.0).abs() < 1e-9 && (s.1 - 80.0).abs() < 1e-9,
            "{s:?}"
        );
    }

    #[test]
    fn nearest_blocking_obstacle_is_avoided_first() {
        let c = AvoidCtx::new(ROBOT, TARGET, vec![(80.0, 66.0), (40.0, 64.0)]);
        assert_eq!(blocking(&c, 10.0), Some((40.0, 64.0)));
    }
}
