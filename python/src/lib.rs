//! robosoc for Python (the `robosoc._robosoc` extension module): the reinforcement-learning
//! environments of `robosoc-gym` (one environment, and N stepped across cores with the GIL
//! released), a log's tidy tables, the statistics of `robosoc stats`, whole seeded matches
//! (`lab::strength`) and the objective of `experiment tune`. The Python package around it
//! (`python/robosoc`) adds the Gymnasium, PettingZoo, pandas and Ray faces.
//!
//! Settings cross as JSON text, so that a misspelt key is the same clear error as in a TOML
//! file; arrays cross as NumPy arrays.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Deserialize;

use robosoc_geom::Side;
use robosoc_gym::{Env as GymEnv, EnvConfig, VecEnv as GymVecEnv};
use robosoc_log::tables::Column;
use robosoc_runtime::config::{robot_profile, MatchConfig, TeamConfig};

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn gym_error(e: robosoc_gym::Error) -> PyErr {
    match e {
        robosoc_gym::Error::Invalid(m) => PyValueError::new_err(m),
        robosoc_gym::Error::Runtime(r) if r.is_usage() => PyValueError::new_err(r.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

fn lab_error(e: robosoc_lab::Error) -> PyErr {
    if e.is_usage() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

fn runtime_error(e: robosoc_runtime::Error) -> PyErr {
    if e.is_usage() {
        PyValueError::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A 2-D float32 array of `rows` rows from a flat vector.
fn matrix<'py>(py: Python<'py>, v: Vec<f32>, rows: usize) -> PyResult<Bound<'py, PyAny>> {
    let cols = v.len().checked_div(rows).unwrap_or(0);
    Ok(PyArray1::from_vec(py, v).reshape([rows, cols])?.into_any())
}

fn actions(a: &PyReadonlyArray1<'_, f32>) -> PyResult<Vec<f32>> {
    Ok(a.as_slice().map_err(value_error)?.to_vec())
}

/// One environment (a seeded match per episode); the Gymnasium and PettingZoo classes wrap it.
#[pyclass(module = "robosoc._robosoc")]
struct Env {
    inner: Mutex<GymEnv>,
}

#[pymethods]
impl Env {
    /// Builds it from JSON settings (`robosoc_gym::EnvConfig`; `{}` is rSoccer's VSS-v0).
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg = EnvConfig::from_json(config_json).map_err(gym_error)?;
        Ok(Env {
            inner: Mutex::new(GymEnv::new(cfg).map_err(gym_error)?),
        })
    }

    /// Starts an episode; returns the observations, one row per agent.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyAny>> {
        let mut e = locked(&self.inner);
        let obs = e.reset(seed).map_err(gym_error)?;
        matrix(py, obs, e.agents())
    }

    /// Starts the episode of this exact seed (what `episode_seed` reported).
    fn start_episode<'py>(&self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        let mut e = locked(&self.inner);
        let obs = e.start_episode(seed).map_err(gym_error)?;
        matrix(py, obs, e.agents())
    }

    /// One step: (observations, rewards, terminated, truncated, goal, terms, events), where
    /// `terms` holds each agent's (goal, move, ball_grad, energy) and `goal` is +1 / -1 / 0 for
    /// a home / away goal.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = actions(&action)?;
        let mut e = locked(&self.inner);
        let s = e.step(&a).map_err(gym_error)?;
        let agents = e.agents();
        let terms: Vec<(f64, f64, f64, f64)> = s
            .terms
            .iter()
            .map(|t| (t.goal, t.move_to_ball, t.ball_grad, t.energy))
            .collect();
        let out = (
            matrix(py, s.obs, agents)?,
            PyArray1::from_vec(py, s.rewards),
            s.terminated,
            s.truncated,
            s.goal,
            terms,
            s.events,
        );
        Ok(out.into_pyobject(py)?.into_any())
    }

    /// The current frame as the synthetic overhead camera sees it (height × width × 3, uint8).
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut e = locked(&self.inner);
        let Some(m) = e.current_match() else {
            return Err(PyRuntimeError::new_err("call reset() before render()"));
        };
        let (w, h) = (m.config().camera.width, m.config().camera.height);
        let truth = m.simulator().state();
        let mut img = image::RgbImage::new(w, h);
        m.camera().render_into(&truth, None, &mut img);
        Ok(PyArray1::from_vec(py, img.into_raw())
            .reshape([h as usize, w as usize, 3])?
            .into_any())
    }

    /// The ground truth: a dict with `frame`, `time`, `ball` (x, y, vx, vy) and `robots`, a
    /// list of (team, id, x, y, theta, vx, vy, omega).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut e = locked(&self.inner);
        let Some(s) = e.state() else {
            return Err(PyRuntimeError::new_err("call reset() before state()"));
        };
        let d = PyDict::new(py);
        d.set_item("frame", s.frame)?;
        d.set_item("time", s.time)?;
        let b = s.ball;
        d.set_item("ball", (b.pos.x, b.pos.y, b.vel.x, b.vel.y))?;
        let robots: Vec<_> = s
            .robots
            .iter()
            .map(|r| {
                (
                    r.id.side.name(),
                    r.id.number,
                    r.pose.x,
                    r.pose.y,
                    r.pose.theta,
                    r.vel.x,
                    r.vel.y,
                    r.omega,
                )
            })
            .collect();
        d.set_item("robots", robots)?;
        Ok(d)
    }

    /// Places the ball (m, m/s), for tests and curricula; call before the next step.
    #[pyo3(signature = (x, y, vx=0.0, vy=0.0))]
    fn place_ball(&self, x: f64, y: f64, vx: f64, vy: f64) -> PyResult<()> {
        if ![x, y, vx, vy].iter().all(|v| v.is_finite()) {
            return Err(PyValueError::new_err(
                "the ball's position and velocity must be finite",
            ));
        }
        let mut e = locked(&self.inner);
        let Some(m) = e.current_match() else {
            return Err(PyRuntimeError::new_err("call reset() before place_ball()"));
        };
        m.simulator().place_ball(
            robosoc_geom::Vec2::new(x, y),
            robosoc_geom::Vec2::new(vx, vy),
        );
        m.reset_tracking();
        Ok(())
    }

    /// Places a robot (`team` "home" or "away", its number, pose in m and rad).
    fn place_robot(&self, team: &str, number: u8, x: f64, y: f64, theta: f64) -> PyResult<()> {
        let side = match team {
            "home" => Side::Home,
            "away" => Side::Away,
            other => {
                return Err(PyValueError::new_err(format!(
                    "team must be home or away, got '{other}'"
                )))
            }
        };
        if ![x, y, theta].iter().all(|v| v.is_finite()) {
            return Err(PyValueError::new_err("the robot's pose must be finite"));
        }
        let mut e = locked(&self.inner);
        let Some(m) = e.current_match() else {
            return Err(PyRuntimeError::new_err("call reset() before place_robot()"));
        };
        let id = robosoc_geom::RobotId::new(side, number);
        if !m
            .simulator()
            .place_robot(id, robosoc_geom::Pose::new(x, y, theta))
        {
            return Err(PyValueError::new_err(format!(
                "there is no {team} robot {number}"
            )));
        }
        m.reset_tracking();
        Ok(())
    }

    /// The score (home, away) of the episode's match.
    fn score(&self) -> (u32, u32) {
        let mut e = locked(&self.inner);
        e.current_match()
            .map(|m| {
                let s = m.score();
                (s.home, s.away)
            })
            .unwrap_or((0, 0))
    }

    /// Numbers in one agent's observation.
    #[getter]
    fn obs_len(&self) -> usize {
        locked(&self.inner).obs_len()
    }

    /// Action numbers per step (all agents).
    #[getter]
    fn action_len(&self) -> usize {
        locked(&self.inner).action_len()
    }

    /// Action numbers per agent.
    #[getter]
    fn agent_action_len(&self) -> usize {
        locked(&self.inner).agent_action_len()
    }

    /// The agents' names.
    #[getter]
    fn agent_names(&self) -> Vec<String> {
        locked(&self.inner).agent_names()
    }

    /// Robots per team.
    #[getter]
    fn team_size(&self) -> usize {
        locked(&self.inner).team_size()
    }

    /// Seconds of simulated time per step.
    #[getter]
    fn step_dt(&self) -> f64 {
        locked(&self.inner).step_dt()
    }

    /// The seed of the episode being played.
    #[getter]
    fn episode_seed(&self) -> u64 {
        locked(&self.inner).episode_seed()
    }

    /// Steps played in this episode.
    #[getter]
    fn steps(&self) -> u64 {
        locked(&self.inner).steps()
    }

    /// The step limit.
    #[getter]
    fn max_steps(&self) -> u64 {
        locked(&self.inner).config().max_steps
    }

    /// The observation's normalisation (position m, speed m/s, turn rate rad/s).
    #[getter]
    fn norms(&self) -> (f64, f64, f64) {
        let n = locked(&self.inner).norms();
        (n.pos, n.v, n.w)
    }
}

