r"""Vanishing points and the image centre by the orthocenter theorem (chapter §2.5, §2.6.2, Q1).

Parallel 3D lines with direction :math:`d` have images that meet at the vanishing point
:math:`v = o - (f_x d_X/d_Z, f_y d_Y/d_Z)` (§2.5.1, in the chapter's sign convention).  For
three mutually orthogonal directions the vanishing points satisfy, for each pair :math:`i \ne j`,

.. math:: (v_i - o)_x (v_j - o)_x + \alpha^2 (v_i - o)_y (v_j - o)_y = -f_x^2,
   \qquad \alpha = f_x/f_y .

With :math:`\alpha = 1` this says the centre ``o`` is the orthocenter of the triangle
:math:`v_1 v_2 v_3` (§2.5.2, Figure 4); otherwise it is the orthocenter after stretching the
image's y axis by α (Figure 6), and the common value gives the focal length (Question 1.2).

:func:`vanishing_point`, :func:`orthocenter`, :func:`image_center_from_vanishing_points` and
:func:`refine_center_and_aspect_ratio` also take stacks with leading batch axes (segments
``(..., K, 2, 2)``, points ``(..., 2)``): one data set raises where a step fails, a stack
returns NaN for those items (the library's rule for stacks, stated in :mod:`calibkit`).
"""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import numpy as np

from ._validate import as_pairs, as_vector, failure_reasons, nan_where, one_set_error, record
from .direct import calibrate_direct
from .errors import CalibrationError, DegenerateConfigurationError
from .result import dot
from .svd import _solve_homogeneous

#: A vanishing point farther than this many times the segments' spread counts as at infinity.
INFINITY_RATIO = 1e8

#: Twice the triangle's area over its longest edge squared below this means collinear points.
COLLINEAR_RTOL = 1e-9


def image_segments(camera, segments):
    """Images of 3D segments: (K, 2, 3) end points in mm -> (K, 2, 2) in pixels.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> ck.image_segments(cam, cube.segments[0]).shape
    (6, 2, 2)
    """
    segments = np.asarray(segments, dtype=float)
    if segments.ndim != 3 or segments.shape[1:] != (2, 3):
        raise ValueError(f"segments must have shape (K, 2, 3); got {segments.shape}")
    return camera.project(segments.reshape(-1, 3)).reshape(-1, 2, 2)


def vanishing_point(segments):
    r"""Least-squares common point of the lines through image segments (§2.5.1, Figure 3).

    Each segment :math:`(p, q)` gives the homogeneous line :math:`l = \tilde p \times \tilde q`,
    scaled so that :math:`l \cdot \tilde x` is the distance of ``x`` from it.  The vanishing point
    :math:`\tilde v` minimises :math:`\sum_k (l_k \cdot \tilde v)^2` under
    :math:`\|\tilde v\| = 1`: the homogeneous system :math:`L \tilde v = 0`, solved by SVD
    (§2.2.4).  The points are first centred and scaled (Hartley), so the answer does not depend
    on the pixel units.

    Parameters
    ----------
    segments : (K, 2, 2) array_like
        ``K >= 2`` image segments, each a pair of end points ``(x, y)`` in pixels.

    Returns
    -------
    (2,) ndarray

    Raises
    ------
    DegenerateConfigurationError
        If the lines are parallel in the image (the vanishing point is at infinity), if they
        all lie on one line, or if a segment has zero length.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> segments = np.array([[[0.0, 0.0], [1.0, 1.0]], [[2.0, 0.0], [1.5, 1.0]]])
    >>> print(np.round(ck.vanishing_point(segments), 6))        # the two lines meet at (4/3, 4/3)
    [1.333333 1.333333]
    >>> ck.vanishing_point(np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 1.0], [1.0, 1.0]]]))
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the image lines are parallel: ...
    """
    seg = np.asarray(segments, dtype=float)
    if seg.ndim < 3 or seg.shape[-2:] != (2, 2):
        raise ValueError(f"segments must have shape (K, 2, 2), a pair of end points (x, y) per "
                         f"segment; got shape {seg.shape}")
    k = seg.shape[-3]
    if k < 2:
        raise ValueError(f"a vanishing point needs at least 2 segments; got {k}")
    if not np.all(np.isfinite(seg)):
        raise ValueError("segments contain non-finite values (NaN or inf)")
    pts = seg.reshape(seg.shape[:-3] + (-1, 2))
    center = pts.mean(axis=-2)
    spread = np.sqrt(np.mean(np.sum((pts - center[..., None, :]) ** 2, axis=-1), axis=-1))
    lengths = np.linalg.norm(seg[..., 1, :] - seg[..., 0, :], axis=-1)
    short = lengths.min(axis=-1) <= 1e-12 * spread
    if seg.ndim == 3 and short:
        # spread == 0 (every end point the same) must not give 0/0 = nan as the measured value
        ratio = float(lengths.min() / spread) if spread > 0 else 0.0
        raise DegenerateConfigurationError(
            f"segment {int(np.argmin(lengths))} has zero length and defines no line",
            "segment length / spread", ratio, 1e-12)
    with np.errstate(divide="ignore", invalid="ignore"):
        # end points centred and scaled, in homogeneous coordinates (..., K, 3)
        scaled = (seg - center[..., None, None, :]) / spread[..., None, None, None]
        ones = np.ones(scaled.shape[:-2] + (1,))
        p = np.concatenate([scaled[..., 0, :], ones], axis=-1)
        q = np.concatenate([scaled[..., 1, :], ones], axis=-1)
        lines = np.cross(p, q)
        lines /= np.linalg.norm(lines[..., :2], axis=-1, keepdims=True)
    try:
        v, _ = _solve_homogeneous(lines)
    except DegenerateConfigurationError as exc:
        raise DegenerateConfigurationError(
            f"all {k} segments lie on one image line: their common point is not "
            f"determined ({exc.quantity} = {exc.value:.3g})", exc.quantity, exc.value,
            exc.threshold) from None
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.linalg.norm(v[..., :2], axis=-1) / np.abs(v[..., 2])
    far = ~(ratio <= INFINITY_RATIO)
    if seg.ndim == 3 and far:
        raise DegenerateConfigurationError(
            f"the image lines are parallel: their vanishing point is at infinity (farther than "
            f"{INFINITY_RATIO:g} x the segments' spread); turn the camera so that these 3D lines "
            f"are not parallel to the image plane",
            "vanishing point distance / spread", float(ratio), INFINITY_RATIO)
    with np.errstate(divide="ignore", invalid="ignore"):
        point = center + spread[..., None] * v[..., :2] / v[..., 2:]
    return nan_where(short | far, point)


