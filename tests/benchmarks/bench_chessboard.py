"""The board finder on every real chessboard photo set, against OpenCV (not collected by pytest).

Run: ``python tests/benchmarks/bench_chessboard.py [--repeat 3] [--sets gesma-webcam,...]
[--data DIR]``.  Per photo set of ``../shared/data`` (OpenCV's samples, the dash camera, the
12 MP phone, the iPhone video frames, the webcam), on the stored grey pixels (read with
:func:`calibkit.beyond.chessboard.read_image` for ours and ``cv2.imread`` for OpenCV's; reading is
not
timed):

- **found**: boards found by ``ck.find_chessboard(grey, pattern)`` and by
  ``cv2.findChessboardCornersSB(grey, pattern, CALIB_CB_NORMALIZE_IMAGE | CALIB_CB_ACCURACY)``
  (the flags of the data sets' own baselines, SOURCE.txt), and photos where only one finds it;
- **order**: photos where both find it but the corners are not in the same order (must be 0;
  on a board with ``cols + rows`` even, SB's half turn counts as the same order);
- **RMS**: corner RMS of ours against SB + ``cv2.cornerSubPix(winSize=(5, 5))`` (the median
  and the largest over the photos both find);
- **time**: median wall time per photo over ``repeat`` calls of ours, and
  of SB + cornerSubPix (the pair a user of OpenCV runs), and their ratio.  OpenCV runs on one
  thread (``cv2.setNumThreads(1)``, as the data sets' baselines), as calibkit does.

With ``--hard``, the rendered hard cases of ``tests/hard_boards.py`` (``CASES``, and the
harder ``STRESS`` variants below that find the finder's limits), ``--seeds`` seeds each: boards
found by each finder, their RMS from the true corners, median time.  A mislinked or misordered
grid would raise (``same_grid``).

On a busy machine run it twice and compare: timings of a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

import calibkit as ck
from calibkit.beyond.chessboard import read_image
from calibkit.beyond.datasets import data_directory

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from hard_boards import CASES, render_photo, same_grid  # noqa: E402

#: Harder than the tests' cases: where the finder's limits are.
STRESS = {
    "squares 12 px": dict(square_px=12.0, pattern=(9, 6)),
    "squares 9 px": dict(square_px=9.0, pattern=(9, 6)),
    "k1 -0.5": dict(k1=-0.5, square_px=22.0, pattern=(11, 8)),
    "motion blur 8 px": dict(motion=8.0),
    "motion blur 12 px": dict(motion=12.0),
    "JPEG quality 10": dict(jpeg=10),
    "light falling by 90 %": dict(light=0.9),
    "blur 2.5 px + noise 8": dict(blur=2.5, noise=8.0),
    "tilt 60 degrees": dict(tilt=(60, 0), square_px=30.0, pattern=(9, 6)),
    "tilt 70 degrees": dict(tilt=(70, 0), square_px=30.0, pattern=(9, 6)),
    "squares 7 px": dict(square_px=7.0, pattern=(9, 6)),
    "squares 5 px": dict(square_px=5.0, pattern=(9, 6)),
    "motion blur 20 px": dict(motion=20.0),
    "blur 4 px + noise 8": dict(blur=4.0, noise=8.0),
    "JPEG quality 5": dict(jpeg=5),
}

#: Set -> (pattern, photo glob).
SETS = {
    "opencv-chessboard-left-right": ((9, 6), "*.jpg"),
    "udacity-camera_cal": ((9, 6), "*.jpg"),
    "gesma-webcam": ((9, 6), "*.png"),
    "iphone6-video-frames": ((9, 7), "*.png"),
    "oppo-k10-phone": ((7, 9), "*.jpg"),
}
FLAGS = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.001)


def opencv(grey8, pattern):
    """SB + cornerSubPix((5, 5)): (n, 2) corners or None."""
    ok, corners = cv2.findChessboardCornersSB(grey8, pattern, flags=FLAGS)
    if not ok:
        return None
    return cv2.cornerSubPix(grey8, corners, (5, 5), (-1, -1), CRITERIA).reshape(-1, 2)


def timed(fn, repeat):
    """``fn()``'s result and its median wall time in seconds over ``repeat`` calls (the first
    photo of a set pays for any warm-up; the median over the photos does not see it)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return result, statistics.median(times)


