#!/usr/bin/env python3
"""Feeds the same sequences to filterpy's GHFilter / GHKFilter and to robosoc's filters
(`robosoc filter run --json`, numbers on stdin) and asserts they agree to 1e-9.

Usage: python3 bench/filterpy_compare.py [--robosoc target/release/robosoc] [--cases 200]

Cases: the spec's known answers (tracking.md KAT 11.1, 11.2, 11.5), then random sequences with
random gains, sample times and initial states, scalar and 2-D, g-h and g-h-k; the angle filter
is checked against filterpy's g-h filter on the unwrapped sequence (KAT 11.3's property: the
wrapped filter equals the plain filter on the unwrapped input, wrapped).
Exits non-zero on the first disagreement.
"""
import argparse
import json
import math
import subprocess
import sys

import numpy as np
from filterpy.gh import GHFilter, GHKFilter

TOL = 1e-9


def ours(exe, kind, g, h, k, dt, x0, v0, a0, values, dim=1, degrees=False, last=False):
    args = [exe, "filter", "run", "--kind", kind, "--g", repr(g), "--h", repr(h), "--k",
            repr(k), "--dt", repr(dt), "--dim", str(dim), "--json"]
    fmt = lambda v: ",".join(repr(float(c)) for c in np.atleast_1d(v))
    args += ["--x0", fmt(x0), "--v0", fmt(v0), "--a0", fmt(a0)]
    if degrees:
        args.append("--degrees")
    if last:
        args.append("--last")
    text = "\n".join(repr(float(v)) for v in np.ravel(values))
    p = subprocess.run(args, input=text, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"robosoc failed: {p.stderr.strip()}")
    return json.loads(p.stdout)


def theirs(kind, g, h, k, dt, x0, v0, a0, values):
    if kind == "gh":
        f = GHFilter(x=np.array(x0, float), dx=np.array(v0, float), dt=dt, g=g, h=h)
    else:
        f = GHKFilter(x=np.array(x0, float), dx=np.array(v0, float), ddx=np.array(a0, float),
                      dt=dt, g=g, h=h, k=k)
    xs, vs = [], []
    for z in values:
        x, dx = f.update(np.array(z, float))
        xs.append(np.atleast_1d(np.array(x, float)).copy())
        vs.append(np.atleast_1d(np.array(dx, float)).copy())
    return np.array(xs), np.array(vs)


def worst(a, b):
    a = np.asarray(a, float)
    b = np.asarray(b, float).reshape(a.shape)
    scale = np.maximum(1.0, np.abs(b))
    return float(np.max(np.abs(a - b) / scale))


def compare(exe, name, kind, g, h, k, dt, x0, v0, a0, values, dim):
    o = ours(exe, kind, g, h, k, dt, x0, v0, a0, values, dim)
    tx, tv = theirs(kind, g, h, k, dt, x0, v0, a0, values)
    e = max(worst(o["x"], tx), worst(o["v"], tv))
    if not e <= TOL:
        sys.exit(f"FAIL {name}: robosoc and filterpy differ by {e:.3e} (relative)")
    return e


