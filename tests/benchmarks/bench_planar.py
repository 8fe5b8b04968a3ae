"""Speed of ``python -m calibkit calibrate`` against the same job in OpenCV (not collected).

Run: ``python tests/benchmarks/bench_planar.py [--repeat 3] [--sets gesma-webcam ...]`` (needs
the real data).  Every chessboard photo set of ``../shared/data``: OpenCV's left and right
samples, the dash camera (udacity-camera_cal), the phone (oppo-k10-phone, 12 MP), the iPhone
video frames and the webcam (gesma-webcam).

Per set, both read the photos from disk and calibrate with all five distortion terms:

- **calibkit**: the command itself, ``calibkit.__main__.main(["calibrate", DIR, "--pattern",
  ..., "--square", ..., "--out", TMP])`` in this process (reading with Pillow, the board
  finder, ``calibrate_planar`` with its covariance, the projection uncertainty it prints,
  writing the JSON and YAML);
- **what --report costs**: ``python -m calibkit calibrate ...`` as a user runs it, a fresh
  process each time (so the import of matplotlib counts), without and with ``--report DIR``
  (ten PNG figures), one after the other; wall time and the process's CPU time (user +
  system, ``resource.getrusage(RUSAGE_CHILDREN)``), since on a loaded machine the wall time
  mostly measures the other processes;
- **OpenCV**: a script doing ``cv2.imread``, ``findChessboardCornersSB`` (flags
  ``CALIB_CB_NORMALIZE_IMAGE | CALIB_CB_ACCURACY``, as the data's SOURCE.txt baselines) +
  ``cornerSubPix`` (winSize (5, 5)) and ``calibrateCamera`` (flags 0, default criteria).

The runs alternate (calibkit, OpenCV, the command without and with --report, then again) and
each prints its median of ``repeat``; what --report adds (aim: at most 2 s) is the median of
the differences of the pairs, printed with the load average of the moment.  Besides the ratio
calibkit / OpenCV (the issue's aim: at most 1.5) it splits calibkit's time into its steps,
measured alone on the same photos: reading, finding the boards, calibrating and the rest of
the command (uncertainty, provenance, writing).  The BLAS thread count matters on a loaded
machine: small matrix products are many times slower with several threads competing for two
cores, so run it also with ``OPENBLAS_NUM_THREADS=1``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

import calibkit as ck
from calibkit import photos as ph
from calibkit.__main__ import main
from calibkit.beyond.datasets import data_directory

#: (name, folder, file glob, pattern, square) of every chessboard photo set.
SETS = [
    ("opencv-left", "opencv-chessboard-left-right", "left*.jpg", (9, 6), 30.0),
    ("opencv-right", "opencv-chessboard-left-right", "right*.jpg", (9, 6), 30.0),
    ("gesma-webcam", "gesma-webcam", "*.png", (9, 6), 1.0),
    ("iphone6-video-frames", "iphone6-video-frames", "*.png", (9, 7), 21.0),
    ("udacity-camera_cal", "udacity-camera_cal", "*.jpg", (9, 6), 1.0),
    ("oppo-k10-phone", "oppo-k10-phone", "*.jpg", (7, 9), 1.0),
]


def timed(fn):
    t0 = time.perf_counter()
    value = fn()
    return time.perf_counter() - t0, value


def run_command(folder, pattern, square, out, report=None):
    argv = ["calibrate", str(folder), "--pattern", f"{pattern[0]}x{pattern[1]}", "--square",
            f"{square:g}", "--out", str(out)] + (["--report", str(report)] if report else [])
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return main(argv)


def run_process(folder, pattern, square, out, report=None):
    """``python -m calibkit calibrate`` in a fresh process: (wall, CPU) seconds, CPU being the
    child's user + system time, and its exit status."""
    argv = [sys.executable, "-m", "calibkit", "calibrate", str(folder), "--pattern",
            f"{pattern[0]}x{pattern[1]}", "--square", f"{square:g}", "--out", str(out)]
    argv += ["--report", str(report)] if report else []
    root = str(Path(ck.__file__).resolve().parents[1])       # this calibkit, not another
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    status = subprocess.run(argv, env=env, capture_output=True, check=False).returncode
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), status


