r"""Exercise checks of notebook 05, the projection matrix method (§3, Question 2).

``check_projection_system(projection_system_student)``
    The matrix ``A`` of :math:`A m = 0` (eq. 33), shape (2N, 12), the x and y equations of each
    point interleaved.  3 points.
``check_decomposition(decompose_student)``
    The camera parameters from any multiple of M (§3.2), returned as the tuple
    ``(fx, fy, ox, oy, R, T)``; most cases are M estimated from noisy points.  4 points.
``check_which_step(which_step_student)``
    Debug this: from a returned calibration ``(fx, fy, R, T)`` and its control points, name
    the step of §3.2 that went wrong: 2 (the sign of s: all depths negative, or f < 0 after
    R's third row was flipped back), 6 (a sign in R1 or R2: det R = -1 with the points in
    front), 7 (skipped: R not orthogonal), or 0 (a valid camera, possibly with T_z < 0).
    3 points.

Mix-ups that are named.  For ``A``: the rows in block order (all x equations, then all y
equations: a valid system with the same solution, but not the layout asked for), the y row
before the x row, a lost minus sign in the last four columns, the whole matrix negated, the
chapter's misprint in eq. (33) (:math:`-y_1Y_1` where :math:`-y_1Z_1` belongs), a transposed
result, one row per point.  For the decomposition: :math:`o_x` and :math:`o_y` swapped,
:math:`f_x` and :math:`f_y` swapped, the sign of M chosen by :math:`T_z > 0` (visible and
hidden cases have the world origin behind the camera), R transposed, OpenCV's ``+f`` rows
(:math:`D R`, :math:`D T`), the scale :math:`|s|` not divided out, :math:`f^2` for ``f``, R left
unorthogonalised (most cases have a noisy M), a dict instead of the tuple.
"""

from __future__ import annotations

import functools

import numpy as np

from ...chapter.camera import Camera, chapter_camera, look_at
from ...chapter.projection import (
    decompose_projection_matrix,
    estimate_projection_matrix,
    projection_system,
)
from ...chapter.target import calibration_cube
from ._core import Case, _as_items, _as_numbers, check_array, grade

__all__ = ["check_projection_system", "check_decomposition", "check_which_step",
           "camera_behind_origin", "which_step"]

SEED = 50_505

#: Relative tolerance of the numerical checks.
RTOL = 1e-6

_M_NAMES = ["m11", "m12", "m13", "m14", "m21", "m22", "m23", "m24", "m31", "m32", "m33", "m34"]


def _camera(distance, tilt, azimuth, fx, alpha, center):
    """The chapter's camera moved and given other intrinsic parameters."""
    cam = chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth)
    return cam.replace(fx=fx, fy=fx / alpha, ox=center[0], oy=center[1])


def camera_behind_origin(camera, world, behind=2000.0):
    """The same camera and points in a world frame whose origin is behind the camera.

    The new origin is the point ``behind`` mm behind the centre of projection on the optical
    axis; world coordinates are measured from it.  Nothing physical changes (same pixels, same
    depths), but :math:`T_z` is now the depth of a point behind the camera: ``-behind``.

    Returns
    -------
    camera : Camera
        With :math:`T' = T + R d`.
    world : (N, 3) ndarray
        ``world - d``.
    """
    d = camera.position - behind * camera.R[2]
    return camera.replace(T=camera.T + camera.R @ d), np.asarray(world, dtype=float) - d


def _close(a, b, rtol=RTOL):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= rtol * scale))


# -- exercise 1: the 2N x 12 system (eq. 33) -----------------------------------------------------


def _ordinal(k):
    """1 -> '1st', 2 -> '2nd', 11 -> '11th' (counting from one, as the text does)."""
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _where(row, col):
    eq = "x" if row % 2 == 0 else "y"
    return (f"the {_ordinal(row + 1)} row (the {eq} equation of the {_ordinal(row // 2 + 1)} "
            f"point), {_ordinal(col + 1)} column (coefficient of {_M_NAMES[col]})")


