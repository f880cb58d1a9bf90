#!/usr/bin/env python3
"""Teach one robot to push the ball towards the opponent goal, and plot its learning curve.

PPO (Stable-Baselines3, or its JAX twin SBX when torch is not installed) on robosoc/VSS-v0
with rSoccer's reward: the ball-potential gradient rewards moving the ball towards the goal,
move-to-ball rewards approaching it, a goal is +10. The other robots stand still
(``opponent="idle", teammates="idle"``), so the curve shows the pushing skill alone; change
them to ``"ou"`` or ``"chaser"`` for harder practice.

    pip install "./python[example]"        # stable-baselines3 + matplotlib (or: pip install sbx-rl)
    python3 examples/python/train_push.py --steps 300000 --out push.png

Each point of the curve is the mean over the last 20 episodes of the return and of the ball
progress term (the sum of the ball-gradient rewards), against training steps.
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import robosoc  # noqa: F401  (registers robosoc/VSS-v0)


def make_env(seed: int):
    def thunk():
        env = gymnasium.make(
            "robosoc/VSS-v0",
            opponent="idle",
            teammates="idle",
            frame_skip=3,  # a decision every 50 ms, like rSoccer's 40 Hz
            max_steps=400,  # 20 s episodes
        )
        env = ProgressLogger(env)
        env.reset(seed=seed)
        return env

    return thunk


class ProgressLogger(gymnasium.Wrapper):
    """Records each episode's return and ball-progress total."""

    episodes: list = []

    def reset(self, **kw):
        self._ret = 0.0
        return self.env.reset(**kw)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self._ret += r
        if term or trunc:
            ProgressLogger.episodes.append(
                (self._ret, info["reward_totals"]["ball_grad"], info["goal"])
            )
        return obs, r, term, trunc, info


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=300_000)
    p.add_argument("--envs", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="push.png", help="the learning curve (PNG)")
    a = p.parse_args()
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.vec_env import DummyVecEnv
    except ImportError:
        from sbx import PPO
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.vec_env import DummyVecEnv

    curve = []

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            eps = ProgressLogger.episodes
            if eps and self.num_timesteps % 2048 < a.envs:
                last = np.array(eps[-20:])
                curve.append((self.num_timesteps, last[:, 0].mean(), last[:, 1].mean(), (last[:, 2] > 0).mean()))
            return True

    venv = DummyVecEnv([make_env(a.seed + k) for k in range(a.envs)])
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=512, learning_rate=3e-4, gamma=0.99, seed=a.seed, verbose=0)
    model.learn(total_timesteps=a.steps, callback=Curve())

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = np.array(curve)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    ax[0].plot(c[:, 0], c[:, 1])
    ax[0].set(xlabel="training steps", ylabel="episode return (mean of 20)", title="return")
    ax[1].plot(c[:, 0], c[:, 2], label="ball progress term")
    ax[1].plot(c[:, 0], 10 * c[:, 3], label="10 × goal rate")
    ax[1].set(xlabel="training steps", title="pushing the ball towards the goal")
    ax[1].legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"{a.out}: {len(ProgressLogger.episodes)} episodes; last 20: return {c[-1, 1]:.2f}, "
          f"ball progress {c[-1, 2]:.2f}, goal rate {c[-1, 3]:.2f} (first: {c[0, 1]:.2f}, {c[0, 2]:.2f})")


if __name__ == "__main__":
    main()