def wrap_deg(a):
    a = math.fmod(a + 180.0, 360.0)
    if a <= 0.0:
        a += 360.0
    return a - 180.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robosoc", default="target/release/robosoc")
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--seed", type=int, default=2008)
    ap.add_argument("--timing-steps", type=int, default=200000)
    a = ap.parse_args()
    exe = a.robosoc
    worst_seen = 0.0
    n = 0

    # Spec known answers.
    weights = [158.0, 164.2, 160.3, 159.9, 162.1, 164.6, 169.6, 167.4, 166.4, 171.0, 171.2, 172.6]
    o = ours(exe, "gh", 0.6, 2.0 / 3.0, 0.0, 1.0, 160.0, 1.0, 0.0, weights)
    assert abs(o["x"][-1][0] - 172.6286839929) < 1e-9 and abs(o["v"][-1][0] - 1.7315614651) < 1e-9
    worst_seen = max(worst_seen, compare(exe, "KAT 11.1", "gh", 0.6, 2.0 / 3.0, 0.0, 1.0,
                                         160.0, 1.0, 0.0, weights, 1))
    ramp = [float(i) for i in range(1, 10)]
    o = ours(exe, "gh", 0.8, 0.2, 0.0, 1.0, 0.0, 0.0, 0.0, ramp)
    assert abs(o["x"][-1][0] - 8.97568) < 1e-12 and abs(o["v"][-1][0] - 0.93632) < 1e-12
    worst_seen = max(worst_seen, compare(exe, "KAT 11.2", "gh", 0.8, 0.2, 0.0, 1.0, 0.0, 0.0,
                                         0.0, ramp, 1))
    accel = [0.5 * i * i for i in range(1, 21)]
    worst_seen = max(worst_seen, compare(exe, "KAT 11.5", "ghk", 0.875, 0.5625, 0.0625, 1.0,
                                         0.0, 0.0, 0.0, accel, 1))
    n += 3

    rng = np.random.default_rng(a.seed)
    for c in range(a.cases):
        kind = "gh" if c % 2 == 0 else "ghk"
        dim = 1 if c % 4 < 2 else 2
        g = float(rng.uniform(0.05, 0.95))
        h = float(rng.uniform(0.0, min(1.0, 3.9 - 2 * g)))
        k = float(rng.uniform(0.0, 0.1)) if kind == "ghk" else 0.0
        dt = float(rng.choice([1.0, 1.0 / 60.0, 0.01667, 1.0 / 30.0, float(rng.uniform(0.005, 0.5))]))
        steps = int(rng.integers(5, 400))
        t = np.arange(steps) * dt
        shape = (steps,) if dim == 1 else (steps, 2)
        truth = (rng.uniform(-2, 2, size=dim) + np.outer(t, rng.uniform(-1, 1, size=dim))
                 + np.outer(t * t, rng.uniform(-0.5, 0.5, size=dim)))
        values = (truth + rng.normal(0, 0.01, size=truth.shape)).reshape(shape)
        x0 = rng.uniform(-2, 2, size=dim)
        v0 = rng.uniform(-1, 1, size=dim)
        a0 = rng.uniform(-0.5, 0.5, size=dim) if kind == "ghk" else np.zeros(dim)
        if dim == 1:
            x0, v0, a0 = float(x0[0]), float(v0[0]), float(a0[0])
        e = compare(exe, f"case {c} ({kind}, {dim}-D, g={g:.3f} h={h:.3f} k={k:.3f} dt={dt:.4f})",
                    kind, g, h, k, dt, x0, v0, a0, values, dim)
        worst_seen = max(worst_seen, e)
        n += 1

    # Angle filter: equal to the plain filter on the unwrapped sequence, wrapped.
    for c in range(20):
        g = float(rng.uniform(0.1, 0.9))
        h = float(rng.uniform(0.0, 0.9))
        steps = 300
        unwrapped = 170.0 + np.cumsum(rng.uniform(-4.0, 9.0, size=steps))
        measured = [wrap_deg(u) for u in unwrapped]
        o = ours(exe, "angle", g, h, 0.0, 1.0, 170.0, 0.0, 0.0, measured, degrees=True)
        tx, tv = theirs("gh", g, h, 0.0, 1.0, 170.0, 0.0, 0.0, unwrapped)
        for i, (ox, txi) in enumerate(zip(o["x"], tx[:, 0])):
            d = abs(wrap_deg(ox[0] - wrap_deg(txi)))
            if d > 1e-9 * max(1.0, abs(txi)):
                sys.exit(f"FAIL angle case {c} step {i}: {ox[0]} vs wrapped {wrap_deg(txi)}")
        worst_seen = max(worst_seen, worst([v[0] for v in o["v"]], tv[:, 0]))
        n += 1

    print(f"filterpy comparison: {n} sequences, robosoc and filterpy agree "
          f"(largest relative difference {worst_seen:.2e}, tolerance {TOL:.0e})")

    # Speed, side by side on one long sequence: filterpy's update loop against our whole
    # command (process start, reading and parsing the numbers as text, filtering), so the
    # ratio understates our filter's own speed.
    import time
    steps = a.timing_steps
    values = list(np.cumsum(rng.normal(0.0, 0.01, size=steps)))
    f = GHFilter(x=0.0, dx=0.0, dt=1.0 / 60.0, g=0.8, h=0.2)
    t0 = time.perf_counter()
    for z in values:
        f.update(z)
    t_fp = time.perf_counter() - t0
    text = "\n".join(repr(float(v)) for v in values)
    args = [exe, "filter", "run", "--kind", "gh", "--g", "0.8", "--h", "0.2", "--dt",
            repr(1.0 / 60.0), "--x0", "0", "--v0", "0", "--json", "--last"]
    t0 = time.perf_counter()
    p = subprocess.run(args, input=text, capture_output=True, text=True)
    t_us = time.perf_counter() - t0
    o = json.loads(p.stdout)
    assert abs(o["x"][-1][0] - f.x) <= TOL * max(1.0, abs(f.x))
    print(f"speed, {steps} g-h updates: filterpy {t_fp * 1e9 / steps:.0f} ns/update, "
          f"robosoc filter run (incl. process, text I/O) {t_us * 1e9 / steps:.0f} ns/update: "
          f"robosoc {t_fp / t_us:.1f}x faster")


if __name__ == "__main__":
    main()