def orthocenter(v1, v2, v3):
    r"""Orthocenter of the triangle :math:`v_1 v_2 v_3`: the common point of its altitudes.

    The altitude through :math:`v_1` is perpendicular to :math:`v_2 - v_3`, so the orthocenter
    ``h`` solves :math:`(h - v_1) \cdot (v_2 - v_3) = 0` and
    :math:`(h - v_2) \cdot (v_1 - v_3) = 0`.

    Raises
    ------
    DegenerateConfigurationError
        If the three points are (nearly) collinear: there is no triangle.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> h = ck.orthocenter([0.0, 0.0], [4.0, 0.0], [0.0, 3.0])     # a right angle at (0, 0)
    >>> print(np.round(h, 6) + 0.0)
    [0. 0.]
    >>> ck.orthocenter([0.0, 0.0], [1.0, 1.0], [2.0, 2.0])
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the vanishing points are collinear ...
    """
    v1, v2, v3 = (_point(v, n) for v, n in ((v1, "v1"), (v2, "v2"), (v3, "v3")))
    e = np.stack([v2 - v3, v1 - v3], axis=-2)               # the two altitudes' normals
    longest = np.max([dot(v2 - v3, v2 - v3), dot(v1 - v3, v1 - v3), dot(v1 - v2, v1 - v2)],
                     axis=0)
    area2 = np.abs(np.linalg.det(e))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(longest > 0, area2 / longest, 0.0)
    collinear = ~(ratio >= COLLINEAR_RTOL)
    if collinear.ndim == 0 and collinear:
        raise DegenerateConfigurationError(
            f"the vanishing points are collinear (2 x area / longest edge^2 = {ratio:.3g}, "
            f"threshold {COLLINEAR_RTOL:g}): they form no triangle",
            "2 x area / longest edge^2", float(ratio), COLLINEAR_RTOL)
    rhs = np.stack([dot(e[..., 0, :], v1), dot(e[..., 1, :], v2)], axis=-1)
    e = np.where(collinear[..., None, None], np.eye(2), e)  # a failed item must not stop solve
    return nan_where(collinear, np.linalg.solve(e, rhs[..., None])[..., 0])


def _point(v, name):
    """A point (2,) (checked as before) or a stack of points (..., 2)."""
    v = np.asarray(v, dtype=float)
    return as_vector(v, name, 2) if v.ndim <= 1 else v


def _check_aspect(aspect_ratio):
    a = float(aspect_ratio)
    if not np.isfinite(a) or a <= 0:
        raise ValueError(f"aspect_ratio must be positive and finite; got {aspect_ratio}")
    return a