/// N environments stepped in parallel in Rust, with the GIL released while they step.
#[pyclass(module = "robosoc._robosoc")]
struct VecEnv {
    inner: Mutex<GymVecEnv>,
}

#[pymethods]
impl VecEnv {
    /// `n` environments of the JSON settings on `threads` threads (0: one per core).
    #[new]
    #[pyo3(signature = (config_json, n, threads=0))]
    fn new(config_json: &str, n: usize, threads: usize) -> PyResult<Self> {
        let cfg = EnvConfig::from_json(config_json).map_err(gym_error)?;
        Ok(VecEnv {
            inner: Mutex::new(GymVecEnv::new(&cfg, n, threads).map_err(gym_error)?),
        })
    }

    /// Resets every environment (`seeds`: one per environment, or empty for each one's next
    /// seed); returns the observations (n × agents·obs_len).
    #[pyo3(signature = (seeds=Vec::new()))]
    fn reset<'py>(&self, py: Python<'py>, seeds: Vec<u64>) -> PyResult<Bound<'py, PyAny>> {
        let mut guard = locked(&self.inner);
        let v: &mut GymVecEnv = &mut guard;
        let n = v.len();
        let obs = py.detach(|| v.reset(&seeds)).map_err(gym_error)?;
        matrix(py, obs, n)
    }

    /// Steps every environment with its row of `actions` (flattened n × action_len): returns
    /// (obs, final_obs, rewards, terminated, truncated, goals, episode_seeds); an environment
    /// whose episode ended is already reset, its last observation in `final_obs`.
    fn step<'py>(
        &self,
        py: Python<'py>,
        actions_flat: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let a = actions(&actions_flat)?;
        let mut guard = locked(&self.inner);
        let v: &mut GymVecEnv = &mut guard;
        let n = v.len();
        let s = py.detach(|| v.step(&a)).map_err(gym_error)?;
        let agents = s.rewards.len() / n.max(1);
        let out = (
            matrix(py, s.obs, n)?,
            matrix(py, s.final_obs, n)?,
            PyArray1::from_vec(py, s.rewards).reshape([n, agents])?,
            PyArray1::from_vec(py, s.terminated),
            PyArray1::from_vec(py, s.truncated),
            PyArray1::from_vec(py, s.goals),
            PyArray1::from_vec(py, s.episode_seeds),
        );
        Ok(out.into_pyobject(py)?.into_any())
    }

    /// Environments.
    #[getter]
    fn num_envs(&self) -> usize {
        locked(&self.inner).len()
    }

    /// Threads stepping them.
    #[getter]
    fn threads(&self) -> usize {
        locked(&self.inner).threads()
    }

    /// Numbers in one agent's observation.
    #[getter]
    fn obs_len(&self) -> usize {
        locked(&self.inner).first().obs_len()
    }

    /// Observations per environment.
    #[getter]
    fn agents(&self) -> usize {
        locked(&self.inner).first().agents()
    }

    /// Action numbers per environment.
    #[getter]
    fn action_len(&self) -> usize {
        locked(&self.inner).first().action_len()
    }

    /// The observation's normalisation (position m, speed m/s, turn rate rad/s).
    #[getter]
    fn norms(&self) -> (f64, f64, f64) {
        let n = locked(&self.inner).first().norms();
        (n.pos, n.v, n.w)
    }
}

