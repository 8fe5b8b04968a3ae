"""Exercise checks of notebook 10, calibrating your own camera (Zhang's planar method).

``check_homography(homography_student)``
    The homography of one view by the normalised DLT: ``student(board_xy, image) -> (3, 3)``,
    any nonzero scale and either sign.
``check_intrinsic_system(intrinsic_system_student)``
    Zhang's system: ``student(homographies) -> V`` of shape (2 n, 6) in the unknowns
    ``b = (B11, B12, B22, B13, B23, B33)``; the order of the rows and the sign of each row are
    free (they do not change the solution of V b = 0).
``check_intrinsics_from_b(intrinsics_from_b_student)``
    K (with skew) from b given at any scale and sign.

Each check compares with calibkit's own implementation (:mod:`calibkit.planar`) on seeded
cases the notebook does not show, names the typical mistakes (no normalisation, one of the two
rows per view missing or written with ``v22 - v11`` in the wrong slot, another order of b's
entries, the skew term left out of ``u0``, K inverted or transposed), and
returns the points earned.  Calling the calibkit function the exercise asks for earns nothing.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.spatial.transform import Rotation

from ...beyond.chessboard import board_points
from ...beyond.planar import (
    estimate_homography,
    intrinsic_system,
    intrinsics_from_b,
    views_homographies,
)
from ...chapter.camera import Camera
from ._core import Case, _as_array, check_array, check_up_to_scale, grade

__all__ = ["check_homography", "check_intrinsic_system", "check_intrinsics_from_b",
           "views_homographies"]

SEED = 21_010  # different from every seed the notebooks use


# -- exercise 1: the homography of one view -----------------------------------------------------


def _image_rms(H, board, image):
    H = np.asarray(H, dtype=float)
    q = np.column_stack([board, np.ones(len(board))]) @ H.T
    return float(np.sqrt(np.mean(np.sum((q[:, :2] / q[:, 2:] - image) ** 2, axis=1))))


def _check_homography(actual, expected, *, board, image, exact):
    values, message = _as_array(actual, expected, "H", "3 x 3")
    if message:
        return message
    if exact:
        message = check_up_to_scale(values, expected, name="H", tol=1e-6)
        if message and check_up_to_scale(values.T, expected, name="H", tol=1e-6) is None:
            return "H: you returned H transposed; h holds H's rows, one after the other"
        return message
    mine, best = _image_rms(values, board, image), _image_rms(expected, board, image)
    if not np.isfinite(mine) or mine > 1.02 * best + 1e-9:
        return (f"H maps the board to the image with an RMS error of {mine:.4g} px, the "
                f"normalised DLT's {best:.4g} px: did you normalise both point sets (centre "
                f"them, scale them to an RMS distance of sqrt(2)) and undo it afterwards?")
    return None


def _homography_cases():
    rng = np.random.default_rng(SEED)
    K = np.array([[820.0, 0, 330], [0, 815, 235], [0, 0, 1]])
    cases = []

    def add(label, board, rotvec, noise, hidden=False, distance=600.0):
        R = Rotation.from_rotvec(rotvec).as_matrix()
        centre = np.append(board.mean(axis=0), 0)
        t = -R @ centre + [0, 0, distance]
        cam = Camera.from_opencv(K, R, t)
        world = np.column_stack([board, np.zeros(len(board))])
        image = cam.project(world) + rng.normal(0, noise, (len(board), 2))
        expected = estimate_homography(board, image, refine=False)
        cases.append(Case(label, (board, image), expected=expected, hidden=hidden,
                          check=functools.partial(_check_homography, board=board, image=image,
                                                  exact=noise == 0)))

    board = board_points((9, 6), 30.0)[:, :2]
    add("exact corners of a 9 x 6 board, tilted 25 degrees", board, (0.44, 0.0, 0.0), 0.0)
    add("exact corners, turned about two axes", board, (-0.3, 0.35, 0.2), 0.0)
    add("corners with 0.5 px of noise", board, (0.2, -0.4, 0.1), 0.5)
    far = board + [2000.0, 1500.0]              # board coordinates far from their origin
    add("0.3 px of noise, board coordinates 2 m from their origin", far, (0.3, 0.3, 0.0), 0.3)
    add("hidden: four corners only, exact", board[[0, 8, 45, 53]], (0.1, 0.5, -0.2), 0.0,
        hidden=True)
    add("hidden: 1 px of noise, a steep view", board, (0.9, 0.1, 0.3), 1.0, hidden=True,
        distance=500.0)
    return cases


def check_homography(student, hidden=False):
    """Grade ``student(board_xy, image) -> H`` (3 x 3).  3 points."""
    return grade("Homography by the normalised DLT", student, _homography_cases(), 3,
                 hidden=hidden, reference=estimate_homography)


# -- exercise 2: Zhang's system V b = 0 ---------------------------------------------------------


def _canonical_rows(V):
    """Rows scaled to unit length with their largest entry positive, sorted."""
    V = np.asarray(V, dtype=float)
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    signs = np.sign(V[np.arange(len(V)), np.argmax(np.abs(V), axis=1)])
    return V * signs[:, None]


def _same_rows(a, b, tol=1e-8):
    a, b = _canonical_rows(a), _canonical_rows(b)
    used = set()
    for row in a:
        d = np.abs(b - row).max(axis=1)
        j = next((int(j) for j in np.argsort(d) if d[j] <= tol and j not in used), None)
        if j is None:
            return False
        used.add(j)
    return True


def _check_v(actual, expected, *, homographies):
    values, message = _as_array(actual, expected, "V", "two rows per homography, 6 columns")
    if message:
        return message
    if np.any(np.linalg.norm(values, axis=1) == 0):
        return "V: a row is all zeros"
    if _same_rows(values, expected):
        return None
    v12 = intrinsic_system(homographies)[0::2]
    if _same_rows(values, np.vstack([v12, v12])):
        return ("V: every view's two rows are both v12: the second is v11 - v22 "
                "(h1^T B h1 = h2^T B h2)")
    swapped = expected[:, [0, 1, 3, 2, 4, 5]]
    if _same_rows(values, swapped):
        return ("V: columns 3 and 4 are swapped: b is ordered (B11, B12, B22, B13, B23, B33)")
    no_two = expected.copy()
    no_two[:, [1, 3, 4]] /= 2
    if _same_rows(values, no_two):
        return ("V: the mixed terms (columns 2, 4, 5) are half what they should be: "
                "h_i^T B h_j counts B12, B13, B23 twice (B is symmetric)")
    return "V: the rows do not span Zhang's equations h1^T B h2 = 0, h1^T B h1 = h2^T B h2"


def _v_cases():
    rng = np.random.default_rng(SEED + 1)
    K = np.array([[800.0, 0.0, 320], [0, 790, 240], [0, 0, 1]])
    cases = []

    def add(label, H, hidden=False):
        H = np.asarray(H, dtype=float)
        cases.append(Case(label, (H,), expected=intrinsic_system(H), hidden=hidden,
                          check=functools.partial(_check_v, homographies=H)))

    add("three views of a board", views_homographies(K, [(0.4, 0, 0), (0, 0.4, 0),
                                                         (-0.3, -0.2, 0.3)]))
    add("one view (two rows)", views_homographies(K, [(0.2, -0.3, 0.1)]))
    scaled = views_homographies(K, [(0.3, 0.1, 0), (-0.1, 0.3, 0.5)]) * np.array([2.0, -0.5])[
        :, None, None]
    add("two views, homographies at other scales and signs", scaled)
    add("hidden: five random views", views_homographies(
        K, rng.uniform(-0.5, 0.5, (5, 3))), hidden=True)
    return cases


def check_intrinsic_system(student, hidden=False):
    """Grade ``student(homographies) -> V`` (2 n x 6).  3 points."""
    return grade("Zhang's system V b = 0", student, _v_cases(), 3, hidden=hidden,
                 reference=intrinsic_system)


# -- exercise 3: K from b -----------------------------------------------------------------------


def _b_of(K):
    Kinv = np.linalg.inv(K)
    B = Kinv.T @ Kinv
    return B[[0, 0, 1, 0, 1, 2], [0, 1, 1, 2, 2, 2]]


def _check_k(actual, expected, *, b):
    del b      # Zhang's formulas are ratios in which b's sign and scale cancel
    values, message = _as_array(actual, expected, "K", "3 x 3, upper triangular")
    if message:
        return message
    if check_array(values, expected, name="K", rtol=1e-6, atol=1e-6) is None:
        return None
    if check_array(values, np.linalg.inv(expected), name="K", rtol=1e-6, atol=1e-9) is None:
        return "K: you returned K^-1; invert it"
    if check_array(values.T, expected, name="K", rtol=1e-6, atol=1e-6) is None:
        return "K: you returned K transposed; K is upper triangular"
    wrong_u0 = expected.copy()
    wrong_u0[0, 2] = expected[0, 2] - expected[0, 1] * expected[1, 2] / expected[1, 1]
    if expected[0, 1] != 0 and check_array(values, wrong_u0, name="K", rtol=1e-6,
                                           atol=1e-6) is None:
        return "K: u0 misses the skew term gamma v0 / beta"
    if abs(values[0, 1]) < 1e-9 and expected[0, 1] != 0:
        return "K: the skew K[0, 1] = gamma is 0; Zhang's closed form gives it too"
    return check_array(values, expected, name="K", rtol=1e-6, atol=1e-6)


def _k_cases():
    rng = np.random.default_rng(SEED + 2)
    cases = []

    def add(label, K, scale, hidden=False):
        K = np.asarray(K, dtype=float)
        b = scale * _b_of(K)
        cases.append(Case(label, (b,), expected=intrinsics_from_b(b), hidden=hidden,
                          check=functools.partial(_check_k, b=b)))

    add("no skew, b of unit scale", [[800.0, 0, 320], [0, 790, 240], [0, 0, 1]], 1.0)
    add("a skew of 2 px, b scaled by 1e6", [[830.0, 2.0, 300], [0, 835, 210], [0, 0, 1]], 1e6)
    add("b with a negative sign", [[650.0, 0.5, 330], [0, 640, 250], [0, 0, 1]], -3.0)
    fx = rng.uniform(500, 1500)
    add("hidden: a random camera, b scaled by -0.01",
        [[fx, rng.uniform(-3, 3), rng.uniform(280, 360)], [0, fx * rng.uniform(0.9, 1.1),
                                                           rng.uniform(200, 280)], [0, 0, 1]],
        -0.01, hidden=True)
    return cases


def check_intrinsics_from_b(student, hidden=False):
    """Grade ``student(b) -> K`` (3 x 3, with skew).  2 points."""
    return grade("K from b", student, _k_cases(), 2, hidden=hidden, reference=intrinsics_from_b)
