"""Speed of the two linear calibrations (not collected by pytest).

Run: ``python tests/benchmarks/bench_calibrate.py``.  Prints medians over repeated runs and the
ratio to the budget: 300 us for each method on the 32-point cube, 3 s for the projection matrix
method on 10^6 points, whose peak memory is compared with the size of its 2N x 12 system.

The budget was set where a plain numpy DLT with its decomposition (``plain_dlt``: Hartley
normalisation, one SVD, an RQ decomposition, no checks and no result) took about 150 us; that
line is printed too, with each method's time as a multiple of it, a figure that does not depend
on the machine.  So is ``lean_projection``, the projection method's steps, outputs and main
checks for one set in the leanest numpy: about the least time that method takes on the machine.
"""

from __future__ import annotations

import statistics
import time
import tracemalloc

import numpy as np

import calibkit as ck


def median_time(fn, repeat, number=1):
    """Median wall time of ``fn()`` in seconds over ``repeat`` batches of ``number`` calls."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


def plain_dlt(world, image):
    """K, R, t of the 32-point cube the shortest honest way: the speed reference."""
    def hartley(p):
        c = p.mean(axis=0)
        s = np.sqrt(p.shape[1]) / np.linalg.norm(p - c, axis=1).mean()
        T = np.diag([s] * p.shape[1] + [1.0])
        T[:-1, -1] = -s * c
        return T, np.c_[p, np.ones(len(p))] @ T.T
    Tw, w = hartley(world)
    Ti, x = hartley(image)
    A = np.zeros((2 * len(w), 12))
    A[0::2, 0:4], A[0::2, 8:12] = w, -x[:, :1] * w
    A[1::2, 4:8], A[1::2, 8:12] = w, -x[:, 1:2] * w
    M = np.linalg.solve(Ti, np.linalg.svd(A, full_matrices=False)[2][-1].reshape(3, 4) @ Tw)
    M *= np.sign(np.linalg.det(M[:, :3]))         # the sign that gives a proper rotation
    Q, U = np.linalg.qr(M[::-1, :3].T)            # RQ of M's left 3 x 3 by a flipped QR
    K, R = U.T[::-1, ::-1], Q.T[::-1]
    D = np.diag(np.sign(np.diag(K)))
    K, R = K @ D, D @ R
    return K / K[2, 2], R, np.linalg.solve(K, M[:, 3])


def lean_projection(world, image):
    """The projection method's whole work for one set in the leanest numpy: the same steps and
    outputs as ``calibrate_projection`` (camera, residuals, RMS, M's RMS, skew, singular
    values; checked against it in ``main``) and its main checks (finite input, flatness, rank,
    depths), but no stacks, no messages, no result objects, and not the singular-M, f^2 > 0
    and det R > 0 tests.  About the least time this method takes on the machine; not part of
    the library."""
    world, image = np.asarray(world, float), np.asarray(image, float)
    if not (np.isfinite(world).all() and np.isfinite(image).all()):
        raise ValueError("non-finite input")
    n = len(world)
    mw, mi = world.mean(axis=0), image.mean(axis=0)
    cw, ci = world - mw, image - mi
    s = np.linalg.svd(cw, compute_uv=False)
    if s[2] < 1e-3 * s[0]:
        raise ValueError("flat")
    kw, ki = np.sqrt(3 * n / (cw * cw).sum()), np.sqrt(2 * n / (ci * ci).sum())
    w, x = kw * cw, ki * ci
    A = np.zeros((n, 2, 12))
    A[:, 0, :3], A[:, 0, 3], A[:, 1, 4:7], A[:, 1, 7] = w, 1, w, 1
    A[:, 0, 8:11], A[:, 0, 11] = -x[:, :1] * w, -x[:, 0]
    A[:, 1, 8:11], A[:, 1, 11] = -x[:, 1:] * w, -x[:, 1]
    _, sv, Vt = np.linalg.svd(A.reshape(-1, 12), full_matrices=False)
    if sv[10] < 1e-12 * sv[0]:
        raise ValueError("rank")
    M = Vt[-1].reshape(3, 4)
    M = np.column_stack([kw * M[:, :3], M[:, 3] - kw * M[:, :3] @ mw])     # M H_w
    M[:2] = M[:2] / ki + mi[:, None] * M[2]                                # H_i^-1 M
    det = np.linalg.det(M[:, :3])
    M *= np.sign(det) / np.linalg.norm(M[2, :3])
    G = M[:, :3] @ M[:, :3].T
    ox, oy = G[0, 2], G[1, 2]
    fx, fy = np.sqrt(G[0, 0] - ox**2), np.sqrt(G[1, 1] - oy**2)
    RT = np.vstack([(ox * M[2] - M[0]) / fx, (oy * M[2] - M[1]) / fy, M[2]])
    U, _, Vt3 = np.linalg.svd(RT[:, :3])
    R = U @ Vt3
    P = world @ R.T + RT[:, 3]
    if (P[:, 2] <= 0).any():
        raise ValueError("behind")
    residuals = image - (-P[:, :2] / P[:, 2:] * (fx, fy) + (ox, oy))
    h = world @ M[:, :3].T + M[:, 3]
    d = image - h[:, :2] / h[:, 2:]
    skew = -(G[0, 1] - ox * oy) / fy
    return (fx, fy, ox, oy, R, RT[:, 3], residuals, np.sqrt((residuals**2).sum() / n),
            np.sqrt((d * d).sum() / n), skew, sv)


def main():
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    rng = np.random.default_rng(0)
    image = camera.project(cube.points) + rng.normal(0, 0.5, (len(cube.points), 2))
    budget = 300e-6
    print(f"{'case':<44}{'median':>12}{'budget':>10}{'ratio':>8}{'x plain':>9}")
    plain = median_time(lambda: plain_dlt(cube.points, image), repeat=50, number=40)
    print(f"{'plain numpy DLT + RQ (reference)':<44}{plain * 1e6:>9.0f} us{'':>10}{'':>8}"
          f"{1:>9.2f}")
    ours, floor = ck.calibrate_projection(cube.points, image), lean_projection(cube.points, image)
    gap = max(abs(ours.camera.fx - floor[0]), abs(ours.camera.R - floor[4]).max(),
              abs(ours.residuals - floor[6]).max(), abs(ours.info["skew"] - floor[9]))
    assert gap < 1e-9, f"the lean reference disagrees with calibrate_projection by {gap:.3g}"
    lean = median_time(lambda: lean_projection(cube.points, image), repeat=50, number=40)
    print(f"{'lean numpy projection method (floor)':<44}{lean * 1e6:>9.0f} us{'':>10}{'':>8}"
          f"{lean / plain:>9.2f}")
    for name, fn in [
        ("calibrate_projection, 32 points", lambda: ck.calibrate_projection(cube.points, image)),
        ("calibrate_direct, 32 points (centre known)",
         lambda: ck.calibrate_direct(cube.points, image, camera.center)),
    ]:
        t = median_time(fn, repeat=50, number=40)
        print(f"{name:<44}{t * 1e6:>9.0f} us{budget * 1e6:>7.0f} us{t / budget:>8.2f}"
              f"{t / plain:>9.2f}")

    n = 10**6
    world = rng.uniform([0, 0, 0], [1000, 1000, 1000], (n, 3))
    big = camera.project(world) + rng.normal(0, 0.5, (n, 2))
    t = median_time(lambda: ck.calibrate_projection(world, big), repeat=5)
    print(f"{'calibrate_projection, 10^6 points':<44}{t:>10.2f} s{3:>8.0f} s{t / 3:>8.2f}")
    tracemalloc.start()
    ck.calibrate_projection(world, big)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    system = 2 * n * 12 * 8
    print(f"peak memory {peak / 2**20:.0f} MiB = {peak / system:.2f} x the 2N x 12 system "
          f"({system / 2**20:.0f} MiB)")


if __name__ == "__main__":
    main()
