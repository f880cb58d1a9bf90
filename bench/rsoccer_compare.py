#!/usr/bin/env python3
"""robosoc's Python environments side by side with rSoccer's, in one process.

1. Steps per second of ``robosoc/VSS-v0`` and of rsoccer-gym's ``VSS-v0`` on one core, with
   the same pre-drawn random actions (both reset when an episode ends); the ratio, per step
   and per simulated second (rSoccer's step is 25 ms, robosoc's one 1/60 s frame).
2. The vector environment's throughput from 1 to N threads (N environments per thread), and
   its efficiency against linear scaling.
3. A Ray tournament's throughput on this machine (whole matches per second).

rsoccer-gym and Ray are optional: without them their lines say so and the rest runs.

Usage: python3 bench/rsoccer_compare.py [--steps 20000] [--threads 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np


def run_env(env, actions, seed=0):
    env.reset(seed=seed)
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return time.perf_counter() - t0


def robosoc_single(actions, repeats):
    import gymnasium
    import robosoc  # noqa: F401

    env = gymnasium.make("robosoc/VSS-v0")
    best = min(run_env(env, actions) for _ in range(repeats))
    return len(actions) / best, env.unwrapped.rust.step_dt


def rsoccer_single(actions, repeats):
    try:
        import gymnasium
        import rsoccer_gym  # noqa: F401
    except ImportError as e:
        return None, f"rsoccer-gym not installed ({e}); pip install rsoccer-gym"
    env = gymnasium.make("VSS-v0")
    best = min(run_env(env, actions) for _ in range(repeats))
    return len(actions) / best, 0.025


def vector_scaling(max_threads, steps, per_thread=4):
    from robosoc.vector import VSSVectorEnv

    out = []
    for t in range(1, max_threads + 1):
        n = per_thread * t
        v = VSSVectorEnv(num_envs=n, threads=t)
        v.reset(seed=0)
        rng = np.random.default_rng(0)
        acts = rng.uniform(-1, 1, size=(64, n, 2)).astype(np.float32)
        rounds = max(1, steps // n)
        t0 = time.perf_counter()
        for k in range(rounds):
            v.step(acts[k % 64])
        dt = time.perf_counter() - t0
        out.append({"threads": t, "envs": n, "steps_per_s": rounds * n / dt})
    base = out[0]["steps_per_s"]
    for row in out:
        row["efficiency"] = row["steps_per_s"] / (base * row["threads"])
    return out


def ray_throughput(cpus, matches, half_duration):
    try:
        import ray
        from robosoc import ray as rray
    except ImportError as e:
        return {"error": f"Ray not installed ({e}); pip install 'ray[tune]'"}
    import robosoc

    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    try:
        match = {"half_duration": half_duration, "halves": 1}
        seeds = range(matches // 2)
        rray.tournament(["chaser"], opponents=["idle"], seeds=range(2), match=match)  # warm-up
        t0 = time.perf_counter()
        table = rray.tournament(["stbc", "chaser"], opponents=["chaser"], seeds=seeds, match=match)
        dt = time.perf_counter() - t0
        t1 = time.perf_counter()
        for s in range(2):
            robosoc.play_match(home="stbc", away="chaser", seed=s, **match)
        serial = (time.perf_counter() - t1) / 2
    finally:
        ray.shutdown()
    n = len(table)
    return {
        "cpus": cpus,
        "matches": n,
        "simulated_s_per_match": half_duration,
        "wall_s": dt,
        "matches_per_s": n / dt,
        "simulated_minutes_per_s": n * half_duration / 60 / dt,
        "serial_s_per_match": serial,
        "speedup_vs_serial": serial * n / dt,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=20000, help="steps per single-env run")
    p.add_argument("--repeats", type=int, default=3, help="runs of each, the best counts")
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--ray-matches", type=int, default=16)
    p.add_argument("--ray-half", type=float, default=60.0, help="simulated seconds per Ray match")
    p.add_argument("--json", help="also write the figures here")
    a = p.parse_args()

    rng = np.random.default_rng(42)
    actions = rng.uniform(-1, 1, size=(a.steps, 2)).astype(np.float32)
    ours, our_dt = robosoc_single(actions, a.repeats)
    theirs, their_dt = rsoccer_single(actions, a.repeats)
    result = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.system()}",
        "date": time.strftime("%Y-%m-%d"),
        "robosoc_steps_per_s": ours,
        "robosoc_step_s": our_dt,
    }
    print(f"robosoc/VSS-v0   {ours:10.0f} steps/s  ({ours * our_dt:7.1f}× real time, one core)")
    if theirs is None:
        print(f"rsoccer VSS-v0   {'-':>10}          {their_dt}")
        result["rsoccer"] = their_dt
    else:
        print(f"rsoccer VSS-v0   {theirs:10.0f} steps/s  ({theirs * their_dt:7.1f}× real time)")
        result.update(
            rsoccer_steps_per_s=theirs,
            rsoccer_step_s=their_dt,
            ratio_steps=ours / theirs,
            ratio_simulated_time=ours * our_dt / (theirs * their_dt),
        )
        print(
            f"ratio            {ours / theirs:10.1f}× per step, "
            f"{ours * our_dt / (theirs * their_dt):.1f}× per simulated second"
        )
    scaling = vector_scaling(a.threads, a.steps)
    result["vector"] = scaling
    for row in scaling:
        print(
            f"vector env  {row['threads']} thread(s) × {row['envs']:2d} envs: "
            f"{row['steps_per_s']:9.0f} steps/s, {100 * row['efficiency']:5.1f} % of linear"
        )
    r = ray_throughput(a.threads, a.ray_matches, a.ray_half)
    result["ray"] = r
    if "error" in r:
        print(f"ray tournament   {r['error']}")
    else:
        print(
            f"ray tournament   {r['matches']} matches of {a.ray_half:.0f} s on {r['cpus']} CPUs: "
            f"{r['matches_per_s']:.2f} matches/s ({r['simulated_minutes_per_s']:.1f} simulated min/s), "
            f"{r['speedup_vs_serial']:.2f}× one process"
        )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
