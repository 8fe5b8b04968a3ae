"""Speed of ``python -m calibkit calibrate`` against the same job in OpenCV (not collected).

Run: ``python tests/benchmarks/bench_planar.py [--repeat 5]`` (needs the real data).

Both read OpenCV's 13 left sample photos from disk and calibrate with all five distortion
terms:

- **calibkit**: the command itself, ``calibkit.__main__.main(["calibrate", DIR, "--pattern",
  "9x6", "--square", "30", "--out", TMP])`` in this process (reading with Pillow,
  ``find_chessboard``, ``calibrate_planar`` with its covariance, writing the JSON and YAML);
- **OpenCV**: a script doing ``cv2.imread``, ``findChessboardCornersSB`` + ``cornerSubPix``
  (winSize (5, 5)) and ``calibrateCamera`` (flags 0, default criteria).

Prints the median of ``repeat`` runs of each, the split of calibkit's time into detection and
calibration, and the ratio calibkit / OpenCV (the issue's aim: at most 3).  The BLAS thread
count matters on a loaded machine: small matrix products are many times slower with several
threads competing for two cores, so run it also with ``OPENBLAS_NUM_THREADS=1``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

import calibkit as ck
from calibkit.__main__ import main
from calibkit.datasets import load_opencv_chessboard


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run_command(folder, out):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        status = main(["calibrate", str(folder), "--pattern", "9x6", "--square", "30", "--out",
                       str(out)])
    assert status == 0


def opencv_script(paths):
    board = ck.board_points((9, 6), 30.0).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.1)
    objs, imgs, size = [], [], None
    for path in paths:
        gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        size = gray.shape[::-1]
        found, corners = cv2.findChessboardCornersSB(gray, (9, 6))
        if found:
            objs.append(board)
            imgs.append(cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), criteria))
    return cv2.calibrateCamera(objs, imgs, size, None, None)[0]


def main_bench():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    photos = load_opencv_chessboard()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "photos"
        folder.mkdir()
        for path in photos.paths:
            shutil.copy(path, folder)
        out = Path(tmp) / "out"
        run_command(folder, out)                                   # warm-up (imports)
        t_cmd = median_time(lambda: run_command(folder, out), args.repeat)
        t_cv = median_time(lambda: opencv_script(photos.paths), args.repeat)
        images = [photos.read(i) for i in range(len(photos.paths))]
        t_detect = median_time(lambda: [ck.find_chessboard(im, (9, 6)) for im in images],
                               args.repeat)
        corners = [ck.find_chessboard(im, (9, 6)) for im in images]
        board = ck.board_points((9, 6), 30.0)
        t_calib = median_time(lambda: ck.calibrate_planar([board] * 13, corners, (640, 480)),
                              args.repeat)
    print(f"13 photos, 640 x 480, median of {args.repeat} runs")
    print(f"  python -m calibkit calibrate (in process): {t_cmd:8.3f} s")
    print(f"    of which find_chessboard x 13:            {t_detect:8.3f} s")
    print(f"    and calibrate_planar:                     {t_calib:8.3f} s")
    print(f"  OpenCV script (SB + cornerSubPix + calib):  {t_cv:8.3f} s")
    print(f"  ratio calibkit / OpenCV:                    {t_cmd / t_cv:8.2f}  (aim <= 3)")


if __name__ == "__main__":
    main_bench()