def bench_set(folder, pattern, glob, repeat):
    files = sorted(folder.glob(glob))
    rows = []
    for f in files:
        grey8 = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE | cv2.IMREAD_IGNORE_ORIENTATION)
        grey = read_image(f, orient=False)
        ours, t_ours = timed(lambda g=grey: ck.find_chessboard(g, pattern), repeat)
        theirs, t_theirs = timed(lambda g=grey8: opencv(g, pattern), repeat)
        rms = order = None
        if ours is not None and theirs is not None:
            # a board with cols + rows even looks the same after a half turn: SB's choice
            # between the two orders is not tied to the image there (chessboard.py's notes)
            same = [theirs] + ([theirs[::-1]] if sum(pattern) % 2 == 0 else [])
            rms = min(float(np.sqrt(np.mean(np.sum((ours - t) ** 2, axis=1)))) for t in same)
            # the same order: each of our corners nearest to SB's corner of the same index
            nearest = [np.argmin(np.hypot(*(t[None] - ours[:, None]).transpose(2, 0, 1)), 1)
                       for t in same]
            order = not any(np.array_equal(n, np.arange(len(ours))) for n in nearest)
        rows.append((f.name, ours is not None, theirs is not None, rms, order, t_ours, t_theirs))
        print(f"  {f.name:44s} ours {'yes' if ours is not None else 'NO ':3s} "
              f"SB {'yes' if theirs is not None else 'NO ':3s} "
              f"{'' if rms is None else f'rms {rms:.3f} px':14s} "
              f"{'ORDER DIFFERS' if order else '':14s}"
              f"{t_ours * 1e3:7.0f} ms {t_theirs * 1e3:7.0f} ms", flush=True)
    return rows


def bench_hard(seeds, only=""):
    print(f"{'hard case':46s} {'ours':>5s} {'SB':>5s} {'rms ours':>9s} {'rms SB':>7s} "
          f"{'ours s':>7s} {'SB s':>6s}")
    for name, kwargs in {**CASES, **STRESS}.items():
        if only not in name:
            continue
        pattern = kwargs.get("pattern", (13, 12))
        rows = []
        for seed in range(seeds):
            image, truth = render_photo(seed=seed, **kwargs)
            ours, t_ours = timed(lambda im=image, p=pattern: ck.find_chessboard(im, p), 1)
            (ok, sb), t_sb = timed(lambda im=image, p=pattern: cv2.findChessboardCornersSB(
                im, p, flags=FLAGS), 1)
            rows.append((None if ours is None else same_grid(ours, truth, pattern),
                         same_grid(sb.reshape(-1, 2), truth, pattern) if ok else None,
                         t_ours, t_sb))
        found = [r[0] for r in rows if r[0] is not None]
        found_sb = [r[1] for r in rows if r[1] is not None]
        print(f"{name:46s} {len(found):3d}/{seeds} {len(found_sb):3d}/{seeds} "
              f"{np.median(found) if found else float('nan'):9.3f} "
              f"{np.median(found_sb) if found_sb else float('nan'):7.3f} "
              f"{statistics.median(r[2] for r in rows):7.2f} "
              f"{statistics.median(r[3] for r in rows):6.2f}", flush=True)


def main(argv=None):
    cv2.setNumThreads(1)             # as the data sets' baselines; calibkit runs on one core too
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sets", default=",".join(SETS), help="comma-separated set names")
    parser.add_argument("--data", default=None, help="data directory (default: CALIBKIT_DATA or "
                                                     "../shared/data)")
    parser.add_argument("--hard", action="store_true", help="the rendered hard cases instead")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--only", default="", help="only the hard cases whose names hold this")
    args = parser.parse_args(argv)
    if args.hard:
        return bench_hard(args.seeds, args.only)
    root = Path(data_directory(args.data))
    summary = []
    for name in args.sets.split(","):
        pattern, glob = SETS[name]
        print(f"{name} (pattern {pattern[0]}x{pattern[1]}):  ours / SB + cornerSubPix")
        rows = bench_set(root / name, pattern, glob, args.repeat)
        ours = sum(r[1] for r in rows)
        theirs = sum(r[2] for r in rows)
        rms = [r[3] for r in rows if r[3] is not None]
        a, b = statistics.median(r[5] for r in rows), statistics.median(r[6] for r in rows)
        summary.append((name, len(rows), ours, theirs,
                        [r[0] for r in rows if r[2] and not r[1]],
                        sum(bool(r[4]) for r in rows),
                        statistics.median(rms) if rms else float("nan"),
                        max(rms) if rms else float("nan"), a, b))
    print()
    print(f"{'set':30s} {'photos':>6s} {'ours':>5s} {'SB':>4s} {'order':>6s} {'rms med':>8s} "
          f"{'rms max':>8s} {'ours ms':>8s} {'SB ms':>7s} {'ratio':>6s}  missed by ours")
    for name, n, ours, theirs, missed, order, med, worst, a, b in summary:
        print(f"{name:30s} {n:6d} {ours:5d} {theirs:4d} {order:6d} {med:8.3f} {worst:8.3f} "
              f"{a * 1e3:8.0f} {b * 1e3:7.0f} {a / b:6.2f}  {', '.join(missed) or '-'}")


if __name__ == "__main__":
    main()
