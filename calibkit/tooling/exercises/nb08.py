r"""Exercise checks of notebook 08, the real data sets.  They need no data files.

``check_tsai_to_opencv(tsai_to_opencv_student)``
    ``tsai_to_opencv_student(kappa1, f)`` converts Tsai's radial distortion
    :math:`\kappa_1` (1/mm², undistortion in sensor millimetres,
    :math:`X_u = X_d (1 + \kappa_1 r_d^2)`) into OpenCV's ``(k1, k2)`` (distortion of the
    normalised coordinates, :math:`x_d = x_u (1 + k_1 r_u^2 + k_2 r_u^4)`), to second order:
    :math:`k_1 = -\kappa_1 f^2`, :math:`k_2 = 3 \kappa_1^2 f^4`.  2 points.
``check_projection_distance(projection_distance_student)``
    ``projection_distance_student(M, P)``: the Frobenius norm of the difference of M and P, each
    first scaled to unit Frobenius norm with the sign that makes :math:`\det A_{:, :3} > 0`,
    so that neither scale nor sign matters.  2 points.

Mix-ups that are named: the sign of :math:`k_1` (Tsai undistorts, OpenCV distorts); a missing
power of ``f`` (millimetres against normalised coordinates); :math:`k_2 = \kappa_1^2 f^4`
without the 3; the pair in the wrong order; a norm of the last row (the chapter's §3.2 scale)
instead of the whole matrix; the sign from :math:`m_{34} > 0` instead of the determinant, or no
sign fixed at all; the squared norm; the difference matrix itself.
"""

from __future__ import annotations

import functools

import numpy as np

from ...beyond.datasets import tsai_to_opencv
from ...chapter.camera import Camera, chapter_camera, look_at
from ._core import Case, _as_number, grade, shown_pair

__all__ = ["check_tsai_to_opencv", "check_projection_distance", "projection_distance",
           "tsai_to_opencv", "unit_projection_matrix"]

SEED = 80_808
RTOL = 1e-6


def unit_projection_matrix(M):
    """M / ||M||_F with det M[:, :3] > 0."""
    M = np.asarray(M, dtype=float)
    M = M / np.linalg.norm(M)
    return M * np.sign(np.linalg.det(M[:, :3]))


# -- exercise 1: Tsai's kappa1 in OpenCV's terms ----------------------------------------------


def _check_k(actual, expected, *, kappa1, f):
    if actual is None:
        return "returned None; return the pair (k1, k2)"
    try:
        values = list(actual)
    except TypeError:
        return f"returned a single {type(actual).__name__}; return the pair (k1, k2)"
    if len(values) != 2:
        return f"returned {len(values)} values; return two: (k1, k2)"
    got = []
    for name, value in zip(("k1", "k2"), values, strict=True):
        number, message = _as_number(value, name)
        if message:
            return message
        got.append(number)
    k1, k2 = expected
    ok = [np.isclose(g, e, rtol=RTOL, atol=0) for g, e in zip(got, expected, strict=True)]
    if all(ok):
        return None
    variants = [
        ((k2, k1), "the pair is in the wrong order: return (k1, k2)"),
        ((-k1, k2), "k1 has the wrong sign: Tsai's kappa1 undistorts (X_u = X_d (1 + kappa1 "
                    "r^2)) while OpenCV's k1 distorts, so k1 = -kappa1 f^2"),
        ((kappa1, k2), "k1 is still in 1/mm^2: OpenCV's r is in normalised units, r_mm = f r, "
                       "so multiply by f^2"),
        ((-kappa1 * f, k2), "one power of f is missing: r^2 in mm is f^2 times r^2 in "
                            "normalised units"),
        ((k1, k2 / 3), "k2 lacks the factor 3: inverting x_u = x_d (1 + kappa r_d^2) gives "
                       "x_d = x_u (1 - kappa r_u^2 + 3 kappa^2 r_u^4 - ...)"),
        ((k1, 0.0), "k2 is zero: the inverse of Tsai's one-term model has a second term, "
                    "3 kappa1^2 f^4"),
        ((k1, -k2), "k2 has the wrong sign: it is +3 kappa1^2 f^4 whatever the sign of kappa1"),
        ((-kappa1 * f, 3 * kappa1**2 * f**2), "one power of f is missing in both: r_mm = f r, so "
         "r_mm^2 = f^2 r^2 and r_mm^4 = f^4 r^4: k1 = -kappa1 f^2, k2 = 3 kappa1^2 f^4"),
        ((-kappa1 / f**2, 3 * kappa1**2 / f**4), "you divided by the powers of f: r_mm = f r "
         "makes r_mm^2 = f^2 r^2, so kappa1 r_mm^2 = (kappa1 f^2) r^2: multiply"),
        ((k1, 3 * kappa1**2 * f**2), "k2 needs f^4, not f^2: it multiplies r_mm^4 = f^4 r^4"),
        ((k1, 2 * kappa1**2 * f**4), "k2's factor is 3: x_d = x_u (1 - kappa r_u^2 + "
         "3 kappa^2 r_u^4 - ...) (invert the series to second order)"),
    ]
    for candidate, message in variants:
        if all(np.isclose(g, c, rtol=RTOL, atol=0) for g, c in zip(got, candidate, strict=True)):
            return message
    wrong = [f"{n} is {g:.6g}, expected {e:.6g}" for n, g, e, good in
             zip(("k1", "k2"), got, expected, ok, strict=True) if not good]
    return "; ".join(wrong)


