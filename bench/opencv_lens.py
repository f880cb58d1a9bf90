#!/usr/bin/env python3
"""OpenCV peer for robosoc's landmark lens fit (issue 17).

Fits OpenCV's camera model (cv2.calibrateCamera on the one planar view the landmarks give:
focal length, pose and the same distortion terms) and robosoc's (`robosoc vision calibrate
IMAGE --landmarks F --json`: homography + lens by Levenberg-Marquardt) to the very same
landmarks, side by side, and compares

* the reprojection error of the landmarks fitted (RMS px), and
* the error on landmarks held out of both fits (the field's marks by default: RMS and max,
  px in the picture and mm on the floor) — the figure that says whether a model generalises.

Two term sets: k1 alone (principal point fixed at the centre), and k1 k2 p1 p2 with a free
principal point. One landmarks file is read; `--hold` picks the held-out names by substring.

Usage: opencv_lens.py IMAGE LANDMARKS.toml [--robosoc BIN] [--hold free-ball,penalty]
Prints a Markdown table and, with --json, one JSON object.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import tomllib

try:
    import cv2
    import numpy as np
except ImportError as e:  # one clear line, non-zero exit
    print(f"error: {e}; install the peer with: pip install opencv-python-headless numpy", file=sys.stderr)
    sys.exit(2)

MODELS = {
    "k1": ["k1"],
    "k1 k2 p1 p2 centre": ["k1", "k2", "p1", "p2", "centre"],
}


def robosoc_fit(binary, image, lm, points, checks, terms):
    """robosoc's fit of `points`, checked on `checks`: (rows, check rows) from its JSON."""
    body = {k: v for k, v in lm.items() if k not in ("points", "checks", "distortion", "fit_distortion")}
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as f:
        for k, v in body.items():
            f.write(f"{k} = {json.dumps(v)}\n")
        f.write(f"distortion = {json.dumps(terms)}\n")
        for table, pts in (("points", points), ("checks", checks)):
            for p in pts:
                f.write(f"[[{table}]]\nname = \"{p['name']}\"\npixel = [{p['pixel'][0]}, {p['pixel'][1]}]\n")
        path = f.name
    try:
        run = subprocess.run(
            [binary, "vision", "calibrate", image, "--landmarks", path, "--json"],
            capture_output=True, text=True,
        )
    finally:
        os.unlink(path)
    if run.returncode != 0:
        raise RuntimeError(run.stderr.strip().removeprefix("error: "))
    return json.loads(run.stdout)


def opencv_fit(size, fitted, held, terms):
    """OpenCV's fit: per-point pixel errors of the fitted and held-out landmarks, and floor (mm)
    errors of the held-out ones (each pixel undistorted and cast onto the floor plane)."""
    w, h = size
    obj = np.array([[p["field"][0], p["field"][1], 0.0] for p in fitted], np.float64)
    img = np.array([p["pixel"] for p in fitted], np.float64)
    f0 = math.hypot((w - 1) / 2, (h - 1) / 2)
    k0 = np.array([[f0, 0, (w - 1) / 2], [0, f0, (h - 1) / 2], [0, 0, 1]], np.float64)
    flags = cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_ASPECT_RATIO | cv2.CALIB_FIX_K3
    if "k2" not in terms:
        flags |= cv2.CALIB_FIX_K2
    if "p1" not in terms:
        flags |= cv2.CALIB_ZERO_TANGENT_DIST
    if "centre" not in terms:
        flags |= cv2.CALIB_FIX_PRINCIPAL_POINT
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-12)
    _, k, d, rv, tv = cv2.calibrateCamera(
        [obj.astype(np.float32)], [img.astype(np.float32)], (w, h), k0, np.zeros(5), flags=flags, criteria=crit
    )
    r, t = rv[0], tv[0]

    def reproject(pts):
        if not pts:
            return []
        o = np.array([[p["field"][0], p["field"][1], 0.0] for p in pts], np.float64)
        pr, _ = cv2.projectPoints(o, r, t, k, d)
        return [math.dist(a, p["pixel"]) for a, p in zip(pr.reshape(-1, 2), pts)]

    rot, _ = cv2.Rodrigues(r)
    centre = -rot.T @ t.reshape(3)

    def floor(pts):
        if not pts:
            return []
        px = np.array([p["pixel"] for p in pts], np.float64).reshape(-1, 1, 2)
        n = cv2.undistortPoints(px, k, d).reshape(-1, 2)
        out = []
        for (x, y), p in zip(n, pts):
            ray = rot.T @ np.array([x, y, 1.0])
            s = -centre[2] / ray[2]
            q = centre + s * ray
            out.append(1000 * math.dist(q[:2], p["field"]))
        return out

    return reproject(fitted), reproject(held), floor(held), k, d


