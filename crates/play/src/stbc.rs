//! The State Transition Based Control engine [§4, spec `behaviour.md` §2]: a machine is a table
//! of states, each with an action run every cycle while in it and the arcs (boolean conditions)
//! that leave it, in priority order. Only the current state's arcs are evaluated; the first true
//! one wins, the levels below are reset, and the new state's action runs in the same cycle
//! (the semantics of Appendix A's `runAction`). State 0 is S0, the initialisation state: it has
//! no behavioural action and is left on the first cycle.
//!
//! Machines are declared as data so that they read like the thesis's tables:
//!
//! ```
//! use robosoc_play::stbc::{Arc, StateDef, StateMachine};
//! struct Ctx { ball_x: f64, target_y: f64 }
//! const S0: usize = 0;
//! const NEAR: usize = 1;
//! const FAR: usize = 2;
//! let mut m = StateMachine::new("Keeper", vec![
//!     StateDef::init(vec![Arc::new("S0S1", NEAR, |c: &Ctx| c.ball_x <= 30.0),
//!                         Arc::new("S0S2", FAR, |c: &Ctx| c.ball_x > 30.0)]),
//!     StateDef::new("Near", |c: &mut Ctx| c.target_y = 1.0,
//!                   vec![Arc::new("S1S2", FAR, |c: &Ctx| c.ball_x > 35.0)]),
//!     StateDef::new("Far", |c: &mut Ctx| c.target_y = 0.0,
//!                   vec![Arc::new("S2S1", NEAR, |c: &Ctx| c.ball_x < 25.0)]),
//! ]);
//! let mut c = Ctx { ball_x: 10.0, target_y: -1.0 };
//! m.step(&mut c);
//! assert_eq!((m.state(), c.target_y, m.path()), (NEAR, 1.0, "Keeper/Near".to_string()));
//! # let _ = S0;
//! ```

/// A transition condition SxSy: true when the machine should move to `to`.
pub struct Arc<C> {
    /// The thesis's label, e.g. `S1S2`.
    pub label: &'static str,
    /// Destination state index.
    pub to: usize,
    /// The condition.
    pub cond: fn(&C) -> bool,
}

impl<C> Arc<C> {
    /// An arc to state `to`.
    pub fn new(label: &'static str, to: usize, cond: fn(&C) -> bool) -> Self {
        Arc { label, to, cond }
    }
}

/// One state: its name, action and outgoing arcs in priority order.
pub struct StateDef<C> {
    /// Name used in the state path.
    pub name: &'static str,
    /// Behaviour run every cycle while in the state (`None` for S0).
    pub action: Option<fn(&mut C)>,
    /// Arcs out of the state, first true wins.
    pub arcs: Vec<Arc<C>>,
}

impl<C> StateDef<C> {
    /// A behavioural state.
    pub fn new(name: &'static str, action: fn(&mut C), arcs: Vec<Arc<C>>) -> Self {
        StateDef {
            name,
            action: Some(action),
            arcs,
        }
    }

    /// The initialisation state S0 (no action).
    pub fn init(arcs: Vec<Arc<C>>) -> Self {
        StateDef {
            name: "S0",
            action: None,
            arcs,
        }
    }
}

/// What one cycle did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepResult {
    /// The transition taken (from, to), if any.
    pub transition: Option<(usize, usize)>,
}

/// A state machine over a context type `C` (inputs, outputs and sub-machines).
pub struct StateMachine<C> {
    name: &'static str,
    states: Vec<StateDef<C>>,
    current: usize,
    transitions: u64,
    entries: Vec<u64>,
    alarms: u64,
}

impl<C> StateMachine<C> {
    /// A machine in S0. Panics if an arc points at a state that does not exist — a
    /// programming error in the table, caught by every test that builds the machine.
    pub fn new(name: &'static str, states: Vec<StateDef<C>>) -> Self {
        let n = states.len();
        assert!(n > 0, "machine {name} has no states");
        for s in &states {
            for a in &s.arcs {
                assert!(
                    a.to < n,
                    "machine {name}: arc {} of {} points at state {} of {n}",
                    a.label,
                    s.name,
                    a.to
                );
            }
        }
        StateMachine {
            name,
            states,
            current: 0,
            transitions: 0,
            entries: vec![0; n],
            alarms: 0,
        }
    }

