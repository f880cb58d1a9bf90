//! One environment: a whole match in which the agent drives some robots.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robosoc_geom::{FieldGeometry, Pose, RobotId, Side, Vec2, WheelSpeeds, WorldState, FRAME_DT};
use robosoc_runtime::config::{robot_profile, MatchConfig, MAX_MATCH_S};
use robosoc_runtime::Match;
use robosoc_sim::{RefereeConfig, RefereeEventKind, RuleSet};

use crate::config::{Controlled, EnvConfig, Start};
use crate::ou::OrnsteinUhlenbeck;
use crate::{Error, Result};

/// rSoccer's observation bound: every normalised value is clipped to ±1.2.
pub const NORM_BOUND: f64 = 1.2;

/// Each reward term of one step, weighted, so that they sum to the reward.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rewards {
    /// The goal term (±weight on a goal, else 0).
    pub goal: f64,
    /// The move-to-ball term.
    pub move_to_ball: f64,
    /// The ball-potential-gradient term.
    pub ball_grad: f64,
    /// The energy term.
    pub energy: f64,
}

impl Rewards {
    /// Their sum: the step's reward.
    pub fn total(&self) -> f64 {
        self.goal + self.move_to_ball + self.ball_grad + self.energy
    }
}

/// What one step returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The observation(s) after the step, one row of [`Env::obs_len`] per agent.
    pub obs: Vec<f32>,
    /// The reward of each agent.
    pub rewards: Vec<f32>,
    /// Each agent's reward terms.
    pub terms: Vec<Rewards>,
    /// A goal ended the episode.
    pub terminated: bool,
    /// The step limit (or the match's end) cut the episode.
    pub truncated: bool,
    /// +1: the home team scored in this step; -1: the away team did; 0: no goal.
    pub goal: i8,
    /// The referee's calls in this step (`goal`, `free_ball`, `penalty`, …).
    pub events: Vec<&'static str>,
}

/// Normalisation of the observation (rSoccer's `norm_pos`, `norm_v`, `norm_w`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Norms {
    /// Positions are divided by this (m): the larger of half the width and half the length
    /// plus the goal-area depth.
    pub pos: f64,
    /// Speeds are divided by this (m/s): the robot's top rim speed.
    pub v: f64,
    /// Turn rates are divided by this (rad/s): the top rim speed over half the wheel base.
    pub w: f64,
}

/// An environment: a seeded match per episode, the agent's robots driven by its actions.
pub struct Env {
    cfg: EnvConfig,
    base: MatchConfig,
    field: FieldGeometry,
    team_size: usize,
    controlled: Vec<RobotId>,
    random: Vec<(RobotId, OrnsteinUhlenbeck)>,
    norms: Norms,
    max_v: f64,
    wheel_radius: f64,
    step_dt: f64,
    m: Option<Match>,
    rng: ChaCha8Rng,
    seeder: ChaCha8Rng,
    potential: [Option<f64>; 2],
    steps: u64,
    events_seen: usize,
    done: bool,
    episode_seed: u64,
}

fn clip(v: f64) -> f32 {
    v.clamp(-NORM_BOUND, NORM_BOUND) as f32
}

/// An action in [-1, 1] per wheel as rim speeds: rSoccer's scaling, clip and dead zone.
fn wheels(max_v: f64, deadzone: f64, left: f64, right: f64) -> WheelSpeeds {
    let one = |a: f64| {
        let v = (a * max_v).clamp(-max_v, max_v);
        if v.abs() < deadzone {
            0.0
        } else {
            v
        }
    };
    WheelSpeeds::new(one(left), one(right))
}

