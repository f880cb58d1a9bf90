"""The vector environment: Gymnasium's vector API, the same episodes as single environments,
same-step auto-reset."""

import gymnasium
import numpy as np
import pytest

import robosoc  # noqa: F401
from robosoc import _robosoc
from robosoc.envs import env_config
from robosoc.vector import VSSVectorEnv


def test_shapes_and_spaces():
    v = VSSVectorEnv(num_envs=4, threads=2)
    obs, info = v.reset(seed=0)
    assert obs.shape == (4, 40) and obs.dtype == np.float32
    assert v.observation_space.shape == (4, 40) and v.action_space.shape == (4, 2)
    v.action_space.seed(0)
    obs, rew, term, trunc, info = v.step(v.action_space.sample())
    assert obs.shape == (4, 40) and rew.shape == (4,) and term.shape == (4,) and trunc.shape == (4,)
    assert v.threads == 2
    assert v.single_observation_space.contains(obs[0])


def test_each_environment_plays_the_episode_a_single_one_plays():
    seeds = [3, 9, 27]
    v = VSSVectorEnv(num_envs=3, threads=2, max_steps=40)
    v._vec.reset(seeds)
    singles = [_robosoc.Env(env_config("one", max_steps=40)) for _ in seeds]
    want = np.stack([e.reset(s)[0] for e, s in zip(singles, seeds)])
    rng = np.random.default_rng(1)
    for step in range(100):
        a = rng.uniform(-1, 1, size=(3, 2)).astype(np.float32)
        obs, rew, term, trunc, info = v.step(a)
        for k, e in enumerate(singles):
            o, r, t, tr, *_ = e.step(a[k])
            if t or tr:
                assert (term[k] or trunc[k]) and np.array_equal(info["final_obs"][k], o[0])
                o = e.reset(None)
            else:
                assert not (term[k] or trunc[k])
            assert np.array_equal(obs[k], o[0]), f"env {k} step {step}"
            assert rew[k] == pytest.approx(float(r[0]), abs=1e-6)
        if step == 39:
            # 40 steps of the limit: every environment that did not score was truncated and
            # starts again at once.
            assert (term | trunc).all()


def test_make_vec_uses_the_rust_vector_environment():
    v = gymnasium.make_vec("robosoc/VSS-v0", num_envs=2, vectorization_mode="vector_entry_point")
    assert isinstance(v.unwrapped, VSSVectorEnv)
    obs, _ = v.reset(seed=1)
    assert obs.shape == (2, 40)


def test_make_vec_of_the_team_environment_drives_the_team():
    v = gymnasium.make_vec("robosoc/VSSTeam-v0", num_envs=2)
    assert v.single_action_space.shape == (6,)
    v.reset(seed=0)
    v.step(np.zeros((2, 6), np.float32))


def test_the_team_variant_vectorises():
    v = VSSVectorEnv(num_envs=2, controlled="team")
    obs, _ = v.reset(seed=0)
    obs, rew, *_ = v.step(np.zeros((2, 6), np.float32))
    assert obs.shape == (2, 40) and rew.shape == (2,)
    with pytest.raises(ValueError, match="expected 12 action values"):
        v.step(np.zeros((2, 2), np.float32))