def _check_system(actual, expected, *, world, image):
    n = len(world)
    meaning = ("rows 2i and 2i+1 are the x and the y equation of point i; the 12 columns "
               "multiply m11 ... m34")
    try:
        values = np.asarray(actual, dtype=float)
    except (TypeError, ValueError):
        values = None
    if values is not None and values.shape == (n, 24):
        return (f"A: expected shape ({2 * n}, 12), got ({n}, 24): each point gives two rows, "
                f"its x equation and its y equation, not one long row")
    if values is not None and values.shape == (2 * n, 12) and np.all(np.isfinite(values)):
        if _close(values, expected):
            return None
        if values.shape == expected.T.shape and _close(values, expected.T):
            return ("A: your matrix is the transpose of A (with 6 points both are 12 x 12): "
                    "rows are equations, columns the 12 unknowns m11 ... m34")
        blocks = np.vstack([expected[0::2], expected[1::2]])
        if _close(values, blocks):
            return ("A: your rows are in block order, all N x equations first and then all N y "
                    "equations. That system is just as valid (the same equations, so the same "
                    "solution m), but the docstring asks for the equations of each point "
                    "together: row 2i is point i's x equation, row 2i+1 its y equation")
        swapped = expected.reshape(n, 2, 12)[:, ::-1].reshape(2 * n, 12)
        if _close(values, swapped):
            return ("A: within each pair the y equation comes first; row 2i must be point i's x "
                    "equation (X, Y, Z, 1, 0, 0, 0, 0, -xX, -xY, -xZ, -x) and row 2i+1 its y "
                    "equation")
        lost = expected.copy()
        lost[:, 8:] *= -1
        if _close(values, lost):
            return ("A: the last four columns have the wrong sign. Multiplying eq. (32) out gives "
                    "m11 X + m12 Y + m13 Z + m14 - x (m31 X + m32 Y + m33 Z + m34) = 0, so the "
                    "coefficients of m31..m34 are -xX, -xY, -xZ, -x (and -yX, ..., -y)")
        if _close(values, -expected):
            return ("A: every entry has the opposite sign. -A has the same solutions, but build "
                    "A as in eq. (33): +X, +Y, +Z, +1 in the first eight columns, minus signs in "
                    "the last four")
        misprint = expected.copy()
        misprint[1::2, 10] = -image[:, 1] * world[:, 1]
        if _close(values, misprint):
            return ("A: the 11th column of the y rows holds -yY; it must be -yZ (the "
                    "coefficient of m33 is -y Z). The printed eq. (33) repeats Y_1 there: a "
                    "misprint")
        mixed = expected.copy()
        mixed[0::2, 8:], mixed[1::2, 8:] = expected[1::2, 8:], expected[0::2, 8:]
        if _close(values, mixed):
            return ("A: the last four columns of the x rows use y and those of the y rows use x; "
                    "the x equation has -xX, -xY, -xZ, -x")
        wrong = ~np.isclose(values, expected, rtol=RTOL, atol=1e-9 * np.max(np.abs(expected)))
        r, c = np.argwhere(wrong)[0]
        return (f"A: {int(wrong.sum())} of {wrong.size} entries are wrong; the first is "
                f"{_where(int(r), int(c))}: {values[r, c]:.6g}, expected {expected[r, c]:.6g}")
    return check_array(actual, expected, name="A", meaning=meaning, rtol=RTOL)


def _system_cases():
    rng = np.random.default_rng(SEED)
    cube = calibration_cube()
    cases = []

    def add(label, world, cam, hidden=False):
        world = np.asarray(world, dtype=float)
        image = cam.project(world)
        cases.append(Case(label, (world, image), expected=projection_system(world, image),
                          check=functools.partial(_check_system, world=world, image=image),
                          hidden=hidden))

    cam1 = _camera(5000, 25, 35, 1050, 0.8, (300, 240))
    pick = rng.choice(len(cube.points), 6, replace=False)
    add("6 cube points (the minimum), a camera with α = 0.80", cube.points[pick], cam1)
    add("the 16 + 16 cube points, another camera", cube.points,
        _camera(4200, 35, 50, 880, 1.25, (320, 256)))
    add("two points, one on each face: four rows", cube.points[[3, 20]], cam1)
    cam4 = _camera(6000, 20, 45, 1300, 0.6, (256, 300))
    add("hidden: 40 random points inside the cube", rng.uniform(100, 900, (40, 3)), cam4,
        hidden=True)
    cam5, world5 = camera_behind_origin(cam1, cube.points)
    add("hidden: world coordinates from an origin behind the camera", world5, cam5, hidden=True)
    return cases


