//! N environments stepped at once on a pool of threads, with Gymnasium's same-step auto-reset.

use rayon::prelude::*;

use crate::config::EnvConfig;
use crate::env::Env;
use crate::{Error, Result};

/// What one step of every environment returns, environment after environment.
#[derive(Debug, Clone, PartialEq)]
pub struct VecStep {
    /// Observations after the step (`n × agents × obs_len`); an environment whose episode
    /// ended was reset, and this is its new episode's first observation.
    pub obs: Vec<f32>,
    /// The last observation of each episode that ended in this step (zeros for the others).
    pub final_obs: Vec<f32>,
    /// Rewards (`n × agents`).
    pub rewards: Vec<f32>,
    /// A goal ended the episode.
    pub terminated: Vec<bool>,
    /// The step limit cut the episode.
    pub truncated: Vec<bool>,
    /// +1 home goal, -1 away goal, 0 none.
    pub goals: Vec<i8>,
    /// The seed of each environment's episode after the step (a new one after a reset).
    pub episode_seeds: Vec<u64>,
}

/// N environments with the same settings, stepped in parallel.
pub struct VecEnv {
    envs: Vec<Env>,
    pool: rayon::ThreadPool,
    threads: usize,
}

impl VecEnv {
    /// `n` environments of `cfg` on `threads` threads (0: one per core).
    pub fn new(cfg: &EnvConfig, n: usize, threads: usize) -> Result<Self> {
        if n == 0 {
            return Err("a vector environment needs at least one environment".into());
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |c| c.get())
        } else {
            threads
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|k| format!("robosoc-env-{k}"))
            .build()
            .map_err(|e| Error::Invalid(format!("cannot start {threads} threads: {e}")))?;
        let envs = (0..n)
            .map(|_| Env::new(cfg.clone()))
            .collect::<Result<Vec<_>>>()?;
        Ok(VecEnv {
            envs,
            pool,
            threads,
        })
    }

    /// Environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Never true: there is at least one environment.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Threads stepping them.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The first environment (for its sizes and names).
    pub fn first(&self) -> &Env {
        &self.envs[0]
    }

    /// Resets every environment, environment `k` with `seeds[k]` (or each with the next seed
    /// of its own sequence when `seeds` is empty). Returns the observations.
    pub fn reset(&mut self, seeds: &[u64]) -> Result<Vec<f32>> {
        if !seeds.is_empty() && seeds.len() != self.envs.len() {
            return Err(format!(
                "expected {} seeds (one per environment), got {}",
                self.envs.len(),
                seeds.len()
            )
            .into());
        }
        let envs = &mut self.envs;
        let obs = self.pool.install(|| {
            envs.par_iter_mut()
                .enumerate()
                .map(|(k, e)| e.reset(seeds.get(k).copied()))
                .collect::<Result<Vec<_>>>()
        })?;
        Ok(obs.concat())
    }

    /// Steps every environment with its slice of `actions` (`n × action_len`); an episode that
    /// ends is reset at once with its sequence's next seed.
    pub fn step(&mut self, actions: &[f32]) -> Result<VecStep> {
        let per = self.envs[0].action_len();
        if actions.len() != per * self.envs.len() {
            return Err(format!(
                "expected {} action values ({} environments × {per}), got {}",
                per * self.envs.len(),
                self.envs.len(),
                actions.len()
            )
            .into());
        }
        let envs = &mut self.envs;
        let outs = self.pool.install(|| {
            envs.par_iter_mut()
                .zip(actions.par_chunks(per))
                .map(|(e, a)| {
                    let s = e.step(a)?;
                    let ended = s.terminated || s.truncated;
                    let next = if ended { Some(e.reset(None)?) } else { None };
                    Ok((s, next, e.episode_seed()))
                })
                .collect::<Result<Vec<_>>>()
        })?;
        let obs_len = self.envs[0].obs_len() * self.envs[0].agents();
        let n = outs.len();
        let mut out = VecStep {
            obs: Vec::with_capacity(n * obs_len),
            final_obs: vec![0.0; n * obs_len],
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            goals: Vec::with_capacity(n),
            episode_seeds: Vec::with_capacity(n),
        };
        for (k, (s, next, seed)) in outs.into_iter().enumerate() {
            match next {
                Some(first) => {
                    out.final_obs[k * obs_len..(k + 1) * obs_len].copy_from_slice(&s.obs);
                    out.obs.extend(first);
                }
                None => out.obs.extend_from_slice(&s.obs),
            }
            out.rewards.extend(s.rewards);
            out.terminated.push(s.terminated);
            out.truncated.push(s.truncated);
            out.goals.push(s.goal);
            out.episode_seeds.push(seed);
        }
        Ok(out)
    }
}
