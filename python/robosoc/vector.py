"""N robosoc environments stepped inside Rust, in parallel, without holding the GIL.

:class:`VSSVectorEnv` follows Gymnasium's vector API with same-step auto-reset: when an
episode ends, the observation returned for that environment is already its next episode's
first one, and the last observation of the finished episode is in ``infos["final_obs"]``
(masked by ``infos["_final_obs"]``).
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import numpy as np
from gymnasium import spaces
from gymnasium.vector import VectorEnv
from gymnasium.vector.utils import batch_space

from . import _robosoc
from .envs import NORM_BOUNDS, env_config

try:  # Gymnasium >= 1.1 names its auto-reset modes
    from gymnasium.vector import AutoresetMode

    _SAME_STEP: Any = AutoresetMode.SAME_STEP
except ImportError:  # pragma: no cover
    _SAME_STEP = "SameStep"


class VSSVectorEnv(VectorEnv):
    """``num_envs`` environments of the same settings (those of :class:`robosoc.envs.VSSEnv`,
    plus ``controlled``: "one" or "team") on ``threads`` threads (0: one per core)."""

    metadata = {"autoreset_mode": _SAME_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        threads: int = 0,
        controlled: str = "one",
        render_mode: Optional[str] = None,
        max_episode_steps: Optional[int] = None,
        **settings: Any,
    ):
        # gymnasium.make_vec hands the registration's step limit to a vector entry point.
        if max_episode_steps is not None:
            settings.setdefault("max_steps", int(max_episode_steps))
        if controlled not in ("one", "team"):
            raise ValueError("controlled must be 'one' or 'team' (every robot: robosoc.pettingzoo)")
        if render_mode is not None:
            raise ValueError("the vector environment does not render")
        self._vec = _robosoc.VecEnv(env_config(controlled, **settings), int(num_envs), int(threads))
        self.num_envs = self._vec.num_envs
        self.render_mode = None
        self.single_observation_space = spaces.Box(
            -NORM_BOUNDS, NORM_BOUNDS, shape=(self._vec.obs_len,), dtype=np.float32
        )
        self.single_action_space = spaces.Box(
            -1.0, 1.0, shape=(self._vec.action_len,), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._np_random_seeded = False

    @property
    def threads(self) -> int:
        """Threads stepping the environments."""
        return self._vec.threads

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[Optional[int]]]] = None,
        options: Optional[dict] = None,
    ):
        if seed is None:
            rng = np.random.default_rng()
            seeds = [int(s) for s in rng.integers(0, 2**63 - 1, size=self.num_envs)]
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + k for k in range(self.num_envs)]
        else:
            if len(seed) != self.num_envs:
                raise ValueError(f"expected {self.num_envs} seeds, got {len(seed)}")
            rng = np.random.default_rng()
            seeds = [int(s) if s is not None else int(rng.integers(0, 2**63 - 1)) for s in seed]
        obs = self._vec.reset(seeds)
        return obs, {}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(-1)
        obs, final_obs, rewards, terminated, truncated, goals, seeds = self._vec.step(a)
        ended = terminated | truncated
        infos = {"goal": goals, "_goal": goals != 0, "episode_seed": seeds}
        if ended.any():
            infos["final_obs"] = final_obs
            infos["_final_obs"] = ended
        return obs, rewards[:, 0].astype(np.float64), terminated, truncated, infos

    def close_extras(self, **kwargs: Any):
        self._vec = None


class VSSTeamVectorEnv(VSSVectorEnv):
    """The whole-team variant (``robosoc/VSSTeam-v0``), ``num_envs`` at once."""

    def __init__(self, num_envs: int = 1, threads: int = 0, **settings: Any):
        settings.pop("controlled", None)
        super().__init__(num_envs=num_envs, threads=threads, controlled="team", **settings)