def check_projection_system(student, hidden=False):
    """Grade ``student(world, image) -> A`` against eq. (33), interleaved rows.  3 points."""
    return grade("The 2N x 12 system A m = 0 (eq. 33)", student, _system_cases(), 3,
                 hidden=hidden, reference=projection_system)


# -- exercise 2: the decomposition (§3.2) --------------------------------------------------------


_FIELDS = ("fx", "fy", "ox", "oy", "R", "T")


def _unpack(actual):
    """``(fx, fy, ox, oy, R, T)`` as floats and arrays, or a message saying why not."""
    want = "return the tuple (fx, fy, ox, oy, R, T)"
    if isinstance(actual, Camera):
        actual = tuple(getattr(actual, f) for f in _FIELDS)
    if isinstance(actual, dict):
        return None, f"returned a dict; {want} in that order"
    actual, message = _as_items(actual, 6, want, ": six values")
    if message:
        return None, message
    out, message = _as_numbers(actual[:4], _FIELDS[:4])
    if message:
        return None, message
    for name, value, shape in (("R", actual[4], (3, 3)), ("T", actual[5], (3,))):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return None, f"{name}: returned a {type(value).__name__}; expected an array {shape}"
        if arr.shape != shape:
            if name == "T" and arr.size == 3:
                arr = arr.reshape(3)
            else:
                return None, f"{name}: expected shape {shape}, got {arr.shape}"
        if not np.all(np.isfinite(arr)):
            return None, f"{name}: contains NaN or inf"
        out.append(arr)
    return out, None


class _Raised:
    """What the guarded student function raised, handed to the check instead of a result."""

    def __init__(self, error):
        self.error = error


def _guarded(student):
    """``student`` with a ValueError about a reflection turned into a :class:`_Raised`.

    ``calibkit.nearest_orthogonal`` refuses a reflection; a student who takes the sign of M
    from :math:`T_z > 0` meets that error in step 7 on the hidden case, and the check can then
    say why it happened.
    """
    if not callable(student):
        return student

    @functools.wraps(student)
    def run(*args, **kwargs):
        try:
            return student(*args, **kwargs)
        except NotImplementedError:
            raise
        except ValueError as error:
            if "reflection" in str(error):
                return _Raised(error)
            raise

    return run


def _tz_rule_message(tz):
    return ("you chose the sign of s by T_z > 0 (§3.2, step 2). Here the world origin lies "
            f"behind the camera, so the true T_z is {tz:.0f} mm < 0 and that rule picks -M: R "
            "comes out a reflection (det R = -1) and every point behind the camera. Decide the "
            "sign by det(M[:, :3]) = s³ f_x f_y instead: it has the sign of s for any pose")


