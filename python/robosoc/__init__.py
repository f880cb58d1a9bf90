"""robosoc from Python.

robosoc is a real-time control system for teams of bi-wheeled soccer robots (FIRA MiroSot,
VSSS) with its own physics simulator, referee and match loop, written in Rust. This package
exposes it to Python:

- ``robosoc/VSS-v0`` and ``robosoc/VSSTeam-v0``: Gymnasium environments with the observation,
  action and reward layout of rSoccer's VSS-v0 (:mod:`robosoc.envs`);
- :class:`robosoc.vector.VSSVectorEnv`: N environments stepped in Rust across cores;
- :class:`robosoc.pettingzoo.VSSParallelEnv`: every robot an agent (PettingZoo's Parallel API);
- :func:`read_log`: a match log as pandas DataFrames; :func:`stats`: ``robosoc stats``;
- :func:`play_match`, :func:`run_match`, :func:`tune_score`: whole seeded matches, and
  :mod:`robosoc.ray` to run tournaments and searches on a Ray cluster.
"""

from __future__ import annotations

import json
from typing import Any, Dict, Mapping, Optional

from . import _robosoc
from ._robosoc import __version__, strategies, tunables
from .logs import LogTables, read_log, stats

__all__ = [
    "__version__",
    "LogTables",
    "play_match",
    "read_log",
    "run_match",
    "stats",
    "strategies",
    "tune_score",
    "tunables",
]


def _spec(spec: Optional[Mapping[str, Any]], kwargs: Dict[str, Any]) -> str:
    merged = dict(spec or {})
    merged.update(kwargs)
    return json.dumps(merged)


def play_match(spec: Optional[Mapping[str, Any]] = None, **kwargs: Any) -> Dict[str, Any]:
    """Plays one whole seeded match and returns its result (score, goals with their credits,
    free balls, penalties, stuck-ball share, role flips).

    Keys (all optional): ``home`` ("stbc"), ``away`` ("chaser"), ``seed`` (0), ``robot``
    ("thesis" or "firasim"), ``rules`` ("vssref" or "thesis"), ``field`` ("vsss-3v3"),
    ``half_duration`` (s), ``halves``, ``home_params`` / ``away_params`` ({tunable: value} on
    an stbc team's defaults, see :func:`tunables`), ``match_toml`` (a whole match config).
    The same spec and seed always give the same result, on any machine and worker.
    """
    return json.loads(_robosoc.play_match_json(_spec(spec, kwargs)))


def run_match(
    spec: Optional[Mapping[str, Any]] = None, log: Optional[str] = None, **kwargs: Any
) -> Dict[str, Any]:
    """Plays a match like ``robosoc match`` (``duration`` in s, else full time), writing its
    log to ``log`` when given; returns the summary (frames, score, trajectory hash, events)."""
    return json.loads(_robosoc.run_match_json(_spec(spec, kwargs), None if log is None else str(log)))


def tune_score(
    params: Mapping[str, float],
    opponents=("chaser",),
    seeds: int = 4,
    first_seed: int = 0,
    match: Optional[Mapping[str, Any]] = None,
    jobs: int = 1,
) -> Dict[str, Any]:
    """The objective of ``robosoc experiment tune`` for one stbc parameter set: the mean goal
    difference over ``seeds`` whole matches from ``first_seed`` against each opponent
    (``goal_difference``, ``se``, ``per_opponent``, ``stuck_share``). ``params`` maps tunable
    names (:func:`tunables`) to values; ``match`` holds the match settings of
    :func:`play_match` (robot, rules, half_duration, …)."""
    spec = {
        "params": dict(params),
        "opponents": list(opponents),
        "seeds": int(seeds),
        "first_seed": int(first_seed),
        "jobs": int(jobs),
        "match": dict(match or {}),
    }
    return json.loads(_robosoc.tune_score_json(json.dumps(spec)))


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # the environments need Gymnasium; the rest of the package does not
        return
    from .envs import MAX_EPISODE_STEPS

    for env_id, entry, vector in (
        ("robosoc/VSS-v0", "robosoc.envs:VSSEnv", "robosoc.vector:VSSVectorEnv"),
        ("robosoc/VSSTeam-v0", "robosoc.envs:VSSTeamEnv", "robosoc.vector:VSSTeamVectorEnv"),
    ):
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=entry,
                max_episode_steps=MAX_EPISODE_STEPS,
                vector_entry_point=vector,
            )


_register()