impl Env {
    /// Builds the environment (and one match, to check every setting); call
    /// [`Env::reset`] before the first step.
    pub fn new(cfg: EnvConfig) -> Result<Self> {
        let mut base = match &cfg.match_toml {
            Some(t) => MatchConfig::from_toml(t)?,
            None => MatchConfig::default(),
        };
        base.field_preset = cfg.field.clone();
        base.field = None;
        base.realtime = false;
        match cfg.rules.as_str() {
            "vssref" => base.referee.rules = RuleSet::Vssref,
            "thesis" => {
                let keep = base.referee.clone();
                base.referee = RefereeConfig {
                    placement: keep.placement,
                    ..RefereeConfig::thesis()
                };
            }
            other => {
                return Err(Error::Invalid(format!(
                    "unknown rules '{other}' (expected vssref or thesis)"
                )))
            }
        }
        base.apply_robot(&robot_profile(&cfg.robot)?);
        if !(1..=600).contains(&cfg.frame_skip) {
            return Err(format!("frame_skip must be 1..=600, got {}", cfg.frame_skip).into());
        }
        let step_dt = cfg.frame_skip as f64 * FRAME_DT;
        let episode_s = cfg.max_steps as f64 * step_dt;
        if cfg.max_steps == 0 || episode_s + 1.0 > MAX_MATCH_S {
            return Err(format!(
                "max_steps must be at least 1 and {} steps of {step_dt:.4} s at most a day",
                cfg.max_steps
            )
            .into());
        }
        if !(cfg.deadzone.is_finite() && cfg.deadzone >= 0.0) {
            return Err(format!("deadzone must be a speed >= 0, got {}", cfg.deadzone).into());
        }
        let w = &cfg.reward;
        if ![w.goal, w.move_to_ball, w.ball_grad, w.energy]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err("reward weights must be finite numbers".into());
        }
        // One half longer than the episode: no half time, no change of ends, no full time
        // before the step limit truncates it.
        base.referee.halves = 1;
        base.referee.half_duration = episode_s + 1.0;
        base.duration = Some(episode_s + 1.0);
        let ou = |name: &str| name == "ou";
        let strategy = |name: &str, driven: bool| {
            if driven || ou(name) {
                "idle".to_string()
            } else {
                name.to_string()
            }
        };
        let all = cfg.controlled == Controlled::All;
        base.team_mut(Side::Home).strategy =
            strategy(&cfg.teammates, all || cfg.controlled == Controlled::Team);
        base.team_mut(Side::Away).strategy = strategy(&cfg.opponent, all);
        let n = base.team_size();
        let team = |side: Side| (0..n as u8).map(move |k| RobotId::new(side, k));
        let controlled: Vec<RobotId> = match cfg.controlled {
            Controlled::One => vec![RobotId::new(Side::Home, 0)],
            Controlled::Team => team(Side::Home).collect(),
            Controlled::All => team(Side::Home).chain(team(Side::Away)).collect(),
        };
        let mut random = Vec::new();
        for id in team(Side::Home).chain(team(Side::Away)) {
            let name = match id.side {
                Side::Home => &cfg.teammates,
                Side::Away => &cfg.opponent,
            };
            if !controlled.contains(&id) && ou(name) {
                random.push((id, OrnsteinUhlenbeck::new(step_dt)));
            }
        }
        // Builds one match now so that every setting is checked here, not at the first reset.
        let probe = Match::new(base.clone())?;
        let field = base.field_geometry()?;
        let robot = &base.physics.robot;
        let max_v = robot.max_rim_speed;
        let norms = Norms {
            pos: (field.width / 2.0).max(field.half_length() + field.goal_area_depth),
            v: max_v,
            w: max_v / (robot.wheel_base / 2.0),
        };
        let wheel_radius = robot.wheel_radius;
        drop(probe);
        Ok(Env {
            team_size: n,
            controlled,
            random,
            norms,
            max_v,
            wheel_radius,
            step_dt,
            field,
            m: None,
            rng: ChaCha8Rng::seed_from_u64(0),
            seeder: ChaCha8Rng::seed_from_u64(0),
            potential: [None; 2],
            steps: 0,
            events_seen: 0,
            done: true,
            episode_seed: 0,
            base,
            cfg,
        })
    }

    /// The settings.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Robots per team.
    pub fn team_size(&self) -> usize {
        self.team_size
    }

    /// Observations per step: 1, or one per robot when every robot is driven.
    pub fn agents(&self) -> usize {
        match self.cfg.controlled {
            Controlled::All => self.controlled.len(),
            _ => 1,
        }
    }

    /// The agents' names: `home_0` … for the robots they drive (`team` for the whole team).
    pub fn agent_names(&self) -> Vec<String> {
        match self.cfg.controlled {
            Controlled::Team => vec!["team".into()],
            _ => self
                .controlled
                .iter()
                .map(|id| format!("{}_{}", id.side.name(), id.number))
                .collect(),
        }
    }

    /// Numbers in one agent's observation: 4 + 7 per own robot + 5 per opponent.
    pub fn obs_len(&self) -> usize {
        4 + 12 * self.team_size
    }

    /// Action numbers per step: two per driven robot.
    pub fn action_len(&self) -> usize {
        2 * self.controlled.len()
    }

    /// Action numbers per agent.
    pub fn agent_action_len(&self) -> usize {
        self.action_len() / self.agents()
    }

    /// The observation's normalisation.
    pub fn norms(&self) -> Norms {
        self.norms
    }

    /// Seconds of simulated time per step.
    pub fn step_dt(&self) -> f64 {
        self.step_dt
    }

    /// The seed of the episode being played (every episode is reproducible from it).
    pub fn episode_seed(&self) -> u64 {
        self.episode_seed
    }

    /// Steps played in this episode.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The match being played, if an episode was started.
    pub fn current_match(&mut self) -> Option<&mut Match> {
        self.m.as_mut()
    }

    /// The ground truth now, if an episode was started.
    pub fn state(&mut self) -> Option<WorldState> {
        self.m.as_mut().map(|m| m.simulator().state())
    }

    /// Starts an episode. `Some(seed)` seeds the sequence of episode seeds (as Gymnasium's
    /// `reset(seed=…)`), `None` takes the sequence's next one. Returns the first observation.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Vec<f32>> {
        if let Some(s) = seed {
            self.seeder = ChaCha8Rng::seed_from_u64(s);
        }
        let episode: u64 = self.seeder.random();
        self.start_episode(episode)
    }

    /// Starts the episode of seed `episode` exactly (what [`Env::episode_seed`] reported).
    pub fn start_episode(&mut self, episode: u64) -> Result<Vec<f32>> {
        let mut cfg = self.base.clone();
        cfg.seed = episode;
        let mut m = Match::new(cfg)?;
        // Placement and random robots draw from their own stream, so a change to one never
        // moves the other.
        self.rng = ChaCha8Rng::seed_from_u64(episode ^ 0x5851_f42d_4c95_7f2d);
        if self.cfg.start == Start::Random {
            place_randomly(&mut m, &mut self.rng);
        }
        for (_, ou) in &mut self.random {
            ou.reset();
        }
        let still = WheelSpeeds::new(0.0, 0.0);
        for &id in self
            .controlled
            .iter()
            .chain(self.random.iter().map(|(id, _)| id))
        {
            m.set_override(id, Some(still));
        }
        self.potential = [None; 2];
        self.steps = 0;
        self.done = false;
        self.events_seen = m.events().len();
        self.episode_seed = episode;
        let state = m.simulator().state();
        let obs = self.observe(&m, &state);
        self.m = Some(m);
        Ok(obs)
    }

    /// Plays one step: the agent's wheel speeds (two per driven robot, in [-1, 1], robots in
    /// the order of [`Env::agent_names`]) for `frame_skip` frames, or until a goal.
    pub fn step(&mut self, actions: &[f32]) -> Result<Step> {
        if self.m.is_none() {
            return Err("call reset() before step()".into());
        }
        if self.done {
            return Err("the episode is over: call reset() before step()".into());
        }
        if actions.len() != self.action_len() {
            return Err(format!(
                "expected {} action values (two wheel speeds per driven robot), got {}",
                self.action_len(),
                actions.len()
            )
            .into());
        }
        if let Some(a) = actions.iter().find(|a| !a.is_finite()) {
            return Err(format!("actions must be finite numbers, got {a}").into());
        }
        let Some(mut m) = self.m.take() else {
            return Err("call reset() before step()".into());
        };
        let (max_v, dz) = (self.max_v, self.cfg.deadzone);
        let mut energy = Vec::with_capacity(self.controlled.len());
        for (k, &id) in self.controlled.iter().enumerate() {
            let w = wheels(max_v, dz, actions[2 * k] as f64, actions[2 * k + 1] as f64);
            energy.push(-(w.left.abs() + w.right.abs()) / self.wheel_radius);
            m.set_override(id, Some(w));
        }
        for (id, ou) in &mut self.random {
            let a = ou.sample(&mut self.rng);
            m.set_override(*id, Some(wheels(max_v, dz, a[0], a[1])));
        }
        let mut scorer = None;
        let mut events = Vec::new();
        for _ in 0..self.cfg.frame_skip {
            m.step();
            for e in &m.events()[self.events_seen..] {
                events.push(e.name());
                if let RefereeEventKind::Goal { scorer: s, .. } = e.kind {
                    scorer = Some(s);
                }
            }
            self.events_seen = m.events().len();
            if scorer.is_some() || m.finished() {
                break;
            }
        }
        let state = m.simulator().state();
        self.steps += 1;
        let terminated = scorer.is_some();
        let truncated = !terminated && (self.steps >= self.cfg.max_steps || m.finished());
        self.done = terminated || truncated;

        let w = self.cfg.reward;
        let grads = [Side::Home, Side::Away].map(|s| self.ball_grad(&m, s, &state));
        let moves: Vec<f64> = self
            .controlled
            .iter()
            .map(|&id| move_to_ball(id, &state))
            .collect();
        let goal_term = |side: Side| match scorer {
            Some(s) if s == side => w.goal,
            Some(_) => -w.goal,
            None => 0.0,
        };
        let shaped = |side: Side, mv: f64, en: f64| {
            if scorer.is_some() {
                Rewards {
                    goal: goal_term(side),
                    ..Rewards::default()
                }
            } else {
                Rewards {
                    goal: 0.0,
                    move_to_ball: w.move_to_ball * mv,
                    ball_grad: w.ball_grad * grads[side.index()],
                    energy: w.energy * en,
                }
            }
        };
        let terms: Vec<Rewards> = match self.cfg.controlled {
            Controlled::One => vec![shaped(Side::Home, moves[0], energy[0])],
            Controlled::Team => {
                let mv = moves.iter().sum::<f64>() / moves.len() as f64;
                vec![shaped(Side::Home, mv, energy.iter().sum())]
            }
            Controlled::All => self
                .controlled
                .iter()
                .enumerate()
                .map(|(k, id)| shaped(id.side, moves[k], energy[k]))
                .collect(),
        };
        let obs = self.observe(&m, &state);
        self.m = Some(m);
        Ok(Step {
            obs,
            rewards: terms.iter().map(|t| t.total() as f32).collect(),
            terms,
            terminated,
            truncated,
            goal: match scorer {
                Some(Side::Home) => 1,
                Some(Side::Away) => -1,
                None => 0,
            },
            events,
        })
    }

    /// rSoccer's ball potential gradient for `side`: the potential rises towards the
    /// opponent goal (distances to both goals, y weighted twice), its change × 3 per second,
    /// clipped to ±5; 0 on the first step of an episode.
    fn ball_grad(&mut self, m: &Match, side: Side, state: &WorldState) -> f64 {
        let s = m.attack_direction(side).sign();
        let p = ball_potential(&self.field, s * state.ball.pos.x, state.ball.pos.y);
        let slot = &mut self.potential[side.index()];
        let grad = match *slot {
            Some(q) => ((p - q) * 3.0 / self.step_dt).clamp(-5.0, 5.0),
            None => 0.0,
        };
        *slot = Some(p);
        grad
    }

    /// Every agent's observation, agent after agent.
    fn observe(&self, m: &Match, state: &WorldState) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.obs_len() * self.agents());
        match self.cfg.controlled {
            Controlled::All => {
                for &id in &self.controlled {
                    self.observe_for(m, id, state, &mut out);
                }
            }
            _ => self.observe_for(m, self.controlled[0], state, &mut out),
        }
        out
    }

    /// rSoccer's `VSS-v0` observation of robot `me`, in its team's frame: the ball, `me`,
    /// its team mates by number, the opponents by number.
    fn observe_for(&self, m: &Match, me: RobotId, state: &WorldState, out: &mut Vec<f32>) {
        let s = m.attack_direction(me.side).sign();
        let n = self.norms;
        let b = &state.ball;
        out.extend([
            clip(s * b.pos.x / n.pos),
            clip(s * b.pos.y / n.pos),
            clip(s * b.vel.x / n.v),
            clip(s * b.vel.y / n.v),
        ]);
        let own = std::iter::once(me.number)
            .chain((0..self.team_size as u8).filter(|&k| k != me.number))
            .map(|k| RobotId::new(me.side, k));
        for id in own {
            match state.robot(id) {
                Some(r) => out.extend([
                    clip(s * r.pose.x / n.pos),
                    clip(s * r.pose.y / n.pos),
                    // The team frame turns headings by π when it flips x and y.
                    (s * r.pose.theta.sin()) as f32,
                    (s * r.pose.theta.cos()) as f32,
                    clip(s * r.vel.x / n.v),
                    clip(s * r.vel.y / n.v),
                    clip(r.omega / n.w),
                ]),
                None => out.extend([0.0; 7]),
            }
        }
        for k in 0..self.team_size as u8 {
            match state.robot(RobotId::new(me.side.other(), k)) {
                Some(r) => out.extend([
                    clip(s * r.pose.x / n.pos),
                    clip(s * r.pose.y / n.pos),
                    clip(s * r.vel.x / n.v),
                    clip(s * r.vel.y / n.v),
                    clip(r.omega / n.w),
                ]),
                None => out.extend([0.0; 5]),
            }
        }
    }
}

