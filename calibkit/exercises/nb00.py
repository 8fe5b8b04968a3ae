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

from ..camera import Camera, look_at
from ..target import calibration_cube
from ._core import Case, _as_array, check_array, diagnose, grade

__all__ = ["check_project_points", "check_effective_focal_lengths"]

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
                 hidden=hidden)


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
    specs = [
        ("16 mm lens, 8.8 x 6.6 mm sensor, 640 x 480 px", 16.0, (8.8, 6.6), (640, 480), False),
        ("8 mm lens, 6.4 x 4.8 mm sensor, 800 x 800 px", 8.0, (6.4, 4.8), (800, 800), False),
        ("25 mm lens, 7.2 x 5.4 mm sensor, 1024 x 1024 px", 25.0, (7.2, 5.4), (1024, 1024),
         False),
        ("hidden: 35 mm lens, 36 x 24 mm sensor, 6000 x 3000 px", 35.0, (36.0, 24.0),
         (6000, 3000), True),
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
    return grade("Effective focal lengths, eq. (2)", student, _focal_cases(), 2, hidden=hidden)
