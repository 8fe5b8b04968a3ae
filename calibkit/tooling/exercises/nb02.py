r"""Exercise checks of notebook 02, the direct method's homogeneous system (§2.1, §2.3).

``check_direct_system(direct_system_student)``
    The ``(N, 8)`` matrix ``A`` of eq. (4)-(6), one row per point, exactly as eq. (4) writes it:
    :math:`(x_i X_i, x_i Y_i, x_i Z_i, x_i, -y_i X_i, -y_i Y_i, -y_i Z_i, -y_i)` with
    :math:`(x_i, y_i)` relative to the image centre.
``check_solve_for_v(solve_for_v_student)``
    The unit solution ``v`` of :math:`A v = 0` (eq. 18-19), either sign, and a ``ValueError``
    for coplanar points, where the solution is not unique.

Mix-ups that are named: raw pixel coordinates instead of coordinates relative to the centre,
the centre added instead of subtracted, x and y swapped, a missing minus sign, the two halves
of the row in the wrong order, the projection matrix method's ``2N x 12`` system, a non-unit
``v``, the singular vector of the largest singular value, and a column of ``V^T`` for a row.
"""

from __future__ import annotations

import functools

import numpy as np

from ...chapter.camera import Camera, chapter_camera, look_at
from ...chapter.direct import calibrate_direct, direct_system
from ...chapter.svd import solve_homogeneous
from ...chapter.target import calibration_cube
from ._core import (
    Case,
    _as_array,
    check_array,
    check_up_to_scale,
    diagnose,
    grade,
    same_line,
)

__all__ = ["check_direct_system", "check_solve_for_v"]

SEED = 20_202

ROW = "one row (xX, xY, xZ, x, -yX, -yY, -yZ, -y) per point"


def _rows(world, x, y):
    Ph = np.column_stack([world, np.ones(len(world))])
    return x[:, None] * Ph, y[:, None] * Ph


def _system_variants(world, image, center):
    world = np.asarray(world, float)
    image = np.asarray(image, float)
    c = np.asarray(center, float)
    x, y = (image - c).T
    xP, yP = _rows(world, x, y)
    rxP, ryP = _rows(world, *image.T)
    axP, ayP = _rows(world, *(image + c).T)
    return [
        ("you used the pixel coordinates (x_im, y_im); eq. (4) needs them relative to the image "
         "centre: x = x_im - o_x, y = y_im - o_y", np.hstack([rxP, -ryP])),
        ("you added the image centre; eq. (4) uses x = x_im - o_x, y = y_im - o_y",
         np.hstack([axP, -ayP])),
        ("x and y are swapped: the first four columns multiply x = x_im - o_x, the last four "
         "-y (eq. 4)", np.hstack([yP, -xP])),
        ("the last four columns need a minus sign: eq. (4) is x X v1 + ... + x v4 - y X v5 - ... "
         "- y v8 = 0", np.hstack([xP, yP])),
        ("the minus sign is on the wrong half: the x-terms come with +, the y-terms with -",
         np.hstack([-xP, yP])),
        ("the two halves are in the wrong order: v = (r21, r22, r23, T_y, αr11, αr12, αr13, "
         "αT_x) (eq. 5) puts the x-terms first", np.hstack([-yP, xP])),
        ("the ones column is in the wrong place: within each half the order is X, Y, Z, 1",
         np.hstack([xP[:, [3, 0, 1, 2]], -yP[:, [3, 0, 1, 2]]])),
    ]


def _check_system(actual, expected, *, args):
    n = len(args[0])
    shape = np.shape(actual) if not isinstance(actual, (tuple, dict)) else None
    if shape == (2 * n, 12):
        return (f"A has shape (2N, 12) = {shape}: that is the projection matrix method's "
                f"system (eq. 33); the direct method has one row of 8 per point, shape ({n}, 8)")
    # relative to A's scale: float32 rounds A's entries (up to ~1e5) by ~1e-7 of their size;
    # every listed slip changes whole columns by far more
    scale = float(np.abs(expected).max())
    message = check_array(actual, expected, name="A", meaning=ROW, rtol=1e-6,
                          atol=1e-9 * scale)
    if message is None:
        return None
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "A", None)
    if shape_problem:
        return message
    if "sign is flipped" in message:
        return ("A: every entry has the opposite sign. -A has the same solutions, but the "
                "exercise asks for the rows exactly as eq. (4) writes them: +x X first")
    return diagnose(actual, _system_variants(*args), rtol=1e-6, atol=1e-9 * scale) or message


