"""Exercise checks of notebook 00, the camera model (§1.2, eq. 1-2; §5.2 b).

``check_project_points(project_points_student)``
    Eq. (1): world points to pixels, given ``fx, fy, ox, oy, R, T``.
``check_effective_focal_lengths(effective_focal_lengths_student)``
    Eq. (2): ``f_x = f/s_x``, ``f_y = f/s_y`` from a data sheet.

Each check builds seeded cases (cameras and points the notebook does not show), compares with
calibkit's own :class:`calibkit.Camera`, prints feedback and returns the points earned.  Wrong
answers that are right in another convention are named: OpenCV's ``+f`` instead of the
chapter's ``-f``, ``f_x`` and ``f_y`` swapped, ``R^T`` instead of ``R``, a forgotten image
centre, pixel sizes from the wrong image dimension, and so on.
"""

from __future__ import annotations

import functools

import numpy as np

from ...chapter.camera import Camera, angles_from_rotation, look_at, rotation_from_angles
from ...chapter.target import calibration_cube
from ._core import Case, _as_array, check_array, diagnose, grade, shown_pair

__all__ = ["check_project_points", "check_effective_focal_lengths", "check_rotation_from_angles",
           "check_angles_from_rotation", "check_cube_points"]

SEED = 20_000  # different from every seed the notebooks use


# -- exercise 1: eq. (1) ------------------------------------------------------------------------

POINTS_MEANING = "one row (x_im, y_im) per world point"


def _projection_variants(world, fx, fy, ox, oy, R, T):
    """Answers a student might give in another convention, with the message for each."""
    world = np.asarray(world, float)
    P = world @ R.T + T
    X, Y, Z = P.T
    Pt = world @ R + T           # R^T instead of R
    Pbad = (world + T) @ R.T     # R (P_w + T)

    def pix(a, b, c, d, x=X, y=Y, z=Z):
        return np.column_stack([a + b * x / z, c + d * y / z])

    return [
        ("right up to the chapter's minus sign: you used OpenCV's x = +f X/Z; eq. (1) has "
         "x_im - o_x = -f_x X/Z and y_im - o_y = -f_y Y/Z",
         pix(ox, fx, oy, fy)),
        ("x_im is right but y_im has the wrong sign: eq. (1) has y_im - o_y = -f_y Y/Z",
         pix(ox, -fx, oy, fy)),
        ("y_im is right but x_im has the wrong sign: eq. (1) has x_im - o_x = -f_x X/Z",
         pix(ox, fx, oy, -fy)),
        ("f_x and f_y are swapped: x_im uses f_x = f/s_x (eq. 2), y_im uses f_y = f/s_y",
         pix(ox, -fy, oy, -fx)),
        ("f_x and f_y are swapped and the signs are OpenCV's +f: eq. (1) has -f_x X/Z in x "
         "and -f_y Y/Z in y",
         pix(ox, fy, oy, fx)),
        ("you forgot the image centre: eq. (1) gives x' = x_im - o_x, so add (o_x, o_y)",
         pix(0, -fx, 0, -fy)),
        ("the image centre has the wrong sign: x_im = o_x - f_x X/Z, not -o_x - f_x X/Z",
         pix(-ox, -fx, -oy, -fy)),
        ("o_x and o_y are swapped", pix(oy, -fx, ox, -fy)),
        ("you used R^T: world to camera is P = R P_w + T (rows of R are the camera axes)",
         pix(ox, -fx, oy, -fy, *Pt.T)),
        ("you computed R (P_w + T); the camera coordinates are P = R P_w + T",
         pix(ox, -fx, oy, -fy, *Pbad.T)),
        ("you computed R (P_w - T); the camera coordinates are P = R P_w + T (T is added after "
         "the rotation)", pix(ox, -fx, oy, -fy, *((world - T) @ R.T).T)),
        ("you computed R P_w - T; the camera coordinates are P = R P_w + T",
         pix(ox, -fx, oy, -fy, *(world @ R.T - T).T)),
        ("the two columns are swapped: each row must be (x_im, y_im)",
         pix(ox, -fx, oy, -fy)[:, ::-1]),
        ("you returned the camera coordinates (X, Y) without dividing by Z and scaling",
         P[:, :2]),
    ]


def _check_projection(actual, expected, *, args):
    message = check_array(actual, expected, name="image points", meaning=POINTS_MEANING)
    if message is None:
        return None
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "image points", None)
    if shape_problem:
        return message
    return diagnose(actual, _projection_variants(*args)) or message


