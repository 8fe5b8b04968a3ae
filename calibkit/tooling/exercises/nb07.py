r"""Exercise checks of notebook 07, nonlinear refinement and uncertainty.

``check_residuals(residuals_student)``
    The residual vector of the refinement: ``residuals_student(params, R0, world, image)``
    with ``params = (fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz)`` and :math:`R = \exp([w]_\times) R_0`
    returns the (2N,) vector *predicted minus measured*, ordered
    :math:`(x_1, y_1, x_2, y_2, \dots)`.  2 points.
``check_jacobian_row(jacobian_row_student)``
    ``jacobian_row_student(camera, point)``: the derivatives of the predicted :math:`x_{im}` of
    one point with respect to the ten parameters (the rotation as a small turn ``w`` about the
    camera axes at ``w = 0``), shape (10,).  2 points.
``check_reading(read_covariance_student)``
    ``read_covariance_student(matrix)`` returns ``(standard_errors, correlation)`` of a
    covariance matrix.  2 points.

Mix-ups that are named: measured minus predicted (the sign of the residual); an (N, 2) array
instead of a flat vector; all x first, then all y; OpenCV's ``+f``; :math:`R_0 \exp([w]_\times)`
for :math:`\exp([w]_\times) R_0`; w in degrees; the derivative of :math:`y_{im}` for that of
:math:`x_{im}`; the sign of the rotation columns; ``P = R P_w + T`` for ``q = R P_w`` in them;
variances for standard errors; a correlation divided by the variances.
"""

from __future__ import annotations

import functools
import importlib

import numpy as np
from scipy.spatial.transform import Rotation

from ...chapter.camera import chapter_camera
from ...chapter.target import calibration_cube
from ._core import Case, _as_items, _as_numbers, check_array, grade

__all__ = ["check_residuals", "check_jacobian_row", "check_reading"]

SEED = 70_707
RTOL = 1e-6


def _refine():
    return importlib.import_module("calibkit.beyond.refine")


def _exp(w):
    return Rotation.from_rotvec(np.asarray(w, dtype=float)).as_matrix()


def _camera(distance, tilt, azimuth, fx, alpha, center):
    cam = chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth)
    return cam.replace(fx=fx, fy=fx / alpha, ox=center[0], oy=center[1])


def _close(a, b, scale):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL * scale + 1e-12))


def _first_variant(values, variants, scale):
    for message, candidate in variants:
        if _close(values, candidate, scale):
            return message
    return None


# -- exercise 1: the residual vector ---------------------------------------------------------


def _predict(params, R0, world, *, sign=-1.0, left=True, degrees=False, turn="exp"):
    p = np.asarray(params, dtype=float)
    w = np.radians(p[4:7]) if degrees else p[4:7]
    if turn == "first order":
        E = np.eye(3) + np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    elif turn == "euler":
        from scipy.spatial.transform import Rotation

        E = Rotation.from_euler("xyz", w).as_matrix()
    else:
        E = _exp(w)
    R = E @ R0 if left else R0 @ E
    P = world @ R.T + p[7:10]
    return np.column_stack([p[2] + sign * p[0] * P[:, 0] / P[:, 2],
                            p[3] + sign * p[1] * P[:, 1] / P[:, 2]])