def _random_camera(rng, eye, target, fx, fy, center):
    R, T = look_at(eye, target)
    return Camera(fx, fy, center[0], center[1], R, T)


def _system_cases():
    rng = np.random.default_rng(SEED)
    cube = calibration_cube()
    cases = []

    def add(label, world, cam, hidden=False, noise=0.0):
        image = cam.project(world) + noise * rng.standard_normal((len(world), 2))
        args = (np.asarray(world, float), image, np.array(cam.center))
        cases.append(Case(label, args, expected=direct_system(*args),
                          check=functools.partial(_check_system, args=args), hidden=hidden))

    cam = _random_camera(rng, [-2800.0, -2500.0, 2400.0], [500, 500, 450], 900.0, 1000.0,
                         (310.0, 250.0))
    add("10 cube points, centre (310, 250)", cube.points[rng.permutation(32)[:10]], cam)
    cam = _random_camera(rng, [-1500.0, -3600.0, 1500.0], [450, 550, 500], 1200.0, 1150.0,
                         (256.0, 200.0))
    add("all 32 cube points, 0.5 px noise", cube.points, cam, noise=0.5)
    cam = _random_camera(rng, [-3500.0, -900.0, 3000.0], [500, 500, 500], 800.0, 800.0,
                         (400.0, 300.0))
    add("a single point, shape (1, 3)", cube.points[[7]], cam)
    cam = _random_camera(rng, [-3000.0, -3000.0, -1500.0], [500, 500, 500], 1400.0, 1000.0,
                         (640.0, 360.0))
    add("hidden: camera below the cube, 12 points", cube.points[rng.permutation(32)[:12]], cam,
        hidden=True)
    return cases


def check_direct_system(student, hidden=False):
    """Grade ``student(world, image, center) -> A`` of shape (N, 8) against eq. (4).  3 points."""
    return grade("Build A of eq. (4)-(6)", student, _system_cases(), 3, hidden=hidden,
                 reference=direct_system)


# -- exercise 2: solve for v --------------------------------------------------------------------


class _Raised:
    """What the wrapped student function returns when it raised a ValueError."""

    def __init__(self, error):
        self.error = error

    def __repr__(self):
        return f"raised {type(self.error).__name__}"


def _catch_value_error(student):
    """Wrap ``student`` so a ValueError becomes a returned :class:`_Raised` (for the check)."""
    if not callable(student):
        return student

    @functools.wraps(student)
    def wrapped(*args, **kwargs):
        try:
            return student(*args, **kwargs)
        except NotImplementedError:
            raise
        except ValueError as error:
            return _Raised(error)

    return wrapped