def image_center_from_vanishing_points(v1, v2, v3, aspect_ratio=1.0):
    r"""Image centre from three vanishing points of orthogonal directions (§2.5.2, Figure 6).

    Stretch the y coordinates by the assumed :math:`\alpha = f_x/f_y`, take the orthocenter,
    and shrink back.  With a wrong α the result is *not* the centre (Figure 6).

    Parameters
    ----------
    v1, v2, v3 : (2,) array_like
        Vanishing points (pixels).
    aspect_ratio : float
        The assumed :math:`\alpha = f_x / f_y`.

    Returns
    -------
    (2,) ndarray
        ``(o_x, o_y)``.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> v = [ck.vanishing_point(ck.image_segments(cam, cube.segments[a])) for a in range(3)]
    >>> center = ck.image_center_from_vanishing_points(*v, aspect_ratio=cam.aspect_ratio)
    >>> bool(np.allclose(center, cam.center))
    True
    """
    a = np.asarray(aspect_ratio, dtype=float)
    a = _check_aspect(a) if a.ndim == 0 else a
    s = np.stack([np.ones_like(a), a], axis=-1)             # (1, alpha) per data set
    return orthocenter(*(_point(v, n) * s for v, n in
                         ((v1, "v1"), (v2, "v2"), (v3, "v3")))) / s


def focal_length_from_vanishing_points(v1, v2, v3, center, aspect_ratio=1.0):
    r"""Effective focal lengths from the vanishing points and the centre (Question 1.2).

    Each pair gives :math:`f_x^2 = -[(v_i - o)_x (v_j - o)_x + \alpha^2 (v_i - o)_y (v_j - o)_y]`;
    the three values agree on exact data and are averaged.

    Returns
    -------
    fx, fy : float
        :math:`f_y = f_x / \alpha`.

    Raises
    ------
    DegenerateConfigurationError
        If a pair gives :math:`f_x^2 \le 0` (the points cannot be vanishing points of
        orthogonal directions seen with this centre and aspect ratio).

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> v = [ck.vanishing_point(ck.image_segments(cam, cube.segments[a])) for a in range(3)]
    >>> fx, fy = ck.focal_length_from_vanishing_points(*v, cam.center, cam.aspect_ratio)
    >>> bool(np.isclose(fx, cam.fx) and np.isclose(fy, cam.fy))
    True
    """
    a = _check_aspect(aspect_ratio)
    o = as_vector(center, "center", 2)
    d = [as_vector(v, n, 2) - o for v, n in ((v1, "v1"), (v2, "v2"), (v3, "v3"))]
    f2 = np.array([-(d[i][0] * d[j][0] + a * a * d[i][1] * d[j][1])
                   for i, j in ((0, 1), (0, 2), (1, 2))])
    if np.any(f2 <= 0):
        raise DegenerateConfigurationError(
            f"f^2 = {f2.min():.4g} <= 0 from the vanishing points: they are not those of three "
            f"orthogonal directions for this centre and aspect ratio", "f^2", float(f2.min()), 0.0)
    fx = float(np.sqrt(f2.mean()))
    return fx, fx / a


@dataclasses.dataclass(frozen=True)
class CenterRefinement:
    """Outcome of :func:`refine_center_and_aspect_ratio`.

    Attributes
    ----------
    calibration : Calibration
        The direct method's result at the final centre.
    center : (2,) ndarray
    aspect_ratio : float
    history : list of (center, aspect_ratio)
        One entry per iteration, starting with the initial guess's centre.
    iterations : int
    """

    calibration: object
    center: np.ndarray
    aspect_ratio: float
    history: list
    iterations: int


def _unsettled_error(max_iter, d_alpha, d_center):
    return CalibrationError(f"the centre/aspect-ratio iteration did not settle in {max_iter} "
                            f"rounds (last changes: alpha {d_alpha:.3g}, centre "
                            f"{d_center:.3g})")