def opencv_script(paths, pattern):
    board = ck.board_points(pattern, 1.0).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.1)
    flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY
    objs, imgs, size = [], [], None
    for path in paths:
        gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        size = gray.shape[::-1]
        found, corners = cv2.findChessboardCornersSB(gray, pattern, flags=flags)
        if found:
            objs.append(board)
            imgs.append(cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1), criteria))
    if len(objs) < 3:
        return len(objs), float("nan")
    return len(objs), cv2.calibrateCamera(objs, imgs, size, None, None)[0]


def bench_set(name, folder, glob, pattern, square, repeat, tmp):
    paths = sorted(Path(folder).glob(glob))
    photos_dir = Path(tmp) / name
    photos_dir.mkdir()
    for path in paths:
        shutil.copy(path, photos_dir)
    out, report = Path(tmp) / f"{name}-out", Path(tmp) / f"{name}-report"
    status = run_command(photos_dir, pattern, square, out)          # warm-up, and the result
    times = {"command": [], "OpenCV script": []}
    process = {"python -m calibkit calibrate": [], "  the same with --report": []}
    found_cv, loads = None, []
    for _ in range(repeat):
        times["command"].append(timed(lambda: run_command(photos_dir, pattern, square, out))[0])
        t, (found_cv, _) = timed(lambda: opencv_script(paths, pattern))
        times["OpenCV script"].append(t)
        process["python -m calibkit calibrate"].append(
            run_process(photos_dir, pattern, square, out))
        process["  the same with --report"].append(
            run_process(photos_dir, pattern, square, out, report))
        loads.append(os.getloadavg()[0])
    med = {k: statistics.median(v) for k, v in times.items()}
    plain, with_report = process.values()
    extra = [statistics.median(b[i] - a[i] for a, b in zip(plain, with_report, strict=True))
             for i in (0, 1)]
    load = statistics.median(loads)
    # calibkit's steps alone, once each (the command's own median above is the number)
    try:
        t_read, photos = timed(lambda: ph.read_photos(photos_dir))
    except ValueError as error:
        print(f"\n{name}: the command refuses the set ({error}); OpenCV script "
              f"{med['OpenCV script']:.3f} s, {found_cv} boards")
        return float("nan"), float("nan"), float("nan")
    t_find, corners = timed(lambda: ph.find_boards(photos.images, pattern))
    found = sum(c is not None for c in corners)
    t_cal = float("nan")
    if found >= 3:
        t_cal, _ = timed(lambda: ph.calibrate_photos(photos.names, corners, pattern, square,
                                                     photos.image_size))
    w, h = photos.image_size
    print(f"\n{name}: {len(paths)} photos {w} x {h}, board {pattern[0]}x{pattern[1]}; found by "
          f"calibkit {found}, by OpenCV {found_cv}; command exit status {status}")
    for k, v in med.items():
        print(f"  {k:<30}{v:8.3f} s")
    for k, v in process.items():
        print(f"  {k:<30}{statistics.median(r[0] for r in v):8.3f} s wall, "
              f"{statistics.median(r[1] for r in v):.3f} s CPU (fresh processes, exit status "
              f"{', '.join(sorted({str(r[2]) for r in v}))})")
    print(f"    reading {t_read:.3f} s, finding {t_find:.3f} s, calibrating {t_cal:.3f} s, the "
          f"rest {med['command'] - t_read - t_find - t_cal:.3f} s")
    ratio = med["command"] / med["OpenCV script"]
    print(f"  ratio calibkit / OpenCV {ratio:6.2f} (aim <= 1.5); without the finder "
          f"{(med['command'] - t_find):.3f} s")
    print(f"  --report adds {extra[0]:.3f} s wall, {extra[1]:.3f} s CPU (aim <= 2; load "
          f"average {load:.1f} on {os.cpu_count()} cores)")
    return ratio, *extra


def main_bench():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sets", nargs="*", default=[s[0] for s in SETS],
                        help="which sets (default: all)")
    args = parser.parse_args()
    root = data_directory()
    print(f"median of {args.repeat} interleaved runs; OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS', '(unset)')}")
    summary = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, folder, glob, pattern, square in SETS:
            if name in args.sets:
                summary[name] = bench_set(name, root / folder, glob, pattern, square,
                                          args.repeat, tmp)
    print("\nset                     ratio  --report adds (wall, CPU)")
    for name, (ratio, wall, cpu) in summary.items():
        print(f"{name:<22}{ratio:7.2f}{wall:10.2f} s{cpu:7.2f} s")


if __name__ == "__main__":
    main_bench()