def _check_decomposition(actual, expected, *, scale, noisy):
    e = expected
    if isinstance(actual, _Raised):
        said = f"your function raised {type(actual.error).__name__}: {actual.error}"
        if e.T[2] < 0:
            return f"{said}. Most likely {_tz_rule_message(e.T[2])}"
        return (f"{said}. R came out a reflection: check the sign of s (step 2) and the minus "
                f"signs of step 6")
    got, message = _unpack(actual)
    if message:
        return message
    fx, fy, ox, oy, R, T = got
    if all(_close(g, getattr(e, f)) for g, f in zip(got, _FIELDS, strict=True)):
        return None
    D = np.diag([-1.0, -1.0, 1.0])
    hints = []
    if not _close(ox, e.ox) and _close(ox, e.oy) and _close(oy, e.ox):
        hints.append("o_x and o_y are swapped: o_x = q1·q3 / s², from the first row of M, "
                     "which belongs to x (step 4)")
    if not _close(fx, e.fx) and _close(fx, e.fy) and _close(fy, e.fx):
        hints.append("f_x and f_y are swapped: f_x comes from q1, the x row (step 5)")
    if _close(R, -e.R) and _close(T, -e.T):
        if e.T[2] < 0:
            return "R and T have the wrong sign: " + _tz_rule_message(e.T[2])
        return "R and T have the wrong sign: the sign of s is flipped (step 2)"
    if np.linalg.det(R) < 0 and not hints:
        hints.append(f"R is a reflection (det R = {np.linalg.det(R):.3f}): a sign went wrong; "
                     "check the sign of s (step 2) and the minus signs of step 6")
    if _close(R, D @ e.R) and _close(T, D @ e.T):
        return ("R's first two rows and T_x, T_y have the wrong sign: that is OpenCV's +f "
                "convention (R_cv = D R, t_cv = D T). In the chapter's eq. (31) q1 = -f_x R1 + "
                "o_x R3, so R1 = (o_x R3 - q1/s) / f_x and T_x = (o_x T_z - q41/s) / f_x")
    if _close(R[:2], -e.R[:2]) and not _close(R[2], -e.R[2]):
        hints.append("the first two rows of R have the wrong sign: R1 = (o_x R3 - q1/s) / f_x "
                     "(eq. 31 has -f_x r_1j)")
    s2 = scale * scale
    if abs(s2 - 1) > 1e-3 and _close(ox, e.ox * s2) and _close(oy, e.oy * s2):
        hints.append(f"o_x and o_y come out multiplied by s² = {s2:.4g}: this M is the true "
                     f"one times s = {scale:g}; divide q1·q3 and q2·q3 by s² = ||q3||² "
                     f"(steps 1 and 4)")
    elif abs(scale - 1) > 1e-3 and _close(T[2], e.T[2] * scale):
        hints.append(f"T_z comes out multiplied by s = {scale:g}: divide q43 by s (step 2)")
    if _close(fx, e.fx**2) or _close(fy, e.fy**2):
        hints.append("you returned f² for f: take the square root in step 5")
    if _close(R, e.R.T) and not _close(R, e.R):
        hints.append("R is transposed: R1, R2, R3 are the ROWS of R (R1 from q1, R2 from q2, "
                     "R3 = q3/s); stack them with np.vstack, not as columns")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > 1e-6:
        hints.append(f"R is not a rotation (max |R^T R - I| = {err:.2g})"
                     + (": this M comes from noisy data, so its rows are not exactly "
                        "orthogonal; step 7 makes R orthogonal by SVD (eq. 16-17)"
                        if noisy else ""))
    if hints:
        return "; ".join(hints)
    parts = []
    for name, g in zip(_FIELDS, got, strict=True):
        if not _close(g, getattr(e, name)):
            ref = getattr(e, name)
            if np.ndim(ref) == 0:
                parts.append(f"{name} is {g:.6g}, expected {ref:.6g}")
            else:
                i = np.unravel_index(np.argmax(np.abs(g - ref)), np.shape(ref))
                where = "[" + ", ".join(str(int(k)) for k in i) + "]"
                parts.append(f"{name}{where} is {g[i]:.6g}, expected {ref[i]:.6g}")
    return "; ".join(parts)


def _noisy_M(cam, world, rng, pixel_noise=0.5):
    """An estimated M of ``cam`` from image points with noise: not an exact rotation inside."""
    image = cam.project(world) + pixel_noise * rng.standard_normal((len(world), 2))
    return estimate_projection_matrix(world, image)