def _random_rotation(rng):
    from scipy.spatial.transform import Rotation

    return Rotation.random(random_state=rng).as_matrix()


def _projection_cases():
    rng = np.random.default_rng(SEED)
    cube = calibration_cube()
    cases = []

    def add(label, world, cam, hidden=False):
        args = (np.asarray(world, float), cam.fx, cam.fy, cam.ox, cam.oy, np.array(cam.R),
                np.array(cam.T))
        cases.append(Case(label, args, expected=cam.project(world),
                          check=functools.partial(_check_projection, args=args),
                          hidden=hidden))

    # a camera looking at the cube from another side, non-square pixels
    R, T = look_at([2600.0, -3100.0, 1900.0], [450.0, 520.0, 430.0])
    cam = Camera(1000.0, 1300.0, 320.0, 240.0, R, T)
    add("8 cube points, fx != fy, centre (320, 240)", cube.points[rng.permutation(32)[:8]], cam)
    # a single point
    R, T = look_at([-3000.0, -1500.0, 2500.0], [500.0, 500.0, 500.0])
    cam = Camera(850.0, 900.0, 300.0, 210.0, R, T)
    add("a single point, shape (1, 3)", cube.points[[5]], cam)
    # random rotation, points placed in front of the camera
    R = _random_rotation(rng)
    cam = Camera(700.0, 760.0, 250.0, 270.0, R, [30.0, -40.0, 3000.0])
    local = np.column_stack([rng.uniform(-600, 600, (12, 2)), rng.uniform(2200, 3800, 12)])
    add("12 random points, random rotation", (local - cam.T) @ cam.R, cam)   # P = local
    # hidden: larger focal lengths and a far-off centre
    R, T = look_at([-2500.0, -3500.0, -1200.0], [500.0, 500.0, 500.0], up=[0.0, 0.0, 1.0])
    cam = Camera(1500.0, 1100.0, 640.0, 360.0, R, T)
    add("hidden: camera below the cube, fx > fy", cube.points, cam, hidden=True)
    return cases


def check_project_points(student, hidden=False):
    """Grade ``student(world, fx, fy, ox, oy, R, T) -> (N, 2)`` against eq. (1).  3 points."""
    return grade("Project world points with eq. (1)", student, _projection_cases(), 3,
                 hidden=hidden, reference=(Camera.project, Camera.projection_matrix))


# -- exercise 2: eq. (2) ------------------------------------------------------------------------


def _focal_variants(f, sensor, image):
    W, H = sensor
    w, h = image
    sx, sy = W / w, H / h
    return [
        ("f_x and f_y are swapped: f_x = f/s_x uses the pixel width s_x = sensor width / columns",
         [f / sy, f / sx]),
        ("you returned 1/f_x and 1/f_y (pixels per mm of focal length?): f_x = f/s_x, "
         "not s_x/f", [sx / f, sy / f]),
        ("you multiplied: f_x = f/s_x divides the focal length by the pixel size",
         [f * sx, f * sy]),
        ("you returned the pixel sizes (s_x, s_y) in mm, not f/s_x and f/s_y", [sx, sy]),
        ("you divided by the sensor size, not by the pixel size: s_x = sensor width / columns",
         [f / W, f / H]),
        ("the pixel size uses the wrong image dimension: s_x = sensor width / number of "
         "columns (image width), s_y = sensor height / number of rows (image height)",
         [f * h / W, f * w / H]),
        ("the pixel sizes use the wrong sensor dimension: s_x = sensor *width* / columns, "
         "s_y = sensor *height* / rows", [f * w / H, f * h / W]),
    ]


def _check_focal(actual, expected, *, args):
    if isinstance(actual, dict):
        return "effective focal lengths: returned a dict; return a pair (f_x, f_y)"
    message = check_array(actual, expected, name="(f_x, f_y)",
                          meaning="the two effective focal lengths in pixels", rtol=1e-6)
    if message is None:
        return None
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "(f_x, f_y)", None)
    if shape_problem:
        return message
    return diagnose(actual, _focal_variants(*args)) or message


