"""Tournaments and tuning on a local two-worker Ray: the same results as playing serially."""

import pytest

ray = pytest.importorskip("ray")

import robosoc
from robosoc import ray as rray

SHORT = {"half_duration": 15.0, "halves": 1}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_a_two_worker_tournament_equals_the_serial_matches(local_ray):
    table = rray.tournament(
        ["stbc", "chaser"],
        opponents=["idle", "chaser"],
        param_sets={"slow_spin": {"plays.spin_speed": 0.7}},
        seeds=[0, 1],
        match=SHORT,
    )
    # stbc: 2 parameter sets; chaser: the default only; × 2 opponents × 2 seeds.
    assert len(table) == (2 + 1) * 2 * 2
    for row in table.itertuples():
        spec = dict(SHORT, home=row.home, away=row.away, seed=row.seed)
        if row.params == "slow_spin":
            spec["home_params"] = {"plays.spin_speed": 0.7}
        r = robosoc.play_match(spec)
        assert (row.home_goals, row.away_goals) == (r["home"], r["away"])
    ranks = rray.standings(table)
    assert set(ranks["home"]) == {"stbc", "chaser"} and ranks["matches"].sum() == len(table)


def test_a_tune_search_reports_train_and_held_out_scores(local_ray, tmp_path):
    out = rray.tune_stbc(
        opponents=["idle"],
        seeds=1,
        num_samples=2,
        holdout_seeds=1,
        match=SHORT,
        storage_path=str(tmp_path),
    )
    names = {n: (lo, hi) for n, lo, hi, _ in robosoc.tunables()}
    assert set(out["best_params"]) == set(names)
    for n, v in out["best_params"].items():
        assert names[n][0] <= v <= names[n][1]
    assert len(out["trials"]) == 2
    # The objective is experiment tune's: the same set on the same seeds scores the same.
    again = robosoc.tune_score(out["best_params"], ["idle"], 1, 0, SHORT)
    assert again["goal_difference"] == pytest.approx(out["best_train"]["goal_difference"])
    assert "goal_difference" in out["tuned_holdout"] and "goal_difference" in out["default_holdout"]