/// A log's metadata, tables and what had to be repaired: (metadata dict, {table: {column:
/// array or list}}, recovery text or None).
#[pyfunction]
fn read_log<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let contents = py
        .detach(|| robosoc_log::read_log(&path))
        .map_err(|e| match e {
            robosoc_log::LogError::Io(..) => PyRuntimeError::new_err(e.to_string()),
            other => PyValueError::new_err(other.to_string()),
        })?;
    let meta = PyDict::new(py);
    if let Some(m) = &contents.metadata {
        meta.set_item("format_version", m.format_version)?;
        meta.set_item("robosoc_version", &m.robosoc_version)?;
        meta.set_item("seed", m.seed)?;
        meta.set_item("frame_rate", m.frame_rate)?;
        meta.set_item("field", m.field.as_ref().map(|f| f.name.clone()))?;
        meta.set_item("home_team", &m.home_team)?;
        meta.set_item("away_team", &m.away_team)?;
        meta.set_item("vision", &m.vision)?;
        meta.set_item("tracking", &m.tracking)?;
        meta.set_item("motion", &m.motion)?;
        meta.set_item("start_time", &m.start_time)?;
        meta.set_item("config_toml", &m.config_toml)?;
    }
    let tables = PyDict::new(py);
    for t in py.detach(|| robosoc_log::tables::tables(&contents.frames)) {
        let cols = PyDict::new(py);
        for (name, c) in t.columns {
            match c {
                Column::F64(v) => cols.set_item(name, PyArray1::from_vec(py, v))?,
                Column::I64(v) => cols.set_item(name, PyArray1::from_vec(py, v))?,
                Column::Bool(v) => cols.set_item(name, PyArray1::from_vec(py, v))?,
                Column::Str(v) => cols.set_item(name, PyList::new(py, v)?)?,
            }
        }
        tables.set_item(t.name, cols)?;
    }
    let recovery = (!contents.recovery.clean()).then(|| contents.recovery.describe());
    Ok((meta, tables, recovery).into_pyobject(py)?.into_any())
}

