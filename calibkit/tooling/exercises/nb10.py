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

Each check compares with calibkit's own implementation (:mod:`calibkit.beyond.planar`) on seeded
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
from ._core import Case, _as_array, check_array, check_up_to_scale, diagnose, grade, same_line

__all__ = ["check_homography", "check_intrinsic_system", "check_intrinsics_from_b",
           "views_homographies"]

SEED = 21_010  # different from every seed the notebooks use


# -- exercise 1: the homography of one view -----------------------------------------------------


def _image_rms(H, board, image):
    H = np.asarray(H, dtype=float)
    q = np.column_stack([board, np.ones(len(board))]) @ H.T
    return float(np.sqrt(np.mean(np.sum((q[:, :2] / q[:, 2:] - image) ** 2, axis=1))))


def _dlt(board, image, *, normalise=True, undo="right", pick="last", sign=-1.0):
    """The DLT homography, right (the defaults) or with one typical slip."""
    from ...chapter.projection import normalizing_transform

    board, image = np.asarray(board, float), np.asarray(image, float)
    eye = np.eye(3)
    Tb, Ti = (normalizing_transform(board), normalizing_transform(image)) if normalise else \
        (eye, eye)

    def apply(T, p):
        q = np.column_stack([p, np.ones(len(p))]) @ T.T
        return q[:, :2] / q[:, 2:]

    nb, ni = apply(Tb, board), apply(Ti, image)
    P = np.column_stack([nb, np.ones(len(nb))])
    A = np.zeros((len(nb), 2, 9))
    A[:, 0, 0:3], A[:, 1, 3:6] = P, P
    A[:, 0, 6:9] = sign * ni[:, :1] * P
    A[:, 1, 6:9] = sign * ni[:, 1:] * P
    Vt = np.linalg.svd(A.reshape(-1, 9))[2]
    Hn = {"last": Vt[-1], "first": Vt[0], "column": Vt[:, -1]}[pick].reshape(3, 3)
    if undo == "right":
        return np.linalg.solve(Ti, Hn @ Tb)
    if undo == "none":
        return Hn
    return Ti @ Hn @ np.linalg.inv(Tb)          # undone the wrong way round


def _homography_slips(board, image):
    return [
        ("you returned H transposed; h holds H's rows, one after the other",
         lambda: _dlt(board, image).T),
        ("you returned the homography of the normalised points: undo the normalisation, "
         "H = T_image^-1 H_n T_board", lambda: _dlt(board, image, undo="none")),
        ("the normalisation is undone the wrong way round: H = T_image^-1 H_n T_board, not "
         "T_image H_n T_board^-1", lambda: _dlt(board, image, undo="wrong")),
        ("board and image are swapped: that H maps the image to the board (it is H^-1)",
         lambda: _dlt(image, board)),
        ("h belongs to the *largest* singular value (the first row of V^T); the solution is the "
         "last row", lambda: _dlt(board, image, pick="first")),
        ("h belongs to the *largest* singular value (the first row of V^T); the solution is the "
         "last row", lambda: _dlt(board, image, pick="first", normalise=False)),
        ("h is the last *column* of V^T; the singular vectors are its rows: take Vt[-1]",
         lambda: _dlt(board, image, pick="column")),
        ("h is the last *column* of V^T; the singular vectors are its rows: take Vt[-1]",
         lambda: _dlt(board, image, pick="column", normalise=False)),
        ("the x x' and y y' terms of the rows have the wrong sign: each row is (X, Y, 1, 0, 0, "
         "0, -xX, -xY, -x) and (0, 0, 0, X, Y, 1, -yX, -yY, -y)",
         lambda: _dlt(board, image, sign=1.0)),
        ("you solved the DLT without normalising the points (centre them and scale them to an "
         "RMS distance of sqrt(2), then undo it): with noise and coordinates far from 0 the "
         "unnormalised system is badly conditioned", lambda: _dlt(board, image,
                                                                   normalise=False)),
    ]


