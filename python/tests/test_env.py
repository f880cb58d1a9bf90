"""robosoc/VSS-v0 and robosoc/VSSTeam-v0: Gymnasium's checker, rSoccer's layout, the reward
terms with known answers, seeded determinism and clear errors."""

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robosoc  # noqa: F401  (registers the environments)
from robosoc.envs import VSSEnv, VSSTeamEnv


def park_robots(env, x=-0.55):
    """Every robot on a line far from the ball's path, still."""
    rust = env.rust
    k = 0
    for team in ("home", "away"):
        for n in range(rust.team_size):
            rust.place_robot(team, n, x, -0.5 + 0.2 * k, 0.0)
            k += 1


def test_gymnasium_checker_passes_for_both_environments():
    for env_id in ("robosoc/VSS-v0", "robosoc/VSSTeam-v0"):
        env = gymnasium.make(env_id, render_mode="rgb_array")
        check_env(env.unwrapped)
        frame = env.unwrapped.render()
        assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
        env.close()


def test_spaces_follow_rsoccer_vss_v0():
    env = gymnasium.make("robosoc/VSS-v0")
    assert env.observation_space.shape == (40,)
    assert env.action_space.shape == (2,)
    assert env.observation_space.high[0] == pytest.approx(1.2)
    assert env.spec.max_episode_steps == 1800
    team = VSSTeamEnv()
    assert team.observation_space.shape == (40,) and team.action_space.shape == (6,)
    five = VSSEnv(field="vsss-5v5")
    assert five.observation_space.shape == (4 + 7 * 5 + 5 * 5,)


def test_the_observation_is_the_state_normalised_in_rsoccers_order():
    env = VSSEnv()
    obs, _ = env.reset(seed=3)
    s = env.rust.state()
    pos, v, w = env.rust.norms
    clip = lambda x: max(-1.2, min(1.2, x))
    bx, by, bvx, bvy = s["ball"]
    assert obs[:4] == pytest.approx([clip(bx / pos), clip(by / pos), clip(bvx / v), clip(bvy / v)], abs=1e-6)
    robots = {(t, n): r for (t, n, *r) in s["robots"]}
    for i in range(3):
        x, y, th, vx, vy, om = robots[("home", i)]
        want = [x / pos, y / pos, math.sin(th), math.cos(th), vx / v, vy / v, om / w]
        assert obs[4 + 7 * i : 11 + 7 * i] == pytest.approx([clip(u) for u in want], abs=1e-6)
        x, y, th, vx, vy, om = robots[("away", i)]
        want = [x / pos, y / pos, vx / v, vy / v, om / w]
        assert obs[25 + 5 * i : 30 + 5 * i] == pytest.approx([clip(u) for u in want], abs=1e-6)
    # rSoccer's VSS field: the larger of 0.65 and 0.75 + the 0.15 m goal area.
    assert pos == pytest.approx(0.9)


def test_seeded_episodes_repeat_exactly_and_other_seeds_differ():
    def run(seed, steps=300):
        env = VSSEnv(opponent="chaser")
        env.action_space.seed(11)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(steps):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(np.append(obs, r))
            if term or trunc:
                obs, _ = env.reset()
        return np.concatenate(out)

    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_goal_scored_is_plus_ten_and_ends_the_episode():
    env = VSSEnv(opponent="idle", teammates="idle")
    env.reset(seed=1)
    park_robots(env)
    env.rust.place_ball(0.6, 0.0, 1.2, 0.0)
    for _ in range(120):
        obs, r, term, trunc, info = env.step(np.zeros(2, np.float32))
        if term:
            break
    assert term and not trunc
    assert r == pytest.approx(10.0)
    assert info["goal"] == 1 and "goal" in info["events"]
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros(2, np.float32))


