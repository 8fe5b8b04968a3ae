r"""The direct parameter method (chapter §2.1, §2.3, §2.4, §2.6.1), given the image centre.

With the centre :math:`(o_x, o_y)` known, the image points relative to it, :math:`x' = x_{im} -
o_x`, :math:`y' = y_{im} - o_y`, satisfy one linear equation per point in eight unknowns (eq. 4),

.. math:: v = (r_{21}, r_{22}, r_{23}, T_y, \alpha r_{11}, \alpha r_{12}, \alpha r_{13}, \alpha T_x)

(eq. 5), solved up to scale by SVD.  The algorithm's steps 4-10 (§2.6.1) are one function each:

====  ======================================================  =============================
step  what                                                    function
====  ======================================================  =============================
4     build ``A`` of :math:`A v = 0` (eq. 4-6)                :func:`direct_system`
5     solve it by SVD (eq. 18-19)                             :func:`calibkit.solve_homogeneous`
6     scale :math:`|\gamma|` and aspect ratio α (eq. 22-24)   :func:`scale_and_aspect_ratio`
7     :math:`R_1, R_2, T_x, T_y` up to a sign s (eq. 25)      :func:`rows_up_to_sign`
8     the sign s, by a vote of all points (§2.4.3)            :func:`sign_of_scale`
9     :math:`R_3 = R_1 \times R_2` (eq. 25b), orthogonality   :func:`third_row`,
      by SVD (eq. 27-28)                                      :func:`calibkit.nearest_orthogonal`
10    :math:`T_z, f_x` by least squares (eq. 28-29);          :func:`solve_tz_fx`
      :math:`f_y = f_x/\alpha`
====  ======================================================  =============================

:func:`calibrate_direct` runs them all.  Steps 1-3 (centre, 3D points, image points) come from
:mod:`calibkit.chapter.vanishing` and the data.

Every step takes one data set or a stack of them with leading batch axes (``world (..., N,
3)``, ``image (..., N, 2)``, ``center (..., 2)``, ``v (..., 8)``); one data set raises where a
step fails, a stack returns NaN for those items (the library's rule for stacks, stated in
:mod:`calibkit`).
"""

from __future__ import annotations

import numpy as np

from ._validate import (
    as_pairs,
    as_vector,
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
)
from .projection import homogeneous
from .result import Calibration, Cameras
from .svd import (
    _matvec,
    _nearest_orthogonal,
    _rank_error,
    _solve_homogeneous,
    _solve_least_squares,
)

#: The direct method's minimum number of point pairs (7 independent unknowns, §2.1).
MIN_POINTS = 7

#: An image coordinate relative to the centre within this fraction of the largest one counts
#: as zero (a point on the image row or column through the centre).
ON_AXIS_RTOL = 1e-9

#: Added to a rank-deficiency error when points lie on the image row y' = 0 or column x' = 0.
ON_AXIS_MESSAGE = ("{k} of {n} image points lie on the image {line} through the centre, where "
                   "eq. (3) gives no equation for {row} (it reads {reads}): a board whose plane "
                   "contains the optical centre is seen edge-on there; move the camera off that "
                   "plane")
_ON_AXIS = {1: ("row y' = 0", "the first row of R", "x' Y = 0"),
            0: ("column x' = 0", "the second row of R", "y' X = 0")}

#: The sign vote and f_x (or the depths) disagree the way a reflection makes them.
DIRECT_MIRROR_MESSAGE = ("the sign vote (margin {margin:.2f}) gives f_x = {fx:.4g} and {behind} "
                         "of {n} points behind the camera, while the reflected frame "
                         "(det R = -1) fits with f_x = {mirror_fx:.4g} and every point in "
                         "front: " + MIRROR_IMAGE_FIX)


def _centred(image, center):
    """Image points relative to the centre; ``center`` (2,) or one per data set (..., 2)."""
    return image - _as_center(center)[..., None, :]


def _as_center(center):
    center = np.asarray(center, dtype=float)
    if center.ndim <= 1:
        return as_vector(center, "center", 2)
    if center.shape[-1] != 2 or not np.all(np.isfinite(center)):
        raise ValueError(f"center must have shape (2,) or (..., 2) and be finite; got shape "
                         f"{center.shape}")
    return center