def _check_homography(actual, expected, *, board, image, exact):
    """Exact data: H up to scale and sign, 1e-6 per entry of the unit-norm matrices.  Noisy
    data: any H whose RMS image error is within 2 % of the normalised DLT's (an iterative
    refinement does better and passes; every slip below does much worse)."""
    values, message = _as_array(actual, expected, "H", "3 x 3")
    if message:
        return message
    if exact:
        if check_up_to_scale(values, expected, name="H", tol=1e-6) is None:
            return None
        mine = _image_rms(values, board, image)
        message = (f"H maps the board to the image with an RMS error of {mine:.4g} px; on these "
                   f"exact corners the right H maps them exactly (RMS 0), and any nonzero "
                   f"multiple of it is fine")
    else:
        mine, best = _image_rms(values, board, image), _image_rms(expected, board, image)
        if np.isfinite(mine) and mine <= 1.02 * best + 1e-9:
            return None
        message = (f"H maps the board to the image with an RMS error of {mine:.4g} px, the "
                   f"normalised DLT's {best:.4g} px")
    slips = _homography_slips(board, image)
    if not exact:        # with noise the unnormalised DLT is a different H; exact, it is not
        slips = slips[-1:] + slips[:-1]
    hint = diagnose(values, slips, match=lambda a, v: same_line(a, v, 1e-6))
    return f"H: {hint}" if hint else message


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
    add("hidden: exact corners, a steep view", board, (-0.8, 0.3, -0.4), 0.0, hidden=True,
        distance=450.0)
    small = board_points((5, 4), 25.0)[:, :2]
    add("hidden: exact corners of a 5 x 4 board", small, (0.25, -0.2, 0.6), 0.0, hidden=True)
    add("hidden: 0.5 px of noise, board coordinates 1 m from their origin", small + [-800, 600],
        (-0.2, 0.4, -0.1), 0.5, hidden=True)
    add("hidden: 0.2 px of noise, a 5 x 4 board", small, (0.5, 0.0, 0.2), 0.2, hidden=True)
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


def _v_row(H, i, j, *, rows=False, half=False, single=False):
    """Zhang's v_ij of each homography (columns h_i, h_j), or with a slip: ``rows`` takes H's
    rows for its columns, ``half`` leaves out the factor 2 of the mixed terms' symmetry,
    ``single`` keeps one product of each mixed term (h_i1 h_j2, not + h_i2 h_j1)."""
    H = np.asarray(H, float)
    H = np.swapaxes(H, -1, -2) if rows else H
    hi, hj = H[..., :, i], H[..., :, j]
    if single:
        return np.stack([hi[..., 0] * hj[..., 0], hi[..., 0] * hj[..., 1],
                         hi[..., 1] * hj[..., 1], hi[..., 0] * hj[..., 2],
                         hi[..., 1] * hj[..., 2], hi[..., 2] * hj[..., 2]], axis=-1)
    k = 0.5 if half else 1.0
    return np.stack([hi[..., 0] * hj[..., 0],
                     k * (hi[..., 0] * hj[..., 1] + hi[..., 1] * hj[..., 0]),
                     hi[..., 1] * hj[..., 1],
                     k * (hi[..., 2] * hj[..., 0] + hi[..., 0] * hj[..., 2]),
                     k * (hi[..., 2] * hj[..., 1] + hi[..., 1] * hj[..., 2]),
                     hi[..., 2] * hj[..., 2]], axis=-1)


def _zhang_v(H, *, rows=False, half=False, plus=False, only12=False, single=False,
             single12=False):
    """V of Zhang's method, right (the defaults) or with one slip."""
    H = np.asarray(H, float)
    how = dict(rows=rows, half=half, single=single)
    v12 = _v_row(H, 0, 1, **how)
    second = _v_row(H, 0, 0, **how) + (1 if plus else -1) * _v_row(H, 1, 1, **how)
    if only12:
        second = v12
    if single12:     # only v12 written with the single products
        v12 = _v_row(H, 0, 1, single=True)
    return np.stack([v12, second], axis=1).reshape(-1, 6)