def refine_center_and_aspect_ratio(world, image, vanishing_points, aspect_ratio=1.0,
                                   tol=1e-10, max_iter=100):
    r"""Alternate the orthocenter and the direct method until centre and α settle (§2.6.2).

    Start from an assumed α (1, or a data-sheet value), find the centre by the orthocenter
    (:func:`image_center_from_vanishing_points`), calibrate with the direct method at that
    centre, take its α, and repeat until α changes by less than ``tol`` (relative) and the
    centre by less than ``tol`` times the vanishing triangle's size.

    Parameters
    ----------
    world, image : array_like
        Control points and their images.
    vanishing_points : sequence of three (2,) array_like
        The vanishing points of the three orthogonal directions.
    aspect_ratio : float
        Initial α.
    tol : float
    max_iter : int

    Returns
    -------
    CenterRefinement
        For a stack of data sets (``world (..., N, 3)``, vanishing points ``(..., 2)``) its
        fields are stacked; an item that fails or does not settle is NaN (its reason in
        ``calibration.info["failure"]``), and ``history`` holds the whole stack's centres and
        ratios after each round.

    Raises
    ------
    CalibrationError
        If the iteration has not settled after ``max_iter`` rounds.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> v = [ck.vanishing_point(ck.image_segments(cam, cube.segments[a])) for a in range(3)]
    >>> out = ck.refine_center_and_aspect_ratio(cube.points, cam.project(cube.points), v)
    >>> bool(np.allclose(out.center, cam.center) and np.isclose(out.aspect_ratio, cam.aspect_ratio))
    True
    """
    world, image = as_pairs(world, image, min_points=7, method="direct method", stack=True)
    single = world.ndim == 2
    v1, v2, v3 = (_point(v, f"vanishing_points[{i}]") for i, v in enumerate(vanishing_points))
    alpha = _check_aspect(aspect_ratio)
    # one data set is the batch of one: every array below has a leading axis of data sets
    batch = world.shape[:-2]
    world, image = world.reshape((-1,) + world.shape[-2:]), image.reshape((-1,) + image.shape[-2:])
    v1, v2, v3 = (np.broadcast_to(v, batch + (2,)).reshape(-1, 2) for v in (v1, v2, v3))
    size = np.max([np.linalg.norm(v1 - v2, axis=-1), np.linalg.norm(v2 - v3, axis=-1),
                   np.linalg.norm(v1 - v3, axis=-1)], axis=0)
    alpha = np.full(len(world), alpha)
    center = image_center_from_vanishing_points(v1, v2, v3, alpha)
    if single and not np.isfinite(center).all():
        image_center_from_vanishing_points(v1[0], v2[0], v3[0], alpha[0])   # raises its error
    history = [(center.copy(), alpha.copy())]
    ok = np.isfinite(center).all(axis=-1)
    reasons = failure_reasons(len(world))       # a stack's: the message each item raises alone
    record(reasons, ~ok, lambda i: one_set_error(
        image_center_from_vanishing_points, v1[i], v2[i], v3[i], alpha[i]))
    active = ok.copy()                          # items still iterating
    iterations = np.zeros(len(world), dtype=int)
    d_alpha, d_center = np.zeros(len(world)), np.zeros(len(world))    # each item's last changes
    for iteration in range(1, max_iter + 1):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        round_fit = calibrate_direct(world[idx], image[idx], center[idx])
        fit, failed = round_fit.camera, ~round_fit.camera.ok
        if single and failed[0]:
            calibrate_direct(world[0], image[0], center[0])         # raises the round's error
        reasons[idx[failed]] = round_fit.info["failure"][failed]
        ok[idx[failed]] = active[idx[failed]] = False
        idx, new_alpha = idx[~failed], (fit.fx / fit.fy)[~failed]
        new_center = image_center_from_vanishing_points(v1[idx], v2[idx], v3[idx], new_alpha)
        lost = ~np.isfinite(new_center).all(axis=-1)           # collinear after the stretch
        if single and lost.any():
            image_center_from_vanishing_points(v1[0], v2[0], v3[0], new_alpha[0])  # raises
        for k in np.flatnonzero(lost):
            reasons[idx[k]] = str(one_set_error(image_center_from_vanishing_points, v1[idx[k]],
                                                v2[idx[k]], v3[idx[k]], new_alpha[k]))
        ok[idx[lost]] = active[idx[lost]] = False
        idx, new_alpha, new_center = idx[~lost], new_alpha[~lost], new_center[~lost]
        d_alpha[idx] = np.abs(new_alpha - alpha[idx]) / new_alpha
        d_center[idx] = np.linalg.norm(new_center - center[idx], axis=-1) / size[idx]
        alpha[idx], center[idx], iterations[idx] = new_alpha, new_center, iteration
        history.append((center.copy(), alpha.copy()))
        active[idx[(d_alpha[idx] < tol) & (d_center[idx] < tol)]] = False
    if single and active[0]:
        raise _unsettled_error(max_iter, d_alpha[0], d_center[0])
    record(reasons, active, lambda i: _unsettled_error(max_iter, d_alpha[i], d_center[i]))
    ok &= ~active                               # not settled after max_iter: failed
    calibration = calibrate_direct(world, image, np.where(ok[:, None], center, 0.0))
    if single:
        return CenterRefinement(calibrate_direct(world[0], image[0], center[0]), center[0],
                                float(alpha[0]), [(c[0], float(a[0])) for c, a in history],
                                int(iterations[0]))
    info = dict(calibration.info, failure=reasons.reshape(batch))
    calibration = dataclasses.replace(calibration, camera=calibration.camera.failing(~ok),
                                      info=MappingProxyType(info))
    shape = lambda x: x.reshape(batch + x.shape[1:])      # noqa: E731
    return CenterRefinement(calibration, shape(nan_where(~ok, center)),
                            shape(nan_where(~ok, alpha)), history, shape(iterations))