def _decomposition_cases():
    rng = np.random.default_rng(SEED + 1)
    cube = calibration_cube()
    cases = []

    def add(label, M, scale, truth=None, noisy=False, hidden=False):
        truth = decompose_projection_matrix(M) if truth is None else truth
        cases.append(Case(label, (M,), expected=truth,
                          check=functools.partial(_check_decomposition, scale=scale,
                                                  noisy=noisy), hidden=hidden))

    cam1 = _camera(5000, 25, 35, 1050, 0.8, (300, 240))
    add("M of a camera with α = 0.80, centre (300, 240), times 2.2",
        2.2 * cam1.projection_matrix(), 2.2, truth=cam1)
    cam2 = _camera(4200, 35, 50, 880, 1.25, (320, 256))
    add("M estimated from 0.5 px noisy image points, times -2.5 (M and -M project alike)",
        -2.5 * _noisy_M(cam2, cube.points, rng), -2.5, noisy=True)
    cam3, world3 = camera_behind_origin(_camera(4600, 30, 40, 990, 0.9, (270, 250)),
                                        cube.points)
    add("the world origin lies behind the camera (T_z < 0), a noisy M times 3",
        3.0 * _noisy_M(cam3, world3, rng), 3.0, noisy=True)
    cam4 = _camera(6000, 20, 45, 1300, 0.6, (256, 300))
    add("a noisy M times 0.001", 1e-3 * _noisy_M(cam4, cube.points, rng), 1e-3, noisy=True)
    cam5, world5 = camera_behind_origin(_camera(3900, 35, 55, 1150, 1.15, (240, 270)),
                                        cube.points, behind=800.0)
    add("hidden: origin behind the camera again, a noisy M times -0.02",
        -0.02 * _noisy_M(cam5, world5, rng), -0.02, noisy=True, hidden=True)
    cam6 = _camera(3800, 40, 30, 760, 1.1, (230, 290))
    add("hidden: a noisy M times 40 of a camera with α = 1.10",
        40.0 * _noisy_M(cam6, cube.points, rng, 1.0), 40.0, noisy=True, hidden=True)
    cam7, world7 = camera_behind_origin(cam2, cube.points, behind=3000.0)
    add("hidden: the exact M, world origin 3 m behind the camera, times -1.6",
        -1.6 * cam7.projection_matrix(), -1.6, truth=cam7, hidden=True)
    cam8 = _camera(5200, 28, 62, 1020, 0.7, (280, 230))
    add("hidden: a noisy M of a camera with α = 0.70, times 0.37",
        0.37 * _noisy_M(cam8, cube.points, rng), 0.37, noisy=True, hidden=True)
    return cases


def check_decomposition(student, hidden=False):
    """Grade ``student(M) -> (fx, fy, ox, oy, R, T)`` against §3.2.  4 points."""
    return grade("Camera parameters from M (§3.2)", _guarded(student), _decomposition_cases(),
                 4, hidden=hidden, reference=decompose_projection_matrix)


# -- exercise 3: debug this: which step of §3.2 went wrong? -------------------------------------

#: The answers of exercise 3: the step of §3.2 to blame, 0 when the calibration is sound.
STEPS = {0: "nothing: a valid camera", 2: "step 2, the sign of s",
         6: "step 6, a sign in R1 or R2", 7: "step 7 skipped, R not orthogonal"}


def which_step(fx, fy, R, T, world, tol=1e-6):
    """The step of §3.2 that produced this calibration's defect (0: none), for the narrative."""
    R, T, world = (np.asarray(a, dtype=float) for a in (R, T, world))
    if np.max(np.abs(R @ R.T - np.eye(3))) > tol:
        return 7
    depths = world @ R[2] + T[2]
    if np.all(depths < 0) or fx < 0 or fy < 0:
        return 2
    if np.linalg.det(R) < 0:
        return 6
    return 0


def _which(fx, fy, R, T, world, *, tol=1e-6, column=False, det_first=False, tz=False,
           no_f=False):
    """:func:`which_step`, right (the defaults) or with one of the typical slips."""
    R, T, world = (np.asarray(a, dtype=float) for a in (R, T, world))
    if np.max(np.abs(R @ R.T - np.eye(3))) > tol:
        return 7
    if det_first and np.linalg.det(R) < 0:
        return 6
    depths = world @ (R[:, 2] if column else R[2]) + T[2]
    behind = T[2] < 0 if tz else np.all(depths < 0)
    if behind or (not no_f and (fx < 0 or fy < 0)):
        return 2
    if np.linalg.det(R) < 0:
        return 6
    return 0