def _focal_cases():
    # Every case has a non-square image (columns != rows) and non-square pixels (s_x != s_y),
    # so that rows for columns and f_x for f_y both show.
    specs = [
        ("16 mm lens, 8.8 x 6.6 mm sensor, 640 x 512 px", 16.0, (8.8, 6.6), (640, 512), False),
        ("8 mm lens, 4.8 x 3.6 mm PAL CCD, 720 x 576 px", 8.0, (4.8, 3.6), (720, 576), False),
        ("25 mm lens, 7.2 x 5.4 mm sensor, 1024 x 600 px", 25.0, (7.2, 5.4), (1024, 600),
         False),
        ("hidden: 35 mm lens, 36 x 24 mm sensor, 6000 x 3000 px", 35.0, (36.0, 24.0),
         (6000, 3000), True),
        ("hidden: 4.2 mm lens, 5.6 x 4.2 mm sensor, 1920 x 1200 px", 4.2, (5.6, 4.2),
         (1920, 1200), True),
    ]
    cases = []
    for label, f, sensor, image, hidden in specs:
        expected = np.array([f / (sensor[0] / image[0]), f / (sensor[1] / image[1])])
        args = (f, sensor, image)
        cases.append(Case(label, args, expected=expected,
                          check=functools.partial(_check_focal, args=args), hidden=hidden))
    return cases


def check_effective_focal_lengths(student, hidden=False):
    """Grade ``student(focal_length, sensor_size, image_size) -> (f_x, f_y)`` (eq. 2).  2 points.
    """
    return grade("Effective focal lengths, eq. (2)", student, _focal_cases(), 2, hidden=hidden,
                 reference=Camera.from_sensor)


# -- exercise 3: R from the angles (§5.2 b) -------------------------------------------------------


def _elementary(alpha, beta, gamma, sign=1.0):
    """R_x(alpha), R_y(beta), R_z(gamma); ``sign=-1`` turns each the other way."""
    ca, sa = np.cos(alpha), sign * np.sin(alpha)
    cb, sb = np.cos(beta), sign * np.sin(beta)
    cg, sg = np.cos(gamma), sign * np.sin(gamma)
    Rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    Rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    return Rx, Ry, Rz


def _rotation_variants(alpha, beta, gamma):
    Rx, Ry, Rz = _elementary(alpha, beta, gamma)
    right = Rz @ Ry @ Rx
    return [
        ("you multiplied in the other order, R_x R_y R_z: the course's R = R_z(gamma) "
         "R_y(beta) R_x(alpha) turns about X first, so R_x stands on the right", Rx @ Ry @ Rz),
        ("you returned R^T, the inverse turn: R = R_z(gamma) R_y(beta) R_x(alpha) rotates "
         "points, its transpose rotates them back", right.T),
        ("each elementary turn goes the wrong way (sin with the wrong sign): R_x(alpha) has "
         "-sin(alpha) in its 2nd row, 3rd column", np.linalg.multi_dot(
             _elementary(alpha, beta, gamma, -1.0)[::-1])),
        ("you treated the angles as degrees (np.radians or np.deg2rad on them): the exercise "
         "gives them in radians",
         np.linalg.multi_dot(_elementary(*np.radians([alpha, beta, gamma]))[::-1])),
        ("alpha and gamma are swapped: alpha turns about X, gamma about Z",
         np.linalg.multi_dot(_elementary(gamma, beta, alpha)[::-1])),
    ]


def _check_rotation(actual, expected, *, args):
    message = check_array(actual, expected, name="R", meaning="a 3 x 3 rotation matrix")
    if message is None:
        return None
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "R", None)
    if shape_problem:
        return message
    return diagnose(actual, _rotation_variants(*args)) or message


def _rotation_cases():
    # every case turns about all three axes by different, non-special angles, so that the order,
    # the transpose, the signs and degrees each change the matrix
    specs = [
        ("alpha, beta, gamma = 0.3, -0.5, 1.1 rad", (0.3, -0.5, 1.1), False),
        ("large angles: 2.5, 1.2, -2.8 rad", (2.5, 1.2, -2.8), False),
        ("hidden: -1.3, 0.4, 0.7 rad", (-1.3, 0.4, 0.7), True),
    ]
    cases = []
    for label, angles, hidden in specs:
        Rx, Ry, Rz = _elementary(*angles)
        cases.append(Case(label, angles, expected=Rz @ Ry @ Rx,
                          check=functools.partial(_check_rotation, args=angles), hidden=hidden))
    return cases


def check_rotation_from_angles(student, hidden=False):
    """Grade ``student(alpha, beta, gamma) -> R = R_z R_y R_x`` (radians).  2 points."""
    return grade("R from alpha, beta, gamma", student, _rotation_cases(), 2, hidden=hidden,
                 reference=rotation_from_angles)


# -- exercise 4: the angles back from R, gimbal lock included --------------------------------


