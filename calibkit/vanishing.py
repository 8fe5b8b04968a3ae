r"""Vanishing points and the image centre by the orthocenter theorem (chapter §2.5, §2.6.2, Q1).

Parallel 3D lines with direction :math:`d` have images that meet at the vanishing point
:math:`v = o - (f_x d_X/d_Z, f_y d_Y/d_Z)` (§2.5.1, in the chapter's sign convention).  For
three mutually orthogonal directions the vanishing points satisfy, for each pair :math:`i \ne j`,

.. math:: (v_i - o)_x (v_j - o)_x + \alpha^2 (v_i - o)_y (v_j - o)_y = -f_x^2,
   \qquad \alpha = f_x/f_y .

With :math:`\alpha = 1` this says the centre ``o`` is the orthocenter of the triangle
:math:`v_1 v_2 v_3` (§2.5.2, Figure 4); otherwise it is the orthocenter after stretching the
image's y axis by α (Figure 6), and the common value gives the focal length (Question 1.2).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._validate import as_pairs, as_vector
from .direct import calibrate_direct
from .errors import CalibrationError, DegenerateConfigurationError
from .svd import solve_homogeneous

#: A vanishing point farther than this many times the segments' spread counts as at infinity.
INFINITY_RATIO = 1e8

#: Twice the triangle's area over its longest edge squared below this means collinear points.
COLLINEAR_RTOL = 1e-9


def image_segments(camera, segments):
    """Images of 3D segments: (K, 2, 3) end points in mm -> (K, 2, 2) in pixels."""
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
    """
    seg = np.asarray(segments, dtype=float)
    if seg.ndim != 3 or seg.shape[1:] != (2, 2):
        raise ValueError(f"segments must have shape (K, 2, 2), a pair of end points (x, y) per "
                         f"segment; got shape {seg.shape}")
    if seg.shape[0] < 2:
        raise ValueError(f"a vanishing point needs at least 2 segments; got {seg.shape[0]}")
    if not np.all(np.isfinite(seg)):
        raise ValueError("segments contain non-finite values (NaN or inf)")
    pts = seg.reshape(-1, 2)
    center = pts.mean(axis=0)
    spread = np.sqrt(np.mean(np.sum((pts - center) ** 2, axis=1)))
    lengths = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    if lengths.min() <= 1e-12 * spread:
        # spread == 0 (every end point the same) must not give 0/0 = nan as the measured value
        ratio = float(lengths.min() / spread) if spread > 0 else 0.0
        raise DegenerateConfigurationError(
            f"segment {int(np.argmin(lengths))} has zero length and defines no line",
            "segment length / spread", ratio, 1e-12)
    p = np.column_stack([(seg[:, 0] - center) / spread, np.ones(len(seg))])
    q = np.column_stack([(seg[:, 1] - center) / spread, np.ones(len(seg))])
    lines = np.cross(p, q)
    lines /= np.linalg.norm(lines[:, :2], axis=1, keepdims=True)
    try:
        v, _ = solve_homogeneous(lines)
    except DegenerateConfigurationError as exc:
        raise DegenerateConfigurationError(
            f"all {len(seg)} segments lie on one image line: their common point is not "
            f"determined ({exc.quantity} = {exc.value:.3g})", exc.quantity, exc.value,
            exc.threshold) from None
    ratio = np.inf if v[2] == 0 else np.linalg.norm(v[:2]) / abs(v[2])
    if ratio > INFINITY_RATIO:
        raise DegenerateConfigurationError(
            f"the image lines are parallel: their vanishing point is at infinity (farther than "
            f"{INFINITY_RATIO:g} x the segments' spread); turn the camera so that these 3D lines "
            f"are not parallel to the image plane",
            "vanishing point distance / spread", float(ratio), INFINITY_RATIO)
    return center + spread * v[:2] / v[2]


def orthocenter(v1, v2, v3):
    r"""Orthocenter of the triangle :math:`v_1 v_2 v_3`: the common point of its altitudes.

    The altitude through :math:`v_1` is perpendicular to :math:`v_2 - v_3`, so the orthocenter
    ``h`` solves :math:`(h - v_1) \cdot (v_2 - v_3) = 0` and
    :math:`(h - v_2) \cdot (v_1 - v_3) = 0`.

    Raises
    ------
    DegenerateConfigurationError
        If the three points are (nearly) collinear: there is no triangle.
    """
    v1, v2, v3 = (as_vector(v, n, 2) for v, n in ((v1, "v1"), (v2, "v2"), (v3, "v3")))
    e = np.array([v2 - v3, v1 - v3])
    longest = max(np.sum((v2 - v3) ** 2), np.sum((v1 - v3) ** 2), np.sum((v1 - v2) ** 2))
    area2 = abs(np.linalg.det(e))
    ratio = area2 / longest if longest > 0 else 0.0
    if ratio < COLLINEAR_RTOL:
        raise DegenerateConfigurationError(
            f"the vanishing points are collinear (2 x area / longest edge^2 = {ratio:.3g}, "
            f"threshold {COLLINEAR_RTOL:g}): they form no triangle",
            "2 x area / longest edge^2", float(ratio), COLLINEAR_RTOL)
    return np.linalg.solve(e, [e[0] @ v1, e[1] @ v2])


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
    """
    a = _check_aspect(aspect_ratio)
    s = np.array([1.0, a])
    return orthocenter(*(as_vector(v, n, 2) * s for v, n in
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

    Raises
    ------
    CalibrationError
        If the iteration has not settled after ``max_iter`` rounds.
    """
    world, image = as_pairs(world, image, min_points=7, method="direct method")
    v1, v2, v3 = (as_vector(v, f"vanishing_points[{i}]", 2) for i, v in enumerate(vanishing_points))
    size = max(np.linalg.norm(v1 - v2), np.linalg.norm(v2 - v3), np.linalg.norm(v1 - v3))
    alpha = _check_aspect(aspect_ratio)
    center = image_center_from_vanishing_points(v1, v2, v3, alpha)
    history = [(center, alpha)]
    for iteration in range(1, max_iter + 1):
        calibration = calibrate_direct(world, image, center)
        alpha = calibration.camera.aspect_ratio
        new_center = image_center_from_vanishing_points(v1, v2, v3, alpha)
        history.append((new_center, alpha))
        d_alpha = abs(alpha - history[-2][1]) / alpha
        d_center = np.linalg.norm(new_center - center) / size
        center = new_center
        if d_alpha < tol and d_center < tol:
            return CenterRefinement(calibrate_direct(world, image, center), center, alpha,
                                    history, iteration)
    raise CalibrationError(f"the centre/aspect-ratio iteration did not settle in {max_iter} "
                           f"rounds (last changes: alpha {d_alpha:.3g}, centre {d_center:.3g})")