#: The typical slips of exercise 3: what each does, and how :func:`_which` makes it.
STEP_SLIPS = [
    ("the depths from R's third column, world @ R[:, 2] + T_z; a point's depth is the third "
     "*row* of R P_w + T, R[2] @ P_w + T_z", dict(column=True)),
    ("the determinant tested before the depths: a wrong sign of s negates R and T together, "
     "so det R = -1 there too, but every depth is negative: test the depths first",
     dict(det_first=True)),
    ("an orthogonality tolerance as loose as 1e-2: step 6's rows from a noisy M are off by "
     "less than that; rounding is ~1e-15, so a tolerance such as 1e-6 separates the two",
     dict(tol=1e-2)),
    ("R R^T compared with I exactly (tolerance 0): rounding alone leaves ~1e-15; use a "
     "tolerance such as 1e-6", dict(tol=0.0)),
    ("the sign of T_z taken for the points' side: T_z < 0 only says that the world origin is "
     "behind the camera; look at the control points' depths", dict(tz=True)),
    ("the focal lengths left out: f_x < 0 or f_y < 0 is what is left of a wrong s after R's "
     "third row was flipped back (section 6), so it is step 2", dict(no_f=True)),
]


def _step_message(got, want, *, fx, fy, R, T, world):
    R, T, world = (np.asarray(a, dtype=float) for a in (R, T, world))
    depths = world @ R[2] + T[2]
    det = float(np.linalg.det(R))
    err = float(np.max(np.abs(R @ R.T - np.eye(3))))
    said = f"you answered {got} ({STEPS[got]}), but it is {want} ({STEPS[want]})"
    if want == 0:
        if got == 7:
            return (f"{said}: max |R R^T - I| = {err:.1e} is rounding; compare with a tolerance "
                    f"such as 1e-6, not exactly")
        if T[2] < 0:
            return (f"{said}: T_z = {T[2]:.0f} mm < 0 only says that the world origin is behind "
                    f"the camera; the control points' depths (R P_w + T)_z run from "
                    f"{depths.min():.0f} to {depths.max():.0f} mm, all in front")
        return f"{said}: f_x, f_y > 0, det R = +1, R orthogonal and every depth positive"
    if want == 2:
        if fx < 0 or fy < 0:
            return (f"{said}: det R = +1 and the points are in front, but f_x = {fx:.1f} px "
                    f"< 0; a negative focal length is what is left of a wrong sign of s after "
                    f"R's third row was flipped back (section 6)")
        return (f"{said}: every control point has negative depth (from {depths.min():.0f} to "
                f"{depths.max():.0f} mm) and det R = {det:+.0f}: R and T are both negated, "
                f"which is what the wrong sign of s does")
    if want == 6:
        return (f"{said}: det R = {det:+.0f}, but every control point is in front "
                f"(depths {depths.min():.0f} to {depths.max():.0f} mm), so R3 and T_z, and "
                f"with them the sign of s, are right; one of R1, R2 has the wrong sign")
    return (f"{said}: max |R R^T - I| = {err:.1e}, far above rounding: the rows of R are not "
            f"orthonormal, so step 7 (the nearest rotation, eq. 16-17) is missing")


def _check_step(actual, expected, *, fx, fy, R, T, world):
    if isinstance(actual, bool | np.bool_ | str | bytes) or actual is None:
        return f"returned {actual!r}; return one of the step numbers {sorted(STEPS)}"
    try:
        got = int(actual)
        exact = float(actual) == got
    except (TypeError, ValueError):
        return (f"returned a {type(actual).__name__}; return one of the step numbers "
                f"{sorted(STEPS)}")
    if not exact or got not in STEPS:
        return f"returned {actual!r}; return one of the step numbers {sorted(STEPS)}"
    if got == expected:
        return None
    message = _step_message(got, expected, fx=fx, fy=fy, R=R, T=T, world=world)
    slips = [text for text, how in STEP_SLIPS
             if _which(fx, fy, R, T, world, **how) == got]
    if len(slips) == 1:
        return f"{message}. What gives {got} here: {slips[0]}"
    if slips:
        return f"{message}. Each of these gives {got} here: " + "; ".join(slips)
    return message