/// `robosoc stats` as JSON (the same calculator and defaults as the command line).
#[pyfunction]
#[pyo3(signature = (path, source="tracked", smoothing="centred:5", start=None, end=None, ball_distance=None, v_min=None, max_speed=None, preset="auto"))]
#[allow(clippy::too_many_arguments)]
fn stats_json(
    py: Python<'_>,
    path: PathBuf,
    source: &str,
    smoothing: &str,
    start: Option<String>,
    end: Option<String>,
    ball_distance: Option<f64>,
    v_min: Option<f64>,
    max_speed: Option<f64>,
    preset: &str,
) -> PyResult<(String, Vec<String>)> {
    let mut q = robosoc_analysis::recording::stats_query(&path, source);
    q.smoothing = smoothing.into();
    q.from = start;
    q.to = end;
    q.ball_distance = ball_distance;
    q.v_min = v_min;
    q.max_speed = max_speed;
    q.preset = preset.into();
    let r = py
        .detach(|| robosoc_analysis::recording::compute(&q))
        .map_err(value_error)?;
    let json = serde_json::to_string(&r).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((json, r.warnings.clone()))
}

/// A match to play from Python: the teams, the seed, the league settings and parameters.
#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct MatchSpec {
    home: String,
    away: String,
    seed: u64,
    robot: String,
    rules: String,
    field: String,
    half_duration: Option<f64>,
    halves: Option<u32>,
    duration: Option<f64>,
    home_params: BTreeMap<String, f64>,
    away_params: BTreeMap<String, f64>,
    match_toml: Option<String>,
}

