r"""The projection matrix method (chapter §3, Question 2).

Estimate the 3 x 4 matrix ``M`` of eq. (30)-(31) from a homogeneous system :math:`A m = 0` of
2N equations in its 12 entries (eq. 33), then read all ten camera parameters out of it (§3.2).

The sign of M
-------------
``M`` and ``-M`` project identically, so the sign must come from physics.  The chapter (§3.2,
step 2) takes :math:`m_{34} = T_z > 0`; that holds when the world origin is in front of the
camera, which nothing guarantees (a world origin behind the camera has :math:`T_z < 0`).  By
eq. (31) :math:`\det M_{:, :3} = f_x f_y \det R = f_x f_y > 0` for the true M, whatever the pose,
so calibkit fixes the sign by the determinant.  That holds for a *right-handed* world frame
(and the image axes of eq. 1); in a mirror image of the scene (a left-handed world frame, or
flipped or swapped image axes) the sign with :math:`\det M_{:, :3} > 0` puts every control point
behind the camera, and the methods raise :class:`calibkit.MirrorImageError` saying so.

Skew
----
The chapter's M (eq. 31) has no skew: its left block is :math:`K R` with
:math:`K = [[-f_x, 0, o_x], [0, -f_y, o_y], [0, 0, 1]]`.  An estimated M is a general 3 x 4
matrix; its RQ decomposition reads a skew :math:`K_{12}` (pixels) that the decomposition of
§3.2 drops.  :func:`calibrate_projection` reports M's own reprojection RMS and that skew, and
warns (:class:`calibkit.SkewWarning`) when dropping it costs accuracy.

One data set or many
--------------------
Every step takes one data set or a stack of them, as ``numpy.linalg`` does: ``world (..., N,
3)``, ``image (..., N, 2)``, ``M (..., 3, 4)``.  One data set raises where a step fails; in a
stack those items come back as NaN (the library's one rule, stated in :mod:`calibkit`):
a mirror image, for one, is a NaN item, and a stack does not warn about skew (its ``info``
holds every item's ``skew`` and ``M_rms``).  The Monte Carlo studies of
:mod:`calibkit.beyond.experiments` run these very functions on thousands of noisy data sets at once.
"""

from __future__ import annotations

import warnings

import numpy as np

from ._validate import (
    as_pairs,
    as_points,
    by_coordinate,
    check_not_flat,
    failure_reasons,
    nan_where,
    one_set_error,
    record,
)
from .camera import Camera
from .errors import (
    MIRROR_IMAGE_FIX,
    CalibrationError,
    DegenerateConfigurationError,
    MirrorImageError,
    SkewWarning,
)
from .result import Calibration, Cameras, _rms
from .svd import _nearest_orthogonal, _rank_error, _solve_homogeneous, _solve_homogeneous_stack

#: The projection matrix method's minimum number of point pairs (11 unknowns, 2 equations each).
MIN_POINTS = 6

#: :math:`|\det M_{:, :3}| / \|M_{:, :3}\|^3` below this means the left 3 x 3 block is singular.
SINGULAR_RTOL = 1e-12

#: :func:`calibrate_projection` warns (:class:`calibkit.SkewWarning`) when the zero-skew camera's
#: RMS exceeds M's own by this factor *and* by :data:`SKEW_WARN_PX` pixels.
SKEW_WARN_RATIO = 1.5
SKEW_WARN_PX = 0.5

#: Every control point behind the camera for the sign of M with a proper rotation.
MIRROR_MESSAGE = ("all {n} control points come out behind the camera for the sign of M that "
                  "gives a proper rotation (det M[:, :3] > 0), and only a reflection "
                  "(det R = -1) puts them in front: " + MIRROR_IMAGE_FIX)

#: Some control points on either side of the camera.
BEHIND_MESSAGE = "{k} of {n} control points come out behind the camera (Z <= 0)"

SKEW_MESSAGE = ("M fits the data to {m_rms:.2f} px RMS, but the zero-skew camera read out of it "
                "(eq. 31 has no skew) fits to {rms:.2f} px: M has a skew of {skew:.2f} px. "
                "ck.refine(result, world, image) finds the best zero-skew camera")