def _check_v(actual, expected, *, args):
    """v up to sign within 1e-5 per entry of the unit vectors (v is a unit direction; the SVD
    is good to ~1e-12 here, the eigenvectors of A^T A to ~1e-6); for points on one plane,
    ValueError.

    The cases come in four equal groups, so that each typical slip keeps at most 3/4: faces
    flat to 1e-8..1e-7 mm (an absolute rank threshold), exact data on both faces (a test of
    σ8 instead of σ7), 7 points, fewer equations than unknowns (a reduced SVD), and the rest
    (noisy data, exactly coplanar faces).

    The rank test must be relative: the points flat to 1e-7 mm give σ7 ≈ 7e-6 (above any
    absolute threshold such as 1e-10, in mm² px) but σ7/σ1 ≈ 2e-11, rank 5 to within rounding of
    A's entries, which are ~1e5 times larger."""
    world, image, center = args
    if isinstance(expected, _Raised):
        if isinstance(actual, _Raised):
            return None
        s = np.linalg.svd(direct_system(world, image, center), compute_uv=False)
        if s[-2] > 1e-10:
            return (f"points on one plane to within rounding: σ7 = {s[-2]:.2g} is not tiny on "
                    f"its own, but σ7/σ1 = {s[-2] / s[0]:.1g}, so v is not unique and your "
                    f"function should raise ValueError. Compare σ7 with σ1 (a relative "
                    f"threshold), not with a fixed number: A's scale is that of the data")
        return ("coplanar points: A has rank 5, so v is not unique; your function should "
                "raise ValueError (look at the singular values: σ7/σ1 is tiny)")
    if isinstance(actual, _Raised):
        said = f"your function raised {type(actual.error).__name__}: {actual.error}"
        s = np.linalg.svd(direct_system(world, image, center), compute_uv=False)
        if s[-1] <= 1e-10 * s[0]:
            return (f"{said}. On exact data σ8 = 0 is expected (σ8/σ1 = {s[-1] / s[0]:.0e}): "
                    f"that is the null vector v itself. v is unique when only one singular "
                    f"value vanishes: test σ7/σ1 (here {s[-2] / s[0]:.1g})")
        return said
    if isinstance(actual, tuple):
        return f"v: returned a tuple of {len(actual)} items; return only v, of shape (8,)"
    # 1e-5 per entry of the unit vectors: the SVD of A is good to ~1e-12, an eigenvector of
    # A^T A (a valid route, which squares A's condition number) to ~1e-6 on the 7-point
    # systems; every listed slip turns v by whole degrees
    message = check_up_to_scale(actual, expected, name="v", tol=1e-5)
    if message is None:                       # the right line: is it the unit vector on it?
        return check_up_to_scale(actual, expected, name="v", tol=1e-5, unit=True)
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "v", None)
    if shape_problem:
        return message
    Vt = np.linalg.svd(direct_system(world, image, center))[2]
    return diagnose(actual, [
        ("v belongs to the *largest* singular value (the first row of V^T); the solution of "
         "eq. (19) is the last row, e_8", Vt[0]),
        ("v is the last *column* of V^T; the singular vectors are its rows: take Vt[-1]",
         Vt[:, -1]),
        ("with 7 equations for 8 unknowns a reduced SVD (full_matrices=False) returns only 7 "
         "rows of V^T, and its last is not the null vector: the null vector is the 8th row of "
         "the full V^T (np.linalg.svd(A), the default)",
         lambda: np.linalg.svd(direct_system(world, image, center), full_matrices=False)[2][-1]
         if len(world) < 8 else None),
        ("you solved the system built from pixel coordinates, without subtracting the image "
         "centre: eq. (4) uses x = x_im - o_x, y = y_im - o_y",
         lambda: np.linalg.svd(direct_system(world, image, np.zeros(2)))[2][-1]),
    ], match=same_line) or message


