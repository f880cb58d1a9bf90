"""Every robot an agent: PettingZoo's Parallel API on robosoc's match loop.

Agents are ``home_0`` … ``home_{n-1}`` and ``away_0`` …; each observes rSoccer's VSS-v0 layout
from its own team's frame (its team attacks +x, itself first) and acts with two wheel speeds.
Each is rewarded with its own move-to-ball and energy terms and its team's ball-gradient and
goal terms. A goal ends the episode for every agent (terminated); the step limit truncates it.
"""

from __future__ import annotations

import functools
from typing import Any, Dict, Optional

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from . import _robosoc
from .envs import NORM_BOUNDS, env_config


class VSSParallelEnv(ParallelEnv):
    """Both teams' robots as agents. Settings as :class:`robosoc.envs.VSSEnv` (``field``,
    ``robot``, ``rules``, ``frame_skip``, ``max_steps``, ``start``, ``reward``, …)."""

    metadata = {"name": "robosoc_vss_v0", "render_modes": ["rgb_array"], "render_fps": 60}

    def __init__(self, render_mode: Optional[str] = None, **settings: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self._env = _robosoc.Env(env_config("all", **settings))
        self.possible_agents = list(self._env.agent_names)
        self.agents = []
        self._obs_space = spaces.Box(
            -NORM_BOUNDS, NORM_BOUNDS, shape=(self._env.obs_len,), dtype=np.float32
        )
        self._act_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._rng = np.random.default_rng()

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Space:
        return self._act_space

    @property
    def rust(self) -> "_robosoc.Env":
        """The Rust environment underneath."""
        return self._env

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        episode = int(self._rng.integers(0, 2**63 - 1))
        obs = self._env.start_episode(episode)
        self.agents = list(self.possible_agents)
        observations = {a: obs[k] for k, a in enumerate(self.agents)}
        infos = {a: {"episode_seed": episode} for a in self.agents}
        return observations, infos

    def step(self, actions: Dict[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode is over: call reset() before step()")
        flat = np.zeros(2 * len(self.possible_agents), dtype=np.float32)
        for k, agent in enumerate(self.possible_agents):
            if agent in actions:
                flat[2 * k : 2 * k + 2] = np.asarray(actions[agent], dtype=np.float32).reshape(2)
        obs, rewards, terminated, truncated, goal, terms, events = self._env.step(flat)
        names = self.possible_agents
        observations = {a: obs[k] for k, a in enumerate(names)}
        rew = {a: float(rewards[k]) for k, a in enumerate(names)}
        terminations = {a: bool(terminated) for a in names}
        truncations = {a: bool(truncated) for a in names}
        infos = {
            a: {
                "goal": int(goal),
                "events": list(events),
                "reward_terms": dict(zip(("goal", "move", "ball_grad", "energy"), terms[k])),
            }
            for k, a in enumerate(names)
        }
        if terminated or truncated:
            self.agents = []
        return observations, rew, terminations, truncations, infos

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render()
        return None

    def close(self):
        pass


def parallel_env(**settings: Any) -> VSSParallelEnv:
    """PettingZoo's conventional constructor."""
    return VSSParallelEnv(**settings)