    /// Runs one cycle; `reset_below` is called on a transition, before the new state's action,
    /// to reset every sub-machine below this level (spec §2.6).
    pub fn step_with(&mut self, ctx: &mut C, reset_below: impl FnOnce(&mut C)) -> StepResult {
        let from = self.current;
        let next = self.states[from]
            .arcs
            .iter()
            .find(|a| (a.cond)(ctx))
            .map(|a| a.to);
        let mut result = StepResult { transition: None };
        if let Some(to) = next {
            if to != from {
                reset_below(ctx);
                self.current = to;
                self.transitions += 1;
                self.entries[to] += 1;
                result.transition = Some((from, to));
            }
        }
        if let Some(action) = self.states[self.current].action {
            action(ctx);
        }
        result
    }

    /// Runs one cycle of a machine without sub-machines.
    pub fn step(&mut self, ctx: &mut C) -> StepResult {
        self.step_with(ctx, |_| {})
    }

    /// The current state index (0 = S0).
    pub fn state(&self) -> usize {
        self.current
    }

    /// The current state's name.
    pub fn state_name(&self) -> &'static str {
        self.states[self.current].name
    }

    /// `Machine/State`.
    pub fn path(&self) -> String {
        format!("{}/{}", self.name, self.state_name())
    }

    /// The machine's name.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Back to S0 (a higher level changed state, or the task restarts).
    pub fn reset(&mut self) {
        self.current = 0;
    }

    /// Forces a state, as the Appendix A dispatcher's externally held state variable allows;
    /// an unknown index raises the alarm and resets to S0 (spec §2.4 proposed default).
    pub fn set_state(&mut self, s: usize) {
        if s < self.states.len() {
            self.current = s;
        } else {
            self.alarms += 1;
            self.current = 0;
        }
    }

    /// Transitions taken since the machine was built (chattering shows here).
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// Times each state was entered.
    pub fn entries(&self) -> &[u64] {
        &self.entries
    }

    /// Unknown-state alarms raised.
    pub fn alarms(&self) -> u64 {
        self.alarms
    }

    /// The labels of the arcs leaving state `s`, in priority order (for reports and tests).
    pub fn arcs_from(&self, s: usize) -> Vec<&'static str> {
        self.states
            .get(s)
            .map(|d| d.arcs.iter().map(|a| a.label).collect())
            .unwrap_or_default()
    }
}

/// Joins the state paths of nested machines: `Team/Roles/AD` + `Attacker/CShoot` → one path.
pub fn join_paths(parts: &[String]) -> String {
    parts
        .iter()
        .filter(|p| !p.is_empty())
        .cloned()
        .collect::<Vec<_>>()
        .join("/")
}

/// Sensor hysteresis on one boundary [§2.5]: the side changes only once the input is past the
/// boundary by more than the margin (chosen larger than the sensor noise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// The boundary.
    pub boundary: f64,
    /// The margin on either side.
    pub margin: f64,
    above: bool,
}

impl Hysteresis {
    /// Starts on the side `x` is on (no margin for the first reading).
    pub fn new(boundary: f64, margin: f64, x: f64) -> Self {
        Hysteresis {
            boundary,
            margin,
            above: x > boundary,
        }
    }

    /// Takes a reading; returns whether the input counts as above the boundary.
    pub fn update(&mut self, x: f64) -> bool {
        self.above = beyond(x, self.boundary, self.margin, self.above);
        self.above
    }

    /// The current side.
    pub fn is_above(&self) -> bool {
        self.above
    }
}

/// Stateless form of [`Hysteresis`]: is `x` above `boundary`, given that it was (`was_above`)
/// or was not last cycle?
pub fn beyond(x: f64, boundary: f64, margin: f64, was_above: bool) -> bool {
    if was_above {
        x >= boundary - margin
    } else {
        x > boundary + margin
    }
}