impl Default for MatchSpec {
    fn default() -> Self {
        MatchSpec {
            home: "stbc".into(),
            away: "chaser".into(),
            seed: 0,
            robot: "thesis".into(),
            rules: "vssref".into(),
            field: "vsss-3v3".into(),
            half_duration: None,
            halves: None,
            duration: None,
            home_params: BTreeMap::new(),
            away_params: BTreeMap::new(),
            match_toml: None,
        }
    }
}

impl MatchSpec {
    fn parse(json: &str) -> PyResult<Self> {
        serde_json::from_str(json).map_err(|e| PyValueError::new_err(format!("match spec: {e}")))
    }

    /// The match configuration: teams (an stbc team's named tunables on its defaults), robot
    /// profile, rules and length.
    fn config(&self) -> PyResult<MatchConfig> {
        let mut cfg = match &self.match_toml {
            Some(t) => MatchConfig::from_toml(t).map_err(runtime_error)?,
            None => MatchConfig::default(),
        };
        cfg.seed = self.seed;
        cfg.field_preset = self.field.clone();
        match self.rules.as_str() {
            "vssref" => cfg.referee.rules = robosoc_sim::RuleSet::Vssref,
            "thesis" => cfg.referee = robosoc_sim::RefereeConfig::thesis(),
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown rules '{other}' (expected vssref or thesis)"
                )))
            }
        }
        if let Some(h) = self.half_duration {
            cfg.referee.half_duration = h;
        }
        if let Some(n) = self.halves {
            cfg.referee.halves = n;
        }
        cfg.duration = self.duration;
        cfg.apply_robot(&robot_profile(&self.robot).map_err(runtime_error)?);
        for (side, name, params) in [
            (Side::Home, &self.home, &self.home_params),
            (Side::Away, &self.away, &self.away_params),
        ] {
            let mut team = TeamConfig::new(name);
            if !params.is_empty() {
                if !name.starts_with("stbc") {
                    return Err(PyValueError::new_err(format!(
                        "{side} parameters are for an stbc team, not '{name}'"
                    )));
                }
                let values: Vec<(String, f64)> =
                    params.iter().map(|(k, v)| (k.clone(), *v)).collect();
                let base = match name.as_str() {
                    "stbc-thesis" => robosoc_play::StbcParams::thesis(),
                    _ => robosoc_play::StbcParams::default(),
                };
                team.params =
                    Some(robosoc_lab::tune::params_with(&base, &values).map_err(lab_error)?);
            }
            *cfg.team_mut(side) = team;
        }
        cfg.validate().map_err(runtime_error)?;
        Ok(cfg)
    }
}

