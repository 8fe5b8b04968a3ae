"""Speed of the batched Monte Carlo studies against a loop over the library (not collected by
pytest).

Run: ``python tests/benchmarks/bench_experiments.py [--trials 10000] [--repeat 5]
[--methods projection direct refine]``.

The same noisy data for both (``calibkit.beyond.experiments.add_noise``, 0.1 mm and 0.5 px, the
chapter's 32-point cube): ``calibkit.beyond.experiments.monte_carlo`` against a Python loop that
calls
``ck.calibrate_projection`` (or ``ck.calibrate_direct``, ``ck.refine_center_and_aspect_ratio``)
once per trial.  Prints the median time of each over ``repeat`` runs, the speed-up, and the
largest relative difference between the two sets of cameras (it should be below 1e-9).

Where the time goes (issue 26; CPU time of ``calibrate_projection`` on 10^4 trials, 2 cores
shared, December 2026): 307 ms before the issue's changes, 233 ms after (``monte_carlo``
300 -> 203 ms).  After them, the largest single step is ``numpy.linalg.eigvalsh`` of the 10^4
12 x 12 Gram matrices, ~69 ms: the stacked result reports every item's singular values
(``Calibration.singular_values``, ``condition_number``) and the rank tests read them.  Then
the inverse iteration for the null vectors (~48 ms), the Hartley normalisation and eq. (33)'s
Gram matrix from moment sums (~45 ms), the residuals and M's own RMS (~21 ms), the
decomposition with its polar iteration (~16 ms) and the flatness test (~14 ms).  Before, the
inverse iteration (LAPACK ``inv`` and ``det`` per item, ~64 ms), building the (2N, 12) systems
and ``A^T A`` (~45 ms), the residuals (~29 ms) and the flatness test by ``eigvalsh`` per item
(~18 ms) came next to the same ``eigvalsh``.  Validation, the NaN rule's masking and
``errstate`` and building one ``Cameras`` and one ``Calibration`` per stack cost about 7 ms
together (mostly the two copies of ``Cameras.failing``, ~3 ms each).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import calibkit as ck
from calibkit import experiments as ex


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def loop(method, camera, cube, trials, seed):
    """The same study as monte_carlo, one library call per trial; (fx, R, T) arrays."""
    world = cube.points
    W, I = ex.add_noise(world, camera.project(world), 0.1, 0.5, np.random.default_rng(seed),
                        trials=trials)
    if method == "refine":
        S = ex.add_segment_noise([ck.image_segments(camera, s) for s in cube.segments], 0.5,
                                 np.random.default_rng([seed, 1]), trials=trials)
    fx, R, T = np.full(trials, np.nan), np.full((trials, 3, 3), np.nan), np.full((trials, 3),
                                                                                   np.nan)
    for t in range(trials):
        try:
            if method == "projection":
                cam = ck.calibrate_projection(W[t], I[t]).camera
            elif method == "direct":
                cam = ck.calibrate_direct(W[t], I[t], camera.center).camera
            else:
                vps = [ck.vanishing_point(f[t]) for f in S]
                cam = ck.refine_center_and_aspect_ratio(W[t], I[t], vps).calibration.camera
        except ck.CalibrationError:
            continue
        fx[t], R[t], T[t] = cam.fx, cam.R, cam.T
    return fx, R, T


def batched(method, camera, cube, trials, seed):
    m, c = {"projection": ("projection", None), "direct": ("direct", None),
            "refine": ("direct", "refine")}[method]
    return ex.monte_carlo(camera, cube, m, 0.5, 0.1, trials, seed, c)


def max_difference(result, reference):
    fx, R, T = reference
    ok = np.isfinite(fx)
    if not np.array_equal(ok, ~result.failed):
        return float("inf")
    return max(float(np.max(np.abs(result.fx[ok] - fx[ok]) / fx[ok])),
               float(np.max(np.abs(result.R[ok] - R[ok]))),
               float(np.max(np.linalg.norm(result.T[ok] - T[ok], axis=1)
                            / np.linalg.norm(T[ok], axis=1))))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--methods", nargs="+", default=["projection", "direct", "refine"],
                        choices=["projection", "direct", "refine"],
                        help="the studies to time (the loop of 10^4 refine trials takes minutes)")
    args = parser.parse_args(argv)
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    batched("projection", camera, cube, 200, 0)                  # warm up

    print(f"Monte Carlo studies on the 32-point cube, 0.1 mm / 0.5 px, median of "
          f"{args.repeat} runs")
    print(f"{'method':<12}{'trials':>8}{'batched':>12}{'loop':>12}{'speed-up':>10}"
          f"{'max rel. diff':>15}")
    for method in args.methods:
        for trials in (2000, args.trials):
            t_batch = median_time(lambda m=method, n=trials: batched(m, camera, cube, n, 1),
                                  args.repeat)
            loop_repeat = 1 if trials > 2000 else max(1, args.repeat // 2)
            t_loop = median_time(lambda m=method, n=trials: loop(m, camera, cube, n, 1),
                                 loop_repeat)
            diff = max_difference(batched(method, camera, cube, trials, 1),
                                  loop(method, camera, cube, trials, 1))
            print(f"{method:<12}{trials:>8}{1000 * t_batch:>10.0f} ms{1000 * t_loop:>9.0f} ms"
                  f"{t_loop / t_batch:>9.1f}x{diff:>15.1e}")


if __name__ == "__main__":
    main()