/// Behavioural hysteresis [§2.5]: once started, an action holds until its own completion
/// condition, whatever the condition that started it does meanwhile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Latch {
    active: bool,
}

impl Latch {
    /// Updates with the start and finish conditions; returns whether the action is active.
    pub fn update(&mut self, start: bool, finished: bool) -> bool {
        if self.active {
            if finished {
                self.active = false;
            }
        } else if start {
            self.active = true;
        }
        self.active
    }

    /// Is the action running?
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Stops it (a higher level changed state).
    pub fn reset(&mut self) {
        self.active = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// A keeper-like context with a sub-machine, counting condition evaluations.
    struct Ctx {
        ball_x: f64,
        evaluated: Cell<u32>,
        actions: Vec<&'static str>,
        sub: StateMachine<SubCtx>,
        sub_ctx: SubCtx,
    }

    struct SubCtx {
        frames: u32,
    }

    const S0: usize = 0;
    const TRACK: usize = 1;
    const CLEAR: usize = 2;

    fn sub_machine() -> StateMachine<SubCtx> {
        StateMachine::new(
            "Clear",
            vec![
                StateDef::init(vec![Arc::new("S0S1", 1, |_: &SubCtx| true)]),
                StateDef::new(
                    "GoBehind",
                    |c: &mut SubCtx| c.frames += 1,
                    vec![Arc::new("S1S2", 2, |c: &SubCtx| c.frames >= 3)],
                ),
                StateDef::new("Push", |c: &mut SubCtx| c.frames += 1, vec![]),
            ],
        )
    }

    fn keeper() -> StateMachine<Ctx> {
        StateMachine::new(
            "Goalie",
            vec![
                StateDef::init(vec![
                    Arc::new("S0S2", CLEAR, |c: &Ctx| {
                        c.evaluated.set(c.evaluated.get() + 1);
                        c.ball_x <= 15.0
                    }),
                    Arc::new("S0S1", TRACK, |c: &Ctx| {
                        c.evaluated.set(c.evaluated.get() + 1);
                        c.ball_x > 15.0
                    }),
                ]),
                StateDef::new(
                    "TrackBall",
                    |c: &mut Ctx| c.actions.push("track"),
                    vec![Arc::new("S1S2", CLEAR, |c: &Ctx| {
                        c.evaluated.set(c.evaluated.get() + 1);
                        c.ball_x < 13.0
                    })],
                ),
                StateDef::new(
                    "ClearBall",
                    |c: &mut Ctx| {
                        c.actions.push("clear");
                        c.sub.step(&mut c.sub_ctx);
                    },
                    vec![Arc::new("S2S1", TRACK, |c: &Ctx| {
                        c.evaluated.set(c.evaluated.get() + 1);
                        c.ball_x > 25.0
                    })],
                ),
            ],
        )
    }

    fn ctx(x: f64) -> Ctx {
        Ctx {
            ball_x: x,
            evaluated: Cell::new(0),
            actions: Vec::new(),
            sub: sub_machine(),
            sub_ctx: SubCtx { frames: 0 },
        }
    }

    fn reset(c: &mut Ctx) {
        c.sub.reset();
        c.sub_ctx.frames = 0;
    }

    #[test]
    fn s0_is_left_on_the_first_cycle_and_the_new_action_runs_at_once() {
        let mut m = keeper();
        let mut c = ctx(50.0);
        assert_eq!(m.state(), S0);
        let r = m.step_with(&mut c, reset);
        assert_eq!(r.transition, Some((S0, TRACK)));
        assert_eq!(c.actions, ["track"]);
        assert_eq!(m.path(), "Goalie/TrackBall");
        // Priority order: S0S2 is evaluated first and was false, then S0S1.
        assert_eq!(c.evaluated.get(), 2);
    }

    #[test]
    fn only_the_current_states_arcs_are_evaluated() {
        let mut m = keeper();
        let mut c = ctx(50.0);
        m.step_with(&mut c, reset);
        c.evaluated.set(0);
        for _ in 0..10 {
            m.step_with(&mut c, reset);
        }
        // TrackBall has one arc: exactly one evaluation per cycle, no transition.
        assert_eq!(c.evaluated.get(), 10);
        assert_eq!(m.transitions(), 1);
        assert_eq!(m.arcs_from(TRACK), ["S1S2"]);
    }

    #[test]
    fn hysteresis_band_between_the_two_arcs() {
        let mut m = keeper();
        let mut c = ctx(50.0);
        m.step_with(&mut c, reset);
        // Track → Clear needs x < 13; Clear → Track needs x > 25. Values in between never
        // switch, whichever state the machine is in.
        for x in [13.0, 20.0, 24.9] {
            c.ball_x = x;
            m.step_with(&mut c, reset);
            assert_eq!(m.state(), TRACK, "{x}");
        }
        c.ball_x = 12.9;
        m.step_with(&mut c, reset);
        assert_eq!(m.state(), CLEAR);
        for x in [13.0, 20.0, 25.0] {
            c.ball_x = x;
            m.step_with(&mut c, reset);
            assert_eq!(m.state(), CLEAR, "{x}");
        }
        c.ball_x = 25.1;
        m.step_with(&mut c, reset);
        assert_eq!(m.state(), TRACK);
        assert_eq!(m.transitions(), 3);
        assert_eq!(m.entries(), &[0, 2, 1]);
    }

    #[test]
    fn sub_machine_is_reset_when_the_parent_changes_state() {
        let mut m = keeper();
        let mut c = ctx(10.0);
        for _ in 0..5 {
            m.step_with(&mut c, reset);
        }
        assert_eq!(m.state(), CLEAR);
        assert_eq!(c.sub.path(), "Clear/Push");
        let path = join_paths(&[m.path(), c.sub.path()]);
        assert_eq!(path, "Goalie/ClearBall/Clear/Push");
        // Leave and come back: the sub-machine starts again from S0, not from Push.
        c.ball_x = 30.0;
        m.step_with(&mut c, reset);
        assert_eq!(c.sub.state(), 0);
        c.ball_x = 10.0;
        m.step_with(&mut c, reset);
        assert_eq!(c.sub.path(), "Clear/GoBehind");
        assert_eq!(c.sub_ctx.frames, 1);
    }

    #[test]
    fn unknown_state_raises_the_alarm_and_resets() {
        let mut m = keeper();
        m.set_state(7);
        assert_eq!((m.state(), m.alarms()), (S0, 1));
        m.set_state(CLEAR);
        assert_eq!(m.state_name(), "ClearBall");
    }

    #[test]
    #[should_panic(expected = "points at state 9")]
    fn a_table_with_a_dangling_arc_is_refused() {
        let _ = StateMachine::<()>::new(
            "Broken",
            vec![StateDef::init(vec![Arc::new("S0S9", 9, |_: &()| true)])],
        );
    }

    #[test]
    fn sensor_hysteresis_just_inside_and_outside_the_band() {
        // Boundary 65 cm (C1C2), margin 2 cm.
        let mut h = Hysteresis::new(65.0, 2.0, 60.0);
        assert!(!h.update(66.9));
        assert!(!h.update(67.0));
        assert!(h.update(67.1));
        assert!(h.update(63.1));
        assert!(h.update(63.0));
        assert!(!h.update(62.9));
        assert!(!beyond(66.0, 65.0, 2.0, false) && beyond(66.0, 65.0, 2.0, true));
    }

    #[test]
    fn behavioural_latch_holds_until_done() {
        let mut l = Latch::default();
        assert!(l.update(true, false));
        // The starting condition goes away: the action still runs until it is finished.
        assert!(l.update(false, false));
        assert!(!l.update(false, true));
        assert!(!l.update(false, false));
        assert!(l.update(true, false));
        l.reset();
        assert!(!l.is_active());
    }
}
