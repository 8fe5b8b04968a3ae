r"""Exercise checks of notebook 08, the real data sets.  They need no data files.

``check_tsai_to_opencv(tsai_to_opencv_student)``
    ``tsai_to_opencv_student(kappa1, f)`` converts Tsai's radial distortion
    :math:`\kappa_1` (1/mm², undistortion in sensor millimetres,
    :math:`X_u = X_d (1 + \kappa_1 r_d^2)`) into OpenCV's ``(k1, k2)`` (distortion of the
    normalised coordinates, :math:`x_d = x_u (1 + k_1 r_u^2 + k_2 r_u^4)`), to second order:
    :math:`k_1 = -\kappa_1 f^2`, :math:`k_2 = 3 \kappa_1^2 f^4`.  2 points.
``check_unit_matrix(unit_projection_matrix_student)``
    ``unit_projection_matrix_student(M)``: M scaled to unit Frobenius norm with the sign that
    makes :math:`\det M_{:, :3} > 0`, the form in which two projection matrices can be
    compared.  2 points.

Mix-ups that are named: the sign of :math:`k_1` (Tsai undistorts, OpenCV distorts); a missing
power of ``f`` (millimetres against normalised coordinates); :math:`k_2 = \kappa_1^2 f^4`
without the 3; the pair in the wrong order; a norm of the last row (the chapter's §3.2 scale)
instead of the whole matrix; the sign from :math:`m_{34} > 0` instead of the determinant.
"""

from __future__ import annotations

import functools

import numpy as np

from ..camera import chapter_camera
from ._core import Case, _as_number, check_array, grade

__all__ = ["check_tsai_to_opencv", "check_unit_matrix"]

SEED = 80_808
RTOL = 1e-9


def tsai_to_opencv(kappa1, f):
    """OpenCV's (k1, k2) for Tsai's kappa1 and focal length f (mm), to second order."""
    return -kappa1 * f**2, 3 * kappa1**2 * f**4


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
    return grade("Tsai's kappa1 as OpenCV's k1, k2", student, _k_cases(), 2, hidden=hidden)


# -- exercise 2: comparable projection matrices -----------------------------------------------


def _check_unit(actual, expected, *, M):
    message = check_array(actual, expected, name="M", rtol=1e-9, atol=1e-12,
                          meaning="the 3 x 4 matrix, unit Frobenius norm, det M[:, :3] > 0")
    if message is None:
        return None
    try:
        values = np.asarray(actual, dtype=float)
    except (TypeError, ValueError):
        return message
    if values.shape != (3, 4):
        return message
    by_row = M / np.linalg.norm(M[2, :3])
    by_row = by_row * np.sign(np.linalg.det(by_row[:, :3]))
    if np.allclose(values, by_row, rtol=1e-9):
        return ("this is the chapter's scale (||(m31, m32, m33)|| = 1, §3.2); here scale the "
                "whole matrix to unit Frobenius norm, np.linalg.norm(M)")
    by_m34 = M / np.linalg.norm(M) * np.sign(M[2, 3])
    if np.allclose(values, by_m34, rtol=1e-9) and not np.allclose(values, expected):
        return ("the sign follows m34 > 0 (T_z > 0), which fails when the world origin is "
                "behind the camera; use the sign of det M[:, :3]")
    return message


def _unit_cases():
    rng = np.random.default_rng(SEED)
    cases = []

    def add(label, cam, scale, hidden=False):
        M = scale * cam.projection_matrix()
        cases.append(Case(label, (M.copy(),), expected=unit_projection_matrix(M),
                          check=functools.partial(_check_unit, M=M), hidden=hidden))

    add("the chapter camera's M times 3.7", chapter_camera(), 3.7)
    add("the same times -0.002 (a negative scale)", chapter_camera(distance=5000), -0.002)
    behind = chapter_camera(distance=300.0, target=(2000.0, 2000.0, 0.0))
    add("world origin behind the camera (T_z < 0), times -12", behind, -12.0)
    add("hidden: a random scale", chapter_camera(tilt=20.0, azimuth=60.0),
        float(rng.uniform(-50, -1)), hidden=True)
    return cases


def check_unit_matrix(student, hidden=False):
    """Grade ``student(M) -> (3, 4)`` scaled to unit norm with det M[:, :3] > 0.  2 points."""
    return grade("Projection matrices in comparable form", student, _unit_cases(), 2,
                 hidden=hidden)
