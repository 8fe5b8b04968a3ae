r"""Zhang's planar method: calibrate from several views of a flat target (a printed chessboard).

Every view of a plane is a homography.  Put the board in its own plane :math:`Z = 0`; then, in
OpenCV's frame (see :mod:`calibkit.chapter.camera`; Zhang writes the same model),

.. math::
    s\,(x, y, 1)^T = K [r_1\; r_2\; r_3\; t] (X, Y, 0, 1)^T = K [r_1\; r_2\; t] (X, Y, 1)^T
    = H (X, Y, 1)^T .

1. **Homography per view.**  Each pair gives two rows of a homogeneous system :math:`A h = 0`
   in the nine entries of H, the chapter's eq. (33) with one column of M gone; it is solved by
   SVD (§2.2.4) after Hartley's normalisation (as in §3), and then refined by minimising the
   distance in the image (Levenberg-Marquardt, :math:`H_{33} = 1`).
2. **Intrinsics in closed form.**  :math:`r_1, r_2` are orthonormal, so with :math:`B = K^{-T}
   K^{-1}` (the image of the absolute conic) each view gives two linear equations in the six
   distinct entries :math:`b = (B_{11}, B_{12}, B_{22}, B_{13}, B_{23}, B_{33})`:
   :math:`h_1^T B h_2 = 0` and :math:`h_1^T B h_1 - h_2^T B h_2 = 0`, i.e. rows
   :math:`v_{12}^T` and :math:`(v_{11} - v_{22})^T` of a system :math:`V b = 0` with
   :math:`v_{ij} = (h_{1i} h_{1j},\, h_{1i} h_{2j} + h_{2i} h_{1j},\, h_{2i} h_{2j},\,
   h_{3i} h_{1j} + h_{1i} h_{3j},\, h_{3i} h_{2j} + h_{2i} h_{3j},\, h_{3i} h_{3j})`
   (:math:`h_i` the i-th column of H).  Again the singular vector of the smallest singular
   value.  Three views in general position determine b; K follows from its Cholesky-like
   closed form (Zhang's appendix B, :func:`intrinsics_from_b`).
3. **Extrinsics per view**: :math:`r_1 = \lambda K^{-1} h_1`, :math:`r_2 = \lambda K^{-1} h_2`,
   :math:`r_3 = r_1 \times r_2`, :math:`t = \lambda K^{-1} h_3` with
   :math:`\lambda = 1/\|K^{-1} h_1\|` (its sign puts the board in front of the camera), and R
   made a rotation by SVD (eq. 16-17).
4. **Joint refinement** of :math:`f_x, f_y, c_x, c_y`, OpenCV's distortion
   ``(k1, k2, p1, p2, k3)`` (any subset held at zero) and every pose, by least squares on the
   reprojection error with an analytic Jacobian.  It is the refinement of notebook 07, not a
   copy: the model is :func:`calibkit.beyond.refine.project_with_jacobian` (every board point one
   item
   of its stack, with its view's pose) and the solver
   :func:`calibkit.beyond.refine.levenberg_marquardt` (one problem; also for the homographies of
   step 1 and for :func:`fit_pose`).  This is the same minimum as ``cv2.calibrateCamera``.

Frames: OpenCV's pose ``(R_cv, t_cv)`` is the chapter's ``R = D R_cv``, ``T = D t_cv`` with
``D = diag(-1, -1, 1)`` and the same ``fx, fy``, ``cx = ox``, ``cy = oy`` and five coefficients
(:mod:`calibkit.chapter.camera`); a small turn ``w_cv`` about OpenCV's axes is ``w = D w_cv``.

Zhang's K has a skew :math:`\gamma` (:math:`K_{12}`); the closed form estimates it, the
refinement does not (OpenCV's and the chapter's cameras have none; for real sensors it is
negligible: Zhang's own data give 0.2 px for a focal length of 832 px).

Degenerate views
----------------
If all boards are parallel (or nearly), every view gives the same two rows of V and b is not
determined: V's fifth singular value is then as small as its sixth.  calibkit measures
:math:`\sigma_5/\sigma_1` of V (built from homographies in image coordinates centred and scaled by
the image size, so the ratio does not depend on the pixel count) and raises
:class:`~calibkit.chapter.errors.DegenerateConfigurationError` below :data:`PARALLEL_RTOL`.

References
----------
.. [1] Z. Zhang, "A flexible new technique for camera calibration", IEEE PAMI 22(11), 2000
       (MSR-TR-98-71).
.. [2] R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., §4.4
       (normalised DLT), §8.8 (calibration from the image of the absolute conic).
.. [3] OpenCV, ``calibrateCamera``: the distortion model and the flags ``CALIB_FIX_K1..3``,
       ``CALIB_ZERO_TANGENT_DIST``.
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from ..chapter.camera import DISTORTION_NAMES, Camera, D, distort_normalized
from ..chapter.errors import CalibrationError, DegenerateConfigurationError
from ..chapter.projection import normalizing_transform
from ..chapter.svd import nearest_orthogonal, solve_homogeneous
from .chessboard import board_points
from .refine import _exp, levenberg_marquardt, project_with_jacobian

__all__ = ["PARALLEL_RTOL", "MIN_VIEWS", "MIN_CORNERS", "PlanarCalibration", "calibrate_planar",
           "homography_system", "estimate_homography", "intrinsic_system", "intrinsics_from_b",
           "closed_form_intrinsics", "extrinsics_from_homography", "projection_uncertainty",
           "undistort_points", "undistort_image", "fit_pose", "leave_one_out",
           "intrinsic_singular_values", "views_homographies"]

#: :math:`\sigma_5/\sigma_1` of V below this: the views do not determine the intrinsics.
#: On OpenCV's 13 sample views it is 0.06, on Zhang's five 0.02; views all within 1 degree of
#: parallel give about 1e-4.
PARALLEL_RTOL = 2e-3

#: Zhang's closed form needs three views in general position (six unknowns up to scale).
MIN_VIEWS = 3

#: A homography needs four points, no three on a line.
MIN_CORNERS = 4

#: How far from Z = 0 a board point may lie, relative to the board's size.
PLANE_RTOL = 1e-9


# ------------------------------------------------------------------------------ input checks


def _check_views(object_points, image_points):
    if isinstance(object_points, np.ndarray) and object_points.ndim == 2:
        raise ValueError("object_points must be a list of (N_i, 3) arrays, one per view; got one "
                         f"array of shape {object_points.shape} (wrap it in a list)")
    try:
        n_obj, n_img = len(object_points), len(image_points)
    except TypeError:
        raise ValueError("object_points and image_points must be lists of arrays, one per "
                         "view") from None
    if n_obj != n_img:
        raise ValueError(f"object_points and image_points must hold the same number of views; "
                         f"got {n_obj} and {n_img}")
    objs, imgs = [], []
    for i, (obj, img) in enumerate(zip(object_points, image_points, strict=True)):
        obj, img = np.asarray(obj, dtype=float), np.asarray(img, dtype=float)
        if img.ndim == 3 and img.shape[1] == 1:      # OpenCV's (N, 1, 2)
            img = img[:, 0]
        if obj.ndim != 2 or obj.shape[1] != 3:
            raise ValueError(f"object_points[{i}] must have shape (N, 3) (board points X, Y, "
                             f"Z = 0); got shape {obj.shape}")
        if img.ndim != 2 or img.shape[1] != 2:
            raise ValueError(f"image_points[{i}] must have shape (N, 2) (pixels x, y); got "
                             f"shape {img.shape}")
        if len(obj) != len(img):
            raise ValueError(f"object_points[{i}] has {len(obj)} points but image_points[{i}] "
                             f"has {len(img)}")
        for name, arr in (("object_points", obj), ("image_points", img)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}[{i}] contains non-finite values (NaN or inf)")
        if len(obj) < MIN_CORNERS:
            raise ValueError(f"view {i} has {len(obj)} points; a homography needs at least "
                             f"{MIN_CORNERS}")
        size = np.ptp(obj[:, :2], axis=0).max()
        if np.abs(obj[:, 2]).max() > PLANE_RTOL * max(size, 1e-300):
            raise ValueError(f"object_points[{i}] must lie in the board's plane Z = 0; max |Z| "
                             f"= {np.abs(obj[:, 2]).max():.3g}")
        s = np.linalg.svd(obj[:, :2] - obj[:, :2].mean(axis=0), compute_uv=False)
        if s[0] == 0 or s[1] / s[0] < 1e-3:
            ratio = 0.0 if s[0] == 0 else s[1] / s[0]
            raise DegenerateConfigurationError(
                f"the board points of view {i} are collinear (sigma2/sigma1 = {ratio:.3g}); a "
                f"homography needs points that span the plane",
                "sigma2/sigma1 of the centred board points", ratio, 1e-3)
        objs.append(obj)
        imgs.append(img)
    return objs, imgs


def _check_image_size(image_size):
    size = np.asarray(image_size)
    if size.shape != (2,) or not np.all(np.isfinite(size.astype(float))) or np.any(size <= 0):
        raise ValueError(f"image_size must be (width, height) in pixels, two positive numbers; "
                         f"got {image_size!r}")
    return float(size[0]), float(size[1])


def _check_distortion(distortion):
    if isinstance(distortion, str):
        distortion = (distortion,)
    distortion = tuple(distortion)
    unknown = [d for d in distortion if d not in DISTORTION_NAMES]
    if unknown or len(set(distortion)) != len(distortion):
        raise ValueError(f"distortion must name distinct terms among {DISTORTION_NAMES} to "
                         f"estimate; got {distortion!r}")
    return tuple(d for d in DISTORTION_NAMES if d in distortion)    # OpenCV's order


# ----------------------------------------------------------------------- step 1: homography


def _apply(H, points):
    p = points @ H[:2, :2].T + H[:2, 2]
    w = points @ H[2, :2] + H[2, 2]
    return p / w[:, None]


def homography_system(board, image):
    r"""Matrix A of :math:`A h = 0` for a homography (2N, 9), h = H's rows in order.

    Rows :math:`(X, Y, 1, 0, 0, 0, -xX, -xY, -x)` and :math:`(0, 0, 0, X, Y, 1, -yX, -yY, -y)`
    per pair: the chapter's eq. (33) without the Z column.

    Parameters
    ----------
    board : (N, 2) array_like
        Board points (X, Y).
    image : (N, 2) array_like
    """
    board, image = np.asarray(board, dtype=float), np.asarray(image, dtype=float)
    n = len(board)
    P = np.column_stack([board, np.ones(n)])
    A = np.zeros((n, 2, 9))
    A[:, 0, 0:3] = P
    A[:, 1, 3:6] = P
    A[:, 0, 6:9] = -image[:, :1] * P
    A[:, 1, 6:9] = -image[:, 1:] * P
    return A.reshape(2 * n, 9)


def estimate_homography(board, image, refine=True):
    r"""The homography H with :math:`(x, y, 1)^T \sim H (X, Y, 1)^T`, by the normalised DLT.

    Both point sets are normalised (Hartley, :func:`calibkit.normalizing_transform`), the
    system of :func:`homography_system` solved by SVD, the normalisation undone; then, if
    ``refine``, H is refined by minimising the image distance (Levenberg-Marquardt).

    Parameters
    ----------
    board : (N, 2) or (N, 3) array_like
        Board points (a Z column, if present, must be 0 and is dropped).
    image : (N, 2) array_like
    refine : bool

    Returns
    -------
    (3, 3) ndarray
        Scaled to unit Frobenius norm with :math:`H_{33} \ge 0`.
    """
    board = np.asarray(board, dtype=float)[:, :2]
    image = np.asarray(image, dtype=float)
    Tb, Ti = normalizing_transform(board), normalizing_transform(image)
    nb, ni = _apply(Tb, board), _apply(Ti, image)
    h, _ = solve_homogeneous(homography_system(nb, ni))
    Hn = h.reshape(3, 3)
    if refine:
        Hn = _refine_homography(Hn, nb, ni)
    H = np.linalg.solve(Ti, Hn @ Tb)
    H /= np.linalg.norm(H)
    return H if H[2, 2] >= 0 else -H


def _refine_homography(H, board, image):
    """Minimise the image distance over H (normalised coordinates), with :math:`H_{33} = 1`.

    Eight unknowns (the scale fixed by :math:`H_{33}`, which in normalised coordinates is the
    board centroid's image weight, far from 0), by the library's Levenberg-Marquardt
    (:func:`calibkit.beyond.refine.levenberg_marquardt`) on a stack of one view.  A step that sends
    a
    point through the line at infinity (:math:`w \\le 0`) is refused.
    """
    n = len(board)
    P = np.column_stack([board, np.ones(n)])

    def evaluate(state, items):
        q = np.einsum("bij,nj->bni", state["H"], P)          # (b, n, 3): H (X, Y, 1)
        w = q[..., 2:3]
        J = np.zeros((len(items), n, 2, 9))                  # d(x, y)/d(H's rows in order)
        J[..., 0, 0:3] = P / w
        J[..., 1, 3:6] = P / w
        J[..., 0, 6:9] = -(q[..., 0:1] / w**2) * P
        J[..., 1, 6:9] = -(q[..., 1:2] / w**2) * P
        r = q[..., :2] / w - image
        return (r.reshape(len(items), 2 * n), J[..., :8].reshape(len(items), 2 * n, 8),
                np.any(w[..., 0] <= 0, axis=1))

    def update(state, delta):
        step = np.concatenate([delta, np.zeros((len(delta), 1))], axis=1)   # H33 stays 1
        return {"H": state["H"] + step.reshape(-1, 3, 3)}

    # Only a start for the joint refinement: the solver's default tolerance is plenty.
    out, _, _, _ = levenberg_marquardt({"H": (H / H[2, 2])[None]}, evaluate, update,
                                       lambda state: state["H"].reshape(-1, 9)[:, :8])
    return out["H"][0]


# ------------------------------------------------------------- step 2: intrinsics from V b = 0


def _v(H, i, j):
    h = np.asarray(H)
    hi, hj = h[..., :, i], h[..., :, j]
    return np.stack([hi[..., 0] * hj[..., 0], hi[..., 0] * hj[..., 1] + hi[..., 1] * hj[..., 0],
                     hi[..., 1] * hj[..., 1], hi[..., 2] * hj[..., 0] + hi[..., 0] * hj[..., 2],
                     hi[..., 2] * hj[..., 1] + hi[..., 1] * hj[..., 2],
                     hi[..., 2] * hj[..., 2]], axis=-1)


def intrinsic_system(homographies):
    r"""Zhang's system :math:`V b = 0`, shape (2 n_views, 6).

    Rows :math:`v_{12}^T` and :math:`(v_{11} - v_{22})^T` per homography (module notes), with
    :math:`b = (B_{11}, B_{12}, B_{22}, B_{13}, B_{23}, B_{33})` and :math:`B = K^{-T} K^{-1}`.

    Parameters
    ----------
    homographies : (n_views, 3, 3) array_like
    """
    H = np.asarray(homographies, dtype=float)
    if H.ndim != 3 or H.shape[1:] != (3, 3):
        raise ValueError(f"homographies must have shape (n_views, 3, 3); got shape {H.shape}")
    return np.stack([_v(H, 0, 1), _v(H, 0, 0) - _v(H, 1, 1)], axis=1).reshape(-1, 6)


def intrinsics_from_b(b):
    r"""K from :math:`b = (B_{11}, B_{12}, B_{22}, B_{13}, B_{23}, B_{33})`, any scale or sign.

    Zhang's appendix B: with :math:`B = \lambda K^{-T} K^{-1}`,

    .. math::
        v_0 = \frac{B_{12} B_{13} - B_{11} B_{23}}{B_{11} B_{22} - B_{12}^2}, \quad
        \lambda = B_{33} - \frac{B_{13}^2 + v_0 (B_{12} B_{13} - B_{11} B_{23})}{B_{11}},\\
        \alpha = \sqrt{\lambda / B_{11}}, \quad
        \beta = \sqrt{\lambda B_{11} / (B_{11} B_{22} - B_{12}^2)}, \quad
        \gamma = -B_{12} \alpha^2 \beta / \lambda, \quad
        u_0 = \gamma v_0 / \beta - B_{13} \alpha^2 / \lambda .

    Returns
    -------
    (3, 3) ndarray
        :math:`K = [[\alpha, \gamma, u_0], [0, \beta, v_0], [0, 0, 1]]`.

    Raises
    ------
    DegenerateConfigurationError
        If B (either sign) is not positive definite: no camera has that image of the absolute
        conic (the views do not determine it, or the data are wrong).
    """
    b = np.asarray(b, dtype=float)
    if b.shape != (6,) or not np.all(np.isfinite(b)):
        raise ValueError(f"b must be 6 finite numbers (B11, B12, B22, B13, B23, B33); got {b}")
    if b[0] < 0:
        b = -b
    B11, B12, B22, B13, B23, B33 = b
    det2 = B11 * B22 - B12**2
    if B11 <= 0 or det2 <= 0:
        raise DegenerateConfigurationError(
            f"B = K^-T K^-1 from V b = 0 is not positive definite (B11 = {B11:.3g}, "
            f"B11 B22 - B12^2 = {det2:.3g}): these views do not determine the intrinsics",
            "B11 B22 - B12^2", float(det2), 0.0)
    v0 = (B12 * B13 - B11 * B23) / det2
    lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    if lam <= 0:
        raise DegenerateConfigurationError(
            f"B = K^-T K^-1 from V b = 0 is not positive definite (lambda = {lam:.3g}): these "
            f"views do not determine the intrinsics", "lambda", float(lam), 0.0)
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / det2)
    gamma = -B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / beta - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0.0, beta, v0], [0.0, 0.0, 1.0]])


def _image_normalization(image_size):
    """Pixels to coordinates centred on the image and scaled by its size (for V's conditioning)."""
    w, h = image_size
    s = 2.0 / (w + h)
    return np.array([[s, 0, -s * (w - 1) / 2], [0, s, -s * (h - 1) / 2], [0, 0, 1.0]])


def closed_form_intrinsics(homographies, image_size):
    r"""K (with skew) from :math:`V b = 0` and the singular values of V.

    The homographies are first mapped to image coordinates centred on the image and divided by
    half its mean side (:math:`H' = N H`, unit norm each), which makes V well conditioned and
    its singular values independent of the pixel count; :math:`K = N^{-1} K'`.

    Parameters
    ----------
    homographies : (n_views, 3, 3) array_like
        At least three.
    image_size : (2,) array_like
        ``(width, height)``.

    Returns
    -------
    K : (3, 3) ndarray
    singular_values : (6,) ndarray
        Of V (normalised), decreasing.

    Raises
    ------
    DegenerateConfigurationError
        If :math:`\sigma_5/\sigma_1 <` :data:`PARALLEL_RTOL` (the views are too close to
        parallel), or B is not positive definite.
    """
    H = np.asarray(homographies, dtype=float)
    if H.ndim != 3 or H.shape[1:] != (3, 3):
        raise ValueError(f"homographies must have shape (n_views, 3, 3); got shape {H.shape}")
    if len(H) < MIN_VIEWS:
        raise CalibrationError(f"Zhang's closed form needs at least {MIN_VIEWS} views of the "
                               f"board; got {len(H)}")
    N = _image_normalization(_check_image_size(image_size))
    V = intrinsic_system(_normalized_homographies(H, N))
    s = np.linalg.svd(V, compute_uv=False)
    ratio = s[4] / s[0]
    if ratio < PARALLEL_RTOL:
        raise DegenerateConfigurationError(
            f"the views are too close to parallel to determine the intrinsics: sigma5/sigma1 of "
            f"V = {ratio:.3g} (threshold {PARALLEL_RTOL:g}; singular values of V: "
            f"{', '.join(f'{v:.3g}' for v in s)}). Tilt the board by 20-45 degrees, in "
            f"different directions, from view to view", "sigma5/sigma1 of V", float(ratio),
            PARALLEL_RTOL)
    b, _ = solve_homogeneous(V)
    return np.linalg.solve(N, intrinsics_from_b(b)), s


def _normalized_homographies(H, N):
    Hn = N @ H
    return Hn / np.linalg.norm(Hn, axis=(1, 2), keepdims=True)


def intrinsic_singular_values(homographies, image_size):
    """Singular values of V as :func:`closed_form_intrinsics` measures them (any number of
    views, no checks): the homographies in centred, size-scaled image coordinates."""
    H = np.asarray(homographies, dtype=float)
    N = _image_normalization(_check_image_size(image_size))
    return np.linalg.svd(intrinsic_system(_normalized_homographies(H, N)), compute_uv=False)


# ------------------------------------------------------------------------ step 3: extrinsics


def extrinsics_from_homography(K, H):
    r"""The pose ``(R, t)`` of a board from its homography (OpenCV's frame).

    :math:`r_1 = \lambda K^{-1} h_1`, :math:`r_2 = \lambda K^{-1} h_2`, :math:`r_3 = r_1 \times
    r_2`, :math:`t = \lambda K^{-1} h_3`, :math:`\lambda = \pm 1/\|K^{-1} h_1\|` with the sign
    that gives :math:`t_z > 0`; R is then the nearest rotation (eq. 16-17).

    Returns
    -------
    R : (3, 3) ndarray
    t : (3,) ndarray
    """
    G = np.linalg.solve(np.asarray(K, dtype=float), np.asarray(H, dtype=float))
    lam = 1.0 / np.linalg.norm(G[:, 0])
    if G[2, 2] < 0:
        lam = -lam
    r1, r2 = lam * G[:, 0], lam * G[:, 1]
    R = nearest_orthogonal(np.column_stack([r1, r2, np.cross(r1, r2)]))
    return R, lam * G[:, 2]


# -------------------------------------------------------------------- step 4: the refinement


def _views_model(intr, dist, R, T, board, view, free, jacobian=True):
    """Pixels of board points in their views by
    :func:`calibkit.beyond.refine.project_with_jacobian`.

    ``intr = (fx, fy, cx, cy)``, ``dist`` the five coefficients, ``R`` (V, 3, 3) and ``T``
    (V, 3) the poses *in the chapter's frame* (``R = D R_cv``, ``T = D t_cv``), ``board``
    (M, 3) all views' points stacked and ``view`` (M,) the view of each: every point is one
    item of the model's stack, with its view's pose.  Returns pixels (M, 2), the Jacobian
    (M, 2, 10 + len(free)) in the model's column order (``fx, fy, ox, oy, w, T``, then
    ``free``), or None, and the depths (M,).
    """
    m = len(board)
    fx, fy, cx, cy, k1, k2, p1, p2, k3 = (np.full(m, v) for v in (*intr, *dist))
    pix, J, Z = project_with_jacobian(fx, fy, cx, cy, R[view], T[view], k1, k2,
                                      board[:, None, :], free, jacobian, p1=p1, p2=p2, k3=k3)
    return pix[:, 0], None if J is None else J[:, 0], Z[:, 0]


def _intrinsic_columns(J, n_dist):
    """The columns of ``fx, fy, cx, cy`` and the distortion terms of the model's Jacobian."""
    return J[..., [0, 1, 2, 3, *range(10, 10 + n_dist)]]


def _refine_views(K0, R0, t0, board, image, view, free, max_iterations):
    """The joint refinement: one problem for the Levenberg-Marquardt of calibkit.beyond.refine.

    Parameters: ``fx, fy, cx, cy``, the ``free`` distortion terms, and per view a left turn
    ``w`` (re-linearised at every step, as in :func:`calibkit.refine_batch`) and ``T``; the poses
    in the chapter's frame.  Returns the state at the end, its residuals ``image - pixels``
    (M, 2) and Jacobian (2M, p) there, and the solver's ``(cost, converged, iterations)``.
    """
    n_views, m, nd = len(R0), len(board), len(free)
    free_index = [DISTORTION_NAMES.index(n) for n in free]
    n_intr = 4 + nd
    p = n_intr + 6 * n_views
    pose_cols = n_intr + 6 * view[:, None] + np.arange(6)          # (M, 6)

    def jacobian(J):
        out = np.zeros((m, 2, p))
        out[:, :, :n_intr] = _intrinsic_columns(J, nd)
        out[np.arange(m)[:, None, None], np.arange(2)[None, :, None],
            pose_cols[:, None, :]] = J[..., 4:10]
        return out.reshape(2 * m, p)

    def evaluate(state, items):
        pix, J, Z = _views_model(state["intr"][0], state["dist"][0], state["R"][0],
                                 state["T"][0], board, view, free)
        bad = np.any(Z <= 0) or not (state["intr"][0, 0] > 0 and state["intr"][0, 1] > 0)
        return (pix - image).reshape(1, 2 * m), jacobian(J)[None], np.array([bad])

    def update(state, delta):
        poses = delta[:, n_intr:].reshape(len(delta), n_views, 6)
        dist = state["dist"].copy()
        dist[:, free_index] += delta[:, 4:n_intr]
        return {"intr": state["intr"] + delta[:, :4], "dist": dist,
                "R": _exp(poses[..., :3]) @ state["R"], "T": state["T"] + poses[..., 3:]}

    def values(state):
        poses = np.concatenate([np.zeros_like(state["T"]), state["T"]], axis=-1)
        return np.column_stack([state["intr"], state["dist"][:, free_index],
                                poses.reshape(len(poses), -1)])

    start = {"intr": K0[[0, 1, 0, 1], [0, 1, 2, 2]][None], "dist": np.zeros((1, 5)),
             "R": (D @ R0)[None], "T": (t0 @ D)[None]}
    state, cost, converged, iterations = levenberg_marquardt(
        start, evaluate, update, values, max_iterations=max_iterations)
    r, J, _ = evaluate(state, None)
    return ({k: v[0] for k, v in state.items()}, -r[0].reshape(m, 2), J[0], float(cost[0]),
            bool(converged[0]), int(iterations[0]))


@dataclasses.dataclass(frozen=True, eq=False)
class PlanarCalibration:
    r"""The result of :func:`calibrate_planar`.

    Attributes
    ----------
    camera : Camera
        The calibrated camera (chapter's model, all five distortion terms) in the pose of the
        first view; ``cameras`` holds every view's.
    cameras : tuple of Camera
        One per view: the same intrinsics, that view's pose of the board.
    K : (3, 3) ndarray
        OpenCV's camera matrix.
    dist : (5,) ndarray
        OpenCV's ``(k1, k2, p1, p2, k3)``; the terms not estimated are 0.
    rvecs, tvecs : (n_views, 3) ndarray
        Each board's pose in OpenCV's frame (rotation vectors, translations in board units).
    rms : float
        Reprojection RMS over all points (OpenCV's definition).
    view_rms : (n_views,) ndarray
        Reprojection RMS of each view.
    residuals : tuple of (N_i, 2) ndarray
        Measured minus predicted image points, per view.
    image_size : tuple of float
    distortion : tuple of str
        The distortion terms that were estimated.
    parameter_names : tuple of str
        Order of ``covariance``: ``fx, fy, cx, cy``, the estimated distortion terms, then
        ``w1[i], w2[i], w3[i], tx[i], ty[i], tz[i]`` per view (``w`` a small turn about the
        camera axes).
    covariance : (p, p) ndarray
        :math:`\hat\sigma^2 (J^T J)^{-1}` at the minimum (see :mod:`calibkit.beyond.uncertainty`).
    sigma : float
        Noise per image coordinate estimated from the residuals,
        :math:`\sqrt{\|r\|^2 / (2N - p)}`.
    closed_form : (3, 3) ndarray
        K (with Zhang's skew) from :math:`V b = 0`, before refinement.
    singular_values : (6,) ndarray
        Of V (see :func:`closed_form_intrinsics`).
    homographies : (n_views, 3, 3) ndarray
    info : mapping
        ``start_rms`` (closed form, no distortion), ``nfev`` (evaluations of the model: one
        per Levenberg-Marquardt iteration and one at the start), ``iterations``, ``status`` (1:
        converged, the only value returned) and ``message``.
    """

    camera: Camera
    cameras: tuple
    K: np.ndarray
    dist: np.ndarray
    rvecs: np.ndarray
    tvecs: np.ndarray
    rms: float
    view_rms: np.ndarray
    residuals: tuple
    image_size: tuple
    distortion: tuple
    parameter_names: tuple
    covariance: np.ndarray
    sigma: float
    closed_form: np.ndarray
    singular_values: np.ndarray
    homographies: np.ndarray
    info: MappingProxyType = dataclasses.field(default_factory=lambda: MappingProxyType({}))

    @property
    def intrinsic_names(self):
        """``("fx", "fy", "cx", "cy", *distortion)``."""
        return ("fx", "fy", "cx", "cy") + self.distortion

    @property
    def intrinsic_values(self):
        """Values in :attr:`intrinsic_names` order."""
        d = dict(zip(DISTORTION_NAMES, self.dist, strict=True))
        return np.array([self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2],
                         *(d[n] for n in self.distortion)])

    @property
    def intrinsic_covariance(self):
        """The block of :attr:`covariance` for :attr:`intrinsic_names`."""
        k = len(self.intrinsic_names)
        return self.covariance[:k, :k]

    @property
    def standard_errors(self):
        """``{name: standard error}`` of fx, fy, cx, cy and all five distortion terms (0 for a
        term held fixed)."""
        se = np.sqrt(np.diag(self.intrinsic_covariance))
        out = dict(zip(("fx", "fy", "cx", "cy"), (float(v) for v in se[:4]), strict=True))
        free = dict(zip(self.distortion, (float(v) for v in se[4:]), strict=True))
        out.update({n: free.get(n, 0.0) for n in DISTORTION_NAMES})
        return out

    def table(self, k=3, digits=4):
        r"""The intrinsics with :math:`\pm k\sigma` (default 3), one per line."""
        se = self.standard_errors
        d = dict(zip(DISTORTION_NAMES, self.dist, strict=True))
        values = {"fx": self.K[0, 0], "fy": self.K[1, 1], "cx": self.K[0, 2],
                  "cy": self.K[1, 2], **d}
        units = {"fx": "px", "fy": "px", "cx": "px", "cy": "px"}
        lines = [f"{'parameter':<10}{'unit':<6}{'estimate':>14}   {f'+/- {k} sigma':>12}"]
        for name, value in values.items():
            if name in ("fx", "fy", "cx", "cy") or name in self.distortion:
                err = f"{k * se[name]:>12.{digits}f}"
            else:
                err = f"{'(fixed)':>12}"
            lines.append(f"{name:<10}{units.get(name, ''):<6}{value:>14.{digits}f} +/-{err}")
        lines.append(f"reprojection RMS {self.rms:.4f} px over {len(self.residuals)} views; "
                     f"noise sigma {self.sigma:.4f} px per coordinate")
        return "\n".join(lines)

    def project(self, view, board):
        """Predicted pixels of board points (N, 3) in view ``view``."""
        return self.cameras[view].project(board)

    def __repr__(self):
        return (f"PlanarCalibration(views={len(self.cameras)}, rms={self.rms:.4g} px, "
                f"fx={self.K[0, 0]:.5g}, fy={self.K[1, 1]:.5g}, cx={self.K[0, 2]:.5g}, "
                f"cy={self.K[1, 2]:.5g}, dist={np.round(self.dist, 5).tolist()})")


def calibrate_planar(object_points, image_points, image_size,
                     distortion=DISTORTION_NAMES, *, max_nfev=2000):
    r"""Calibrate a camera from several views of a planar target (Zhang's method).

    Homography per view (normalised DLT, refined), intrinsics in closed form from
    :math:`V b = 0`, extrinsics per view, then a joint least-squares refinement of
    ``fx, fy, cx, cy``, the ``distortion`` terms and every pose (module notes).  It reaches
    the minimum of ``cv2.calibrateCamera`` run with the same free parameters (flags
    ``CALIB_FIX_K1/K2/K3`` and ``CALIB_ZERO_TANGENT_DIST`` for the terms left out).

    Parameters
    ----------
    object_points : list of (N_i, 3) array_like
        The board's points in each view, in its own plane Z = 0 (mm, or any unit: the poses
        come out in it).
    image_points : list of (N_i, 2) array_like
        Their measured pixels (OpenCV's (N_i, 1, 2) is accepted too).
    image_size : (2,) array_like
        ``(width, height)`` in pixels; it only conditions the closed form.
    distortion : sequence of str
        Distortion terms to estimate, among ``("k1", "k2", "p1", "p2", "k3")`` (all by
        default, as ``calibrateCamera`` with ``flags=0``); the others stay 0. ``()`` fits the
        chapter's pinhole model.
    max_nfev : int
        Most evaluations of the model in the joint refinement (one per Levenberg-Marquardt
        iteration, plus one at the start).

    Returns
    -------
    PlanarCalibration

    Raises
    ------
    ValueError
        Bad shapes or counts (the message names the argument and the view), points off the
        plane Z = 0, unknown distortion names, a bad ``image_size``.
    CalibrationError
        Fewer than three views; a joint refinement that has not converged after ``max_nfev``
        evaluations.  (It never ends with a board behind the camera or a non-positive focal
        length: a step there is refused.)
    DegenerateConfigurationError
        Views too close to parallel (:math:`\sigma_5/\sigma_1` of V, see
        :data:`PARALLEL_RTOL`), collinear board points, or a Jacobian of deficient rank.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> board = ck.board_points((9, 6), 30.0)
    >>> K = np.array([[800.0, 0, 320], [0, 790, 240], [0, 0, 1]])
    >>> views = [ck.Camera.from_opencv(K, r, [-120, -80, 600]) for r in
    ...          ([0.3, 0, 0], [0, 0.35, 0], [-0.2, -0.3, 0.1], [0.25, 0.25, -0.1])]
    >>> result = ck.calibrate_planar([board] * 4, [c.project(board) for c in views], (640, 480))
    >>> bool(result.rms < 1e-6), round(float(result.K[0, 0]), 3)
    (True, 800.0)
    >>> parallel = [ck.Camera.from_opencv(K, [0.3, 0, 0], [-120 + 20 * i, -80, 600])
    ...             for i in range(4)]                  # the board only slid, never turned
    >>> ck.calibrate_planar([board] * 4, [c.project(board) for c in parallel], (640, 480))
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the views are too close to parallel ...
    """
    free = _check_distortion(distortion)
    objs, imgs = _check_views(object_points, image_points)
    size = _check_image_size(image_size)
    if len(objs) < MIN_VIEWS:
        raise CalibrationError(f"Zhang's method needs at least {MIN_VIEWS} views of the board "
                               f"in different orientations; got {len(objs)}")
    H, K0, singular_values, R0, t0 = _closed_form_start(objs, imgs, size)
    board, image = np.concatenate(objs), np.concatenate(imgs)
    view = np.repeat(np.arange(len(objs)), [len(o) for o in objs])
    start_pix = _views_model(K0[[0, 1, 0, 1], [0, 1, 2, 2]], np.zeros(5), D @ R0, t0 @ D,
                             board, view, free, jacobian=False)[0]
    start_rms = float(np.sqrt(np.mean(np.sum((image - start_pix) ** 2, axis=1))))
    s, r, J, cost, converged, iterations = _refine_views(K0, R0, t0, board, image, view, free,
                                                         max_nfev - 1)
    if not converged:
        raise CalibrationError(f"the joint refinement did not converge within {max_nfev - 1} "
                               f"iterations (reprojection RMS {np.sqrt(cost / len(board)):.4g} "
                               f"px); allow more with max_nfev")
    cov, sigma2 = _covariance_at_minimum(J, r, 4 + len(free), len(objs))
    K = np.array([[s["intr"][0], 0, s["intr"][2]], [0, s["intr"][1], s["intr"][3]],
                  [0, 0, 1.0]])
    R, t = D @ s["R"], s["T"] @ D                     # back to OpenCV's frame
    return _planar_result(
        K, s["dist"], R, t, r, view, size, free, cov, sigma2,
        dict(closed_form=K0, singular_values=singular_values, homographies=H),
        dict(start_rms=start_rms, nfev=iterations + 1, iterations=iterations, status=1,
             message=f"converged in {iterations} iterations"))


def _closed_form_start(objs, imgs, size):
    """Zhang's linear steps: a homography per view, the intrinsics in closed form (with
    their skew, and without it for the poses), and every view's pose from its homography.

    Returns ``H`` (V, 3, 3), ``K0``, the singular values of :math:`V b = 0`, ``R0`` (V, 3, 3)
    and ``t0`` (V, 3), the poses in OpenCV's frame.
    """
    H = np.stack([estimate_homography(o, i) for o, i in zip(objs, imgs, strict=True)])
    K0, singular_values = closed_form_intrinsics(H, size)
    K0_noskew = K0.copy()
    K0_noskew[0, 1] = 0.0
    poses = [extrinsics_from_homography(K0_noskew, h) for h in H]
    return (H, K0, singular_values, np.stack([p[0] for p in poses]),
            np.stack([p[1] for p in poses]))


def _covariance_at_minimum(J, r, n_intr, n_views):
    r"""The parameters' covariance at the minimum, :math:`\sigma^2 (J^T J)^{-1}`, with the
    pose columns of the Jacobian (the chapter's frame) turned into OpenCV's frame
    (:math:`w_{cv} = D w`, :math:`t_{cv} = D T`; the intrinsics' block does not depend on how
    the poses are parametrised), and :math:`\sigma^2` from the residuals ``r`` (M, 2)."""
    m, p = len(r), n_intr + 6 * n_views
    J = J * np.concatenate([np.ones(n_intr), np.tile([-1, -1, 1, -1, -1, 1], n_views)])
    dof = 2 * m - p
    if dof <= 0:
        raise CalibrationError(f"{m} points give {2 * m} coordinates for {p} parameters: too "
                               f"few to estimate the noise")
    sigma2 = float(np.sum(r**2)) / dof
    from .uncertainty import _inverse_normal_matrix
    try:
        # J^T J = R^T R for J = Q R: the small triangular factor gives the same inverse.
        cov = sigma2 * _inverse_normal_matrix(np.linalg.qr(J, mode="r"))
    except ValueError as error:
        raise DegenerateConfigurationError(
            f"the views do not determine every parameter: {error}") from error
    return cov, sigma2


def _planar_result(K, dist, R, t, r, view, size, free, cov, sigma2, linear, info):
    """The :class:`PlanarCalibration` of the refined ``K``, ``dist`` and poses (OpenCV's
    frame), with the residuals ``r`` of every point split by view; ``linear`` holds the
    closed-form steps' outputs."""
    n_views = len(R)
    cameras = tuple(Camera.from_opencv(K, Ri, ti, dist) for Ri, ti in zip(R, t, strict=True))
    per_view = [r[view == i] for i in range(n_views)]
    names = ("fx", "fy", "cx", "cy") + free + tuple(
        f"{c}[{i}]" for i in range(n_views) for c in ("w1", "w2", "w3", "tx", "ty", "tz"))
    return PlanarCalibration(
        camera=cameras[0], cameras=cameras, K=K, dist=dist,
        rvecs=Rotation.from_matrix(R).as_rotvec(), tvecs=t.copy(),
        rms=float(np.sqrt(np.mean(np.sum(r**2, axis=1)))),
        view_rms=np.array([np.sqrt(np.mean(np.sum(v**2, axis=1))) for v in per_view]),
        residuals=tuple(per_view), image_size=size, distortion=free, parameter_names=names,
        covariance=cov, sigma=float(np.sqrt(sigma2)), **linear,
        info=MappingProxyType(info))


# ---------------------------------------------------------------------- using the calibration


def undistort_points(calibration, pixels, iterations=20):
    r"""Normalised, undistorted coordinates ``(a, b)`` (OpenCV's frame) of distorted pixels.

    Inverts :func:`calibkit.chapter.camera.distort_normalized` by OpenCV's fixed-point iteration
    (``undistortPoints``): divide out the radial factor and subtract the tangential terms of the
    current estimate.  It converges for the distortion of ordinary lenses inside the frame.

    Parameters
    ----------
    calibration : PlanarCalibration or Camera
    pixels : (N, 2) array_like

    Returns
    -------
    (N, 2) ndarray
    """
    cam = calibration.camera if isinstance(calibration, PlanarCalibration) else calibration
    pixels = np.asarray(pixels, dtype=float)
    xd = (pixels[:, 0] - cam.ox) / cam.fx
    yd = (pixels[:, 1] - cam.oy) / cam.fy
    k1, k2, p1, p2, k3 = cam.dist_coeffs
    a, b = xd.copy(), yd.copy()
    for _ in range(iterations):
        r2 = a * a + b * b
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        a, b = ((xd - 2 * p1 * a * b - p2 * (r2 + 2 * a * a)) / radial,
                (yd - p1 * (r2 + 2 * b * b) - 2 * p2 * a * b) / radial)
    return np.column_stack([a, b])


def projection_uncertainty(calibration, pixels, distance=None, *, fixed_poses=False,
                           covariance=False):
    r"""How far (px, 1 sigma, worst direction) the image of a fixed point could move.

    The way mrcal measures it.  A calibration fixes no world: it places the camera against the
    boards it saw.  Take the point the calibrated camera sees at each pixel (its ray, at
    ``distance`` from the camera or at infinity) and tie it to the boards: its coordinates in
    each board's frame, through that view's pose.  A calibration from other noise moves the
    intrinsics *and* re-fits the poses; the point, carried back into the camera by the moved
    poses (averaged over the views, as mrcal does) and projected by the moved intrinsics, lands
    elsewhere.  To first order that move is :math:`\delta q = J_q\, \delta x` with x every
    parameter of the fit, so its covariance is :math:`J_q \Sigma J_q^T`, Σ the fit's whole
    covariance (:attr:`PlanarCalibration.covariance`).  The intrinsics-poses blocks of Σ are
    the re-fit: a shift of :math:`c_x` that a turn of every pose compensates moves the point
    with the poses and is not counted (:func:`_tied_point_jacobian`).

    Parameters
    ----------
    calibration : PlanarCalibration
    pixels : (N, 2) array_like
    distance : float, optional
        Distance of the point from the camera, in board units (mm); ``None`` (default) is
        infinity, where only the poses' rotations matter.
    fixed_poses : bool
        Propagate the intrinsics' covariance alone, with the poses held (the point fixed in
        the camera's frame): what the poses absorb is then counted too.  For comparison.
    covariance : bool
        Also return the (N, 2, 2) covariances.

    Returns
    -------
    (N,) ndarray
        :math:`\sqrt{\lambda_{max}}` of each point's 2 x 2 covariance (px), mrcal's
        "worst direction" standard deviation; and the covariances if ``covariance``.  NaN
        where the model has no ray for the pixel (:func:`undistort_points` does not converge
        there: far outside the boards, a fitted distortion can fold back on itself).

    References
    ----------
    .. [1] D. Kogan, mrcal, "Projection uncertainty",
           https://mrcal.secretsauce.net/uncertainty.html
    """
    pixels = np.asarray(pixels, dtype=float).reshape(-1, 2)
    if distance is not None and not (np.isfinite(distance) and distance > 0):
        raise ValueError(f"distance must be a positive number of board units or None "
                         f"(infinity); got {distance!r}")
    J, valid = _tied_point_jacobian(calibration, pixels, distance)
    if fixed_poses:
        k = len(calibration.intrinsic_names)
        J, sigma = J[..., :k], calibration.intrinsic_covariance
    else:
        sigma = calibration.covariance
    cov = np.einsum("nip,njp->nij", J @ sigma, J)
    worst = np.sqrt(np.maximum(np.linalg.eigvalsh(cov)[:, -1], 0.0))
    worst[~valid] = np.nan
    cov[~valid] = np.nan
    return (worst, cov) if covariance else worst


def _tied_point_jacobian(calibration, pixels, distance):
    r""":math:`\partial q / \partial x` (N, 2, p) for points seen at ``pixels``, tied to the boards.

    The point :math:`p` (OpenCV's camera frame) sits on the pixel's ray at ``distance`` (or is
    its direction, at infinity).  In view i it has board coordinates
    :math:`R_i^T (p - t_i)`; after a change :math:`(\delta w_i, \delta t_i)` of that pose
    (:attr:`PlanarCalibration.parameter_names`: a left turn about the camera's axes) the
    board puts it back at :math:`p + \delta w_i \times (p - t_i) + \delta t_i`.  The mean over
    the views is the moved point (at infinity only the turns count:
    :math:`p + \overline{\delta w} \times p`); the pixel moves with the projection's Jacobian
    in p and in the intrinsics.  Also returns whether each ray projects back onto its pixel
    (within :data:`RAY_TOLERANCE`).
    """
    ab = undistort_points(calibration, pixels)
    n, n_views = len(ab), len(calibration.rvecs)
    ray = np.column_stack([ab, np.ones(n)])
    p = ray if distance is None else distance * ray / np.linalg.norm(ray, axis=1)[:, None]
    intr = calibration.K[[0, 1, 0, 1], [0, 1, 2, 2]]
    # the chapter's frame: P_ch = D p, so dq/dp = (dq/dT_ch) D
    seen, Jm, _ = _views_model(intr, calibration.dist, D[None], np.zeros((1, 3)), p,
                               np.zeros(n, dtype=int), calibration.distortion)
    dq_dp = Jm[..., 7:10] @ D                                            # (n, 2, 3)
    k = len(calibration.intrinsic_names)
    J = np.zeros((n, 2, k + 6 * n_views))
    J[..., :k] = _intrinsic_columns(Jm, len(calibration.distortion))
    lever = p[:, None, :] - (0.0 if distance is None else calibration.tvecs[None])  # (n, V, 3)
    cross = np.einsum("ijk,nvk->nvij", _LEVI_CIVITA, lever)     # d(w x u)/dw
    poses = J[..., k:].reshape(n, 2, n_views, 6)
    poses[..., :3] = np.einsum("nia,nvab->nivb", dq_dp, cross) / n_views
    if distance is not None:
        poses[..., 3:] = dq_dp[:, :, None, :] / n_views
    return J, np.all(np.abs(seen - pixels) < RAY_TOLERANCE, axis=1)


#: How far (px) a ray found by :func:`undistort_points` may project from its pixel.
RAY_TOLERANCE = 1e-3

#: The Levi-Civita symbol: ``einsum("ijk,k->ij", _LEVI_CIVITA, u) @ w`` is :math:`w \times u`.
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[[0, 1, 2], [1, 2, 0], [2, 0, 1]] = 1.0
_LEVI_CIVITA[[0, 1, 2], [2, 0, 1], [1, 2, 0]] = -1.0


def undistort_image(image, calibration, order=1):
    """The photo as an ideal pinhole camera with the same K would have taken it.

    Each output pixel is the projection (with distortion) of the ray that pixel sees through
    the undistorted camera; the photo is sampled there (``scipy.ndimage.map_coordinates``).

    Parameters
    ----------
    image : (H, W) or (H, W, C) array_like
    calibration : PlanarCalibration or Camera
    order : int
        Spline order of the interpolation (1 = bilinear).

    Returns
    -------
    ndarray
        Same shape and dtype as ``image``; pixels that come from outside the photo are 0.
    """
    from scipy.ndimage import map_coordinates

    cam = calibration.camera if isinstance(calibration, PlanarCalibration) else calibration
    image = np.asarray(image)
    h, w = image.shape[:2]
    y, x = np.mgrid[0:h, 0:w].astype(float)
    a, b = (x - cam.ox) / cam.fx, (y - cam.oy) / cam.fy
    ad, bd = distort_normalized(a, b, cam.dist_coeffs)
    coords = [cam.oy + cam.fy * bd, cam.ox + cam.fx * ad]
    if image.ndim == 2:
        return map_coordinates(image, coords, order=order, cval=0).astype(image.dtype)
    return np.stack([map_coordinates(image[..., c], coords, order=order, cval=0)
                     for c in range(image.shape[2])], axis=-1).astype(image.dtype)


def fit_pose(calibration, board, image):
    r"""The pose of one more view of the board with the intrinsics held fixed.

    Starts from the homography of the undistorted points (:func:`extrinsics_from_homography`
    with K = I) and minimises the reprojection error over the six pose parameters alone
    (:func:`calibkit.beyond.refine.levenberg_marquardt`; the minimum of ``cv2.solvePnPRefineLM``).

    Parameters
    ----------
    calibration : PlanarCalibration
    board : (N, 3) array_like
        Board points, Z = 0.
    image : (N, 2) array_like

    Returns
    -------
    rvec, tvec : (3,) ndarray
        OpenCV's frame.
    rms : float
        Reprojection RMS of the view, px.
    """
    (board,), (image,) = _check_views([board], [image])
    ab = undistort_points(calibration, image)
    R0, t0 = extrinsics_from_homography(np.eye(3), estimate_homography(board, ab))
    n = len(board)
    fx, fy, cx, cy, k1, k2, p1, p2, k3 = (np.array([v]) for v in (
        *calibration.K[[0, 1, 0, 1], [0, 1, 2, 2]], *calibration.dist))

    def evaluate(state, items):
        pix, J, Z = project_with_jacobian(fx, fy, cx, cy, state["R"], state["T"], k1, k2,
                                          board, 0, p1=p1, p2=p2, k3=k3)
        return ((pix - image).reshape(-1, 2 * n), J[..., 4:10].reshape(-1, 2 * n, 6),
                np.any(Z <= 0, axis=1))

    def update(state, delta):
        return {"R": _exp(delta[:, :3]) @ state["R"], "T": state["T"] + delta[:, 3:]}

    # the chapter's frame (R = D R_cv, T = D t_cv), one problem for the library's solver
    state, cost, _, _ = levenberg_marquardt(
        {"R": (D @ R0)[None], "T": (t0 @ D)[None]}, evaluate, update,
        lambda state: np.column_stack([np.zeros((len(state["T"]), 3)), state["T"]]))
    return (Rotation.from_matrix(D @ state["R"][0]).as_rotvec(), state["T"][0] @ D,
            float(np.sqrt(cost[0] / n)))


def leave_one_out(object_points, image_points, image_size, distortion=DISTORTION_NAMES):
    r"""Cross-validation: calibrate without each view in turn, then fit only its pose.

    A view's *validation* RMS is its reprojection error under intrinsics that never saw it;
    compared with its RMS in the full calibration it shows whether the model generalises
    (close) or fits the noise of the views it was given (much larger).

    Returns
    -------
    (n_views,) ndarray
        Validation RMS of each view, px.
    """
    objs, imgs = _check_views(object_points, image_points)
    out = []
    for i in range(len(objs)):
        rest = [j for j in range(len(objs)) if j != i]
        result = calibrate_planar([objs[j] for j in rest], [imgs[j] for j in rest], image_size,
                                  distortion)
        out.append(fit_pose(result, objs[i], imgs[i])[2])
    return np.array(out)


def views_homographies(K, rotvecs, distance=600.0, board=None):
    """Exact homographies ``K [r1 r2 t]`` of boards turned by ``rotvecs``, for experiments.

    Each board (default: 9 x 6 inner corners, 30 mm squares) is turned about its centre by one
    rotation vector and put ``distance`` mm in front of the camera ``K`` (3 x 3, OpenCV's
    form); notebook 10 uses it to show that parallel boards leave ``V b = 0`` undetermined.
    Returns an array (n_views, 3, 3).
    """
    board = board_points((9, 6), 30.0) if board is None else board
    centre = np.asarray(board, dtype=float).mean(axis=0)
    out = []
    for r in rotvecs:
        R = Rotation.from_rotvec(r).as_matrix()
        t = -R @ centre + [0, 0, distance]
        out.append(np.asarray(K, dtype=float) @ np.column_stack([R[:, 0], R[:, 1], t]))
    return np.array(out)
