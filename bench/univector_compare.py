#!/usr/bin/env python3
"""robosoc's univector field (`robosoc motion field`, Kim et al.'s hyperbolic-spiral move-to-goal)
side by side with NeonPathPlanning's UnivectorField (PyPI `NeonPathPlanning`, the field a VSSS
team published: phi = theta_pg - n (theta_pr - theta_pg)) on the same grid, target and guide.

The two are different formulations of the same idea, so they are not expected to agree
everywhere; the script reports where they agree (behind the target, along the guide), how far
apart they are elsewhere, and what matters to a robot: following each field from a ring of
start points, how far each arrives from the guide heading and how long the path is.

usage: univector_compare.py --robosoc target/release/robosoc [--n 2.0]
Exit status 1 when robosoc's field fails its own property (any arrival more than 0.35 rad off
the guide, or a start that never arrives).
"""
import argparse
import csv
import io
import math
import statistics
import subprocess
import sys

try:
    from NeonPathPlanning.univector_field import UnivectorField
    from NeonPathPlanning.commons import Point
except ImportError:
    sys.exit("univector_compare: pip install NeonPathPlanning")


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def ours_grid(robosoc, target, guide, step, area):
    out = subprocess.run(
        [robosoc, "motion", "field", "--target", "%g,%g" % target, "--guide", repr(guide),
         "--step", repr(step), "--area", ",".join("%g" % v for v in area)],
        check=True, capture_output=True, text=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    return {(round(float(r["x"]), 6), round(float(r["y"]), 6)): float(r["heading"]) for r in rows}


class Grid:
    """Nearest-point lookup of a field sampled every `step` metres."""

    def __init__(self, table, step, area):
        self.t, self.step, self.area = table, step, area

    def __call__(self, x, y):
        i = round((x - self.area[0]) / self.step)
        j = round((y - self.area[1]) / self.step)
        key = (round(self.area[0] + i * self.step, 6), round(self.area[1] + j * self.step, 6))
        return self.t.get(key)


def follow(field, start, target, step=0.004, limit=3000):
    x, y = start
    length = 0.0
    for _ in range(limit):
        h = field(x, y)
        if h is None:
            return None
        if math.hypot(x - target[0], y - target[1]) < 0.02:
            return h, length
        x += step * math.cos(h)
        y += step * math.sin(h)
        length += step
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robosoc", required=True)
    ap.add_argument("--n", type=float, default=2.0, help="NeonPathPlanning's n")
    a = ap.parse_args()

    target = (0.3, 0.1)
    goal = (0.75, 0.0)
    guide = math.atan2(goal[1] - target[1], goal[0] - target[0])
    area = (-0.75, -0.65, 0.75, 0.65)

    neon = UnivectorField(a.n, rect_size=0)
    neon.set_target(Point(*target), guide, guide_type="a")

    def theirs(x, y):
        return neon.compute(Point(x, y))

    # Headings on a 2.5 cm grid, away from the target itself.
    coarse = ours_grid(a.robosoc, target, guide, 0.025, area)
    diffs = []
    for (x, y), h in coarse.items():
        if math.hypot(x - target[0], y - target[1]) < 0.05:
            continue
        diffs.append(abs(wrap(h - theirs(x, y))))
    diffs.sort()
    med = statistics.median(diffs)
    p90 = diffs[int(0.9 * len(diffs))]
    within = sum(d < math.radians(30) for d in diffs) / len(diffs)

    # Behind the target on the guide line both should point along the guide.
    behind = []
    g = (math.cos(guide), math.sin(guide))
    for k in (0.1, 0.2, 0.3, 0.4):
        p = (target[0] - g[0] * k, target[1] - g[1] * k)
        key = min(coarse, key=lambda q: math.hypot(q[0] - p[0], q[1] - p[1]))
        behind.append((abs(wrap(coarse[key] - guide)), abs(wrap(theirs(*key) - guide))))

    # Following each field from 16 starts 0.4 m from the target.
    fine_step = 0.004
    fine = Grid(ours_grid(a.robosoc, target, guide, fine_step, area), fine_step, area)
    rows, ours_fail = [], False
    for k in range(16):
        ang = k * math.pi / 8
        start = (target[0] + 0.4 * math.cos(ang), target[1] + 0.4 * math.sin(ang))
        if not (area[0] < start[0] < area[2] and area[1] < start[1] < area[3]):
            continue
        o = follow(fine, start, target)
        t = follow(theirs, start, target)
        if o is None or abs(wrap(o[0] - guide)) > 0.35:
            ours_fail = True
        rows.append((math.degrees(ang), o, t))

    print("univector field, robosoc (Kim et al., de 5.37 cm, Kr 4.15 cm) vs NeonPathPlanning (n = %g)" % a.n)
    print("target (%.2f, %.2f), guide %.1f deg (towards the goal)" % (target[0], target[1], math.degrees(guide)))
    print("grid 2.5 cm, %d points: heading difference median %.1f deg, 90th percentile %.1f deg, "
          "%.0f %% within 30 deg" % (len(diffs), math.degrees(med), math.degrees(p90), 100 * within))
    print("behind the target on the guide line (0.1-0.4 m): robosoc %s deg, Neon %s deg off the guide" % (
        ", ".join("%.1f" % math.degrees(b[0]) for b in behind),
        ", ".join("%.1f" % math.degrees(b[1]) for b in behind)))
    print("| start angle | robosoc arrival error (deg) | robosoc path (m) | Neon arrival error (deg) | Neon path (m) |")
    print("|---|---|---|---|---|")
    for ang, o, t in rows:
        fo = ("%.1f" % math.degrees(abs(wrap(o[0] - guide))), "%.3f" % o[1]) if o else ("never", "-")
        ft = ("%.1f" % math.degrees(abs(wrap(t[0] - guide))), "%.3f" % t[1]) if t else ("never", "-")
        print("| %.1f | %s | %s | %s | %s |" % (ang, fo[0], fo[1], ft[0], ft[1]))
    if ours_fail:
        print("univector_compare: FAILED (robosoc's field misses the guide heading)")
        return 1
    print("univector_compare: robosoc's field arrives on the guide heading from every start")
    return 0


if __name__ == "__main__":
    sys.exit(main())