def _from_angles(angles):
    Rx, Ry, Rz = _elementary(*np.asarray(angles, float))
    return Rz @ Ry @ Rx


def _naive_angles(R):
    """What the textbook formulas give without a lock branch: atan2 of the entries as they are
    (at lock r32, r33, r21, r11 are 0, and atan2(0, 0) = 0, or ±π for a -0.0)."""
    R = np.asarray(R, float)
    return np.array([np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
                     np.arctan2(R[1, 0], R[0, 0])])


def _wrap(angle):
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def _check_angles(actual, R, *, locked):
    """Any angles that rebuild R within 1e-6 (R's entries are at most 1, so this is relative;
    rounding in the formulas costs ~1e-15, a wrong angle at least the change it makes)."""
    values, message = _as_array(actual, np.zeros(3), "(alpha, beta, gamma)",
                                "three angles in radians")
    if message:
        return message
    rebuilt = _from_angles(values)
    if np.allclose(rebuilt, R, atol=1e-6):
        return None
    if np.allclose(_from_angles(np.radians(values)), R, atol=1e-6):
        return "your angles are in degrees; the exercise asks for radians"
    if np.allclose(rebuilt, np.asarray(R).T, atol=1e-6):
        return "your angles rebuild R^T, not R: read the angles off R itself"
    worst = np.abs(rebuilt - R).max()
    if not locked:
        a, b, g = _naive_angles(R)
        slips = [
            ("beta has the wrong sign: r31 = -sin(beta), so beta = -arcsin(r31)", (a, -b, g)),
            ("the arguments of arctan2 are swapped: numpy's arctan2(y, x) takes the sine-like "
             "entry first, alpha = arctan2(r32, r33), gamma = arctan2(r21, r11)",
             (np.arctan2(R[2, 2], R[2, 1]), b, np.arctan2(R[0, 0], R[1, 0]))),
            ("alpha's arctan2 has its arguments swapped: alpha = arctan2(r32, r33)",
             (np.arctan2(R[2, 2], R[2, 1]), b, g)),
            ("gamma's arctan2 has its arguments swapped: gamma = arctan2(r21, r11)",
             (a, b, np.arctan2(R[0, 0], R[1, 0]))),
            ("alpha and gamma are swapped: alpha (about X) comes from r32, r33, gamma (about Z) "
             "from r21, r11", (g, b, a)),
            ("you used arctan(y / x), which only returns angles between -90° and +90° and "
             "loses the quadrant; arctan2(y, x) returns the whole circle",
             (np.arctan(R[2, 1] / R[2, 2]), b, np.arctan(R[1, 0] / R[0, 0]))),
        ]
        for text, angles in slips:
            if np.allclose([_wrap(x - y) for x, y in zip(values, angles, strict=True)], 0.0,
                           atol=1e-6):
                return text
    if locked:
        sign = 1.0 if R[2, 0] < 0 else -1.0            # beta = +90°: r31 = -1
        combo = "alpha - gamma" if sign > 0 else "alpha + gamma"
        beta = "+90°" if sign > 0 else "-90°"
        want = _wrap(np.arctan2(R[0, 1], R[0, 2])) if sign > 0 else \
            _wrap(np.arctan2(-R[0, 1], -R[0, 2]))
        if not np.isclose(values[1], sign * np.pi / 2, atol=1e-6):
            got, _ = shown_pair(values[1], sign * np.pi / 2)
            return (f"beta is {got} rad; here r31 = {R[2, 0]:+.0f}, so beta = {beta} "
                    f"({sign * np.pi / 2:+.6f} rad)")
        naive = _naive_angles(R)
        if np.allclose(np.abs(values[[0, 2]]), np.abs(naive[[0, 2]]), atol=1e-9):
            return (f"beta = {beta} is right, but at gimbal lock cos(beta) = 0 makes r32, r33, "
                    f"r21 and r11 all zero, so atan2(0, 0) tells you nothing: only {combo} is "
                    f"fixed; set gamma = 0 and read alpha from r12 and r13")
        have = _wrap(values[0] - sign * values[2])
        if np.isclose(_wrap(have + want), 0.0, atol=1e-6):
            return (f"beta = {beta} is right, but {combo} is {have:+.6f} rad and R needs "
                    f"{want:+.6f} rad: the sign is flipped (with beta = {beta}, r12 = "
                    f"{'sin' if sign > 0 else '-sin'}({combo}) and r13 = "
                    f"{'cos' if sign > 0 else '-cos'}({combo}))")
        other = _wrap(values[0] + sign * values[2])
        if np.isclose(_wrap(other - want), 0.0, atol=1e-6):
            plus = "alpha + gamma" if sign > 0 else "alpha - gamma"
            return (f"beta = {beta} is right, but you made {plus} = {want:+.6f} rad; at beta = "
                    f"{beta} R fixes {combo} (the formula of the other lock)")
        return (f"beta = {beta} is right, but {combo} is {have:+.6f} rad and R needs "
                f"{want:+.6f} rad; R_z(gamma) R_y(beta) R_x(alpha) of your angles differs from "
                f"R by up to {worst:.3g} in one entry")
    return (f"R_z(gamma) R_y(beta) R_x(alpha) of your angles differs from R by up to {worst:.3g} "
            f"in one entry; any angles that rebuild R are accepted")