def projection_system(world, image):
    r"""Matrix ``A`` of the homogeneous system :math:`A m = 0` (eq. 33), shape (2N, 12).

    For each point, rows :math:`2i` and :math:`2i+1` are
    :math:`(X, Y, Z, 1, 0, 0, 0, 0, -xX, -xY, -xZ, -x)` and
    :math:`(0, 0, 0, 0, X, Y, Z, 1, -yX, -yY, -yZ, -y)`, with
    :math:`m = (m_{11}, \dots, m_{14}, m_{21}, \dots, m_{34})`.

    Parameters
    ----------
    world : (..., N, 3) array_like
    image : (..., N, 2) array_like

    Returns
    -------
    (..., 2N, 12) ndarray

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> A = ck.projection_system(cube.points, cam.project(cube.points))
    >>> A.shape, ck.numerical_rank(A)            # 2N rows, rank 11: M is A's null vector
    ((64, 12), 11)
    """
    world, image = as_pairs(world, image, min_points=1, method="projection system", stack=True)
    return _system(world, image)


def _system(world, image):
    """:func:`projection_system` of checked arrays."""
    Ph = homogeneous(world)
    A = np.zeros(Ph.shape[:-1] + (2, 12))       # rows 2i and 2i+1: the x and y equations of point i
    A[..., 0, 0:4] = Ph
    A[..., 1, 4:8] = Ph
    np.multiply(-image[..., :1], Ph, out=A[..., 0, 8:12])
    np.multiply(-image[..., 1:], Ph, out=A[..., 1, 8:12])
    return A.reshape(Ph.shape[:-2] + (-1, 12))


#: The 10 distinct products P_a P_b of P = (X, Y, Z, 1), a <= b.
_GRAM_PAIRS = [(a, b) for a in range(4) for b in range(a, 4)]


