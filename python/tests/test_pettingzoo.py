"""The multi-agent environment against PettingZoo's own API and seed tests."""

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from robosoc.pettingzoo import VSSParallelEnv, parallel_env


def test_pettingzoo_parallel_api_test_passes():
    parallel_api_test(VSSParallelEnv(max_steps=300), num_cycles=400)


def test_pettingzoo_seed_test_passes():
    parallel_seed_test(lambda: parallel_env(max_steps=200))


def test_every_agent_sees_its_own_team_frame():
    env = VSSParallelEnv()
    obs, _ = env.reset(seed=2)
    assert env.agents == ["home_0", "home_1", "home_2", "away_0", "away_1", "away_2"]
    # The away team attacks -x in world terms, +x in its own frame: the ball is mirrored.
    assert obs["away_0"][:4] == pytest.approx(-obs["home_0"][:4], abs=1e-6)
    # Each agent comes first in its own observation: home_1's own block is home_0's second.
    assert obs["home_1"][4:11] == pytest.approx(obs["home_0"][11:18], abs=1e-6)
    # away_0's own block is home_0's view of away_0 (x, y, vx, vy, ω), mirrored in x and y.
    mine = obs["away_0"][[4, 5, 8, 9]]
    seen = obs["home_0"][[25, 26, 27, 28]]
    assert mine == pytest.approx(-seen, abs=1e-6)


def test_rewards_are_per_agent_and_a_goal_ends_everyone():
    env = VSSParallelEnv()
    env.reset(seed=3)
    rust = env.rust
    for k, team in enumerate(["home"] * 3 + ["away"] * 3):
        rust.place_robot(team, k % 3, -0.5, -0.5 + 0.2 * k, 0.0)
    rust.place_ball(0.6, 0.0, 1.2, 0.0)
    still = {a: np.zeros(2, np.float32) for a in env.agents}
    for _ in range(120):
        obs, rew, term, trunc, info = env.step(still)
        if any(term.values()):
            break
    assert all(term.values()) and env.agents == []
    assert rew["home_0"] == pytest.approx(10.0) and rew["away_2"] == pytest.approx(-10.0)