def _angle_cases():
    specs = [
        ("ordinary angles 0.3, -0.5, 1.1 rad", (0.3, -0.5, 1.1), False, False),
        ("|alpha| and |gamma| beyond 90°: 2.6, 0.4, -2.2 rad", (2.6, 0.4, -2.2), False, False),
        ("gimbal lock, beta = +90°, alpha - gamma = 0.8 rad", (1.0, np.pi / 2, 0.2), True, False),
        ("gimbal lock, beta = -90°, alpha + gamma = -1.5 rad", (-0.9, -np.pi / 2, -0.6), True,
         False),
        ("hidden: -2.0, -1.3, 2.9 rad", (-2.0, -1.3, 2.9), False, True),
        ("hidden: 1.2, 1.45, -0.3 rad (near lock, cos(beta) = 0.12)", (1.2, 1.45, -0.3), False,
         True),
        ("hidden: -0.4, -0.2, -3.0 rad", (-0.4, -0.2, -3.0), False, True),
        ("hidden: 2.2, -0.7, 1.9 rad", (2.2, -0.7, 1.9), False, True),
        ("hidden: -2.7, 0.9, -1.8 rad", (-2.7, 0.9, -1.8), False, True),
        ("hidden: gimbal lock, beta = +90°, alpha - gamma = -2.4 rad", (-1.4, np.pi / 2, 1.0),
         True, True),
        ("hidden: gimbal lock, beta = +90°, alpha - gamma = 2.9 rad", (2.5, np.pi / 2, -0.4),
         True, True),
        ("hidden: gimbal lock, beta = +90°, alpha - gamma = -0.3 rad", (0.0, np.pi / 2, 0.3),
         True, True),
        ("hidden: gimbal lock, beta = -90°, alpha + gamma = 2.2 rad", (1.5, -np.pi / 2, 0.7),
         True, True),
        ("hidden: gimbal lock, beta = -90°, alpha + gamma = -2.8 rad", (-2.0, -np.pi / 2, -0.8),
         True, True),
        ("hidden: gimbal lock, beta = -90°, alpha + gamma = 0.4 rad", (0.1, -np.pi / 2, 0.3),
         True, True),
    ]
    cases = []
    for label, angles, locked, hidden in specs:
        R = _from_angles(angles)
        if locked:       # entries that are cos(beta) times something are exactly zero
            R[np.abs(R) < 1e-12] = 0.0
        cases.append(Case(label, (R,), expected=R,
                          check=functools.partial(_check_angles, locked=locked), hidden=hidden))
    return cases


def check_angles_from_rotation(student, hidden=False):
    """Grade ``student(R) -> (alpha, beta, gamma)``: any angles that rebuild R.  2 points."""
    return grade("alpha, beta, gamma from R, gimbal lock included", student, _angle_cases(), 2,
                 hidden=hidden, reference=(angles_from_rotation, Camera.angles))


# -- exercise 5: the cube's control points (§5.2 a) ------------------------------------------