def _side_on(eye, offset, fx=1000.0, fy=1100.0, center=(300.0, 250.0)):
    """A camera at ``eye`` looking at the cube, the world origin ``offset`` mm beside it (along
    the camera's X axis): R's third column then differs from its third row by a lot."""
    cube = calibration_cube().points
    R, T = look_at(eye, [500.0, 500.0, 450.0])
    cam = Camera(fx, fy, center[0], center[1], R, T)
    d = cam.position + offset * cam.R[0]
    return cam.replace(T=cam.T + cam.R @ d), cube - d


#: Side-on views in which depths from R's third column misjudge R and T negated.
_SIDE_ON = [([-3500.0, 500.0, 500.0], 1500.0), ([-3500.0, 500.0, 2500.0], 1500.0),
            ([-4000.0, 1500.0, 800.0], 0.0), ([-4000.0, 1500.0, 800.0], 1500.0),
            ([-4000.0, 1500.0, 800.0], -1500.0), ([-3500.0, 500.0, 500.0], 0.0),
            ([-3800.0, 900.0, 1200.0], 1500.0), ([-4200.0, 1200.0, 300.0], 1200.0),
            ([-3600.0, 1800.0, 1500.0], 1800.0), ([-3900.0, 700.0, 2000.0], 1000.0),
            ([-4100.0, 1300.0, 1000.0], -1200.0), ([-3700.0, 1000.0, 600.0], 2000.0)]