def _vector(v, size, name="v"):
    """``v`` as (size,) (checked as before) or a stack (..., size)."""
    v = np.asarray(v, dtype=float)
    return as_vector(v, name, size) if v.ndim <= 1 else v


def direct_system(world, image, center):
    r"""Matrix ``A`` of the homogeneous system :math:`A v = 0` (eq. 4-6).

    Row ``i`` is :math:`(x_i X_i, x_i Y_i, x_i Z_i, x_i, -y_i X_i, -y_i Y_i, -y_i Z_i, -y_i)`
    with :math:`(x_i, y_i)` the image point relative to the centre.

    Parameters
    ----------
    world : (N, 3) array_like
        Control points (mm).
    image : (N, 2) array_like
        Their images (pixels).
    center : (2,) array_like
        The assumed image centre :math:`(o_x, o_y)`.

    Returns
    -------
    (N, 8) ndarray

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> A = ck.direct_system(cube.points, cam.project(cube.points), center=cam.center)
    >>> A.shape, ck.numerical_rank(A)            # 32 equations, rank 7: v is A's null vector
    ((32, 8), 7)
    """
    world, image = as_pairs(world, image, min_points=1, method="direct system", stack=True)
    return _system(world, _centred(image, center))


def _system(world, xy):
    """:func:`direct_system` of checked world points and image points relative to the centre."""
    Ph = homogeneous(world)
    return np.concatenate([xy[..., :1] * Ph, -xy[..., 1:] * Ph], axis=-1)


def scale_and_aspect_ratio(v):
    r"""Scale :math:`|\gamma|` and aspect ratio α from the solution vector (eq. 22-24).

    Since :math:`(r_{21}, r_{22}, r_{23})` and :math:`(r_{11}, r_{12}, r_{13})` are unit rows of R,
    :math:`|\gamma| = \|(\bar v_1, \bar v_2, \bar v_3)\|` (eq. 22) and
    :math:`\alpha |\gamma| = \|(\bar v_5, \bar v_6, \bar v_7)\|` (eq. 23).

    Parameters
    ----------
    v : (8,) array_like

    Returns
    -------
    gamma_abs, alpha : float

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> A = ck.direct_system(cube.points, cam.project(cube.points), center=cam.center)
    >>> v, _ = ck.solve_homogeneous(A)
    >>> gamma_abs, alpha = ck.scale_and_aspect_ratio(v)
    >>> round(alpha, 6) == round(cam.aspect_ratio, 6)
    True
    """
    v = _vector(v, 8)
    gamma_abs = np.sqrt((v[..., :3] ** 2).sum(axis=-1))                        # eq. (22)
    alpha_gamma = np.sqrt((v[..., 4:7] ** 2).sum(axis=-1))                     # eq. (23)
    if v.ndim == 1:
        if gamma_abs == 0:
            raise CalibrationError("v1..v3 are all zero: the second row of R cannot be recovered")
        return float(gamma_abs), float(alpha_gamma / gamma_abs)
    gamma_abs = nan_where(gamma_abs == 0, gamma_abs)
    return gamma_abs, alpha_gamma / gamma_abs


def rows_up_to_sign(v, gamma_abs, alpha):
    r"""First two rows of R and :math:`T_x, T_y`, each times the unknown sign s (eq. 25, 25a).

    Returns
    -------
    R1, R2 : (3,) ndarray
        :math:`s R_1^T` and :math:`s R_2^T`.
    Tx, Ty : float
        :math:`s T_x` and :math:`s T_y`.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> A = ck.direct_system(cube.points, cam.project(cube.points), cam.center)
    >>> v, _ = ck.solve_homogeneous(A)
    >>> R1, R2, Tx, Ty = ck.rows_up_to_sign(v, *ck.scale_and_aspect_ratio(v))
    >>> bool(np.allclose(np.abs(R1), np.abs(cam.R[0])) and np.isclose(abs(Tx), abs(cam.T[0])))
    True
    """
    v = _vector(v, 8) / np.asarray(gamma_abs)[..., None]
    alpha = np.asarray(alpha)
    if v.ndim == 1:
        return v[4:7] / alpha, v[:3], float(v[7] / alpha), float(v[3])
    return v[..., 4:7] / alpha[..., None], v[..., :3], v[..., 7] / alpha, v[..., 3]


