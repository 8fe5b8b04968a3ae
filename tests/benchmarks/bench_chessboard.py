"""Speed of finding the board in OpenCV's sample photos, against OpenCV (not collected by pytest).

Run: ``python tests/benchmarks/bench_chessboard.py [--repeat 5] [--data DIR]``.  For each of the
26 photographs (640 x 480, 9 x 6 inner corners), the median wall and process CPU time over
``repeat`` calls of

- ``ck.find_chessboard(grey, (9, 6))`` (default ``refine="gradient"``), on the grey array;
- ``cv2.findChessboardCornersSB(grey, (9, 6))`` + ``cv2.cornerSubPix(winSize=(5, 5))``, with
  the default flags, as the issue's reference script calls it (it finds 22 of the 26 boards; the
  time counts the failures too, which take longest);

then the medians over the photos and the ratio ours / OpenCV.  Reading the JPEGs is not timed.
The issue aims for the whole ``calibrate`` command at most 3x OpenCV's time.  On a busy machine
the CPU time is the fairer number (OpenCV may use several threads: its CPU time can exceed its
wall time).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import cv2
import numpy as np

import calibkit as ck
from calibkit.chessboard import read_image
from calibkit.datasets import data_directory

PATTERN = (9, 6)
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.001)


def median_times(fn, repeat):
    """Median wall and CPU time of ``fn()`` in seconds over ``repeat`` calls (after one warm-up)."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def opencv(grey):
    ok, corners = cv2.findChessboardCornersSB(grey, PATTERN)
    if ok:
        corners = cv2.cornerSubPix(grey, corners, (5, 5), (-1, -1), CRITERIA)
    return ok


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--data", default=None, help="data directory (default: CALIBKIT_DATA or "
                                                     "../shared/data)")
    args = parser.parse_args(argv)
    folder = Path(data_directory(args.data)) / "opencv-chessboard-left-right"
    files = sorted(folder.glob("left*.jpg")) + sorted(folder.glob("right*.jpg"))
    rows = []
    print(f"{'photo':12s} {'ours wall':>10s} {'cpu':>7s} {'OpenCV wall':>12s} {'cpu':>7s}  found")
    for f in files:
        grey8 = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        grey = read_image(f)
        found = ck.find_chessboard(grey, PATTERN) is not None
        ours = median_times(lambda g=grey: ck.find_chessboard(g, PATTERN), args.repeat)
        theirs = median_times(lambda g=grey8: opencv(g), args.repeat)
        rows.append((ours, theirs))
        print(f"{f.name:12s} {ours[0] * 1e3:8.0f}ms {ours[1] * 1e3:5.0f}ms "
              f"{theirs[0] * 1e3:10.0f}ms {theirs[1] * 1e3:5.0f}ms  ours {found}, OpenCV "
              f"{opencv(grey8)}")
    ours = np.array([r[0] for r in rows])
    theirs = np.array([r[1] for r in rows])
    for k, name in enumerate(("wall", "CPU")):
        a, b = np.median(ours[:, k]), np.median(theirs[:, k])
        sa, sb = ours[:, k].sum(), theirs[:, k].sum()
        print(f"{name:4s}: median per photo ours {a * 1e3:.0f} ms, OpenCV {b * 1e3:.0f} ms, ratio "
              f"{a / b:.2f}; all 26 photos ours {sa:.2f} s, OpenCV {sb:.2f} s, ratio {sa / sb:.2f}")


if __name__ == "__main__":
    main()