def _step_cases():
    """Cases of exercise 3, each behaviour (0; 2 by depths; 2 by f < 0; 6; 7 with R R^T - I
    from 1e-4 to 1e-2) visible once and hidden at least three times.

    The slips of :data:`STEP_SLIPS` decide the mix: a slip fails only its own kind of case
    (depths from R's column: side-on views; the determinant first: R and T negated; a loose
    orthogonality tolerance: step 6's rows from a noisy M; f left out: f < 0), so each of those
    kinds is at least a quarter of all the cases, and every slip keeps at most 3/4 of the
    points.  Orthogonality is judged with 1e-6: rounding leaves ~1e-15 and step 6's rows are
    off by 1.5e-3 to 9e-3 here (0.3 to 1 px of noise), so any tolerance from 1e-12 to 1e-3
    (np.allclose's default included) grades the same, and 1e-2 does not."""
    rng = np.random.default_rng(SEED + 2)
    cube = calibration_cube().points
    cases = []

    def add(label, want, fx, fy, R, T, world, hidden=False):
        args = (float(fx), float(fy), np.array(R, dtype=float), np.array(T, dtype=float),
                np.array(world, dtype=float))
        assert which_step(*args) == want, label
        cases.append(Case(label, args, expected=want,
                          check=functools.partial(_check_step, fx=args[0], fy=args[1],
                                                  R=args[2], T=args[3], world=args[4]),
                          hidden=hidden))

    def noisy(cam, world, noise=0.5):
        image = cam.project(world) + noise * rng.standard_normal((len(world), 2))
        return decompose_projection_matrix(estimate_projection_matrix(world, image))

    def step6_rows(cam, world, noise=0.5, band=(1.5e-3, 9e-3)):
        """R's rows as step 6 gives them from a noisy M (before step 7), with max |R R^T - I|
        in ``band`` (the first noise draw that gives it)."""
        for _ in range(200):
            image = cam.project(world) + noise * rng.standard_normal((len(world), 2))
            fx, fy, R, T = rows_from(image, world)
            if band[0] <= np.max(np.abs(R @ R.T - np.eye(3))) <= band[1]:
                return fx, fy, R, T
        raise RuntimeError("no noise draw gives step 6's rows in the band")

    def rows_from(image, world):
        M = estimate_projection_matrix(world, image)
        M = M * np.sign(np.linalg.det(M[:, :3])) / np.linalg.norm(M[2, :3])
        q1, q2, q3 = M[:, :3]
        ox, oy = q1 @ q3, q2 @ q3
        fx, fy = np.sqrt(q1 @ q1 - ox**2), np.sqrt(q2 @ q2 - oy**2)
        R = np.vstack([(ox * q3 - q1) / fx, (oy * q3 - q2) / fy, q3])
        T = np.array([(ox * M[2, 3] - M[0, 3]) / fx, (oy * M[2, 3] - M[1, 3]) / fy, M[2, 3]])
        return fx, fy, R, T

    def camera(k):
        """The k-th of a family of cameras around the cube."""
        return _camera(3800 + 150 * k, 24 + 2 * (k % 6), 32 + 3 * (k % 8), 800 + 40 * k,
                       0.8 + 0.05 * (k % 7), (250 + 7 * k, 230 + 5 * (k % 9)))

    flip1, flip2, flip3 = np.diag([-1.0, 1, 1]), np.diag([1.0, -1, 1]), np.diag([-1.0, -1, 1])
    # -- visible: one of each kind
    cam_b, world_b = camera_behind_origin(_camera(4600, 30, 40, 990, 0.9, (270, 250)), cube)
    c = noisy(cam_b, world_b)
    add("a noisy calibration with the world origin 2 m behind the camera (T_z < 0)", 0,
        c.fx, c.fy, c.R, c.T, world_b)
    cam2 = _camera(4200, 35, 50, 880, 1.25, (320, 256))
    add("a calibration whose points all came out behind the camera", 2,
        cam_b.fx, cam_b.fy, -cam_b.R, -cam_b.T, world_b)
    c = noisy(cam2, cube)
    add("det R = -1 although the points are in front", 6, c.fx, c.fy, flip1 @ c.R,
        flip1 @ c.T, cube)
    fx, fy, R, T = step6_rows(cam2, cube, 0.5)
    add("R from a noisy M (0.5 px), straight out of step 6", 7, fx, fy, R, T, cube)
    add("negative focal lengths, det R = +1, points in front", 2, -cam_b.fx, -cam_b.fy,
        flip3 @ cam_b.R, flip3 @ cam_b.T, world_b)
    cam, world = _side_on(*_SIDE_ON[0])
    add("a camera beside the cube, looking at it side-on, world origin beside the camera", 0,
        cam.fx, cam.fy, cam.R, cam.T, world)
    add("the same side-on camera with R and T negated", 2, cam.fx, cam.fy, -cam.R, -cam.T,
        world)
    # -- hidden
    for k, (eye, offset) in enumerate(_SIDE_ON[1:]):
        cam, world = _side_on(eye, offset, 900.0 + 50 * k, 1000.0 + 40 * k)
        where = f"from {tuple(int(e) for e in eye)}, origin {offset:+.0f} mm aside"
        add(f"hidden: side-on {where}, R and T negated", 2, cam.fx, cam.fy, -cam.R, -cam.T,
            world, hidden=True)
        if k < 3:
            add(f"hidden: side-on {where}, a sound camera", 0, cam.fx, cam.fy, cam.R, cam.T,
                world, hidden=True)
    for k in range(12):
        cam = camera(k)
        world = cube
        if k % 3 == 0:
            cam, world = camera_behind_origin(cam, cube, behind=600.0 + 400 * k)
        c = noisy(cam, world, (0.3, 0.5, 1.0)[k % 3])
        add(f"hidden: negative focal lengths, det R = +1 ({k + 1})", 2, -c.fx, -c.fy,
            flip3 @ c.R, flip3 @ c.T, world, hidden=True)
        fx, fy, R, T = step6_rows(cam, world, (0.3, 0.5, 0.8, 1.0)[k % 4])
        add(f"hidden: step 6's rows from a noisy M ({k + 1})", 7, fx, fy, R, T, world,
            hidden=True)
        if k < 3:
            add(f"hidden: a sound noisy calibration ({k + 1})", 0, c.fx, c.fy, c.R, c.T, world,
                hidden=True)
            flip = (flip1, flip2, flip1)[k]
            add(f"hidden: det R = -1, points in front ({k + 1})", 6, c.fx, c.fy, flip @ c.R,
                flip @ c.T, world, hidden=True)
    return cases


def check_which_step(student, hidden=False):
    """Grade ``student(fx, fy, R, T, world) -> step`` (0, 2, 6 or 7).  3 points."""
    return grade("Debug this: which step of §3.2 went wrong?", student, _step_cases(), 3,
                 hidden=hidden, reference=which_step)