def sign_of_scale(world, image, center, R1, R2, Tx, Ty):
    r"""The sign s of eq. (25) by a vote of all points (§2.4.3).

    With s = +1, the camera coordinates are :math:`X = R_1 \cdot P + T_x` and
    :math:`Y = R_2 \cdot P + T_y`.  In front of the camera (:math:`Z > 0`, :math:`f > 0`)
    eq. (26) says X has the sign opposite to :math:`x'` and Y the sign opposite to :math:`y'`.
    Each coordinate of each point votes; a single point near the centre could vote wrongly
    under noise, so the majority decides.

    Returns
    -------
    s : int
        +1 or -1.
    margin : float
        Fraction of the votes that agreed with the result (1.0 on exact data).

    Raises
    ------
    CalibrationError
        If the vote is tied.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> image = cam.project(cube.points)
    >>> v, _ = ck.solve_homogeneous(ck.direct_system(cube.points, image, cam.center))
    >>> R1, R2, Tx, Ty = ck.rows_up_to_sign(v, *ck.scale_and_aspect_ratio(v))
    >>> s, margin = ck.sign_of_scale(cube.points, image, cam.center, R1, R2, Tx, Ty)
    >>> bool(abs(s * Tx - cam.T[0]) < 1e-6), margin
    (True, 1.0)
    """
    xy = _centred(np.asarray(image, dtype=float), center)
    return _sign_of_scale(np.asarray(world, dtype=float), xy, np.asarray(R1), np.asarray(R2),
                          Tx, Ty)


def _sign_of_scale(world, xy, R1, R2, Tx, Ty):
    """:func:`sign_of_scale` of world points and image points relative to the centre."""
    X = _matvec(world, R1) + np.asarray(Tx)[..., None]
    Y = _matvec(world, R2) + np.asarray(Ty)[..., None]
    votes = -np.sign(np.concatenate([xy[..., 0] * X, xy[..., 1] * Y], axis=-1))
    total = votes.sum(axis=-1)
    cast = (votes != 0).sum(axis=-1)                         # votes of exactly 0 abstain
    if total.ndim == 0 and total == 0:
        raise CalibrationError(f"the vote for the sign s is tied ({cast} votes); the image "
                               f"points give no evidence of which side of the centre they lie")
    s = np.where(total > 0, 1, -1)
    with np.errstate(invalid="ignore"):
        margin = (votes == s[..., None]).sum(axis=-1) / cast
    if total.ndim == 0:
        return int(s), float(margin)
    return nan_where(total == 0, s), margin


#: The indices i+1 and i+2 (mod 3) of each entry i of a 3-vector, for the vector product.
_NEXT, _AFTER_NEXT = np.array([1, 2, 0]), np.array([2, 0, 1])


def third_row(R1, R2):
    r"""Third row of R as the vector product of the first two (eq. 25b).

    The unknown sign cancels: :math:`(s R_1) \times (s R_2) = R_1 \times R_2`.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> print(ck.third_row(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])))
    [0. 0. 1.]
    """
    a, b = _vector(R1, 3, "R1"), _vector(R2, 3, "R2")
    # (a x b)_i = a_{i+1} b_{i+2} - a_{i+2} b_{i+1}, indices mod 3: all three entries at once
    return a[..., _NEXT] * b[..., _AFTER_NEXT] - a[..., _AFTER_NEXT] * b[..., _NEXT]


def solve_tz_fx(world, image, center, R, Tx):
    r""":math:`T_z` and :math:`f_x` by least squares (eq. 28-29).

    The first line of eq. (1), multiplied out, is linear in the two unknowns:
    :math:`x' T_z + (R_1 \cdot P + T_x) f_x = -x' (R_3 \cdot P)`, one row per point.

    Parameters
    ----------
    world, image, center
        As for :func:`direct_system`.
    R : (3, 3) array_like
        The (orthogonalised) rotation.
    Tx : float
        :math:`T_x` with its sign.

    Returns
    -------
    Tz, fx : float

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> Tz, fx = ck.solve_tz_fx(cube.points, cam.project(cube.points), cam.center, cam.R, cam.T[0])
    >>> bool(abs(Tz - cam.T[2]) < 1e-6), bool(abs(fx - cam.fx) < 1e-6)
    (True, True)
    """
    x = _centred(np.asarray(image, dtype=float), center)[..., 0]
    return _solve_tz_fx(np.asarray(world, dtype=float), x, np.asarray(R, dtype=float), Tx)


