"""Experiments that outgrow one machine, on Ray.

- :func:`tournament`: strategies × parameter sets × opponents × seeds, every match a Ray task,
  gathered into one pandas table (and :func:`standings` to rank it);
- :func:`tune_stbc`: a Ray Tune search over the STBC team's parameters whose trials score by
  the objective of ``robosoc experiment tune`` (the mean goal difference of whole seeded
  matches), then the best set and the defaults played again on held-out seeds.

Each match depends only on its spec and seed, so the same call gives the same table on a
laptop's ``ray.init(num_cpus=2)`` and on a cluster (``ray.init(address="auto")`` on a node of
an existing cluster, with ``robosoc`` installed on every node).
"""

from __future__ import annotations

import itertools
import math
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence

import ray as _ray

import robosoc as _pkg


@_ray.remote(num_cpus=1)
def _play(spec: Dict[str, Any]) -> Dict[str, Any]:
    return _pkg.play_match(spec)


def _ensure_ray(address: Optional[str]) -> None:
    if not _ray.is_initialized():
        _ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)


def tournament(
    strategies: Sequence[str],
    opponents: Optional[Sequence[str]] = None,
    param_sets: Optional[Mapping[str, Mapping[str, float]]] = None,
    seeds: Iterable[int] = range(4),
    match: Optional[Mapping[str, Any]] = None,
    address: Optional[str] = None,
):
    """Plays every home strategy (with each of ``param_sets`` when it is an stbc team: name →
    {tunable: value}; "default" is always included) against every opponent (default: the
    strategies themselves) on every seed, one Ray task per match, and returns a DataFrame
    with one row per match: home, params, away, seed, home_goals, away_goals,
    goal_difference, play_s, stuck_share, free_balls, penalties. ``match`` holds the settings
    of :func:`robosoc.play_match` (robot, rules, half_duration, halves, field)."""
    import pandas as pd

    _ensure_ray(address)
    opponents = list(opponents) if opponents is not None else list(strategies)
    sets: Dict[str, Mapping[str, float]] = {"default": {}}
    sets.update(param_sets or {})
    base = dict(match or {})
    jobs: List[Dict[str, Any]] = []
    for home, away, seed in itertools.product(strategies, opponents, list(seeds)):
        for name, params in sets.items():
            if params and not home.startswith("stbc"):
                continue
            spec = dict(base, home=home, away=away, seed=int(seed))
            if params:
                spec["home_params"] = dict(params)
            jobs.append({"home": home, "params": name, "away": away, "seed": int(seed), "spec": spec})
    results = _ray.get([_play.remote(j["spec"]) for j in jobs])
    rows = []
    for j, r in zip(jobs, results):
        rows.append(
            {
                "home": j["home"],
                "params": j["params"],
                "away": j["away"],
                "seed": j["seed"],
                "home_goals": r["home"],
                "away_goals": r["away"],
                "goal_difference": r["home"] - r["away"],
                "play_s": r["play_s"],
                "stuck_share": r["stuck_share"],
                "free_balls": r["free_balls"],
                "penalties": r["penalties"],
            }
        )
    df = pd.DataFrame(rows)
    return df.sort_values(["home", "params", "away", "seed"]).reset_index(drop=True)


def standings(results):
    """Mean goal difference per (home, params) with its standard error and match count,
    best first."""
    g = results.groupby(["home", "params"])["goal_difference"]
    table = g.agg(["mean", "count", "std"]).reset_index()
    table["se"] = table["std"].fillna(0.0) / table["count"].map(lambda n: math.sqrt(max(n, 1)))
    table = table.rename(columns={"mean": "goal_difference", "count": "matches"})
    return table.drop(columns="std").sort_values("goal_difference", ascending=False).reset_index(drop=True)


def _run_config(storage_path: Optional[str], name: str):
    try:
        from ray.tune import RunConfig  # Ray >= 2.41
    except ImportError:  # pragma: no cover
        from ray.train import RunConfig
    return RunConfig(storage_path=storage_path, name=name, verbose=0)


def tune_stbc(
    opponents: Sequence[str] = ("chaser",),
    seeds: int = 4,
    first_seed: int = 0,
    num_samples: int = 16,
    holdout_seeds: int = 4,
    holdout_first: int = 1000,
    match: Optional[Mapping[str, Any]] = None,
    search_alg: Any = None,
    storage_path: Optional[str] = None,
    address: Optional[str] = None,
) -> Dict[str, Any]:
    """Searches the STBC parameters (:func:`robosoc.tunables`, each uniform over its range)
    with Ray Tune; every trial plays ``seeds`` whole matches from ``first_seed`` against each
    opponent and reports the mean goal difference (``experiment tune``'s objective). Returns
    the best parameters, its training score, and the best and the defaults on the held-out
    seeds (a gain that only shows on the training seeds is fitted to them), and the trials as
    a DataFrame. ``search_alg`` is any Ray Tune searcher (default: random search)."""
    from ray import tune

    _ensure_ray(address)
    base = dict(match or {})
    space = {name: tune.uniform(lo, hi) for name, lo, hi, _default in _pkg.tunables()}

    def trial(config: Dict[str, float]) -> Dict[str, float]:
        s = _pkg.tune_score(config, opponents, seeds, first_seed, base)
        return {"goal_difference": s["goal_difference"], "se": s["se"], "stuck_share": s["stuck_share"]}

    tuner = tune.Tuner(
        tune.with_resources(trial, {"cpu": 1}),
        param_space=space,
        tune_config=tune.TuneConfig(
            metric="goal_difference", mode="max", num_samples=num_samples, search_alg=search_alg
        ),
        run_config=_run_config(storage_path, "robosoc_tune_stbc"),
    )
    grid = tuner.fit()
    best = grid.get_best_result(metric="goal_difference", mode="max")
    best_params = {k: float(v) for k, v in best.config.items()}
    holdout = [
        _ray.remote(num_cpus=1)(_pkg.tune_score).remote(p, opponents, holdout_seeds, holdout_first, base)
        for p in (best_params, {})
    ]
    tuned_holdout, default_holdout = _ray.get(holdout)
    return {
        "best_params": best_params,
        "best_train": {k: float(best.metrics[k]) for k in ("goal_difference", "se")},
        "tuned_holdout": tuned_holdout,
        "default_holdout": default_holdout,
        "trials": grid.get_dataframe(),
    }