def _v_cases():
    rng = np.random.default_rng(SEED + 1)
    cube = calibration_cube()
    cases = []

    def add(label, world, cam, noise=0.0, hidden=False):
        image = cam.project(world) + noise * rng.standard_normal((len(world), 2))
        args = (np.asarray(world, float), image, np.array(cam.center))
        try:
            expected = solve_homogeneous(direct_system(*args))[0]
        except ValueError as error:
            expected = _Raised(error)
        cases.append(Case(label, args, expected=expected,
                          check=functools.partial(_check_v, args=args), hidden=hidden))

    cam = chapter_camera(distance=3800.0, tilt=25.0, azimuth=50.0)
    add("exact data, 32 points (rank 7)", cube.points, cam)
    cam = _random_camera(rng, [-2600.0, -3300.0, 1800.0], [500, 500, 450], 1000.0, 1100.0,
                         (300.0, 260.0))
    add("1 px noise, 20 points (rank 8: the smallest singular value)",
        cube.points[rng.permutation(32)[:20]], cam, noise=1.0)
    face = np.asarray(cube.face) == "y"
    add("coplanar points (one face): raise ValueError", cube.points[face], cam)
    add("one face flat to 1e-7 mm (σ7/σ1 ≈ 2e-11): raise ValueError",
        _flat_to(cube.points[face], 1, 1e-7, rng), cam)
    # seven points, fewer rows than unknowns: the null vector is the 8th row of the full V^T
    # (a reduced SVD, full_matrices=False, has only 7 rows)
    seven = cube.points[[0, 3, 6, 9, 17, 21, 30]]
    add("7 points on both faces (A is 7 x 8)", seven, cam)
    cam = chapter_camera(distance=5000.0, tilt=35.0, azimuth=30.0)
    add("hidden: 0.3 px noise, all points", cube.points, cam, noise=0.3, hidden=True)
    add("hidden: exact data, 10 points", cube.points[rng.permutation(32)[:10]], cam,
        hidden=True)
    add("hidden: 2 px noise, 14 points", cube.points[rng.permutation(32)[:14]],
        _random_camera(rng, [-3200.0, -2000.0, 2600.0], [500, 500, 450], 900.0, 950.0,
                       (320.0, 240.0)), noise=2.0, hidden=True)
    other = ~face
    add("hidden: the other face, exactly coplanar", cube.points[other], cam, hidden=True)
    add("hidden: the other face, flat to 1e-7 mm", _flat_to(cube.points[other], 0, 1e-7, rng),
        cam, hidden=True)
    add("hidden: one face with 0.5 px noise", cube.points[face], cam, noise=0.5, hidden=True)
    for k in range(5):
        pick = np.concatenate([rng.permutation(np.flatnonzero(face))[:3 + k % 2],
                               rng.permutation(np.flatnonzero(~face))[:4 - k % 2]])
        add(f"hidden: 7 points on both faces ({k + 1}), exact", cube.points[pick], cam,
            hidden=True)
    add("hidden: exact data, 20 points", cube.points[rng.permutation(32)[:20]],
        chapter_camera(distance=4200.0, tilt=30.0, azimuth=45.0), hidden=True)
    for k, n in enumerate([12, 32, 9]):
        add(f"hidden: exact data, {n} points, another camera ({k + 1})",
            cube.points[rng.permutation(32)[:n]],
            chapter_camera(distance=3600.0 + 500 * k, tilt=22.0 + 6 * k, azimuth=38.0 + 7 * k),
            hidden=True)
    add("hidden: one face flat to 5e-8 mm, 0.5 px noise", _flat_to(cube.points[face], 1, 5e-8,
                                                                 rng), cam, noise=0.5,
        hidden=True)
    for k, (distance, tilt) in enumerate([(3500.0, 40.0), (4800.0, 15.0)]):
        add(f"hidden: a face flat to 1e-7 mm, another camera ({k + 1})",
            _flat_to(cube.points[face if k else other], 1 if k else 0, 1e-7, rng),
            chapter_camera(distance=distance, tilt=tilt, azimuth=35.0 + 15 * k), hidden=True)
    add("hidden: the other face flat to 2e-8 mm, seen from farther",
        _flat_to(cube.points[other], 0, 2e-8, rng),
        chapter_camera(distance=6500.0, tilt=20.0, azimuth=60.0), hidden=True)
    return cases


def _flat_to(points, axis, depth, rng):
    """``points`` moved off their plane (coordinate ``axis``) by ``depth`` mm at most."""
    points = np.array(points, dtype=float)
    points[:, axis] += depth * rng.uniform(-1.0, 1.0, len(points))
    return points


def check_solve_for_v(student, hidden=False):
    """Grade ``student(world, image, center) -> v`` (unit, any sign; ValueError if coplanar).

    3 points.
    """
    return grade("Solve A v = 0 for v, eq. (18)-(19)", _catch_value_error(student), _v_cases(),
                 3, hidden=hidden, reference=(solve_homogeneous, calibrate_direct))