def _solve_tz_fx(world, x, R, Tx):
    """:func:`solve_tz_fx` of world points and the image's x' (relative to the centre)."""
    A = np.stack([x, _matvec(world, R[..., 0, :]) + np.asarray(Tx)[..., None]], axis=-1)
    b = -x * _matvec(world, R[..., 2, :])
    Tz_fx = _solve_least_squares(A, b)
    if A.ndim == 2:
        return float(Tz_fx[0]), float(Tz_fx[1])
    return Tz_fx[..., 0], Tz_fx[..., 1]


def explain_rank_deficiency(error, image, center):
    """``error`` (a rank-deficient eq. 6) with the points on the row or column through the centre.

    A point imaged on the row :math:`y' = 0` lies in the camera's plane :math:`Y = 0`; its row
    of eq. (4) only says so and holds for any first row of R.  (Likewise :math:`x' = 0`.)  When
    many points lie there, the others alone must fix v, and often cannot.

    Returns
    -------
    DegenerateConfigurationError
        ``error`` itself when no point lies on those lines, else a copy whose message says how
        many do and why it matters.
    """
    xy = _centred(image, center)
    tol = ON_AXIS_RTOL * np.abs(xy).max()
    notes = []
    for axis in (1, 0):
        k = int(np.count_nonzero(np.abs(xy[:, axis]) <= tol))
        if k:
            line, row, reads = _ON_AXIS[axis]
            notes.append(ON_AXIS_MESSAGE.format(k=k, n=len(xy), line=line, row=row, reads=reads))
    if not notes:
        return error
    return DegenerateConfigurationError(f"{error}; " + "; ".join(notes), error.quantity,
                                        error.value, error.threshold)


def reflection_fit(world, image, center, R, Tx):
    r""":math:`f_x` of the reflected frame :math:`[\pm R_1; \pm R_2; -R_3]`, if it fits.

    A mirror-image configuration leaves the first two rows of R (eq. 25) intact but reverses
    the third, :math:`R_1 \times R_2` (eq. 25b): eq. (28) then gives :math:`f_x < 0` or points
    behind the camera.  With :math:`R_3` negated (:math:`\det R = -1`) the same data fit with
    :math:`f_x > 0` and every point in front.

    Returns
    -------
    float or None
        That :math:`f_x` for the first sign that fits, else None.
    """
    for s in (1.0, -1.0):
        Rm = np.vstack([s * R[0], s * R[1], -R[2]])
        Tz, fx = solve_tz_fx(world, image, center, Rm, s * Tx)
        if fx > 0 and np.all(world @ Rm[2] + Tz > 0):
            return fx
    return None