def _check_residuals(actual, expected, *, params, R0, world, image):
    n = len(world)
    values = np.asarray(actual, dtype=float) if _is_numeric(actual) else None
    if values is not None and values.shape == (n, 2):
        if _close(values.ravel(), expected, 1.0):
            return ("expected a flat vector of shape (2N,) = "
                    f"({2 * n},), ordered (x1, y1, x2, y2, ...): use .ravel() on the (N, 2) "
                    "array")
        if _close(-values.ravel(), expected, 1.0):
            return (f"expected a flat vector of shape ({2 * n},), and the sign is flipped: the "
                    f"residual here is predicted minus measured")
    message = check_array(actual, expected, name="residuals", rtol=0, atol=RTOL,
                          meaning="(x1, y1, x2, y2, ...), predicted minus measured")
    if message is None:
        return None
    if values is None or values.shape != expected.shape:
        return message
    pred = _predict(params, R0, world)
    variants = [
        ("right up to sign: the residual here is predicted minus measured (the sign "
         "least_squares is given does not change the minimum, but the Jacobian must match it)",
         -expected),
        ("the order is all x first, then all y; interleave them: (x1, y1, x2, y2, ...) = "
         "(predicted - image).ravel()", (pred - image).T.ravel()),
        ("this is OpenCV's x = o_x + f_x X/Z; the chapter's eq. (1) has a minus sign: "
         "x = o_x - f_x X/Z", (_predict(params, R0, world, sign=1.0) - image).ravel()),
        ("the small turn is applied on the wrong side: R = exp([w]x) R0 (a turn about the "
         "camera's axes), not R0 exp([w]x)",
         (_predict(params, R0, world, left=False) - image).ravel()),
        ("w was read as degrees; the rotation vector is in radians",
         (_predict(params, R0, world, degrees=True) - image).ravel()),
        ("you turned by I + [w]x, the first-order approximation; the turn is the exponential "
         "exp([w]x) (Rodrigues' formula, or Rotation.from_rotvec), exact for any w",
         (_predict(params, R0, world, turn="first order") - image).ravel()),
        ("you read w as Euler angles; it is a rotation vector (axis times angle): "
         "Rotation.from_rotvec(w), not from_euler", (_predict(params, R0, world, turn="euler")
                                                     - image).ravel()),
    ]
    hint = _first_variant(values, variants, 1.0)
    return hint or message


def _is_numeric(actual):
    try:
        arr = np.asarray(actual)
    except Exception:
        return False
    return arr.dtype.kind in "biuf"


def _residual_cases():
    rng = np.random.default_rng(SEED)
    cube = calibration_cube().points
    cases = []

    def add(label, cam, dw, dT, noise, hidden=False):
        image = cam.project(cube) + noise * rng.standard_normal((len(cube), 2))
        R0 = _exp(-np.asarray(dw)) @ cam.R        # so that exp([dw]) R0 = cam.R
        params = np.array([cam.fx * 1.01, cam.fy * 0.99, cam.ox + 3, cam.oy - 2, *dw,
                           *(cam.T + dT)])
        expected = (_predict(params, R0, cube) - image).ravel()
        cases.append(Case(label, (params, R0, cube, image), expected=expected,
                          check=functools.partial(_check_residuals, params=params, R0=R0,
                                                  world=cube, image=image), hidden=hidden))

    add("the chapter's camera, 0.5 px noise, a turn w = (0.02, 0.01, -0.03) rad",
        _camera(4400, 30, 40, 930, 0.75, (256, 256)), [0.02, 0.01, -0.03], [5, -3, 20], 0.5)
    add("a small turn w = (0.01, -0.02, 0.005) rad", _camera(5000, 25, 35, 1050, 0.9,
                                                            (300, 240)),
        [0.01, -0.02, 0.005], [0, 0, 0], 0.2)
    add("another camera, w = (-0.03, 0.01, 0.02) rad, larger T error",
        _camera(3800, 40, 55, 1200, 1.1, (320, 260)), [-0.03, 0.01, 0.02], [-20, 10, -50], 0.0)
    add("hidden: exact data of a wide-angle view", _camera(2600, 35, 45, 700, 1.0, (256, 256)),
        [0.02, 0.02, -0.01], [3, 3, 3], 0.0, hidden=True)
    return cases


def check_residuals(student, hidden=False):
    """Grade ``student(params, R0, world, image) -> (2N,)`` residuals.  2 points."""
    return grade("The residual vector of the refinement", student, _residual_cases(), 2,
                 hidden=hidden)


# -- exercise 2: one row of the Jacobian -------------------------------------------------------


def _row(camera, point):
    return _refine().reprojection_jacobian(camera, np.asarray(point, float)[None], 0)[0]


