"""Gymnasium environments on robosoc's match loop, laid out like rSoccer's VSS-v0.

``robosoc/VSS-v0`` drives home robot 0; ``robosoc/VSSTeam-v0`` drives the whole home team.
Every other robot is rSoccer's Ornstein-Uhlenbeck random driver (``"ou"``) or a registered
robosoc team (``"chaser"``, ``"stbc"``, ``"idle"``, ...). See ``python/README.md`` for the
layout beside rSoccer's.
"""

from __future__ import annotations

import json
from typing import Any, Dict, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _robosoc

#: 30 s of play at one frame (1/60 s) per step: rSoccer's episode length (1 200 steps of 25 ms).
MAX_EPISODE_STEPS = 1800

#: rSoccer's observation bound.
NORM_BOUNDS = 1.2

_KEYS = (
    "field",
    "robot",
    "rules",
    "opponent",
    "teammates",
    "frame_skip",
    "max_steps",
    "start",
    "reward",
    "deadzone",
    "match_toml",
)


def env_config(controlled: str, **settings: Any) -> str:
    """The JSON settings of the Rust environment (unknown keys are refused there, by name)."""
    cfg: Dict[str, Any] = {"controlled": controlled}
    for key, value in settings.items():
        if value is not None:
            cfg[key] = value
    return json.dumps(cfg)


class _Base(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}
    _controlled = "one"

    def __init__(self, render_mode: Optional[str] = None, **settings: Any):
        unknown = set(settings) - set(_KEYS)
        if unknown:
            raise TypeError(
                f"unknown setting(s) {sorted(unknown)}; expected some of {list(_KEYS)}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self._env = _robosoc.Env(env_config(self._controlled, **settings))
        self.metadata = dict(self.metadata, render_fps=round(1.0 / self._env.step_dt))
        n = self._env.obs_len
        self.observation_space = spaces.Box(
            low=-NORM_BOUNDS, high=NORM_BOUNDS, shape=(n,), dtype=np.float32
        )
        self.action_space = spaces.Box(
            low=-1.0, high=1.0, shape=(self._env.action_len,), dtype=np.float32
        )
        self._totals: Dict[str, float] = {}

    @property
    def rust(self) -> "_robosoc.Env":
        """The Rust environment underneath (state, placement, episode seed)."""
        return self._env

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        # Gymnasium's own generator picks the episode: seeded resets repeat exactly, unseeded
        # ones go on from the last seed (or from fresh entropy).
        episode = int(self.np_random.integers(0, 2**63 - 1))
        obs = self._env.start_episode(episode)[0]
        self._totals = {"goal": 0.0, "move": 0.0, "ball_grad": 0.0, "energy": 0.0}
        return obs, {"episode_seed": episode}

    def step(self, action):
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        obs, rewards, terminated, truncated, goal, terms, events = self._env.step(a)
        g, mv, grad, en = terms[0]
        for key, value in (("goal", g), ("move", mv), ("ball_grad", grad), ("energy", en)):
            self._totals[key] += value
        info = {
            "goal": int(goal),
            "events": list(events),
            "reward_terms": {"goal": g, "move": mv, "ball_grad": grad, "energy": en},
            "reward_totals": dict(self._totals),
            "score": self._env.score(),
        }
        return obs[0], float(rewards[0]), bool(terminated), bool(truncated), info

    def render(self):
        if self.render_mode == "rgb_array":
            return self._env.render()
        return None

    def close(self):
        pass


class VSSEnv(_Base):
    """One home robot against the others (rSoccer's VSS-v0).

    Settings (keyword arguments, all optional): ``field`` ("vsss-3v3"), ``robot`` ("thesis",
    "firasim" or a profile TOML file), ``rules`` ("vssref", "thesis"), ``opponent`` and
    ``teammates`` ("ou" or a team name), ``frame_skip`` (frames of 1/60 s per step, 1),
    ``max_steps`` (1800), ``start`` ("random" or "kickoff"), ``reward`` ({goal, move_to_ball,
    ball_grad, energy} weights), ``deadzone`` (0.05 m/s), ``match_toml`` (a match config).
    """

    _controlled = "one"


class VSSTeamEnv(_Base):
    """The whole home team: the observation of robot 0, two wheel speeds per robot; the
    move-to-ball term is the team's mean, the energy term its sum."""

    _controlled = "team"