def _gram_layout():
    """Where each entry of eq. (33)'s :math:`A^T A` sits among the moment sums of :func:`_gram`:
    the index into the (10 products x 4 weights) sums, and the sign (0 for the zero blocks)."""
    pair = {}
    for k, (a, b) in enumerate(_GRAM_PAIRS):
        pair[a, b] = pair[b, a] = k
    weight = {(0, 0): (0, 1), (1, 1): (0, 1), (0, 2): (1, -1), (2, 0): (1, -1),
              (1, 2): (2, -1), (2, 1): (2, -1), (2, 2): (3, 1)}
    index, sign = np.zeros((12, 12), dtype=int), np.zeros((12, 12))
    for r in range(12):
        for c in range(12):
            w, sg = weight.get((r // 4, c // 4), (0, 0))
            index[r, c], sign[r, c] = 4 * pair[r % 4, c % 4] + w, sg
    return index.ravel(), sign.ravel()


_GRAM_LAYOUT = _gram_layout()


def _gram(world, image):
    r""":math:`A^T A` of the stacked systems of eq. (33), (t, 12, 12), without forming ``A``.

    With :math:`P = (X, Y, Z, 1)` a point's two rows are :math:`(P, 0, -xP)` and
    :math:`(0, P, -yP)`, so :math:`A^T A` is made of the 4 x 4 blocks :math:`S_1 = \sum PP^T`,
    :math:`S_x = \sum x PP^T`, :math:`S_y = \sum y PP^T` and
    :math:`S_r = \sum (x^2 + y^2) PP^T`: :math:`[[S_1, 0, -S_x], [0, S_1, -S_y],
    [-S_x, -S_y, S_r]]`.  All of them are one matrix product per item: the 10 distinct
    products :math:`P_a P_b` of each point against the 4 weights :math:`1, x, y, x^2 + y^2`.
    ``world`` (t, N, 3) and ``image`` (t, N, 2) are best stored coordinate by coordinate
    (``world[..., 0]`` contiguous): every step below runs along the points.
    """
    t, n = world.shape[:2]
    P = [world[..., 0], world[..., 1], world[..., 2]]
    products = np.empty((t, 10, n))
    for k, (a, b) in enumerate(_GRAM_PAIRS):
        if b < 3:
            np.multiply(P[a], P[b], out=products[:, k])
        else:
            products[:, k] = P[a] if a < 3 else 1.0
    x, y = image[..., 0], image[..., 1]
    weights = np.empty((t, 4, n))
    weights[:, 0] = 1.0
    weights[:, 1], weights[:, 2] = x, y
    np.add(x * x, y * y, out=weights[:, 3])
    S = products @ weights.mT                               # (t, 10, 4)
    index, sign = _GRAM_LAYOUT
    return (S.reshape(t, 40)[:, index] * sign).reshape(t, 12, 12)


def homogeneous(points):
    """Points (..., N, d) with a column of ones appended: (..., N, d + 1).

    Examples
    --------
    >>> from calibkit.chapter.projection import homogeneous
    >>> import numpy as np
    >>> print(homogeneous(np.array([[1.0, 2.0], [3.0, 4.0]])))
    [[1. 2. 1.]
     [3. 4. 1.]]
    """
    out = np.ones(points.shape[:-1] + (points.shape[-1] + 1,))
    out[..., :-1] = points
    return out


def normalizing_transform(points):
    r"""Hartley's normalisation: a similarity that centres the points at the origin and scales
    them to an RMS distance of :math:`\sqrt{d}` (d = 2 or 3).

    Parameters
    ----------
    points : (..., N, d) array_like

    Returns
    -------
    (..., d+1, d+1) ndarray
        Acts on homogeneous coordinates.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> points = np.array([[100.0, 200.0], [300.0, 200.0], [200.0, 400.0]])
    >>> H = ck.normalizing_transform(points)
    >>> moved = np.c_[points, np.ones(3)] @ H.T
    >>> print(np.round(moved[:, :2].mean(axis=0), 9) + 0.0)     # centred at the origin
    [0. 0.]
    >>> print(round(float((moved[:, :2] ** 2).sum(1).mean()), 6))   # mean squared distance 2
    2.0
    """
    return _normalized(np.asarray(points, dtype=float))[1]


def _normalized(points):
    """The points of a float array (..., N, d) normalised, and the :func:`normalizing_transform`
    ``H`` that does it."""
    n, d = points.shape[-2:]
    mean = points.sum(axis=-2) / n
    centred = points - mean[..., None, :]
    rms = np.sqrt((centred * centred).sum(axis=(-2, -1)) / n)
    if rms.ndim == 0 and rms == 0:
        raise DegenerateConfigurationError("all points coincide", "RMS distance", 0.0, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):    # (coincident items of a stack)
        k = np.sqrt(d) / rms
        translation = -k[..., None] * mean
        normalized = k[..., None, None] * centred           # H applied to the points
    H = np.zeros(rms.shape + (d + 1, d + 1))                # [[k I, -k mean], [0, 1]]
    for i in range(d):
        H[..., i, i] = k
    H[..., :d, d] = translation
    H[..., d, d] = 1.0
    return normalized, nan_where(rms == 0, H)


def _fix_sign_and_scale(M, reasons=None):
    """Scale M so that its third row's left part is a unit vector and det(M[:, :3]) > 0."""
    Q = M[..., :3]
    norm = np.sqrt((Q[..., 2, :] ** 2).sum(axis=-1))     # ||q_3||
    scale = np.sqrt((Q * Q).sum(axis=(-2, -1)))           # ||M[:, :3]|| (Frobenius)
    with np.errstate(divide="ignore", invalid="ignore"):    # M = 0 must not give 0/0 = nan
        det = np.linalg.det(Q)                              # (nor a NaN item of a stack warn)
        ratio = np.where(scale > 0, np.abs(det) / scale**3, 0.0)
        fixed = M * (np.sign(det) / norm)[..., None, None]
    bad = ~(ratio >= SINGULAR_RTOL)                         # (q_3 = 0 gives det = 0 too)
    if bad.ndim == 0 and bad:
        raise _singular_error(ratio)
    record(reasons, bad & np.isfinite(M).all(axis=(-2, -1)),
           lambda item: _singular_error(ratio[item]))
    return nan_where(bad, fixed)


def _singular_error(ratio):
    return DegenerateConfigurationError(
        f"the left 3 x 3 block of M is singular (|det| / ||M[:, :3]||^3 = {ratio:.3g}, "
        f"threshold {SINGULAR_RTOL:g}): it is not the matrix of a camera",
        "|det M[:, :3]| / ||M[:, :3]||^3", float(ratio), SINGULAR_RTOL)


def estimate_projection_matrix(world, image, normalize=True):
    r"""The projection matrix M from 3D-2D pairs by SVD (§3.1, eq. 30-33).

    Parameters
    ----------
    world : (..., N, 3) array_like
        At least 6 non-coplanar control points.
    image : (..., N, 2) array_like
    normalize : bool
        Apply Hartley's normalisation to both point sets before building eq. (33), and undo it
        afterwards.  Raw millimetres and pixels give columns of very different sizes
        (:math:`xX \sim 10^5` next to ``1``) and a large condition number; normalising makes
        the estimate independent of the units.

    Returns
    -------
    (..., 3, 4) ndarray
        M scaled to eq. (31)'s own scale, :math:`\|(m_{31}, m_{32}, m_{33})\| = 1`, with the sign
        that makes :math:`\det M_{:, :3} > 0`.

    Raises
    ------
    DegenerateConfigurationError
        If the points do not determine M: coplanar world points, or a system of eq. (33)
        whose null space has more than one dimension.
    CalibrationError
        With ``normalize=False``, if only the raw system fails the rank test: the points
        determine M, but the raw columns are too unequal in size to solve (world coordinates
        of tens of metres in mm, say).

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> M = ck.estimate_projection_matrix(cube.points, cam.project(cube.points))
    >>> truth = cam.projection_matrix()
    >>> bool(np.allclose(M / M[2, 3], truth / truth[2, 3]))      # eq. (31) up to scale
    True
    """
    return _estimate(*_checked(world, image), normalize)[0]


def _checked(world, image):
    return as_pairs(world, image, min_points=MIN_POINTS, method="projection matrix method",
                    stack=True)


def _estimate(world, image, normalize, reasons=None):
    """M (..., 3, 4) and the singular values of the system solved (..., 12), from checked
    ``world`` and ``image`` (:func:`_checked`); a stack's failures go into ``reasons``."""
    flat = check_not_flat(world, reasons)
    if world.ndim > 2:
        m, singular_values, Hw, Hi = _solve_stack(world, image, normalize)
        record(reasons, ~np.isfinite(m).all(axis=-1), lambda item: _solve_failure(
            world[item], image[item], singular_values[item], normalize))
    else:
        if normalize:
            A, Hw, Hi = _normalized_system(world, image)
        else:
            A = _system(world, image)
        try:
            m, singular_values = _solve_homogeneous(A)
        except DegenerateConfigurationError as raw_error:
            if normalize:
                raise
            _refuse_ill_conditioned_raw_system(world, image, raw_error)
    M = m.reshape(m.shape[:-1] + (3, 4))
    if normalize:
        M = _denormalize(M, Hw, Hi)
    return _fix_sign_and_scale(nan_where(flat, M), reasons), singular_values


def _solve_failure(world, image, singular_values, normalize):
    """Why eq. (33) of one data set has no unique solution: the error its one-set solve raises
    (for the raw system, after the normalised one has said whether the points are to blame)."""
    error = _rank_error(singular_values)
    if normalize or error is None:
        return error
    try:
        _refuse_ill_conditioned_raw_system(world, image, error)
    except CalibrationError as refused:
        return refused
    return None


def _solve_stack(world, image, normalize):
    """Eq. (33) of every data set of a stack, solved from its :func:`_gram` matrix (``A`` is
    built only for the items whose own SVD or QR decomposition is needed); the unit solution
    vectors (..., 12), the singular values (..., 12) and the normalising transforms (or None)."""
    batch, n = world.shape[:-2], world.shape[-2]
    world, image = by_coordinate(world.reshape(-1, n, 3)), by_coordinate(image.reshape(-1, n, 2))
    Hw = Hi = None
    if normalize:
        (world, Hw), (image, Hi) = _normalized(world), _normalized(image)
        Hw, Hi = Hw.reshape(batch + (4, 4)), Hi.reshape(batch + (3, 3))
    m, s = _solve_homogeneous_stack(lambda items: _system(world[items], image[items]),
                                    _gram(world, image), 2 * world.shape[-2])
    return m.reshape(batch + (12,)), s.reshape(batch + (12,)), Hw, Hi


def _normalized_system(world, image):
    """Eq. (33) of the normalised points, and the transforms ``Hw``, ``Hi`` that normalised
    them (the normalised points themselves are not kept: for 10^6 points, memory counts)."""
    (world, Hw), (image, Hi) = _normalized(world), _normalized(image)
    return _system(world, image), Hw, Hi


def _denormalize(M, Hw, Hi):
    r"""The M of the original points from the M of the normalised ones: :math:`H_i^{-1} M H_w`.

    :math:`H_i = [[k I, t], [0, 1]]` is a similarity, undone row by row: the first two rows of
    :math:`N = M H_w` become :math:`(N_{1,2} - t N_3) / k`, the third stays (no solve, and a
    NaN item of a stack stays NaN).
    """
    N = M @ Hw
    k, t = Hi[..., :1, :1], Hi[..., :2, 2:]
    return np.concatenate([(N[..., :2, :] - t * N[..., 2:, :]) / k, N[..., 2:, :]], axis=-2)


def _refuse_ill_conditioned_raw_system(world, image, raw_error):
    """Tell a degenerate point set from a raw eq. (33) that is merely too ill-conditioned.

    The raw system's rank test compares its smallest singular values with the largest; with
    the world origin tens of metres from the points the columns differ so much in size that a
    well-posed set fails it too.  The normalised system of the same points decides which it is.
    """
    try:
        _estimate(world, image, True)
    except DegenerateConfigurationError:
        raise raw_error from None                # the points themselves are degenerate
    raise CalibrationError(
        f"the raw system of eq. (33) is too ill-conditioned to solve here "
        f"({raw_error.quantity} = {raw_error.value:.3g}, threshold {raw_error.threshold:g}), "
        f"although the points determine M: its columns differ in size by many orders of "
        f"magnitude (world coordinates up to {np.abs(world).max():.3g}). Normalise the points "
        f"first (normalize=True), or move the world origin near them") from raw_error


def decompose_projection_matrix(M, world=None):
    r"""The camera parameters from an estimate :math:`\hat M = s M` (§3.2, Question 2).

    With rows :math:`\hat M = [q_1, q_{41}; q_2, q_{42}; q_3, q_{43}]` (eq. 34-35):

    1. :math:`|s| = \|q_3\|`, since the true third row is the unit vector :math:`R_3^T`;
    2. the sign of s from :math:`\det(s M_{:, :3}) = s^3 f_x f_y`, i.e. the sign of
       :math:`\det \hat M_{:, :3}` (not the chapter's :math:`T_z > 0`; see the module notes);
       then :math:`T_z = q_{43}/s`;
    3. :math:`R_3 = q_3 / s`;
    4. :math:`o_x = q_1 \cdot q_3 / s^2`, :math:`o_y = q_2 \cdot q_3 / s^2` (orthogonal rows of R);
    5. :math:`f_x = \sqrt{q_1 \cdot q_1 / s^2 - o_x^2}`,
       :math:`f_y = \sqrt{q_2 \cdot q_2 / s^2 - o_y^2}`;
    6. :math:`R_1 = (o_x R_3 - q_1/s)/f_x`, :math:`R_2 = (o_y R_3 - q_2/s)/f_y`,
       :math:`T_x = (o_x T_z - q_{41}/s)/f_x`, :math:`T_y = (o_y T_z - q_{42}/s)/f_y`;
    7. R made exactly orthogonal by SVD (eq. 16-17).

    Parameters
    ----------
    M : (..., 3, 4) array_like
        Any non-zero multiple of a projection matrix, of either sign (or a stack of them).
    world : (..., N, 3) array_like, optional
        Points known to be in front of the camera (the control points M was estimated from).
        M alone cannot say where the scene is: a mirror image of the scene gives the same
        intrinsic parameters and a camera facing away from it.  With ``world`` the camera is
        checked against them.

    Returns
    -------
    Camera
        For a stack of matrices, a :class:`calibkit.chapter.result.Cameras` of the same shape.

    Raises
    ------
    DegenerateConfigurationError
        If :math:`M_{:, :3}` is singular, or :math:`f_x^2` or :math:`f_y^2` comes out
        :math:`\le 0`.
    MirrorImageError
        If every point of ``world`` is behind the camera: only a reflection fits (a left-handed
        world frame, or flipped or swapped image axes).
    CalibrationError
        If some, not all, points of ``world`` are behind the camera.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam = ck.chapter_camera()
    >>> back = ck.decompose_projection_matrix(-3.0 * cam.projection_matrix())  # any scale or sign
    >>> print(round(back.fx, 3), round(back.fy, 3), bool(np.allclose(back.R, cam.R)))
    930.909 1241.212 True
    """
    M = _fix_sign_and_scale(_as_projection_matrix(M))     # steps 1-2: now s = 1
    camera = _decompose(M, _row_products(M))
    if world is not None:
        camera = check_in_front(camera, as_points(world, "world", 3, stack=True))
    return camera


def _row_products(M):
    r"""The dot products :math:`q_i \cdot q_j` of the rows of :math:`M_{:, :3}`, all at once
    (:math:`Q Q^T`), divided by :math:`\|q_3\|^2` as if M were scaled so that
    :math:`\|q_3\| = 1`: shape (..., 3, 3)."""
    Q = M[..., :3]
    G = Q @ Q.mT
    return G / G[..., 2:, 2:]


def _as_projection_matrix(M):
    """``M`` as a float array (..., 3, 4), or a ValueError (one M must be finite)."""
    M = np.asarray(M, dtype=float)
    if M.shape[-2:] != (3, 4):
        raise ValueError(f"M must have shape (3, 4); got shape {M.shape}")
    if M.ndim == 2 and not np.isfinite(M).all():
        raise ValueError("M must be finite")
    return M


def _decompose(M, G, reasons=None):
    r"""Steps 3-7 of :func:`decompose_projection_matrix`, for an M of sign and scale fixed and
    its :func:`_row_products` ``G`` (``G[..., i-1, j-1]`` = :math:`q_i \cdot q_j`).

    The x and y parameters are read side by side: ``o = (o_x, o_y)``, ``f = (f_x, f_y)``, and
    the rows :math:`(R_1, T_x)` and :math:`(R_2, T_y)` of :math:`[R | T]` at once.
    """
    o = G[..., :2, 2]                                   # step 4 (q3 = R3 is a unit vector)
    f2 = G.diagonal(axis1=-2, axis2=-1)[..., :2] - o**2                          # step 5
    bad = ~(f2 > 0).all(axis=-1)
    if bad.ndim == 0 and bad:
        raise _focal_error(*f2)
    record(reasons, bad & np.isfinite(f2).all(axis=-1), lambda item: _focal_error(*f2[item]))
    with np.errstate(invalid="ignore"):
        f = np.sqrt(f2)
    # steps 3 and 6: (R_1, T_x) = (o_x (R_3, T_z) - (q_1, q_41)) / f_x, (R_2, T_y) alike, where
    # (R_3, T_z) = (q_3, q_43) is M's third row ([..., None] pairs each o and f with its row)
    RT = np.concatenate([(o[..., None] * M[..., 2:, :] - M[..., :2, :]) / f[..., None],
                         M[..., 2:, :]], axis=-2)                               # [R | T]
    R = _nearest_orthogonal(RT[..., :3])                                         # step 7
    if M.ndim == 2:
        return Camera._from_rotation(f[0], f[1], o[0], o[1], R, RT[:, 3])
    return Cameras(f[..., 0], f[..., 1], o[..., 0], o[..., 1], R, RT[..., 3]).failing(bad)


def _focal_error(fx2, fy2):
    name = "fx^2" if fx2 <= 0 else "fy^2"
    return DegenerateConfigurationError(
        f"{name} = {min(fx2, fy2):.4g} <= 0: M is not the matrix of a camera",
        name, float(min(fx2, fy2)), 0.0)


def check_in_front(camera, world, reasons=None):
    r"""Raise unless every control point has positive depth; name a mirror image as such.

    With the sign of M fixed by :math:`\det M_{:, :3} > 0` (a proper rotation), a scene seen
    in a mirror comes out *entirely* behind the camera, and ``-M`` (:math:`\det R = -1`) would
    put it entirely in front: that is a reflection, not a camera.  Points on both sides of the
    camera are a different failure (noise, outliers, wrong correspondences).

    Returns
    -------
    Camera or Cameras
        ``camera``; for a stack, with the items that have a point behind them set to NaN.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> ck.chapter.projection.check_in_front(cam, cube.points) is cam
    True
    >>> behind = cam.replace(T=-cam.T)
    >>> ck.chapter.projection.check_in_front(behind, cube.points)
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.MirrorImageError: all 32 control points come out behind ...
    """
    in_front = camera.depths(world) > 0
    if isinstance(camera, Cameras):
        bad = ~in_front.all(axis=-1)
        record(reasons, bad & camera.ok, lambda item: _behind_error(in_front[item]))
        return camera.failing(bad)
    if not in_front.all():
        raise _behind_error(in_front)
    return camera


def _behind_error(in_front):
    """The error for one set of points of which some (``in_front`` False) are behind."""
    n = len(in_front)
    if not in_front.any():
        return MirrorImageError(MIRROR_MESSAGE.format(n=n))
    return CalibrationError(BEHIND_MESSAGE.format(k=int(n - in_front.sum()), n=n))


def check_handedness(world, image):
    r"""Raise :class:`calibkit.MirrorImageError` if the data are a mirror image of a camera view.

    Estimates M (normalised eq. 33) with the sign of a proper rotation,
    :math:`\det M_{:, :3} > 0`, scaled so that its third row gives depths; if every point is
    behind it, only a reflection fits.  Data the linear method cannot handle (degenerate, too
    few points) pass: the caller's own checks report them.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> ck.chapter.projection.check_handedness(cube.points, cam.project(cube.points))
    >>> mirrored = cube.points * [1.0, 1.0, -1.0]                 # a left-handed world frame
    >>> ck.chapter.projection.check_handedness(mirrored, cam.project(cube.points))
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.MirrorImageError: the linear estimate of M from these data: ...
    """
    try:
        M, _ = _estimate(*_checked(world, image), True)
    except CalibrationError:
        return
    depths = np.column_stack([world, np.ones(len(world))]) @ M[2]
    if np.all(depths <= 0):
        raise MirrorImageError("the linear estimate of M from these data: "
                               + MIRROR_MESSAGE.format(n=len(world)))


def skew_of_projection_matrix(M):
    r"""The skew of M in pixels, from the RQ decomposition of its left 3 x 3 block.

    :math:`M_{:, :3} = K Q` with K upper triangular and Q orthogonal; the signs are chosen so
    that K's diagonal is :math:`(-, -, +)` as in the chapter's model (eq. 31).  The skew is
    :math:`K_{12} / K_{33}`: zero for every M of eq. (31), and the coefficient of
    :math:`Y/Z` in :math:`x_{im}` otherwise.  The RQ decomposition of a 3 x 3 block is
    Gram-Schmidt on its rows from the last: with the rows scaled so that :math:`\|q_3\| = 1`,
    :math:`o_y = q_2 \cdot q_3`, :math:`K_{22} = -\|q_2 - o_y q_3\|` and
    :math:`K_{12} = q_1 \cdot (q_2 - o_y q_3) / K_{22}`.  These are dot products of the rows
    that the decomposition of §3.2 reads as well: with :math:`o_x = q_1 \cdot q_3`,
    :math:`K_{22} = -\sqrt{q_2 \cdot q_2 - o_y^2} = -f_y` (step 5) and
    :math:`K_{12} = -(q_1 \cdot q_2 - o_x o_y) / f_y`.

    Parameters
    ----------
    M : (..., 3, 4) array_like

    Returns
    -------
    float, or (...) ndarray for a stack

    Examples
    --------
    >>> import calibkit as ck
    >>> from calibkit.chapter.projection import skew_of_projection_matrix
    >>> round(abs(skew_of_projection_matrix(ck.chapter_camera().projection_matrix())), 9)
    0.0
    """
    M = _as_projection_matrix(M)
    with np.errstate(divide="ignore", invalid="ignore"):    # (M = 0 has ||q_3|| = 0)
        G = _row_products(M)
    return _skew(G)


def _skew(G):
    """:func:`skew_of_projection_matrix` from M's :func:`_row_products` ``G``: a float for
    one M, an array for a stack."""
    ox, oy = G[..., 0, 2], G[..., 1, 2]
    with np.errstate(divide="ignore", invalid="ignore"):    # (f_y^2 <= 0: not a camera)
        skew = -(G[..., 0, 1] - ox * oy) / np.sqrt(G[..., 1, 1] - oy**2)
    return float(skew) if G.ndim == 2 else skew


def matrix_reprojection_rms(M, world, image):
    """Reprojection RMS (pixels) of the 3 x 4 matrix M itself on the data (stacks too).

    Examples
    --------
    >>> import calibkit as ck
    >>> from calibkit.chapter.projection import matrix_reprojection_rms
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> image = cam.project(cube.points)
    >>> matrix_reprojection_rms(cam.projection_matrix(), cube.points, image) < 1e-9
    True
    """
    M = np.asarray(M, float)
    h = np.asarray(world, float) @ M[..., :3].mT + M[..., None, :, 3]    # M (X, Y, Z, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rms = _rms(image - h[..., :2] / h[..., 2:])
    return float(rms) if rms.ndim == 0 else rms


def _warn_if_skew_matters(rms, m_rms, skew):
    if rms > SKEW_WARN_RATIO * m_rms and rms - m_rms > SKEW_WARN_PX:
        warnings.warn(SKEW_MESSAGE.format(m_rms=m_rms, rms=rms, skew=skew), SkewWarning,
                      stacklevel=3)


def calibrate_projection(world, image, normalize=True):
    r"""Calibrate with the projection matrix method: estimate M (§3.1), decompose it (§3.2).

    Parameters
    ----------
    world : (..., N, 3) array_like
        At least 6 non-coplanar control points (mm), or a stack of such sets.
    image : (..., N, 2) array_like
    normalize : bool
        Hartley normalisation of the system (see :func:`estimate_projection_matrix`).

    Returns
    -------
    Calibration
        ``method="projection"``; ``singular_values`` and ``condition_number`` are those of the
        system actually solved; ``info`` holds ``M``, ``normalized``, ``M_rms`` (the
        reprojection RMS of M itself, pixels) and ``skew`` (M's skew in pixels, see
        :func:`skew_of_projection_matrix`).  To compare the raw and the normalised systems, see
        :func:`projection_condition_numbers`.  For a stack, every field is stacked (``camera``
        is a :class:`calibkit.chapter.result.Cameras`), NaN for the items that fail, and ``info``
        also holds ``failure``, each item's reason (the stack rule of :mod:`calibkit`).

    Raises
    ------
    ValueError, DegenerateConfigurationError
        As for :func:`estimate_projection_matrix` and :func:`decompose_projection_matrix`.
    MirrorImageError
        If every control point comes out behind the camera: the world frame is left-handed or
        the image axes are flipped or swapped.
    CalibrationError
        If some control points come out behind the camera, or (``normalize=False``) the raw
        system is too ill-conditioned to solve.

    Warns
    -----
    SkewWarning
        If the zero-skew camera's RMS is more than 1.5 times M's own and more than 0.5 px
        above it (:data:`SKEW_WARN_RATIO`, :data:`SKEW_WARN_PX`): M has skew that the
        chapter's model drops.  :func:`calibkit.beyond.refine` finds the best zero-skew camera.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> result = ck.calibrate_projection(cube.points, cam.project(cube.points))
    >>> print(round(result.camera.fx, 3), round(result.camera.ox, 3), result.rms < 1e-9)
    930.909 256.0 True
    >>> stack = np.stack([cube.points, cube.points * [1.0, 1.0, 0.0]])   # the second is flat
    >>> ck.calibrate_projection(stack, cam.project(cube.points)).camera.ok
    array([ True, False])
    >>> ck.calibrate_projection(cube.points * [1.0, 1.0, 0.0], cam.project(cube.points))
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the world points are coplanar: ...
    """
    world, image = (by_coordinate(p) for p in _checked(world, image))
    reasons = failure_reasons(world.shape[:-2]) if world.ndim > 2 else None
    M, singular_values = _estimate(world, image, normalize, reasons)
    G = _row_products(M)                                # M's sign and scale are fixed
    camera = check_in_front(_decompose(M, G, reasons), world, reasons)
    if reasons is not None:
        record(reasons, ~camera.ok, lambda item: one_set_error(
            calibrate_projection, world[item], image[item], normalize))
    failure = {} if reasons is None else {"failure": reasons}
    result = Calibration.from_fit(camera, world, image, singular_values, "projection", M=M,
                                  normalized=normalize,
                                  M_rms=matrix_reprojection_rms(M, world, image), skew=_skew(G),
                                  **failure)
    if M.ndim == 2:                                   # a stack reports, one data set warns
        _warn_if_skew_matters(result.rms, result.info["M_rms"], result.info["skew"])
    return result


def projection_condition_numbers(world, image):
    r"""Condition numbers :math:`\sigma_1/\sigma_{11}` of eq. (33), raw and Hartley-normalised.

    Returns
    -------
    dict
        ``{"raw": ..., "normalized": ...}``.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> c = ck.projection_condition_numbers(cube.points, cam.project(cube.points))
    >>> bool(c['normalized'] < c['raw'] / 1000)                    # Hartley's normalisation helps
    True
    """
    world, image = as_pairs(world, image, min_points=MIN_POINTS, method="projection matrix method")
    out = {}
    for key, (w, i) in {"raw": (world, image),
                        "normalized": (_normalized(world)[0], _normalized(image)[0])}.items():
        s = np.linalg.svd(projection_system(w, i), compute_uv=False)
        out[key] = float(s[0] / s[-2]) if s[-2] > 0 else float("inf")
    return out