def _check_row(actual, expected, *, camera, point):
    message = check_array(actual, expected, name="row", rtol=RTOL, atol=1e-9,
                          meaning="d x_im / d (fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz)")
    if message is None:
        return None
    values = np.asarray(actual, dtype=float) if _is_numeric(actual) else None
    if values is None or values.shape != expected.shape:
        return message
    J = _refine().reprojection_jacobian(camera, np.asarray(point, float)[None], 0)
    y_row = J[1]
    q = camera.R @ point
    P = q + camera.T
    plus = expected.copy()
    plus[[0, 4, 5, 6, 7, 8, 9]] *= -1
    rot_sign = expected.copy()
    rot_sign[4:7] *= -1
    withP = expected.copy()
    dP = expected[7:10]
    withP[4:7] = np.cross(P, dP)        # q x dP with P in place of q
    world_cross = expected.copy()
    world_cross[4:7] = np.cross(np.asarray(point, float), dP)   # P_w in place of q = R P_w
    t_first = np.concatenate([expected[:4], expected[7:10], expected[4:7]])
    scale = np.abs(expected).max()
    variants = [
        ("this is the row of y_im; the exercise asks for x_im (row 2i, not 2i + 1)", y_row),
        ("the camera-dependent entries have the opposite sign: that is OpenCV's x = o_x + f_x "
         "X/Z; the chapter has x = o_x - f_x X/Z (eq. 1), so dx/dfx = -X/Z", plus),
        ("the rotation entries have the wrong sign: dP/dw = -[R P_w]x, so the row is "
         "-(dx/dP) [R P_w]x", rot_sign),
        ("the rotation entries use P = R P_w + T; a turn about the camera centre moves "
         "q = R P_w only, so use -[R P_w]x (T does not turn)", withP),
        ("the rotation entries use the world point P_w; the small turn acts on q = R P_w "
         "(R = exp([w]x) R0), so use -[R P_w]x", world_cross),
        ("the T entries come before the w entries: the parameter order is (fx, fy, ox, oy, "
         "w1, w2, w3, Tx, Ty, Tz)", t_first),
    ]
    hint = _first_variant(values, variants, scale)
    if hint:
        return hint
    wrong = [name for i, name in enumerate(("fx", "fy", "ox", "oy", "w1", "w2", "w3", "Tx",
                                            "Ty", "Tz"))
             if abs(values[i] - expected[i]) > RTOL * scale + 1e-12]
    return f"{message}; wrong entries: {', '.join(wrong)}"


def _row_cases():
    rng = np.random.default_rng(SEED + 1)
    cube = calibration_cube().points
    cases = []
    for label, cam, index, hidden in [
        ("chapter camera, a point on the face X = 0", _camera(4400, 30, 40, 930, 0.75,
                                                              (256, 256)), 3, False),
        ("chapter camera, a point on the face Y = 0", _camera(4400, 30, 40, 930, 0.75,
                                                              (256, 256)), 20, False),
        ("another camera, fx = 1200, alpha = 1.1", _camera(3800, 40, 55, 1200, 1.1,
                                                           (320, 260)), 9, False),
        ("hidden: a random point inside the cube", _camera(5200, 20, 30, 1000, 0.8,
                                                           (240, 270)), None, True),
    ]:
        point = rng.uniform(0, 1000, 3) if index is None else cube[index]
        cases.append(Case(label, (cam, point), expected=_row(cam, point),
                          check=functools.partial(_check_row, camera=cam, point=point),
                          hidden=hidden))
    return cases


def check_jacobian_row(student, hidden=False):
    """Grade ``student(camera, point) -> (10,)``, the row of x_im in the Jacobian.  2 points."""
    return grade("One row of the Jacobian (d x_im / d parameters)", student, _row_cases(), 2,
                 hidden=hidden)


# -- exercise 3: reading a covariance: the ratio f_x / T_z --------------------------------------


def ratio_error(matrix, fx, Tz):
    """Standard error of fx/Tz (first order) and the correlation of fx and Tz (for tests)."""
    C = np.asarray(matrix, dtype=float)
    g = np.array([1.0 / Tz, -fx / Tz**2])
    sub = C[np.ix_([0, 9], [0, 9])]
    return float(np.sqrt(g @ sub @ g)), float(C[0, 9] / np.sqrt(C[0, 0] * C[9, 9]))


def _split(actual):
    actual, message = _as_items(
        actual, 2, "return the pair (standard error of f_x/T_z, correlation of f_x and T_z)")
    if message:
        return None, message
    return _as_numbers(actual, ("standard error", "correlation"))