def test_a_goal_conceded_is_minus_ten():
    env = VSSEnv(opponent="idle", teammates="idle")
    env.reset(seed=2)
    park_robots(env, x=0.55)
    env.rust.place_ball(-0.6, 0.0, -1.2, 0.0)
    for _ in range(120):
        _, r, term, _, info = env.step(np.zeros(2, np.float32))
        if term:
            break
    assert term and r == pytest.approx(-10.0) and info["goal"] == -1


def rsoccer_potential(x, y, length=1.5, goal_depth=0.1):
    half = length / 2 + goal_depth
    dx_d, dx_a, dy = (half + x) * 100, (half - x) * 100, y * 100
    return ((-math.sqrt(dx_a**2 + 2 * dy**2) + math.sqrt(dx_d**2 + 2 * dy**2)) / (length * 100) - 1) / 2


def test_the_ball_gradient_term_is_rsoccers_formula():
    env = VSSEnv(opponent="idle", teammates="idle")
    env.reset(seed=4)
    park_robots(env)
    env.rust.place_ball(-0.2, 0.1, 0.8, 0.0)
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert info["reward_terms"]["ball_grad"] == 0.0  # no previous potential on the first step
    before = env.rust.state()["ball"]
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    after = env.rust.state()["ball"]
    dt = env.rust.step_dt
    grad = (rsoccer_potential(after[0], after[1]) - rsoccer_potential(before[0], before[1])) * 3 / dt
    want = 0.8 * max(-5.0, min(5.0, grad))
    assert want > 0  # rolling towards the opponent goal
    assert info["reward_terms"]["ball_grad"] == pytest.approx(want, rel=1e-9)


def test_move_and_energy_terms():
    env = VSSEnv(opponent="idle", teammates="idle")
    env.reset(seed=5)
    park_robots(env, x=0.6)
    env.rust.place_robot("home", 0, -0.4, 0.0, 0.0)
    env.rust.place_ball(0.2, 0.0)
    for _ in range(20):
        _, _, _, _, info = env.step(np.array([0.5, 0.5], np.float32))
    half = info["reward_terms"]
    assert half["move"] > 0  # driving at the ball
    _, _, _, _, info = env.step(np.array([1.0, 1.0], np.float32))
    full = info["reward_terms"]
    # Energy: minus both wheels' speeds in rad/s: twice the command, twice the penalty.
    assert full["energy"] == pytest.approx(2 * half["energy"], rel=1e-9)
    assert full["energy"] < 0
    for _ in range(15):  # a quarter of a second: reversing, not yet at the wall behind it
        _, _, _, _, info = env.step(np.array([-1.0, -1.0], np.float32))
    assert info["reward_terms"]["move"] < 0  # backing away


def test_profiles_rules_and_opponents_are_selectable():
    thesis, firasim = VSSEnv(robot="thesis"), VSSEnv(robot="firasim")
    assert thesis.rust.norms != firasim.rust.norms
    for opponent in robosoc.strategies():
        env = VSSEnv(opponent=opponent, rules="thesis")
        env.reset(seed=0)
        env.step(env.action_space.sample())


def test_bad_settings_and_actions_are_clear_errors():
    with pytest.raises(TypeError, match="unknown setting"):
        VSSEnv(opponnent="chaser")
    with pytest.raises(ValueError, match="rules"):
        VSSEnv(rules="fifa")
    with pytest.raises(ValueError, match="unknown team"):
        VSSEnv(opponent="nobody")
    with pytest.raises(ValueError, match="frame_skip"):
        VSSEnv(frame_skip=0)
    env = VSSEnv()
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="expected 2 action values"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0], np.float32))


def test_the_step_limit_truncates():
    env = VSSEnv(max_steps=10, frame_skip=3)
    env.reset(seed=0)
    for k in range(10):
        _, _, term, trunc, _ = env.step(np.zeros(2, np.float32))
        if term:
            pytest.skip("a random start scored inside ten steps")
    assert trunc and env.rust.steps == 10
    assert env.rust.step_dt == pytest.approx(3 / 60)