def _cube_variants(size, squares, margin):
    def points(lo, step, count, x_face=0.0, y_face=0.0):
        ticks = lo + step * np.arange(1, count + 1)
        a, b = np.meshgrid(ticks, ticks)
        a, b = a.ravel(), b.ravel()
        return np.vstack([np.column_stack([np.full(a.size, x_face), a, b]),
                          np.column_stack([a, np.full(a.size, y_face), b])])

    step = (size - 2 * margin) / squares
    return [
        ("you left out the margin: the boards start `margin` mm in from the cube's edges and "
         "their squares are (size - 2 margin) / squares wide", points(0, size / squares,
                                                                    squares - 1)),
        ("the squares are (size - 2 margin) / squares wide, not size / squares",
         points(margin, size / squares, squares - 1)),
        ("the boards lie on the faces X_w = 0 and Y_w = 0, not X_w = size and Y_w = size",
         points(margin, step, squares - 1, size, size)),
        ("you included the board's outer corners: the control points are the inner corners, "
         "where four squares meet", points(margin - step, step, squares + 1)),
        ("the squares are (size - 2 margin) / squares wide: the margin is on both sides of the "
         "board, you subtracted it once", points(margin, (size - margin) / squares,
                                                 squares - 1)),
        ("the inner corners start one square in from the board's edge, at margin + step, "
         "and you left the margin out of them", points(0, step, squares - 1)),
        ("you included one row of board edges: the inner corners are margin + k step for "
         "k = 1 .. squares - 1", points(margin - step, step, squares)),

    ]


def _same_points(actual, expected, tol):
    """Every expected point has one of ``actual`` within ``tol`` (any order)."""
    from scipy.spatial.distance import cdist

    actual = np.asarray(actual, float)
    return actual.shape == expected.shape and bool(
        np.all(cdist(expected, actual).min(axis=1) < tol))


def _check_cube(actual, expected, *, args):
    """The points in any order, each within 1e-6 of the cube's size: float32 rounds a 2000 mm
    cube's coordinates by at most 6e-5 mm (3e-8 of the size), while the smallest listed mistake
    (outer corners, a wrong square width) moves a point by a whole margin or square."""
    size, squares, _ = args
    tol = 1e-6 * size
    per_face = (squares - 1) ** 2
    try:
        values = np.asarray(actual)
    except Exception:
        values = np.asarray(None)
    if actual is None:
        return "control points: returned None; did you forget to return them?"
    if values.dtype.kind not in "biuf" or values.ndim != 2 or values.shape[1] != 3:
        if values.ndim == 2 and values.shape[0] == 3:
            return (f"control points: expected one row (X_w, Y_w, Z_w) per point, shape "
                    f"({2 * per_face}, 3), got {values.shape}; did you forget to transpose?")
        return (f"control points: expected an array of shape ({2 * per_face}, 3), one row "
                f"(X_w, Y_w, Z_w) per point")
    if not np.all(np.isfinite(values.astype(float))):
        return "control points: contain NaN or inf"
    values = values.astype(float)
    if _same_points(values, expected, tol):
        return None
    hint = diagnose(values, _cube_variants(*args),
                    match=functools.partial(_same_points, tol=tol))
    if hint:
        return hint
    if len(values) != len(expected):
        return (f"control points: {len(values)} rows, expected {len(expected)}: "
                f"({squares} - 1)^2 = {per_face} inner corners on each of the two faces")
    from scipy.spatial.distance import cdist

    gaps = cdist(expected, values).min(axis=1)
    missing = int(np.count_nonzero(gaps > tol))
    worst = int(np.argmax(gaps))
    return (f"control points: {missing} of the {len(expected)} expected points are missing; "
            f"the farthest, ({', '.join(f'{c:g}' for c in expected[worst])}) mm, is "
            f"{gaps[worst]:.3g} mm from the nearest of yours")


def _cube_cases():
    specs = [
        ("the chapter's cube: 1000 mm, 5 x 5 squares, 100 mm margin", (1000.0, 5, 100.0), False),
        ("a 600 mm cube, 7 x 7 squares, 60 mm margin", (600.0, 7, 60.0), False),
        ("a 300 mm cube, 3 x 3 squares, 45 mm margin", (300.0, 3, 45.0), False),
        ("hidden: a 2000 mm cube, 9 x 9 squares, 150 mm margin", (2000.0, 9, 150.0), True),
        ("hidden: a 450 mm cube, 4 x 4 squares, 30 mm margin", (450.0, 4, 30.0), True),
        ("hidden: a 1200 mm cube, 6 x 6 squares, 210 mm margin", (1200.0, 6, 210.0), True),
    ]
    cases = []
    for label, args, hidden in specs:
        size, squares, margin = args
        expected = calibration_cube(size, squares, margin).points
        cases.append(Case(label, args, expected=expected,
                          check=functools.partial(_check_cube, args=args), hidden=hidden))
    return cases


def check_cube_points(student, hidden=False):
    """Grade ``student(size, squares, margin) -> (2 (squares-1)^2, 3)``, any row order.  2 points.
    """
    return grade("The cube's control points", student, _cube_cases(), 2, hidden=hidden,
                 reference=calibration_cube)