def _v_slips(H, expected):
    return [
        ("every view's two rows are both v12: the second is v11 - v22 (h1^T B h1 = h2^T B h2)",
         lambda: _zhang_v(H, only12=True)),
        ("you took H's rows for h1, h2: Zhang's h_i are the *columns* of H (H = K [r1 r2 t])",
         lambda: _zhang_v(H, rows=True)),
        ("the second row is v11 + v22; h1^T B h1 = h2^T B h2 gives (v11 - v22)^T b = 0",
         lambda: _zhang_v(H, plus=True)),
        ("columns 3 and 4 are swapped: b is ordered (B11, B12, B22, B13, B23, B33)",
         lambda: expected[:, [0, 1, 3, 2, 4, 5]]),
        ("the mixed terms (columns 2, 4, 5) are half what they should be: h_i^T B h_j counts "
         "B12, B13, B23 twice (B is symmetric)", lambda: _zhang_v(H, half=True)),
        ("the mixed terms of v12 have only one of their two products: v12's second entry is "
         "h11 h22 + h21 h12 (B12 appears twice in h1^T B h2)",
         lambda: _zhang_v(H, single12=True)),
        ("each mixed term has only one of its two products: B is symmetric, so B12, B13 and "
         "B23 each appear twice in h_i^T B h_j, e.g. v_ij's second entry is h_i1 h_j2 + "
         "h_i2 h_j1", lambda: _zhang_v(H, single=True)),
    ]


def _check_v(actual, expected, *, homographies):
    """V up to the order of its rows and each row's sign and scale (none of them changes the
    solution of V b = 0), rows compared as unit vectors to 1e-8 (rounding is ~1e-15)."""
    values, message = _as_array(actual, expected, "V", "two rows per homography, 6 columns")
    if message:
        return message
    if np.any(np.linalg.norm(values, axis=1) == 0):
        return "V: a row is all zeros"
    if _same_rows(values, expected):
        return None
    hint = diagnose(values, _v_slips(homographies, expected), match=_same_rows)
    if hint:
        return f"V: {hint}"
    rows = _canonical_rows(values)
    want = _canonical_rows(expected)
    bad = [k for k in range(len(rows)) if np.abs(want - rows[k]).max(axis=1).min() > 1e-8]
    k = bad[0]
    gap = np.abs(want - rows[k]).max(axis=1).min()
    return (f"V: {len(bad)} of the {len(rows)} rows are none of Zhang's rows (v12 and v11 - v22 "
            f"of each view, any order, sign or scale); the first, row {k} (view {k // 2}), "
            f"differs from the nearest of them by {gap:.3g} in some entry (rows scaled to unit "
            f"length)")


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
    K2 = np.array([[1200.0, 3.0, 640], [0, 1180, 360], [0, 0, 1]])
    add("hidden: a skewed camera, three views", views_homographies(
        K2, rng.uniform(-0.6, 0.6, (3, 3))), hidden=True)
    add("hidden: one steep view at another scale", 7.0 * views_homographies(
        K2, [(0.7, -0.2, 0.4)]), hidden=True)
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


def _zhang_k(b, *, typo=False, gamma_sign=-1.0, beta_b22=False, no_lambda=False,
             no_sign=False):
    """Zhang's closed form (appendix B), right (the defaults) or with one typical slip."""
    b = np.asarray(b, dtype=float)
    if b[0] < 0 and not no_sign:
        b = -b
    B11, B12, B22, B13, B23, B33 = b
    det2 = B11 * B22 - B12**2
    v0 = (B12 * B13 - B11 * B23) / det2
    lam = 1.0 if no_lambda else B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    with np.errstate(invalid="ignore"):
        alpha = np.sqrt(lam / B11)
        beta = np.sqrt(lam / B22) if beta_b22 else np.sqrt(lam * B11 / det2)
    gamma = gamma_sign * B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / (alpha if typo else beta) - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0.0, beta, v0], [0.0, 0.0, 1.0]])