def rms(v):
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("image")
    ap.add_argument("landmarks")
    ap.add_argument("--robosoc", default="target/release/robosoc")
    ap.add_argument("--hold", default="free-ball,penalty", help="held-out names contain one of these")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    with open(a.landmarks, "rb") as f:
        lm = tomllib.load(f)
    if "opencv" in lm:
        print("error: give a landmarks file without `opencv =` (both fits start from scratch)", file=sys.stderr)
        sys.exit(2)
    hold = [s for s in a.hold.split(",") if s]
    pts = lm["points"] + lm.get("checks", [])
    held_in = [p for p in pts if any(s in p["name"] for s in hold)]
    fit_in = [p for p in pts if p not in held_in]
    rows = []
    for label, terms in MODELS.items():
        # robosoc on every landmark (the fit's residual), then on the others only (held-out).
        try:
            full = robosoc_fit(a.robosoc, a.image, lm, pts, [], terms)
            split = robosoc_fit(a.robosoc, a.image, lm, fit_in, held_in, terms)
        except RuntimeError as e:
            rows.append({"model": label, "skipped": str(e)})
            continue
        size = tuple(full["image"])
        named = {r["name"]: r for r in full["landmarks"]}
        all_pts = [{"name": p["name"], "pixel": p["pixel"], "field": named[p["name"]]["field"]} for p in pts]
        fitted = [p for p in all_pts if p["name"] not in {h["name"] for h in held_in}]
        held = [p for p in all_pts if p["name"] in {h["name"] for h in held_in}]
        cv_all, _, _, k, d = opencv_fit(size, all_pts, [], terms)
        _, cv_held_px, cv_held_mm, _, _ = opencv_fit(size, fitted, held, terms)
        ours_held_px = [r["pixel_error"] for r in split["checks"]]
        ours_held_mm = [r["floor_error_mm"] for r in split["checks"]]
        rows.append({
            "model": label,
            "landmarks": len(all_pts),
            "held_out": len(held),
            "robosoc_fit_px": full["rms_pixels"],
            "opencv_fit_px": rms(cv_all),
            "robosoc_held_px": rms(ours_held_px),
            "opencv_held_px": rms(cv_held_px),
            "robosoc_held_mm": rms(ours_held_mm),
            "opencv_held_mm": rms(cv_held_mm),
            "robosoc_held_max_mm": max(ours_held_mm, default=float("nan")),
            "opencv_held_max_mm": max(cv_held_mm, default=float("nan")),
            "opencv_fx": float(k[0, 0]),
            "opencv_dist": [float(x) for x in d.reshape(-1)[:5]],
        })
    if a.json:
        print(json.dumps({"image": a.image, "opencv": cv2.__version__, "rows": rows}))
        return
    done = [r for r in rows if "skipped" not in r]
    if done:
        print(f"OpenCV {cv2.__version__}; {done[0]['landmarks']} landmarks, {done[0]['held_out']} held out ({', '.join(hold)})\n")
    print("| terms | fit RMS px robosoc / OpenCV | held-out RMS px robosoc / OpenCV | held-out RMS (max) mm robosoc / OpenCV |")
    print("|---|---|---|---|")
    for r in rows:
        if "skipped" in r:
            print(f"| {r['model']} | not fitted: {r['skipped']} | | |")
            continue
        print(
            f"| {r['model']} | {r['robosoc_fit_px']:.2f} / {r['opencv_fit_px']:.2f} | "
            f"{r['robosoc_held_px']:.2f} / {r['opencv_held_px']:.2f} | "
            f"{r['robosoc_held_mm']:.1f} ({r['robosoc_held_max_mm']:.1f}) / {r['opencv_held_mm']:.1f} ({r['opencv_held_max_mm']:.1f}) |"
        )


if __name__ == "__main__":
    main()