def _check_ratio(actual, expected, *, matrix, fx, Tz):
    pair, message = _split(actual)
    if message:
        return message
    (se, corr), (got_se, got_corr) = expected, pair
    C = np.asarray(matrix)
    a, b = C[0, 0] / Tz**2, C[9, 9] * fx**2 / Tz**4
    cross = 2 * C[0, 9] * fx / Tz**3
    problems = []
    if not np.isclose(got_se, se, rtol=RTOL):
        known = [
            (np.sqrt(a + b), "you left out the covariance term: f_x and T_z err together, and "
                             "the term -2 C(f_x, T_z) f_x / T_z^3 makes the ratio far more "
                             "precise than either"),
            (np.sqrt(a + b + cross), "the covariance term has the wrong sign: d(f/T)/dT = "
                                     "-f/T^2, so the cross term is -2 C(f_x, T_z) f_x/T_z^3"),
            (se**2, "that is the variance of the ratio; take its square root"),
            (se * Tz / fx, "that is the relative standard error (divided by f_x/T_z); return "
                           "it in px/mm"),
            (100 * se * Tz / fx, "that is the relative standard error in per cent; return it "
                                 "in px/mm"),
        ]
        why = next((w for v, w in known if np.isclose(got_se, v, rtol=RTOL)), None)
        found = f"standard error is {got_se:.6g}, expected {se:.6g} px/mm"
        problems.append(f"{found}: {why}" if why else found)
    if not np.isclose(got_corr, corr, rtol=RTOL, atol=1e-12):
        n = len(C)
        known = [(C[0, 9] / (C[0, 0] * C[9, 9]), "you divided by the variances; divide by the "
                                                 "product of the standard errors"),
                 (C[0, 9], "that is the covariance; divide it by sigma_fx sigma_Tz"),
                 (C[0, 8] / np.sqrt(C[0, 0] * C[8, 8]), "that is the correlation of f_x and "
                                                        "T_y: T_z is parameter 9 (from 0)"),
                 (C[1, 9] / np.sqrt(C[1, 1] * C[9, 9]), "that is the correlation of f_y and "
                                                        "T_z: f_x is parameter 0")]
        if n > 10:
            known.append((C[0, n - 1] / np.sqrt(C[0, 0] * C[n - 1, n - 1]),
                          "that is the correlation with the last parameter, a distortion term "
                          "here: T_z is parameter 9 (from 0), whatever follows it"))
        why = next((w for v, w in known if np.isclose(got_corr, v, rtol=RTOL, atol=1e-12)), None)
        found = f"correlation is {got_corr:.6g}, expected {corr:.6g}"
        problems.append(f"{found}: {why}" if why else found)
    return "; ".join(problems) if problems else None


def _reading_cases():
    un = importlib.import_module("calibkit.beyond.uncertainty")
    cube = calibration_cube().points
    cases = []
    for label, cam, sigma, radial, hidden in [
        ("Cramér-Rao bound of the chapter camera, 0.5 px (10 parameters)",
         _camera(4400, 30, 40, 930, 0.75, (256, 256)), 0.5, 0, False),
        ("bound of a closer camera with k1, k2 (12 parameters), 0.2 px",
         _camera(2600, 35, 45, 700, 1.0, (256, 256)).replace(k1=-0.2), 0.2, 2, False),
        ("bound of a camera with f_x != f_y, 1 px", _camera(5000, 25, 35, 1050, 0.9,
                                                          (300, 240)), 1.0, 0, False),
        ("hidden: a wide view with k1 (11 parameters), 0.3 px",
         _camera(2000, 40, 50, 600, 1.2, (240, 270)).replace(k1=0.1), 0.3, 1, True),
        ("hidden: a far camera, 0.5 px", _camera(7000, 20, 30, 1500, 0.8, (256, 256)), 0.5, 0,
         True),
    ]:
        M = un.cramer_rao_bound(cam, cube, sigma, radial=radial).matrix
        cases.append(Case(label, (M.copy(), float(cam.fx), float(cam.T[2])),
                          expected=ratio_error(M, cam.fx, cam.T[2]),
                          check=functools.partial(_check_ratio, matrix=M, fx=cam.fx,
                                                  Tz=cam.T[2]), hidden=hidden))
    return cases


def check_reading(student, hidden=False):
    """Grade ``student(matrix, fx, Tz) -> (se of fx/Tz, corr(fx, Tz))``.  2 points."""
    un = importlib.import_module("calibkit.beyond.uncertainty")
    return grade("Reading a covariance: how well is f_x / T_z known?", student,
                 _reading_cases(), 2, hidden=hidden, reference=un.ParameterCovariance)