def _k_slips(b, expected):
    no_skew = expected.copy()
    no_skew[0, 2] = expected[0, 2] - expected[0, 1] * expected[1, 2] / expected[1, 1]
    zero_gamma = expected.copy()
    zero_gamma[0, 1] = 0.0
    return [
        ("you returned K^-1; invert it", lambda: np.linalg.inv(expected)),
        ("you returned K transposed; K is upper triangular", lambda: expected.T),
        ("u0 = γ v0 / α - B13 α² / λ is the misprint reprinted from Zhang's paper: the right "
         "formula divides by β, u0 = γ v0 / β - B13 α² / λ", lambda: _zhang_k(b, typo=True)),
        ("u0 misses the skew term γ v0 / β: u0 = γ v0 / β - B13 α² / λ", lambda: no_skew),
        ("the skew γ has the wrong sign: γ = -B12 α² β / λ", lambda: _zhang_k(b, gamma_sign=1.0)),
        ("the skew K[0, 1] = γ is 0; Zhang's closed form gives it too", lambda: zero_gamma),
        ("β = sqrt(λ / B22) is wrong when there is skew: β = sqrt(λ B11 / (B11 B22 - B12²))",
         lambda: _zhang_k(b, beta_b22=True)),
        ("λ is missing (taken as 1): b is known only up to scale, λ = B33 - (B13² + v0 (B12 B13 "
         "- B11 B23)) / B11 undoes it", lambda: _zhang_k(b, no_lambda=True)),
    ]


def _check_k(actual, expected, *, b):
    """K within 1e-6 of each entry's size (1e-6 px on a focal length of ~800 px; the formulas
    are ratios in which b's sign and scale cancel, so rounding is ~1e-12 relative)."""
    values, message = _as_array(actual, expected, "K", "3 x 3, upper triangular")
    if b[0] < 0 and message and "NaN" in message:
        return (f"{message}: b was given with a negative sign (B11 = {b[0]:.3g} < 0), so λ / B11 "
                f"and the square roots go wrong; b is known only up to sign: flip it when "
                f"B11 < 0")
    if message:
        return message
    if check_array(values, expected, name="K", rtol=1e-6, atol=1e-6) is None:
        return None
    hint = diagnose(values, _k_slips(b, expected), rtol=1e-6, atol=1e-6)
    if hint:
        return f"K: {hint}"
    if values[2, 2] != 0 and check_array(values / values[2, 2], expected, name="K", rtol=1e-6,
                                         atol=1e-6) is None:
        return (f"K: right up to scale, but K[2, 2] = {values[2, 2]:.4g}: K's last entry is 1 "
                f"(divide by it)")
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
    add("a skew of 5 px, f_x and f_y 10 % apart", [[900.0, 5.0, 310], [0, 990, 260], [0, 0, 1]],
        2.0)
    for k, scale in enumerate([-0.01, 1e4, 1.0, -2e-3, 50.0, -1.0]):
        fx = rng.uniform(500, 1500)
        skew = 0.0 if k == 2 else rng.uniform(1.0, 6.0) * rng.choice([-1, 1])
        add(f"hidden: a random camera ({k + 1}), b scaled by {scale:g}",
            [[fx, skew, rng.uniform(280, 360)], [0, fx * rng.uniform(0.85, 1.15),
                                                 rng.uniform(200, 280)], [0, 0, 1]],
            scale, hidden=True)
    return cases


def check_intrinsics_from_b(student, hidden=False):
    """Grade ``student(b) -> K`` (3 x 3, with skew).  2 points."""
    return grade("K from b", student, _k_cases(), 2, hidden=hidden, reference=intrinsics_from_b)