def _k_cases():
    cases = []
    for label, kappa1, f, hidden in [
        ("Willson's truth: kappa1 = -6e-4 / mm^2, f = 70 mm", -6e-4, 70.0, False),
        ("pincushion: kappa1 = +2e-3 / mm^2, f = 16 mm", 2e-3, 16.0, False),
        ("a short lens: kappa1 = -0.24 / mm^2, f = 1.9 mm", -0.24, 1.9, False),
        ("hidden: kappa1 = -3.3e-5 / mm^2, f = 25 mm", -3.3e-5, 25.0, True),
    ]:
        cases.append(Case(label, (kappa1, f), expected=tsai_to_opencv(kappa1, f),
                          check=functools.partial(_check_k, kappa1=kappa1, f=f),
                          hidden=hidden))
    return cases


def check_tsai_to_opencv(student, hidden=False):
    """Grade ``student(kappa1, f) -> (k1, k2)``.  2 points."""
    return grade("Tsai's kappa1 as OpenCV's k1, k2", student, _k_cases(), 2, hidden=hidden,
                 reference=tsai_to_opencv)


# -- exercise 2: the distance of two projection matrices ---------------------------------------


def projection_distance(M, P):
    """||unit(M) - unit(P)||_F, blind to the scale and the sign of either matrix."""
    return float(np.linalg.norm(unit_projection_matrix(M) - unit_projection_matrix(P)))


def _standard(A, scale="frobenius", sign="det"):
    A = np.asarray(A, dtype=float)
    A = A / (np.linalg.norm(A) if scale == "frobenius" else np.linalg.norm(A[2, :3]))
    if sign == "det":
        return A * np.sign(np.linalg.det(A[:, :3]))
    if sign == "m34":
        return A * np.sign(A[2, 3])
    if sign == "m11":
        return A * np.sign(A[0, 0])
    return A


def _check_distance(actual, expected, *, M, P):
    if actual is not None and np.shape(actual) == (3, 4):
        return ("returned a 3 x 4 matrix, the difference itself; return its Frobenius norm, "
                "one number")
    value, message = _as_number(actual, "distance")
    if message:
        return message
    if np.isclose(value, expected, rtol=1e-6, atol=1e-12):
        return None
    got, want = shown_pair(value, expected)
    found = f"distance is {got}, expected {want}"
    variants = [
        (np.linalg.norm(_standard(M, "row") - _standard(P, "row")),
         "that is the chapter's scale, ||(m31, m32, m33)|| = 1 (§3.2); the docstring asks for "
         "unit Frobenius norm, np.linalg.norm of the whole matrix"),
        (np.linalg.norm(_standard(M, sign="m34") - _standard(P, sign="m34")),
         "the sign follows m34 > 0 (T_z > 0), which fails when the world origin is behind the "
         "camera; use the sign of det M[:, :3]"),
        (np.linalg.norm(_standard(M, sign=None) - _standard(P, sign=None)),
         "the sign is not fixed: M and -M are the same camera; multiply each by the sign of "
         "det A[:, :3]"),
        (expected**2, "that is the squared norm; take the square root"),
        (np.linalg.norm(M - P), "the matrices were compared as they are; bring each to the "
                                "standard form (unit norm, det A[:, :3] > 0) first"),
        (np.linalg.norm(_standard(M) - np.asarray(P, float)), "only M was brought to the "
         "standard form; P needs it as well (its scale and sign are as arbitrary as M's)"),
        (np.linalg.norm(np.asarray(M, float) - _standard(P)), "only P was brought to the "
         "standard form; M needs it as well"),
        (np.abs(_standard(M) - _standard(P)).max(), "that is the largest entry of the "
         "difference; the distance is its Frobenius norm, the square root of the sum of all "
         "twelve squares"),
        (np.linalg.norm(_standard(M) - _standard(P), 2), "that is the spectral norm (the "
         "largest singular value) of the difference; the distance is its Frobenius norm, "
         "np.linalg.norm(D) without ord"),
        (min(np.linalg.norm(_standard(M, sign=None) - _standard(P, sign=None)),
             np.linalg.norm(_standard(M, sign=None) + _standard(P, sign=None))),
         "you took the smaller of |M - P| and |M + P| (unit norm): the docstring fixes each "
         "sign by det A[:, :3] > 0, which is not always the closer one"),
        (np.linalg.norm(_standard(M, sign="m11") - _standard(P, sign="m11")),
         "the sign follows m11 > 0; the docstring fixes it by det A[:, :3] > 0"),
    ]
    named = [why for candidate, why in variants
             if np.isclose(value, candidate, rtol=1e-6, atol=1e-12)
             and not np.isclose(candidate, expected, rtol=1e-6, atol=1e-12)]
    if len(named) == 1:
        return f"{found}: {named[0]}"
    if named:            # on this case several slips give the same number
        return f"{found}. Each of these gives your number here: " + "; ".join(named)
    return found


