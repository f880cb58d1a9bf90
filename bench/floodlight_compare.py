#!/usr/bin/env python3
"""Side-by-side check of `robosoc stats` against floodlight (PyPI `floodlight`).

On the same positions — the real Metrica Sports EPTS sample imported with `robosoc import epts`
and a simulated robosoc match — both tools compute each player's distance travelled and top
speed with the same differentiation (central difference over one frame either side, no speed
gate). They must agree within 1 %. A long simulated log then times both: robosoc's whole
`stats` command (reading the log included) against floodlight's models on arrays already in
memory.

    python3 bench/floodlight_compare.py --robosoc target/release/robosoc [--shared ../shared]
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from floodlight import XY
from floodlight.models.kinematics import DistanceModel, VelocityModel


def run(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed: {out.stderr.strip()}")
    return out.stdout


# robosoc_log::positions::PLACEMENT_GAP: frames left out from a repositioned frame on.
PLACEMENT_GAP = 10


def positions(robosoc, log, tmp):
    """Per player (team, id) → array (frames, 2) of tracked positions, NaN where unseen."""
    out = os.path.join(tmp, os.path.basename(log) + "-csv")
    run([robosoc, "export", log, "--csv", out])
    rows = {}
    frames = 0
    with open(os.path.join(out, "tracked.csv")) as f:
        header = f.readline().strip().split(",")
        col = {name: i for i, name in enumerate(header)}
        for line in f:
            c = line.rstrip("\n").split(",")
            if c[col["object"]] != "robot" or c[col["visible"]] != "1":
                continue
            frame = int(c[col["frame"]])
            frames = max(frames, frame + 1)
            key = (c[col["team"]], int(c[col["id"]]))
            rows.setdefault(key, []).append((frame, float(c[col["x"]]), float(c[col["y"]])))
    # robosoc leaves out the frames from each hand placement on (PLACEMENT_GAP of them, the
    # log's `repositioned` marks): give floodlight the same positions.
    blank = set()
    moved = os.path.join(out, "repositioned.csv")
    if os.path.exists(moved):
        with open(moved) as f:
            f.readline()
            until = -1
            for line in f:
                r = int(line)
                until = max(until, r + PLACEMENT_GAP)
                blank.update(range(r, until))
    series = {}
    for key, pts in rows.items():
        a = np.full((frames, 2), np.nan)
        for frame, x, y in pts:
            if frame not in blank:
                a[frame] = (x, y)
        series[key] = a
    return series


def timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def positions_pandas(csv_path):
    """The same arrays as positions(), read with pandas (what a floodlight user would do)."""
    import pandas as pd
    d = pd.read_csv(csv_path, usecols=["frame", "object", "team", "id", "x", "y", "visible"])
    d = d[(d["object"] == "robot") & (d["visible"] == 1)]
    frames = int(d["frame"].max()) + 1
    series = {}
    for (team, rid), g in d.groupby(["team", "id"]):
        arr = np.full((frames, 2), np.nan)
        arr[g["frame"].to_numpy()] = g[["x", "y"]].to_numpy()
        series[(team, int(rid))] = arr
    return series


def floodlight_stats(series, rate):
    """floodlight's distance and top speed per player (central differences), run on each
    stretch of consecutive frames. Frames next to a gap in the recording are left out, as
    robosoc leaves out every frame whose difference span touches missing data."""
    out = {}
    for key, a in series.items():
        n = len(a)
        seen = ~np.isnan(a).any(axis=1)
        d_total, v_max = 0.0, 0.0
        i = 0
        while i < n:
            if not seen[i]:
                i += 1
                continue
            j = i
            while j < n and seen[j]:
                j += 1
            if j - i >= 3:
                xy = XY(a[i:j].copy(), framerate=rate)
                dm = DistanceModel()
                dm.fit(xy, difference="central")
                d = dm.distance_covered().property[:, 0]
                vm = VelocityModel()
                vm.fit(xy, difference="central")
                v = vm.velocity().property[:, 0]
                # Also the recording's first and last frames: there floodlight differences
                # one frame and robosoc two (the spec's even span); both are left out.
                lo, hi = 1, len(d) - 1
                d_total += float(np.sum(d[lo:hi]))
                v_max = max(v_max, float(np.max(v[lo:hi])))
            i = j
        out[key] = (d_total, v_max)
    return out


def robosoc_stats(robosoc, log, frames=None):
    window = ["--from", "1", "--to", str(frames - 1)] if frames else []
    r = json.loads(
        run([robosoc, "stats", log, "--json", "--smoothing", "centred:1", "--v-min", "0"] + window)
    )
    return {(x["team"], x["id"]): (x["distance_m"], x["max_speed"]) for x in r["robots"]}


def compare(name, robosoc, log, rate, tmp):
    series = positions(robosoc, log, tmp)
    # floodlight carries NaN through its differences and counts every jump as distance, while
    # robosoc drops jumps faster than its plausibility limit (set-piece placements in the
    # simulator, identity switches in real tracking). Compare on the players whose data have
    # neither, so both tools see the same positions.
    limit = 12.0 if rate < 50 else 3.0

    def clean(a):
        step = np.hypot(*np.diff(a, axis=0).T) * rate
        if np.isnan(step).all():
            return False
        return np.nanmax(step) <= limit and not np.isnan(a[0]).any()
    complete = {k: a for k, a in series.items() if clean(a)}
    fl = floodlight_stats(complete, rate)
    frames = len(next(iter(series.values())))
    rs = robosoc_stats(robosoc, log, frames)
    worst = 0.0
    for key in sorted(complete):
        d_fl, v_fl = fl[key]
        d_rs, v_rs = rs[key]
        if d_fl > 0.05:
            worst = max(worst, abs(d_rs - d_fl) / d_fl)
        if v_fl > 0.05:
            worst = max(worst, abs(v_rs - v_fl) / v_fl)
    print(
        f"{name}: {len(complete)} of {len(series)} players without jumps; "
        f"distance and top speed agree within {100 * worst:.3f} % (tolerance 1 %)"
    )
    if not complete:
        sys.exit(f"{name}: no player to compare")
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robosoc", default="target/release/robosoc")
    ap.add_argument(
        "--shared",
        default=os.environ.get(
            "ROBOSOC_SHARED", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "shared")
        ),
    )
    ap.add_argument("--long-minutes", type=float, default=10.0)
    a = ap.parse_args()
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(a.shared, "data", "tracking")
        txt = os.path.join(data, "metrica_epts_tracking.txt")
        if os.path.exists(txt):
            log = os.path.join(tmp, "metrica.mcap")
            run([a.robosoc, "import", "epts", txt, "--meta",
                 os.path.join(data, "metrica_epts_metadata.xml"), "--out", log])
            worst = max(worst, compare("Metrica EPTS sample (real)", a.robosoc, log, 25.0, tmp))
        else:
            print(f"skipping the Metrica sample: {txt} not found")
        log = os.path.join(tmp, "sim.mcap")
        run([a.robosoc, "match", "--seed", "3", "--duration", "60", "--log", log])
        worst = max(worst, compare("simulated match, 60 s", a.robosoc, log, 60.0, tmp))

        # Speed on a long log.
        secs = a.long_minutes * 60
        log = os.path.join(tmp, "long.mcap")
        cfg = os.path.join(tmp, "long.toml")
        with open(cfg, "w") as f:
            # Two halves of half the length each, so the referee does not blow full time early.
            f.write(f"[referee]\nhalf_duration = {secs / 2}\n")
        run([a.robosoc, "match", "--seed", "5", "--config", cfg, "--log", log])
        series = positions(a.robosoc, log, tmp)
        csv_path = os.path.join(tmp, "long.mcap-csv", "tracked.csv")
        t0 = time.perf_counter()
        floodlight_stats(series, 60.0)
        t_fl = time.perf_counter() - t0
        # floodlight's whole job from a file: read the same tracked positions (CSV, pandas — a
        # floodlight dependency), build the per-player arrays, run the models.
        t0 = time.perf_counter()
        floodlight_stats(positions_pandas(csv_path), 60.0)
        t_fl_file = time.perf_counter() - t0
        t_rs = min(timed(lambda: robosoc_stats(a.robosoc, log)) for _ in range(3))
        print(
            f"{a.long_minutes:g}-minute log, {len(series)} robots: robosoc stats {t_rs:.3f} s "
            f"(whole command: process start, log read, every statistic); floodlight "
            f"{t_fl_file:.3f} s from the CSV file ({t_fl_file / t_rs:.1f}x robosoc's time), "
            f"{t_fl:.3f} s for its two models alone on arrays in memory "
            f"({t_fl / t_rs:.2f}x robosoc's time)"
        )
    if worst > 0.01:
        sys.exit(f"robosoc and floodlight disagree by {100 * worst:.2f} % (> 1 %)")


if __name__ == "__main__":
    main()
