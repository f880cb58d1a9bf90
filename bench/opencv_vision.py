#!/usr/bin/env python3
"""OpenCV peer for `robosoc vision bench --vs-opencv`.

Runs the usual OpenCV colour-blob pipeline on the very frames robosoc rendered:
cvtColor(RGB -> YUV) -> inRange per colour class -> connectedComponentsWithStats -> centroids
(area >= min_area). Thresholds are derived the way robosoc derives its own: every class colour at
45 %..130 % brightness with +-12 grey levels, converted by OpenCV, min/max widened by the margin.
One thread (cv2.setNumThreads(1)), frames already in memory, only the pipeline is timed.

Usage: opencv_vision.py FRAMES.rgb WIDTH HEIGHT COLOURS.json
Prints one JSON object: {"frames", "ms_per_frame", "blobs_per_frame", "opencv"}.
"""
import json
import sys
import time

try:
    import cv2
    import numpy as np
except ImportError as e:  # one clear line, non-zero exit
    print(f"error: {e}; install the peer with: pip install opencv-python-headless numpy", file=sys.stderr)
    sys.exit(2)


def thresholds(colour, margin):
    samples = []
    for step in range(18):
        s = 0.45 + 0.05 * step
        for n in (-12, 0, 12):
            for ch in range(3):
                p = [c * s + (n if k == ch else 0) for k, c in enumerate(colour)]
                samples.append([min(255, max(0, round(v))) for v in p])
    yuv = cv2.cvtColor(np.array([samples], dtype=np.uint8), cv2.COLOR_RGB2YUV)[0].astype(int)
    lo, hi = yuv.min(axis=0), yuv.max(axis=0)
    pad = np.round((hi - lo) * margin).astype(int) + 1
    return np.clip(lo - pad, 0, 255).astype(np.uint8), np.clip(hi + pad, 0, 255).astype(np.uint8)


def main():
    if len(sys.argv) != 5:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    path, w, h, colours_path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    cfg = json.load(open(colours_path))
    classes = [thresholds(c, cfg.get("margin", 0.15)) for c in cfg["colours"]]
    min_area = cfg.get("min_area", 8)
    raw = np.fromfile(path, dtype=np.uint8)
    n = raw.size // (w * h * 3)
    if n == 0:
        print("error: no frames in " + path, file=sys.stderr)
        sys.exit(1)
    frames = raw[: n * w * h * 3].reshape(n, h, w, 3)
    cv2.setNumThreads(1)
    blobs = 0
    t0 = time.perf_counter()
    for f in frames:
        yuv = cv2.cvtColor(f, cv2.COLOR_RGB2YUV)
        for lo, hi in classes:
            mask = cv2.inRange(yuv, lo, hi)
            k, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=4)
            blobs += int((stats[1:, cv2.CC_STAT_AREA] >= min_area).sum())
    dt = time.perf_counter() - t0
    print(json.dumps({"frames": int(n), "ms_per_frame": dt / n * 1e3, "blobs_per_frame": blobs / n, "opencv": cv2.__version__}))


if __name__ == "__main__":
    main()