def _distance_cases():
    rng = np.random.default_rng(SEED)
    cases = []

    def add(label, cam, other, scale_m, scale_p, hidden=False):
        M = scale_m * cam.projection_matrix()
        P = scale_p * other.projection_matrix()
        cases.append(Case(label, (M.copy(), P.copy()), expected=projection_distance(M, P),
                          check=functools.partial(_check_distance, M=M, P=P), hidden=hidden))

    def origin_at(camera, depth):
        """The same camera with the world origin on its optical axis at ``depth`` mm."""
        d = camera.position + depth * camera.R[2]
        return camera.replace(T=camera.T + camera.R @ d)

    cam = chapter_camera()
    add("the chapter camera times 3.7 against a 5 px longer lens times -0.002", cam,
        cam.replace(fx=cam.fx + 5, fy=cam.fy + 5), 3.7, -0.002)
    near = origin_at(chapter_camera(azimuth=50.0), 4.0)
    add("world origin 4 mm in front of the camera against a pose 10 mm further back "
        "(T_z < 0), times 12 and -0.5", near, near.replace(T=near.T - [0.0, 0.0, 10.0]), 12.0,
        -0.5)
    far = chapter_camera(distance=5000)
    add("a farther camera, two poses 20 mm apart, times -40 and 0.3", far,
        far.replace(T=far.T + [20.0, 0.0, 0.0]), -40.0, 0.3)
    other = chapter_camera(tilt=20.0, azimuth=60.0)
    straddle = origin_at(other, -3.0)
    add("hidden: world origin 3 mm behind against 5 mm in front, random scales", straddle,
        straddle.replace(T=straddle.T + [0.0, 2.0, 8.0]), float(rng.uniform(-50, -1)),
        float(rng.uniform(1, 50)), hidden=True)
    add("hidden: another pose, an f_y 10 px off", other, other.replace(fy=other.fy - 10),
        float(rng.uniform(1, 50)), float(rng.uniform(-50, -1)), hidden=True)
    for k, (azimuth, depth) in enumerate([(30.0, 6.0), (55.0, 2.5), (42.0, 4.0)]):
        ahead = origin_at(chapter_camera(azimuth=azimuth, tilt=25.0 + 5 * k), depth)
        add(f"hidden: world origin {depth:g} mm in front against {depth + 3:g} mm further back "
            f"(T_z < 0) ({k + 1})", ahead,
            ahead.replace(T=ahead.T + [1.0, 0.0, -(depth + 3.0)]), -(2.0 + k), 7.0 + k,
            hidden=True)
    # a camera for which m11 = -f_x r11 + o_x r31 is close to 0: a principal point 40 px to
    # either side flips m11's sign (and not det M[:, :3]'s), so a sign rule by m11 fails
    for k, eye in enumerate([(-4000.0, 2000.0, 1500.0), (-4000.0, 2000.0, 3000.0),
                             (-4000.0, 2000.0, -1500.0), (-4000.0, 2000.0, 500.0)]):
        R, T = look_at(eye, [500.0, 500.0, 450.0])
        zero = 930.0 * R[0, 0] / R[2, 0]
        cam_a = Camera(930.0, 1240.0, zero - 40.0, 256.0, R, T)
        add(("hidden: " if k else "") + f"o_x {zero - 40:.0f} against {zero + 40:.0f} px: m11 "
            f"changes sign, det M[:, :3] does not ({k + 1})", cam_a,
            cam_a.replace(ox=zero + 40.0), 2.0 + k, -(1.0 + k), hidden=bool(k))
    # cameras on the far side of the cube: m11 and det M[:, :3] have opposite signs, so a sign
    # rule by m11 differs from the determinant's
    for k, eye in enumerate([(3000.0, 3000.0, 2000.0), (-2000.0, 4000.0, 1500.0),
                             (3500.0, 500.0, 2500.0), (500.0, 4000.0, -1500.0)]):
        R, T = look_at(eye, [500.0, 500.0, 450.0])
        back = Camera(930.0, 1240.0, 256.0, 256.0, R, T)
        label = (f"a camera behind the cube from {tuple(int(e) for e in eye)}, its T 6 mm off, "
                 f"times {1.5 + k:g} and {-(0.5 + k):g}")
        add(("hidden: " if k else "") + label, back, back.replace(T=back.T + [6.0, -3.0, 2.0]),
            1.5 + k, -(0.5 + k), hidden=bool(k))
    return cases


def check_projection_distance(student, hidden=False):
    """Grade ``student(M, P) -> float``, the scale- and sign-blind distance.  2 points."""
    return grade("The distance of two projection matrices", student, _distance_cases(), 2,
                 hidden=hidden, reference=(projection_distance, unit_projection_matrix))