/// Plays one whole seeded match (`lab::strength::play_one`) and returns its result as JSON:
/// score, goals and their credits, free balls, penalties, stuck-ball share, role flips.
#[pyfunction]
fn play_match_json(py: Python<'_>, spec_json: &str) -> PyResult<String> {
    let cfg = MatchSpec::parse(spec_json)?.config()?;
    let r = py
        .detach(|| {
            let mut cfg = cfg;
            cfg.duration = Some(
                cfg.duration
                    .unwrap_or_else(|| robosoc_lab::strength::whole_match_cap(&cfg)),
            );
            robosoc_lab::strength::play_one(cfg)
        })
        .map_err(lab_error)?;
    serde_json::to_string(&r).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Plays a match like `robosoc match`, writing its log to `log` when given; returns the
/// match summary as JSON (frames, score, trajectory hash, events, timings).
#[pyfunction]
#[pyo3(signature = (spec_json, log=None))]
fn run_match_json(py: Python<'_>, spec_json: &str, log: Option<PathBuf>) -> PyResult<String> {
    let cfg = MatchSpec::parse(spec_json)?.config()?;
    let summary = py.detach(|| -> PyResult<_> {
        let mut m = robosoc_runtime::Match::new(cfg).map_err(runtime_error)?;
        let mut writer = match &log {
            Some(p) => Some(
                robosoc_log::LogWriter::create(p, &m.metadata())
                    .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
            ),
            None => None,
        };
        m.run(|f| match writer.as_mut() {
            Some(w) => w.write_frame(f),
            None => Ok(()),
        })
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        if let Some(w) = writer {
            w.finish()
                .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        }
        Ok(m.summary())
    })?;
    serde_json::to_string(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The parameters `experiment tune` searches: (name, least, greatest, default) each.
#[pyfunction]
fn tunables() -> Vec<(String, f64, f64, f64)> {
    let d = robosoc_lab::tune::point_of(&robosoc_play::StbcParams::default());
    robosoc_lab::tune::TUNABLES
        .iter()
        .zip(d)
        .map(|(t, u)| (t.name.to_string(), t.lo, t.hi, t.lo + u * (t.hi - t.lo)))
        .collect()
}

/// What to score a parameter set on.
#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct ScoreSpec {
    params: BTreeMap<String, f64>,
    opponents: Vec<String>,
    seeds: u64,
    first_seed: u64,
    jobs: usize,
    #[serde(rename = "match")]
    base: serde_json::Value,
}

impl Default for ScoreSpec {
    fn default() -> Self {
        ScoreSpec {
            params: BTreeMap::new(),
            opponents: vec!["chaser".into()],
            seeds: 4,
            first_seed: 0,
            jobs: 1,
            base: serde_json::Value::Object(Default::default()),
        }
    }
}

/// The objective of `experiment tune` for one stbc parameter set, as JSON: mean goal
/// difference of whole seeded matches against each opponent, its standard error, per
/// opponent, and the stuck-ball share.
#[pyfunction]
fn tune_score_json(py: Python<'_>, spec_json: &str) -> PyResult<String> {
    let spec: ScoreSpec = serde_json::from_str(spec_json)
        .map_err(|e| PyValueError::new_err(format!("score spec: {e}")))?;
    let base: MatchSpec = serde_json::from_value(spec.base.clone())
        .map_err(|e| PyValueError::new_err(format!("match spec: {e}")))?;
    let base = base.config()?;
    let values: Vec<(String, f64)> = spec.params.iter().map(|(k, v)| (k.clone(), *v)).collect();
    let params = robosoc_lab::tune::params_with(&robosoc_play::StbcParams::default(), &values)
        .map_err(lab_error)?;
    let setup = robosoc_lab::tune::TuneSetup {
        base,
        opponents: spec.opponents.clone(),
        seeds: spec.seeds,
        first_seed: spec.first_seed,
        holdout_seeds: 1,
        holdout_first: spec.first_seed + spec.seeds,
        generations: 1,
        population: 0,
        search_seed: 0,
        jobs: spec.jobs,
    };
    let s = py
        .detach(|| robosoc_lab::tune::evaluate(&setup, &params, spec.first_seed, spec.seeds))
        .map_err(lab_error)?;
    serde_json::to_string(&s).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The registered team names.
#[pyfunction]
fn strategies() -> Vec<&'static str> {
    robosoc_play::STRATEGY_NAMES.to_vec()
}

/// The extension module.
#[pymodule]
fn _robosoc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_function(wrap_pyfunction!(read_log, m)?)?;
    m.add_function(wrap_pyfunction!(stats_json, m)?)?;
    m.add_function(wrap_pyfunction!(play_match_json, m)?)?;
    m.add_function(wrap_pyfunction!(run_match_json, m)?)?;
    m.add_function(wrap_pyfunction!(tunables, m)?)?;
    m.add_function(wrap_pyfunction!(tune_score_json, m)?)?;
    m.add_function(wrap_pyfunction!(strategies, m)?)?;
    Ok(())
}
