"""Speed of batched refinement against OpenCV (not collected by pytest).

Run: ``python tests/benchmarks/bench_refine.py [--trials 1000] [--repeat 5]``.

The same data for both: ``trials`` noisy images (0.5 px) of the chapter's 32-point cube, and the
same starting estimates (the projection matrix method of each trial).  Times, median over
``repeat`` runs:

- ``refine_batch`` of all trials at once (calibkit, Levenberg-Marquardt on stacked arrays);
- ``trials`` calls of ``cv2.calibrateCamera`` (``CALIB_USE_INTRINSIC_GUESS |
  CALIB_USE_EXTRINSIC_GUESS | CALIB_ZERO_TANGENT_DIST | CALIB_FIX_K1 | K2 | K3``), once with
  OpenCV's default termination criteria (30 iterations, eps = DBL_EPSILON) and once with tight
  ones (10000 iterations, eps = 1e-16);
- and, for reference, ``trials`` calls of :func:`calibkit.beyond.refine` (scipy's MINPACK).

Prints the medians, the ratios (batched / OpenCV; below 1 means the batch is faster) and the
largest difference of the RMS between the batch and OpenCV.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import time

import cv2
import numpy as np

import calibkit as ck

rf = importlib.import_module("calibkit.beyond.refine")


def median_time(fn, repeat):
    times = []
    result = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def opencv_all(world, images, starts, criteria):
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_USE_EXTRINSIC_GUESS
             | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K1 | cv2.CALIB_FIX_K2
             | cv2.CALIB_FIX_K3)
    w = [world.astype(np.float64)]
    rms = np.empty(len(images))
    for t, (image, (K, rvec, tvec)) in enumerate(zip(images, starts, strict=True)):
        rms[t] = cv2.calibrateCamera(w, [image], (512, 512), K.copy(), np.zeros(5),
                                     [rvec.copy()], [tvec.copy()], flags=flags,
                                     criteria=criteria)[0]
    return rms


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    camera, world = ck.chapter_camera(), ck.calibration_cube().points
    rng = np.random.default_rng(0)
    exact = camera.project(world)
    images = exact + rng.normal(0.0, 0.5, (args.trials,) + exact.shape)
    start = rf.batched_projection_start(world, images)
    cv_starts = []
    for t in range(args.trials):
        cam = ck.Camera(start["fx"][t], start["fy"][t], start["ox"][t], start["oy"][t],
                        start["R"][t], start["T"][t])
        K, R, tv = cam.to_opencv()
        cv_starts.append((K, cv2.Rodrigues(R)[0], tv.reshape(3, 1)))
    images64 = [im.astype(np.float64) for im in images]

    t_batch, out = median_time(lambda: rf.refine_batch(start, world, images), args.repeat)
    default = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 30, np.finfo(float).eps)
    tight = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 10000, 1e-16)
    t_cv, rms_cv = median_time(lambda: opencv_all(world, images64, cv_starts, default),
                               args.repeat)
    t_cvt, rms_cvt = median_time(lambda: opencv_all(world, images64, cv_starts, tight),
                                 args.repeat)
    n_scipy = min(args.trials, 200)
    cams = [ck.Camera(start["fx"][t], start["fy"][t], start["ox"][t], start["oy"][t],
                      start["R"][t], start["T"][t]) for t in range(n_scipy)]
    t_sp, _ = median_time(lambda: [rf.refine(c, world, im) for c, im in
                                   zip(cams, images[:n_scipy], strict=True)],
                          max(1, args.repeat // 2))
    t_sp *= args.trials / n_scipy

    print(f"{args.trials} trials, 32 cube points, 0.5 px noise; median of {args.repeat} runs")
    print(f"{'case':<52}{'median':>10}{'ratio':>9}")
    print(f"{'refine_batch (all trials at once)':<52}{t_batch:>8.3f} s{1:>9.2f}")
    print(f"{'cv2.calibrateCamera x trials, default criteria':<52}{t_cv:>8.3f} s"
          f"{t_cv / t_batch:>9.2f}")
    print(f"{'cv2.calibrateCamera x trials, tight criteria':<52}{t_cvt:>8.3f} s"
          f"{t_cvt / t_batch:>9.2f}")
    print(f"{'calibkit.beyond.refine x trials (scipy, est. from 200)':<52}{t_sp:>8.3f} s"
          f"{t_sp / t_batch:>9.2f}")
    print(f"batched / OpenCV (default criteria): {t_batch / t_cv:.3f}  "
          f"(faster: {t_batch < t_cv})")
    print(f"batched / OpenCV (tight criteria):   {t_batch / t_cvt:.3f}  "
          f"(faster: {t_batch < t_cvt})")
    print(f"max |RMS batch - RMS OpenCV|: default {np.max(np.abs(out['rms'] - rms_cv)):.2e} px, "
          f"tight {np.max(np.abs(out['rms'] - rms_cvt)):.2e} px; all converged: "
          f"{bool(out['converged'].all())}, median iterations {np.median(out['iterations']):.0f}")


if __name__ == "__main__":
    main()