def calibrate_direct(world, image, center):
    r"""Calibrate with the direct parameter method, given the image centre (§2.6.1).

    Parameters
    ----------
    world : (..., N, 3) array_like
        At least 7 control points (mm), not coplanar; or a stack of such sets.
    image : (..., N, 2) array_like
        Their images (pixels).
    center : (2,) or (..., 2) array_like
        The image centre, known in advance (e.g. from
        :func:`calibkit.image_center_from_vanishing_points`).

    Returns
    -------
    Calibration
        ``method="direct"``; ``info`` holds ``v`` (the unit solution of eq. 6), ``gamma_abs``,
        ``alpha``, ``sign``, ``sign_margin``, ``R_estimate`` (before orthogonalisation) and
        ``center``.  For a stack every field is stacked (``camera`` is a
        :class:`calibkit.chapter.result.Cameras`), NaN for the items that fail, and ``info`` also
        holds ``failure``, each item's reason (the stack rule of :mod:`calibkit`).

    Raises
    ------
    ValueError
        Bad shapes, non-finite values, fewer than 7 points.
    DegenerateConfigurationError
        Coplanar or collinear points, or a rank-deficient system (the message says how many
        points lie on the image row or column through the centre, if any do).
    MirrorImageError
        If only a reflection fits (``f_x <= 0`` or points behind the camera, and the frame with
        :math:`\det R = -1` fits): the world frame is left-handed, or the image axes are
        flipped or swapped.
    CalibrationError
        If the result is not a physical camera (``f_x <= 0`` or points behind the camera).

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> result = ck.calibrate_direct(cube.points, cam.project(cube.points), center=cam.center)
    >>> print(round(result.camera.fx, 3), round(result.camera.fy, 3), result.rms < 1e-9)
    930.909 1241.212 True
    >>> face = cube.points[cube.points[:, 0] == 0]               # one face only: a plane
    >>> ck.calibrate_direct(face, cam.project(face), center=cam.center)
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the world points are coplanar: ...
    """
    world, image = (by_coordinate(p) for p in as_pairs(
        world, image, min_points=MIN_POINTS, method="direct method", stack=True))
    center = _as_center(center)
    stack = world.ndim > 2
    if stack:
        center = np.broadcast_to(center, world.shape[:-2] + (2,))
    reasons = failure_reasons(world.shape[:-2]) if stack else None
    flat = check_not_flat(world, reasons)
    xy = image - center[..., None, :]           # x', y' of eq. (4), for every step
    A = _system(world, xy)
    try:
        v, singular_values = _solve_homogeneous(A)
    except DegenerateConfigurationError as error:             # one data set only
        raise explain_rank_deficiency(error, image, center) from None
    record(reasons, ~np.isfinite(v).all(axis=-1), lambda item: explain_rank_deficiency(
        _rank_error(singular_values[item]), image[item], center[item]))
    v = nan_where(flat, v)
    gamma_abs, alpha = scale_and_aspect_ratio(v)
    R1, R2, Tx, Ty = rows_up_to_sign(v, gamma_abs, alpha)
    s, margin = _sign_of_scale(world, xy, R1, R2, Tx, Ty)
    # the sign s multiplies a stack of scalars and ([..., None]) a stack of rows
    R1, R2 = s[..., None] * R1 if stack else s * R1, s[..., None] * R2 if stack else s * R2
    Tx, Ty = s * Tx, s * Ty
    R_estimate = np.stack([R1, R2, third_row(R1, R2)], axis=-2)
    R = _nearest_orthogonal(R_estimate)
    Tz, fx = _solve_tz_fx(world, xy[..., 0], R, Tx)
    depths = _matvec(world, R[..., 2, :]) + np.asarray(Tz)[..., None]
    behind = (~(depths > 0)).sum(axis=-1)
    if not stack and (fx <= 0 or behind):
        raise _physical_error(world, image, center, R, Tx, fx, behind, margin)
    if stack:
        camera = Cameras(fx, fx / alpha, center[..., 0], center[..., 1], R,
                         np.stack([Tx, Ty, Tz], axis=-1))
        bad = ~(fx > 0) | (behind > 0)
        record(reasons, bad & camera.ok, lambda item: _physical_error(
            world[item], image[item], center[item], R[item], Tx[item], fx[item],
            behind[item], margin[item]))
        camera = camera.failing(bad)
        record(reasons, ~camera.ok, lambda item: one_set_error(
            calibrate_direct, world[item], image[item], center[item]))
    else:
        camera = Camera._from_rotation(fx, fx / alpha, center[0], center[1], R, [Tx, Ty, Tz])
    failure = {} if reasons is None else {"failure": reasons}
    return Calibration.from_fit(camera, world, image, singular_values, "direct", v=v,
                                gamma_abs=gamma_abs, alpha=alpha, sign=s, sign_margin=margin,
                                R_estimate=R_estimate, center=center, **failure)


def _physical_error(world, image, center, R, Tx, fx, behind, margin):
    """The error of one data set whose camera has ``f_x <= 0`` or points behind it: a mirror
    image if the reflected frame fits (:func:`reflection_fit`), else what is wrong."""
    mirror_fx = reflection_fit(world, image, center, R, Tx)
    if mirror_fx is not None:
        return MirrorImageError(DIRECT_MIRROR_MESSAGE.format(
            margin=margin, fx=fx, behind=int(behind), n=len(world), mirror_fx=mirror_fx))
    if fx <= 0:
        return CalibrationError(f"the least-squares f_x is {fx:.4g} <= 0: the data do not "
                                f"fit a camera with this centre (sign vote margin "
                                f"{margin:.2f})")
    return CalibrationError(f"{int(behind)} of {len(world)} control points come "
                            f"out behind the camera (Z <= 0)")
