"""Shared fixtures: a short logged match for the log tests."""

import pytest

import robosoc


@pytest.fixture(scope="session")
def demo_log(tmp_path_factory):
    """A 10-second chaser match, logged; returns (path, summary)."""
    path = tmp_path_factory.mktemp("logs") / "demo.mcap"
    summary = robosoc.run_match(home="chaser", away="chaser", seed=7, duration=10.0, log=str(path))
    return path, summary
