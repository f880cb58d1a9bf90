"""read_log into pandas and stats from Python, against the match that wrote the log and
against the command line."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import robosoc

ROOT = Path(__file__).resolve().parents[2]
BINARY = ROOT / "target" / "release" / "robosoc"


def test_read_log_round_trip(demo_log):
    path, summary = demo_log
    log = robosoc.read_log(path)
    assert summary["frames"] == 600
    assert len(log.frames) == summary["frames"]
    assert log.frames["frame"].tolist() == list(range(600))
    assert log.recovery is None
    assert log.metadata["seed"] == 7 and log.metadata["home_team"] == "chaser"
    last = log.frames.iloc[-1]
    assert (last["score_home"], last["score_away"]) == (summary["score"]["home"], summary["score"]["away"])
    # Every referee event of the summary is in the events table, in order.
    assert log.events["kind"].astype(str).tolist() == [e["kind"] for e in summary["events"]]
    truth = log.positions("truth")
    assert len(truth) == 600 * 7  # six robots and the ball every frame
    assert set(truth["object"].astype(str)) == {"robot", "ball"}
    ball = truth[truth["object"] == "ball"]
    assert ball["theta"].isna().all() and (ball["id"] == -1).all()
    robots = truth[truth["object"] == "robot"]
    assert robots["theta"].between(-np.pi, np.pi).all()
    assert len(log.commands) == 600 * 6
    assert set(log.commands["team"].astype(str)) == {"home", "away"}
    assert (log.commands[["wheel_left", "wheel_right"]].abs() <= 1.6 + 1e-9).all().all()


@pytest.mark.skipif(not BINARY.exists(), reason="no release binary (cargo build --release) to compare with")
def test_read_log_matches_the_csv_export(demo_log, tmp_path):
    path, _ = demo_log
    subprocess.run([str(BINARY), "export", str(path), "--csv", str(tmp_path)], check=True)
    import pandas as pd

    csv = pd.read_csv(tmp_path / "truth.csv")
    log = robosoc.read_log(path).positions("truth")
    assert len(csv) == len(log)
    assert np.allclose(csv["x"].to_numpy(), log["x"].to_numpy(), rtol=0, atol=1e-12)
    assert np.allclose(csv["vy"].to_numpy(), log["vy"].to_numpy(), rtol=0, atol=1e-12)


def test_stats_from_python(demo_log):
    path, _ = demo_log
    report = robosoc.stats(path, source="truth")
    assert len(report["robots"]) == 6
    table = robosoc.stats(path, source="truth", as_frame=True)
    assert len(table) == 6
    if BINARY.exists():
        out = subprocess.run(
            [str(BINARY), "stats", str(path), "--source", "truth", "--json"],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        assert json.loads(out) == report


def test_a_broken_log_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not a log at all")
    with pytest.raises(ValueError):
        robosoc.read_log(bad)
    with pytest.raises(RuntimeError):
        robosoc.read_log(tmp_path / "missing.mcap")
