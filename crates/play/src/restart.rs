//! Set-piece plans (robosoc's, not the thesis's): the first action once play resumes after a
//! referee stoppage ([`FirstAction`]). Where the team stands is its
//! [`crate::Strategy::placer`] (the placement the built-in referee uses and the league client
//! sends as its `VSSRef_Placement`); `stbc` keeps the league's positions
//! ([`crate::setpiece::poses`]): the two plans of its own measured (a kick-off kicker turned to
//! aim beside the keeper; a free-ball follower on the field-centre side) did no better.
//!
//! The first action is `plays.set_pieces`, off in stbc's defaults: on 40 seeds × 2 × 300 s it
//! was level on the firasim plant and cost goals and own goals on the thesis's (BENCHMARKS.md).
//! It lasts from the first frame of play after the stoppage until the ball has
//! left its mark by [`TAKEN_M`] or [`FIRST_ACTION_S`] passed:
//! - kick-off (ours): the kicker drives straight through the ball at full speed;
//! - free ball: the taker shoots at once (the targeting law of motion), rather than first going
//!   round the ball to aim: a taker that goes round loses the race to one that does not (a
//!   straight strike from the 30° placement won more first touches but sent the ball to the
//!   field centre: measured worse);
//! - free kick and penalty (ours): the penalty aim of the team's plays;
//! - penalty and free kick (theirs): the keeper's penalty mode (Appendix A's `penalty_against`);
//! - goal kick (ours): the keeper drives through the ball upfield;
//! - kick-off and goal kick (theirs): normal play.

use crate::strategy::GameEvent;
use robosoc_geom::Vec2;

/// The first action ends this long after play resumes (s).
pub const FIRST_ACTION_S: f64 = 1.0;
/// The first action ends once the ball is this far from where it lay when play resumed (m).
pub const TAKEN_M: f64 = 0.10;

/// Which stoppage play resumes from, as the first action needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Restart {
    /// Our kick-off.
    KickOff,
    /// A free ball.
    FreeBall,
    /// Our goal kick.
    GoalKick,
}

impl Restart {
    /// The restart a referee decision sets up, when it has a first action.
    pub fn from_event(e: GameEvent) -> Option<Restart> {
        match e {
            GameEvent::KickOff { ours: true } => Some(Restart::KickOff),
            GameEvent::FreeBall => Some(Restart::FreeBall),
            GameEvent::GoalKick { ours: true } => Some(Restart::GoalKick),
            _ => None,
        }
    }

    /// The name in state paths.
    pub fn name(self) -> &'static str {
        match self {
            Restart::KickOff => "KickOff",
            Restart::FreeBall => "FreeBall",
            Restart::GoalKick => "GoalKick",
        }
    }
}

/// The first action's clock: armed by the referee's decision, started by the first frame of
/// play, ended by time or by the ball leaving its mark.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FirstAction {
    armed: Option<Restart>,
    /// (start time s, ball position when play resumed).
    started: Option<(f64, Vec2)>,
}

impl FirstAction {
    /// Arms the action for the stoppage `e` sets up (or disarms it).
    pub fn on_event(&mut self, e: GameEvent) {
        match e {
            GameEvent::PlayResumes => self.started = None,
            e => {
                self.armed = Restart::from_event(e);
                self.started = None;
            }
        }
    }

    /// The restart whose first action runs in this frame of play at `now` with the ball at
    /// `ball`, if any.
    pub fn step(&mut self, now: f64, ball: Vec2) -> Option<Restart> {
        let r = self.armed?;
        let (t0, mark) = *self.started.get_or_insert((now, ball));
        if now - t0 > FIRST_ACTION_S || ball.distance(mark) > TAKEN_M {
            self.armed = None;
            self.started = None;
            return None;
        }
        Some(r)
    }
}

/// Where a robot at `robot` drives to go straight through the ball at `ball` (m): 25 cm past
/// it on the robot → ball line.
pub fn through(robot: Vec2, ball: Vec2) -> Vec2 {
    let d = ball - robot;
    let n = d.norm().max(1e-6);
    ball + d * (0.25 / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_action_runs_from_the_first_frame_of_play_until_the_ball_is_taken() {
        let mut a = FirstAction::default();
        assert_eq!(a.step(0.0, Vec2::ZERO), None);
        a.on_event(GameEvent::FreeBall);
        let mark = Vec2::new(0.375, 0.4);
        // Play resumes at t = 10 s: the action runs...
        assert_eq!(a.step(10.0, mark), Some(Restart::FreeBall));
        assert_eq!(
            a.step(10.5, mark + Vec2::new(0.05, 0.0)),
            Some(Restart::FreeBall)
        );
        // ...until the ball is 10 cm off its mark.
        assert_eq!(a.step(10.6, mark + Vec2::new(0.11, 0.0)), None);
        assert_eq!(a.step(10.7, mark), None);
        // Or until a second has passed.
        a.on_event(GameEvent::KickOff { ours: true });
        assert_eq!(a.step(20.0, Vec2::ZERO), Some(Restart::KickOff));
        assert_eq!(a.step(21.01, Vec2::ZERO), None);
        // Their kick-off has none.
        a.on_event(GameEvent::KickOff { ours: false });
        assert_eq!(a.step(30.0, Vec2::ZERO), None);
    }

    #[test]
    fn through_is_25_cm_past_the_ball() {
        let p = through(Vec2::new(0.0, 0.0), Vec2::new(0.1, 0.0));
        assert!((p.x - 0.35).abs() < 1e-12 && p.y.abs() < 1e-12);
    }
}