/// rSoccer's ball potential at (x, y) in the attacking team's frame: from -1 on the centre of
/// its own goal line through -1/2 at the centre spot to 0 on the opponent's, the distances to
/// the back of both goals with y counted twice.
fn ball_potential(f: &FieldGeometry, x: f64, y: f64) -> f64 {
    let half = f.half_length() + f.goal_depth;
    let dx_d = (half + x) * 100.0;
    let dx_a = (half - x) * 100.0;
    let dy = y * 100.0;
    let to_attack = (dx_a * dx_a + 2.0 * dy * dy).sqrt();
    let to_defence = (dx_d * dx_d + 2.0 * dy * dy).sqrt();
    ((to_defence - to_attack) / (f.length * 100.0) - 1.0) / 2.0
}

/// rSoccer's move-to-ball term: the robot's velocity along the line to the ball over
/// 0.4 m/s, clipped to ±5.
fn move_to_ball(id: RobotId, state: &WorldState) -> f64 {
    let Some(r) = state.robot(id) else {
        return 0.0;
    };
    let d = state.ball.pos - r.pose.position();
    let len = d.norm();
    if len < 1e-9 {
        return 0.0;
    }
    (d.dot(r.vel) / len / 0.4).clamp(-5.0, 5.0)
}

/// rSoccer's random start: the ball and every robot uniformly 0.1 m inside the field, apart
/// from each other, any heading.
fn place_randomly(m: &mut Match, rng: &mut ChaCha8Rng) {
    let size = m.config().physics.robot.size;
    let sim = m.simulator();
    let f = sim.field().clone();
    let (hx, hy) = (f.half_length() - 0.1, f.width / 2.0 - 0.1);
    let spot =
        |rng: &mut ChaCha8Rng| Vec2::new(rng.random_range(-hx..hx), rng.random_range(-hy..hy));
    let ball = spot(rng);
    sim.place_ball(ball, Vec2::new(0.0, 0.0));
    // Ball to robot 0.1 m as rSoccer; robot to robot one and a half bodies, so no two cubes
    // start inside each other whatever their headings.
    let mut taken: Vec<(Vec2, f64)> = vec![(ball, 0.1)];
    for id in sim.robot_ids() {
        let mut p = spot(rng);
        for _ in 0..1000 {
            if taken
                .iter()
                .all(|(q, d)| (p - *q).norm() >= d.max(1.5 * size))
            {
                break;
            }
            p = spot(rng);
        }
        taken.push((p, 1.5 * size));
        let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        sim.place_robot(id, Pose::new(p.x, p.y, theta));
    }
    m.reset_tracking();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_scale_clip_and_have_rsoccers_dead_zone() {
        let w = wheels(1.6, 0.05, 0.5, -2.0);
        assert_eq!(w, WheelSpeeds::new(0.8, -1.6));
        let w = wheels(1.6, 0.05, 0.03, -0.031);
        assert_eq!(w, WheelSpeeds::new(0.0, 0.0));
        let w = wheels(1.6, 0.05, 0.0313, 1.0);
        assert!((w.left - 0.05008).abs() < 1e-9 && w.right == 1.6);
    }

    #[test]
    fn the_ball_potential_rises_towards_the_opponent_goal() {
        // Known answers on the 1.5 m field with 0.1 m deep goals: (0 / 150 - 1) / 2 at the
        // centre spot, ((-10 + 160) / 150 - 1) / 2 = 0 on the opponent goal line.
        let f = robosoc_geom::FieldPreset::from_name("vsss-3v3")
            .unwrap()
            .geometry();
        assert!((ball_potential(&f, 0.0, 0.0) + 0.5).abs() < 1e-12);
        assert!(ball_potential(&f, 0.75, 0.0).abs() < 1e-12);
        assert!((ball_potential(&f, -0.75, 0.0) + 1.0).abs() < 1e-12);
        // Off the axis the ball is further from both goals, y counted twice: at (0, 0.3),
        // both distances are √(85² + 2·30²) and the potential is still -1/2.
        assert!((ball_potential(&f, 0.0, 0.3) + 0.5).abs() < 1e-12);
        assert!(ball_potential(&f, 0.3, 0.0) > ball_potential(&f, 0.3, 0.4));
    }
}
