r"""From pixels to control points: find the cube's chessboard corners in an image (§1.1).

The chapter asks for sub-pixel localisation of the control points (§1.1, question 2): pick a
few of them by hand, refine them, and let the geometry find the rest.  This module does each step
with numpy and scipy.ndimage:

1. :func:`detect_corners` -- candidate chessboard corners, to the nearest pixel: peaks of a
   saddle response (the negative Hessian determinant of the smoothed image).
2. :func:`refine_corners` -- sub-pixel positions: an iterated quadratic (saddle) fit of the
   smoothed image, the gradient-orthogonality least squares of ``cv2.cornerSubPix``, or the
   sub-pixel maximum of Harris's corner response; failures are NaN with a reason.
3. :func:`match_corners` -- which detection is which control point: a first projection matrix
   from a few hand-picked 3D-2D pairs (:func:`calibkit.estimate_projection_matrix`, §3.1)
   predicts every control point; each takes the one detection within a radius, when there is
   exactly one; then M is re-estimated from all matched pairs and the matching repeated.  What
   does not pair is reported (:class:`CornerMatches`), never paired by force.
4. :func:`fit_edge_lines` -- the board's edge lines, refined from the image gradient, for the
   vanishing points of §2.5 (:func:`calibkit.vanishing_point`).

Conventions: images are 2D float arrays of grey levels, ``image[i, j]`` centred on pixel
coordinates ``(x, y) = (j, i)`` (x right, y down, as :mod:`calibkit.beyond.render` and OpenCV);
points
are rows ``(x, y)``.

The saddle fit
--------------
Near a chessboard corner ``p`` the smoothed image is point-symmetric,
:math:`I(p + d) = I(p - d)`: any mix of the four squares' grey levels seen through a symmetric
blur is.  Fit :math:`I(p + (u, v)) \approx a u^2 + b uv + c v^2 + d u + e v + g` by weighted least
squares over a ``(2 window + 1)^2`` grid of samples centred on the current estimate (the
smoothed image is resampled there by cubic-spline interpolation); the quadratic's stationary point
:math:`-H^{-1} (d, e)^T`, :math:`H = [[2a, b], [b, 2c]]`, is the next estimate.  At the true corner
the samples are symmetric, so ``d = e = 0`` and the iteration stops there: the fixed point is
unbiased for any point-symmetric pattern, including a skewed, foreshortened chessboard.  A saddle
has :math:`\det H < 0`; a fit with :math:`\det H \ge 0` is not a chessboard corner.

What it does at other corners
-----------------------------
A corner of a single bright region (an "L" corner, like most corners of a real building, or the
Harris corners of the Oxford Merton College images) is *not* point-symmetric and has no saddle.
There the quadratic fit over the window is dominated by the bright wedge: on a synthetic L
corner of 150 grey levels, started exactly at the corner, the first step jumps about 3 px
towards the dark side (window 5, sigma 0.7-1.5), the iteration runs away, and
``method="saddle"`` reports NaN.  ``method="gradient"`` (the least squares of Förstner and of
``cv2.cornerSubPix``) finds the point that every image gradient in the window points away from,
:math:`\sum_i g_i g_i^T (q - p_i) = 0`: the common point of the edges, for an L corner and an X
corner alike, though on a blurred L corner it is pulled into the bright wedge by a fraction of
the blur (0.1-0.3 px for sigma 0.7-1.5 on the synthetic corner).  ``method="harris"`` finds
something else again: the sub-pixel maximum of Harris's response
:math:`\det A - 0.04 (\operatorname{tr} A)^2` of the structure tensor :math:`A` (gradients at
``sigma``, integrated over ``integration`` px), by the same iterated quadratic fit as the saddle
method but on the response, which must be a maximum.  That is the point a Harris detector
reports: inside the corner's wedge, about ``sigma`` from each edge, and also on blob-like
texture that has no edges at all.

The published corners of the Oxford Merton College images are Harris corners of that kind
(``tests/test_features.py`` measures all of this, per view).  Their frame is one pixel off
the JPEGs' (published ``(x, y)`` is image pixel ``(x + 1, y + 1)``).  Started there,
the Harris refinement (window 2, sigma 1, integration 1.5) converges on about nine in ten and
returns 0.38-0.39 px RMS (median 0.2 px) from them, the same point from starts rounded or moved
by up to 1 px; the rest are reported (``return_status=True``: "not a maximum", "moved too far").
Edge-intersection refinement, ours or ``cv2.cornerSubPix``, moves them 1.2-2.5 px (more with
larger windows) and the two do not agree with each other there either; the gradient method
converges on only a third to a half.  Against the three-view geometry (triangulate, re-estimate
each P, repeat) the Harris-refined corners are about as consistent as the published ones
(0.22-0.25 px against 0.19-0.22 px) and the gradient-refined ones less so (0.36-0.39 px).  So:
saddle fit on chessboards, where it is several times more accurate; gradient method on clean
L corners and junctions of a target; Harris refinement to reproduce or polish detector corners.

References
----------
.. [1] W. Förstner and E. Gülch, "A fast operator for detection and precise location of distinct
       points, corners and centres of circular features", ISPRS Intercommission Workshop, 1987.
.. [2] L. Lucchese and S. K. Mitra, "Using saddle points for subpixel feature detection in camera
       calibration targets", Asia-Pacific Conference on Circuits and Systems, 2002.
.. [3] OpenCV, ``cornerSubPix``, https://docs.opencv.org/ (Feature Detection).
.. [4] C. Harris and M. Stephens, "A combined corner and edge detector", Alvey Vision
       Conference, 1988.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage

from ..chapter._validate import as_points
from ..chapter.errors import DegenerateConfigurationError
from ..chapter.projection import estimate_projection_matrix

__all__ = [
    "CornerExperiment", "CornerMatches", "corner_error_experiment", "corner_subpix",
    "detect_corners",
    "fit_edge_lines", "locate_control_points", "match_corners", "match_nearest", "parabola_peak",
    "project_with_matrix", "REFINE_STATUS", "refine_corners", "saddle_response",
]


def _as_image(image, name="image"):
    img = np.asarray(image, dtype=float)
    if img.ndim != 2:
        raise ValueError(f"{name} must be a 2D grey-level array (h, w); got shape {img.shape}")
    if min(img.shape) < 3:
        raise ValueError(f"{name} must be at least 3 x 3 pixels; got shape {img.shape}")
    if not np.all(np.isfinite(img)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return img


def _as_rows(points, name):
    """``points`` as a (K, 2) float array of (x, y) rows, or a ValueError naming ``name``."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"{name} must have shape (K, 2), one (x, y) per corner; got shape "
                         f"{pts.shape}")
    return pts


def _positive(value, name):
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive number; got {value!r}")
    return v


# ------------------------------------------------------------------------- 1D sub-pixel peaks


def parabola_peak(f_minus, f_zero, f_plus):
    r"""Sub-pixel offset of a peak from three samples at -1, 0, +1 (a parabola through them).

    The parabola through :math:`(-1, f_-), (0, f_0), (1, f_+)` has its vertex at

    .. math:: \delta = \frac{f_- - f_+}{2 (f_- - 2 f_0 + f_+)} ,

    which lies in [-1/2, 1/2] when :math:`f_0` is the largest of the three.  Arrays work
    element-wise.  Where the three samples are collinear (no curvature) the offset is 0.

    Returns
    -------
    float or ndarray
        The offset :math:`\delta` from the middle sample, in samples.
    """
    fm, f0, fp = (np.asarray(v, dtype=float) for v in (f_minus, f_zero, f_plus))
    denom = fm - 2.0 * f0 + fp
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(denom != 0, (fm - fp) / (2.0 * np.where(denom != 0, denom, 1.0)), 0.0)
    return float(delta) if delta.ndim == 0 else delta


# ------------------------------------------------------------------------------- detection


def saddle_response(image, sigma=1.5):
    r"""Chessboard-corner response: :math:`\sigma^4 (I_{xy}^2 - I_{xx} I_{yy})` of the image.

    The second derivatives are Gaussian derivatives at scale ``sigma`` (px).  At a saddle (an X
    corner of a chessboard) the Hessian has eigenvalues of opposite signs, so
    :math:`-\det H > 0` and large; along a straight edge one eigenvalue vanishes and the response
    is about 0; in flat regions it is 0.  The factor :math:`\sigma^4` makes it comparable across
    scales.  An L corner of the same contrast gives a quarter of an X corner's peak.

    Returns
    -------
    (h, w) ndarray
    """
    img = _as_image(image)
    sigma = _positive(sigma, "sigma")
    ixx = ndimage.gaussian_filter(img, sigma, order=(0, 2), mode="nearest")
    iyy = ndimage.gaussian_filter(img, sigma, order=(2, 0), mode="nearest")
    ixy = ndimage.gaussian_filter(img, sigma, order=(1, 1), mode="nearest")
    return sigma**4 * (ixy * ixy - ixx * iyy)


def detect_corners(image, sigma=1.5, threshold=0.2, min_distance=4, border=None,
                   max_corners=None, return_response=False):
    r"""Candidate chessboard corners: local maxima of :func:`saddle_response`.

    Parameters
    ----------
    image : (h, w) array_like
        Grey levels.
    sigma : float
        Scale of the Gaussian derivatives, px.  Keep it below a quarter of the smallest square
        side in the image.
    threshold : float
        Keep maxima above ``threshold`` times the largest response in the image (0-1).  The
        default 0.2 keeps chessboard corners of the cube and drops most L and T corners, whose
        response is at most a quarter of an X corner of the same contrast.
    min_distance : int
        Non-maximum suppression radius: a maximum must be the largest value in the
        ``(2 min_distance + 1)^2`` square around it.
    border : int, optional
        Ignore maxima closer than this to the image border (default ``ceil(3 sigma)``).
    max_corners : int, optional
        Keep only the strongest ones.
    return_response : bool
        Also return the response value of each corner.

    Returns
    -------
    corners : (K, 2) ndarray
        ``(x, y)`` per corner, strongest first; each is the pixel of the maximum moved by a
        parabola fit through the response (:func:`parabola_peak`, along x and along y), so it is
        within about half a pixel, not yet sub-pixel accurate: refine with
        :func:`refine_corners`.
    response : (K,) ndarray
        Only with ``return_response=True``.
    """
    img = _as_image(image)
    if not 0 <= float(threshold) < 1:
        raise ValueError(f"threshold must lie in [0, 1) (a fraction of the largest response); "
                         f"got {threshold!r}")
    if int(min_distance) != min_distance or min_distance < 1:
        raise ValueError(f"min_distance must be a positive integer; got {min_distance!r}")
    r = saddle_response(img, sigma)
    border = int(np.ceil(3 * sigma)) if border is None else int(border)
    border = max(border, 1)
    peak = r.max()
    if peak <= 0:
        empty = np.zeros((0, 2))
        return (empty, np.zeros(0)) if return_response else empty
    local = ndimage.maximum_filter(r, size=2 * int(min_distance) + 1, mode="nearest")
    mask = (r == local) & (r > float(threshold) * peak)
    mask[:border] = mask[-border:] = False
    mask[:, :border] = mask[:, -border:] = False
    rows, cols = np.nonzero(mask)
    values = r[rows, cols]
    order = np.argsort(-values, kind="stable")
    if max_corners is not None:
        order = order[:int(max_corners)]
    rows, cols, values = rows[order], cols[order], values[order]
    dx = parabola_peak(r[rows, cols - 1], values, r[rows, cols + 1])
    dy = parabola_peak(r[rows - 1, cols], values, r[rows + 1, cols])
    corners = np.column_stack([cols + np.clip(dx, -0.5, 0.5), rows + np.clip(dy, -0.5, 0.5)])
    return (corners, values) if return_response else corners


# ------------------------------------------------------------------------------ refinement


def _window_grid(window):
    half = int(window)
    u = np.arange(-half, half + 1, dtype=float)
    uu, vv = np.meshgrid(u, u)          # uu: x offsets (columns), vv: y offsets (rows)
    return uu.ravel(), vv.ravel()


#: Reasons :func:`refine_corners` gives with ``return_status=True``, one per corner.
REFINE_STATUS = {
    "converged": "moved by less than tol in the last iteration",
    "invalid start": "the starting point is not finite",
    "not a saddle": "the quadratic fit has det H >= 0 (method 'saddle')",
    "not a maximum": "the quadratic fit of the corner response is no maximum (method 'harris')",
    "no corner": "the gradients in the window span one direction or none: an edge or a flat "
                 "patch (method 'gradient')",
    "left the image": "the window around the estimate reached past the image border",
    "moved too far": "the estimate moved more than window px from its start",
    "did not settle": "still moving after max_iter iterations",
}


def _harris_response(img, sigma, integration, k=0.04):
    r"""Harris's corner response :math:`\det A - k (\operatorname{tr} A)^2` of the structure
    tensor :math:`A = G_{integration} * (\nabla I \nabla I^T)`, gradients at scale ``sigma``."""
    ix = ndimage.gaussian_filter(img, sigma, order=(0, 1), mode="nearest")
    iy = ndimage.gaussian_filter(img, sigma, order=(1, 0), mode="nearest")
    axx = ndimage.gaussian_filter(ix * ix, integration, mode="nearest")
    axy = ndimage.gaussian_filter(ix * iy, integration, mode="nearest")
    ayy = ndimage.gaussian_filter(iy * iy, integration, mode="nearest")
    return axx * ayy - axy**2 - k * (axx + ayy) ** 2


def _refinement(img, method, sigma, integration, uu, vv, weights):
    """What one method of :func:`refine_corners` samples (spline coefficients of the surfaces)
    and its step: ``step_of(samples) -> (steps (k, 2), whether the fit is good (k,))``."""
    if method == "gradient":
        coeffs = [ndimage.spline_filter(ndimage.gaussian_filter(img, sigma, order=o,
                                                                mode="nearest"))
                  for o in ((0, 1), (1, 0))]               # d/dx (columns), d/dy (rows)
        return coeffs, lambda samples: _gradient_step(samples, uu, vv, weights)
    surface = (ndimage.gaussian_filter(img, sigma, mode="nearest") if method == "saddle"
               else _harris_response(img, sigma, integration))
    A = np.column_stack([uu**2, uu * vv, vv**2, uu, vv, np.ones_like(uu)])
    Aw = A * weights[:, None]
    solver = np.linalg.solve(A.T @ Aw, Aw.T)              # (6, n): weighted least squares
    return [ndimage.spline_filter(surface)], lambda samples: _quadratic_step(
        solver @ samples[0].T, maximum=method == "harris")


def _quadratic_step(coefficients, maximum):
    """The step to the stationary point of each fitted quadratic (6, k), and whether it is a
    saddle (``maximum=False``) or a maximum."""
    a, b, c, d, e, _g = coefficients
    det = 4 * a * c - b * b
    scale = np.abs(a) + np.abs(b) + np.abs(c)
    fit_ok = (det > 1e-12 * scale**2) & (a < 0) if maximum else det < -1e-12 * scale**2
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.column_stack([(-2 * c * d + b * e) / det, (b * d - 2 * a * e) / det])
    return step, fit_ok


def _gradient_step(samples, uu, vv, weights):
    """The step to the point the window's gradients are orthogonal to, and whether they span
    two directions."""
    gx, gy = samples[0] * weights, samples[1]
    sxx, sxy, syy = (gx * samples[0]).sum(1), (gx * gy).sum(1), \
        ((samples[1] * weights) * gy).sum(1)
    bx = (gx * samples[0] * uu + gx * gy * vv).sum(1)
    by = (gx * gy * uu + (samples[1] * weights) * gy * vv).sum(1)
    det = sxx * syy - sxy**2
    fit_ok = det > 1e-12 * (sxx + syy) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.column_stack([(syy * bx - sxy * by) / det, (sxx * by - sxy * bx) / det])
    return step, fit_ok


def refine_corners(image, initial, window=5, sigma=1.0, method="saddle", max_iter=30,
                   tol=1e-4, integration=None, return_status=False):
    r"""Sub-pixel positions of corners near ``initial`` (chapter §1.1: "refine them").

    Parameters
    ----------
    image : (h, w) array_like
        Grey levels.
    initial : (K, 2) array_like
        Starting points ``(x, y)``, within about ``window / 2`` px of the corners (within
        about ``sigma`` for ``"harris"``, whose response peak is about that wide).
    window : int
        Half-width of the fitting window, px: ``(2 window + 1)^2`` samples.  It should hold the
        corner's four squares but no neighbouring corner: at most about half the smallest square
        side.
    sigma : float
        Gaussian pre-smoothing, px (it also makes the cubic interpolation of the samples
        accurate).  Use about the image's own blur, at least 0.7.  For ``"harris"`` it is the
        differentiation scale.
    method : {"saddle", "gradient", "harris"}
        ``"saddle"``: the stationary point of a quadratic fitted to the smoothed image
        (chessboard X corners; see the module notes).  ``"gradient"``: the point to which the
        image gradients in the window are orthogonal, :math:`\sum_i w_i g_i g_i^T (q - p_i) = 0`
        (any corner where straight edges meet, as ``cv2.cornerSubPix``).  ``"harris"``: the
        sub-pixel maximum of Harris's corner response (the quadratic fit of the saddle method,
        applied to the response instead of the image): the point a Harris detector reports,
        inside the corner's wedge rather than at its vertex (see the module notes).
    max_iter : int
        Maximum number of re-centrings.
    tol : float
        Stop when every corner moves by less than ``tol`` px.
    integration : float, optional
        ``"harris"`` only: the integration scale of the structure tensor, px (default
        ``1.5 sigma``).
    return_status : bool
        Also return, per corner, why it was refined or not: a key of :data:`REFINE_STATUS`.

    Returns
    -------
    points : (K, 2) ndarray
        Refined ``(x, y)``.  A row is NaN where refinement failed: the fit is not a saddle
        (``det H >= 0``, saddle method), not a maximum (harris method) or singular (gradient
        method: an edge or a flat patch), the window left the image, the point moved more than
        ``window`` px from its start, or did not settle in ``max_iter`` iterations.  Nothing
        is returned that did not converge.
    status : (K,) ndarray of str
        Only with ``return_status=True``: ``"converged"`` or the reason for the NaN row (see
        :data:`REFINE_STATUS`).

    Notes
    -----
    Samples are Gaussian-weighted (standard deviation ``window / 2``) and taken on a grid
    centred on the *current* estimate, resampled with cubic splines; that is what makes the fixed
    point unbiased for point-symmetric corners.  All corners are refined together (vectorised).
    """
    img = _as_image(image)
    pts = _as_rows(initial, "initial")
    if int(window) != window or window < 2:
        raise ValueError(f"window must be an integer >= 2 (half-width in px); got {window!r}")
    sigma = _positive(sigma, "sigma")
    if method not in ("saddle", "gradient", "harris"):
        raise ValueError(f"method must be 'saddle', 'gradient' or 'harris'; got {method!r}")
    integration = 1.5 * sigma if integration is None else _positive(integration, "integration")
    if len(pts) == 0:
        empty = np.zeros((0, 2))
        return (empty, np.zeros(0, dtype="<U14")) if return_status else empty
    h, w = img.shape
    uu, vv = _window_grid(window)
    weights = np.exp(-(uu**2 + vv**2) / (2 * (window / 2.0) ** 2))
    ok = np.all(np.isfinite(pts), axis=1)
    status = np.where(ok, "did not settle", "invalid start").astype("<U14")
    cur = np.where(ok[:, None], pts, 0.0)
    coeffs, step_of = _refinement(img, method, sigma, integration, uu, vv, weights)
    not_good = {"saddle": "not a saddle", "harris": "not a maximum",
                "gradient": "no corner"}[method]
    active = ok.copy()
    converged = np.zeros(len(pts), bool)
    for _ in range(int(max_iter)):
        idx = np.nonzero(active)[0]
        if len(idx) == 0:
            break
        xs = cur[idx, 0][:, None] + uu[None, :]
        ys = cur[idx, 1][:, None] + vv[None, :]
        inside = (xs.min(1) >= 0) & (ys.min(1) >= 0) & (xs.max(1) <= w - 1) & \
                 (ys.max(1) <= h - 1)
        coords = np.array([ys.ravel(), xs.ravel()])
        samples = [ndimage.map_coordinates(c, coords, order=3, prefilter=False,
                                           mode="nearest").reshape(xs.shape) for c in coeffs]
        step, fit_ok = step_of(samples)
        good = fit_ok & inside
        step[~good] = 0.0
        cur[idx] += step
        moved = np.hypot(*(cur[idx] - pts[idx]).T)
        too_far = good & (moved > window)
        status[idx[~inside]] = "left the image"
        status[idx[inside & ~fit_ok]] = not_good
        status[idx[too_far]] = "moved too far"
        fail = ~good | too_far
        active[idx[fail]] = False
        done = ~fail & (np.hypot(*step.T) < tol)
        converged[idx[done]] = True
        status[idx[done]] = "converged"
        active[idx[done]] = False
    out = cur.copy()
    out[~converged] = np.nan
    return (out, status) if return_status else out


def corner_subpix(image, initial, window=5, max_iter=30, eps=1e-3):
    r"""The sub-pixel corners ``cv2.cornerSubPix`` returns, computed the same way, vectorised.

    Each iteration samples a ``(2 window + 3)^2`` patch of the *unsmoothed* image around the
    current estimate ``q`` by bilinear interpolation (``cv2.getRectSubPix``, edge pixels
    repeated past the border), takes central differences ``g_i`` inside it, weights them by
    :math:`w_i = e^{-(u_i / window)^2 - (v_i / window)^2}` and moves ``q`` to the solution of
    :math:`\sum_i w_i g_i g_i^T (q - p_i) = 0` (the least squares of ``method="gradient"`` in
    :func:`refine_corners`, on raw pixels instead of a smoothed, spline-resampled image).  It
    stops when a step is shorter than ``eps`` or after ``max_iter`` steps: OpenCV's criteria
    ``(EPS + COUNT, max_iter, eps)``.  From the same start it reproduces ``cv2.cornerSubPix`` to
    a few thousandths of a pixel (``tests/test_features.py``).

    Parameters
    ----------
    image : (h, w) array_like
        Grey levels (for OpenCV's numbers, the same 8-bit image it is given).
    initial : (K, 2) array_like
        Starting points ``(x, y)``.
    window : int
        Half-width, OpenCV's ``winSize=(window, window)``.
    max_iter, eps
        OpenCV's termination criteria.

    Returns
    -------
    (K, 2) ndarray
        Refined ``(x, y)``.  Unlike OpenCV (which then returns the start unchanged), a row is NaN
        where the estimate moved more than ``window`` px along x or y, left the image, met a
        window without two gradient directions, or was still moving after ``max_iter`` steps.
    """
    img = _as_image(image)
    pts = _as_rows(initial, "initial")
    if int(window) != window or window < 1:
        raise ValueError(f"window must be a positive integer (half-width in px); got {window!r}")
    half = int(window)
    u = np.arange(-half - 1, half + 2, dtype=float)            # the patch, one px beyond
    uu, vv = np.meshgrid(u, u)
    inner = np.exp(-(u[1:-1] / half) ** 2)
    weights = np.outer(inner, inner)                            # (v, u) as OpenCV's mask
    h, w = img.shape
    cur = pts.copy()
    ok = np.all(np.isfinite(pts), axis=1)
    active = ok.copy()
    converged = np.zeros(len(pts), bool)
    for _ in range(int(max_iter)):
        idx = np.nonzero(active)[0]
        if len(idx) == 0:
            break
        c = cur[idx]
        # getRectSubPix: one pair of bilinear weights for the whole patch
        base = np.floor(c)
        frac = c - base
        xs = base[:, 0, None, None] + uu[None]
        ys = base[:, 1, None, None] + vv[None]
        xi = np.clip(xs, 0, w - 1).astype(int), np.clip(xs + 1, 0, w - 1).astype(int)
        yi = np.clip(ys, 0, h - 1).astype(int), np.clip(ys + 1, 0, h - 1).astype(int)
        fx, fy = frac[:, 0, None, None], frac[:, 1, None, None]
        patch = ((1 - fy) * ((1 - fx) * img[yi[0], xi[0]] + fx * img[yi[0], xi[1]])
                 + fy * ((1 - fx) * img[yi[1], xi[0]] + fx * img[yi[1], xi[1]]))
        gx = patch[:, 1:-1, 2:] - patch[:, 1:-1, :-2]
        gy = patch[:, 2:, 1:-1] - patch[:, :-2, 1:-1]
        px, py = uu[1:-1, 1:-1], vv[1:-1, 1:-1]
        gxx, gxy, gyy = gx * gx * weights, gx * gy * weights, gy * gy * weights
        a, b, cc = gxx.sum((1, 2)), gxy.sum((1, 2)), gyy.sum((1, 2))
        bb1 = (gxx * px + gxy * py).sum((1, 2))
        bb2 = (gxy * px + gyy * py).sum((1, 2))
        det = a * cc - b * b
        fit = np.abs(det) > 1e-12 * np.maximum((a + cc) ** 2, 1e-300)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.column_stack([(cc * bb1 - b * bb2) / det, (a * bb2 - b * bb1) / det])
        step[~fit] = 0.0
        # OpenCV adds the step to the patch's centre, which is the estimate itself
        new = c + step
        cur[idx] = new
        inside = (new[:, 0] >= 0) & (new[:, 0] < w) & (new[:, 1] >= 0) & (new[:, 1] < h)
        far = np.any(np.abs(new - pts[idx]) > half, axis=1)
        fail = ~fit | ~inside | far
        done = ~fail & (np.hypot(*step.T) <= eps)
        converged[idx[done]] = True
        active[idx[fail | done]] = False
    out = cur.copy()
    out[~converged] = np.nan
    return out


# -------------------------------------------------------------------------------- matching


def project_with_matrix(M, world):
    r"""Image points of world points through a 3 x 4 projection matrix (eq. 30):
    :math:`(u, v, w)^T = M (X, Y, Z, 1)^T`, :math:`(x, y) = (u/w, v/w)`.

    Returns
    -------
    (N, 2) ndarray
    """
    M = np.asarray(M, dtype=float)
    if M.shape != (3, 4):
        raise ValueError(f"M must have shape (3, 4); got shape {M.shape}")
    world = as_points(world, "world", 3)
    uvw = world @ M[:, :3].T + M[:, 3]
    return uvw[:, :2] / uvw[:, 2:]


@dataclasses.dataclass(frozen=True, eq=False)
class CornerMatches:
    """Which detected corner is which control point, and what did not pair.

    Attributes
    ----------
    matched : (P, 2) ndarray of int
        Rows ``(control point index, detection index)``, sorted by control point.
    missing : (Q,) ndarray of int
        Control points with no detection within their radius.
    unmatched : (U,) ndarray of int
        Detections that are no control point's (only) candidate: clutter, L or T corners,
        corners of other objects, or rows that are NaN (failed refinements).
    ambiguous : tuple of (int, tuple of int)
        Control points left out because the pairing is not unique: ``(i, (j1, j2, ...))`` when
        several detections lie within control point ``i``'s radius, or when detection ``j`` is the
        only candidate of several control points (each of them is listed with ``(j,)``).
    predicted : (N, 2) ndarray
        Where the last projection matrix puts every control point.
    radius : (N,) ndarray
        The matching radius of each control point, px.
    M : (3, 4) ndarray or None
        The projection matrix of the last iteration (None for :func:`match_nearest`).
    iterations : int
        Rounds of estimate-predict-match (0 for :func:`match_nearest`).
    """

    matched: np.ndarray
    missing: np.ndarray
    unmatched: np.ndarray
    ambiguous: tuple
    predicted: np.ndarray
    radius: np.ndarray
    M: np.ndarray | None = None
    iterations: int = 0

    def pairs(self, world, detections):
        """The matched 3D-2D pairs: ``(world[matched[:, 0]], detections[matched[:, 1]])``."""
        world, detections = np.asarray(world, float), np.asarray(detections, float)
        return world[self.matched[:, 0]], detections[self.matched[:, 1]]

    def summary(self):
        """One line: how many matched, missing, unmatched and ambiguous."""
        return (f"{len(self.matched)} matched, {len(self.missing)} missing, "
                f"{len(self.ambiguous)} ambiguous, {len(self.unmatched)} unmatched detections")

    def __repr__(self):
        return f"CornerMatches({self.summary()}, iterations={self.iterations})"


def _radius(predicted, radius):
    n = len(predicted)
    if radius is not None:
        r = _positive(radius, "radius")
        return np.full(n, r)
    if n < 2:
        raise ValueError("radius=None needs at least 2 control points (it is 0.4 x the distance "
                         "to the nearest other predicted point); give radius in px")
    d = np.hypot(*(predicted[:, None, :] - predicted[None, :, :]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    return 0.4 * d.min(axis=1)


def match_nearest(predicted, detections, radius=None):
    r"""Pair predicted control points with detections: unambiguous nearest neighbours only.

    Control point ``i`` is paired with detection ``j`` when ``j`` is the *only* detection within
    ``radius_i`` of the prediction and ``i`` is the only control point that has ``j`` as its only
    candidate.  Everything else is reported.

    Parameters
    ----------
    predicted : (N, 2) array_like
        Predicted image positions of the control points.
    detections : (K, 2) array_like
        Detected corners; NaN rows are ignored (and reported as unmatched).
    radius : float, optional
        Matching radius in px.  Default: per control point, 0.4 times the distance to its
        nearest other predicted control point, so that two neighbouring control points cannot
        both claim the same detection.

    Returns
    -------
    CornerMatches
        With ``M=None`` and ``iterations=0``.
    """
    pred = as_points(predicted, "predicted", 2)
    det = _as_rows(detections, "detections")
    r = _radius(pred, radius)
    valid = np.all(np.isfinite(det), axis=1)
    if len(det):
        dist = np.hypot(*(pred[:, None, :] - np.where(valid[:, None], det, np.inf)[None]
                          ).transpose(2, 0, 1))
    else:
        dist = np.zeros((len(pred), 0))
    within = dist <= r[:, None]
    count = within.sum(axis=1)
    missing = np.nonzero(count == 0)[0]
    ambiguous = [(int(i), tuple(int(j) for j in np.nonzero(within[i])[0]))
                 for i in np.nonzero(count > 1)[0]]
    single = np.nonzero(count == 1)[0]
    cand = np.array([int(np.nonzero(within[i])[0][0]) for i in single], dtype=int)
    uses = np.bincount(cand, minlength=len(det)) if len(cand) else np.zeros(len(det), int)
    keep = uses[cand] == 1 if len(cand) else np.zeros(0, bool)
    ambiguous += [(int(i), (int(j),)) for i, j in zip(single[~keep], cand[~keep], strict=True)]
    ambiguous.sort()
    matched = np.column_stack([single[keep], cand[keep]]).astype(int).reshape(-1, 2)
    used = np.zeros(len(det), bool)
    used[matched[:, 1]] = True
    return CornerMatches(matched=matched, missing=missing.astype(int),
                         unmatched=np.nonzero(~used)[0].astype(int), ambiguous=tuple(ambiguous),
                         predicted=pred, radius=r)


def match_corners(detections, world, seed_indices, seed_image, radius=None, max_iter=10):
    r"""Match detected corners to the cube's control points, starting from a few picked by hand.

    The chapter's semi-automatic recipe (§1.1): a user clicks ``k >= 6`` control points (not all
    on one face) and says which they are; from these pairs a first projection matrix is
    estimated (§3.1, :func:`calibkit.estimate_projection_matrix`), which predicts where every
    control point is; each prediction takes its unambiguous nearest detection
    (:func:`match_nearest`).  Then M is estimated again from *all* matched pairs and the
    matching repeated, until the set of pairs stops changing.

    Parameters
    ----------
    detections : (K, 2) array_like
        Detected (ideally refined) corners; NaN rows are never matched.
    world : (N, 3) array_like
        All control points, e.g. ``target.points``.
    seed_indices : (k,) array_like of int
        Which control points were picked by hand.
    seed_image : (k, 2) array_like
        Their image positions (refine the clicks first).
    radius : float, optional
        Matching radius, px; see :func:`match_nearest`.
    max_iter : int
        Maximum rounds.

    Returns
    -------
    CornerMatches
        ``M`` is the projection matrix from the final pairs; ``predicted`` its predictions.

    Raises
    ------
    ValueError
        Fewer than 6 seeds, an index out of range, repeated seeds.
    DegenerateConfigurationError
        Coplanar seeds (from the projection matrix estimate), or fewer than 6 matched pairs in
        a later round.
    """
    world = as_points(world, "world", 3)
    idx = np.asarray(seed_indices)
    if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise ValueError(f"seed_indices must be a 1D array of integer control point indices; "
                         f"got {idx!r}")
    if np.any(idx < 0) or np.any(idx >= len(world)):
        raise ValueError(f"seed_indices must lie in [0, {len(world)}); got {idx.tolist()}")
    if len(np.unique(idx)) != len(idx):
        raise ValueError(f"seed_indices must not repeat; got {idx.tolist()}")
    seed_image = as_points(seed_image, "seed_image", 2)
    if len(seed_image) != len(idx):
        raise ValueError(f"seed_image must hold one point per seed index; got {len(seed_image)} "
                         f"points for {len(idx)} indices")
    if len(idx) < 6:
        raise ValueError(f"match_corners needs at least 6 hand-picked pairs for a first "
                         f"projection matrix (§3.1); got {len(idx)}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ValueError(f"max_iter must be a positive integer; got {max_iter!r}")
    det = _as_rows(detections, "detections")
    M = estimate_projection_matrix(world[idx], seed_image)
    previous, rounds = None, 0
    while rounds < int(max_iter):
        rounds += 1
        result = match_nearest(project_with_matrix(M, world), det, radius)
        pairs = result.matched
        key = tuple(map(tuple, pairs))
        if len(pairs) < 6:
            raise DegenerateConfigurationError(
                f"only {len(pairs)} control points matched a detection (6 are needed to "
                f"re-estimate M); {result.summary()}", "matched pairs", float(len(pairs)), 6.0)
        if key == previous:
            break
        previous = key
        M = estimate_projection_matrix(world[pairs[:, 0]], det[pairs[:, 1]])
    return dataclasses.replace(result, predicted=project_with_matrix(M, world), M=M,
                               iterations=rounds)


def locate_control_points(image, world, seed_indices, seed_clicks, *, sigma=1.5, threshold=0.2,
                          window=5, refine_sigma=1.0, radius=None):
    r"""The whole chain of §1.1: detect, refine, and match every control point.

    1. :func:`detect_corners` finds candidates; :func:`refine_corners` refines them (saddle fit;
       candidates that are not saddles become NaN and end up ``unmatched``);
    2. the hand-picked ``seed_clicks`` are refined the same way;
    3. :func:`match_corners` pairs the refined detections with the control points.

    Parameters
    ----------
    image : (h, w) array_like
    world : (N, 3) array_like
        Control points, e.g. ``target.points``.
    seed_indices : (k,) array_like of int
        The control points clicked by hand (k >= 6, on both faces).
    seed_clicks : (k, 2) array_like
        Where they were clicked, within about ``window / 2`` px of the corners.
    sigma, threshold
        For :func:`detect_corners`.
    window, refine_sigma
        For :func:`refine_corners`.
    radius
        For :func:`match_corners`.

    Returns
    -------
    matches : CornerMatches
    detections : (K, 2) ndarray
        The refined detections that ``matches`` indexes; calibrate with
        ``calibrate_projection(*matches.pairs(world, detections))``.

    Raises
    ------
    CalibrationError
        If a seed click does not refine to a chessboard corner (it names which).
    """
    from ..chapter.errors import CalibrationError

    img = _as_image(image)
    found = detect_corners(img, sigma=sigma, threshold=threshold)
    detections = refine_corners(img, found, window=window, sigma=refine_sigma)
    seeds = refine_corners(img, as_points(seed_clicks, "seed_clicks", 2), window=window,
                           sigma=refine_sigma)
    bad = np.nonzero(~np.all(np.isfinite(seeds), axis=1))[0]
    if len(bad):
        raise CalibrationError(f"seed clicks {bad.tolist()} did not refine to a chessboard "
                               f"corner; click closer to the corners (within about "
                               f"{window / 2:g} px)")
    return match_corners(detections, world, seed_indices, seeds, radius=radius), detections


# ------------------------------------------------------------------------------ edge lines


def fit_edge_lines(image, predicted_segments, sigma=1.0, search=4, spacing=1.0, trim=3.0,
                   max_angle=20.0, min_points=8, return_info=False):
    r"""Refine predicted straight edges of the chessboard from the image gradient.

    For each predicted segment ``(p, q)``: at points spaced ``spacing`` px along it (leaving out
    ``trim`` px at each end), sample the smoothed image's derivative along the segment's normal
    ``n`` at offsets ``-search .. search`` px; the edge is where :math:`|\partial I/\partial n|`
    peaks, to sub-pixel precision by a parabola through the peak sample and its neighbours
    (:func:`parabola_peak`).  Samples where the gradient is not close to the normal (more than
    ``max_angle`` degrees off: near corners, junctions and crossings, where another edge meets
    this one) or where the peak is weak (below a quarter of the segment's median) are dropped.
    A line is fitted to the remaining edge points by total least squares (the SVD of the centred
    points, §2.2), once more after dropping points more than 3 robust standard deviations off it.

    Parameters
    ----------
    image : (h, w) array_like
    predicted_segments : (K, 2, 2) array_like
        Segments ``((x0, y0), (x1, y1))`` where edges are expected, e.g.
        :func:`calibkit.image_segments` of a first camera estimate and ``target.segments``.
        They must be within ``search - 1`` px of the true edges.
    sigma : float
        Gaussian derivative scale, px.
    search : int
        Half-length of the 1D search across the edge, px.
    spacing, trim : float
        Sample spacing along the segment and length left out at each end, px.
    max_angle : float
        Largest angle (degrees) between the gradient and the segment's normal.
    min_points : int
        Fewer edge points than this leave the segment unfitted (a NaN row).
    return_info : bool
        Also return the number of edge points and their RMS distance to the fitted line.

    Returns
    -------
    segments : (K, 2, 2) ndarray
        The input end points moved perpendicularly onto the fitted lines, so each segment keeps
        its extent; usable by :func:`calibkit.vanishing_point`.  NaN where a segment has fewer
        than ``min_points`` edge points.
    counts, rms : (K,) ndarray
        Only with ``return_info=True``.
    """
    img = _as_image(image)
    seg = np.asarray(predicted_segments, dtype=float)
    if seg.ndim != 3 or seg.shape[1:] != (2, 2):
        raise ValueError(f"predicted_segments must have shape (K, 2, 2), a pair of end points "
                         f"(x, y) per segment; got shape {seg.shape}")
    if int(search) != search or search < 2:
        raise ValueError(f"search must be an integer >= 2 (px); got {search!r}")
    sigma = _positive(sigma, "sigma")
    spacing = _positive(spacing, "spacing")
    h, w = img.shape
    gx = ndimage.spline_filter(ndimage.gaussian_filter(img, sigma, order=(0, 1), mode="nearest"))
    gy = ndimage.spline_filter(ndimage.gaussian_filter(img, sigma, order=(1, 0), mode="nearest"))
    offsets = np.arange(-int(search), int(search) + 1, dtype=float)
    cos_max = np.cos(np.radians(max_angle))
    out = np.full_like(seg, np.nan)
    counts = np.zeros(len(seg), int)
    rms = np.full(len(seg), np.nan)
    for k, (p, q) in enumerate(seg):
        length = np.linalg.norm(q - p)
        if not np.isfinite(length) or length <= 2 * trim + spacing:
            continue
        d = (q - p) / length
        n = np.array([-d[1], d[0]])
        t = np.arange(trim, length - trim + 1e-9, spacing)
        base = p + t[:, None] * d                                    # (m, 2)
        pos = base[:, None, :] + offsets[None, :, None] * n          # (m, o, 2)
        inside = np.all((pos[..., 0] >= 0) & (pos[..., 0] <= w - 1) & (pos[..., 1] >= 0) &
                        (pos[..., 1] <= h - 1), axis=1)
        coords = np.array([pos[..., 1].ravel(), pos[..., 0].ravel()])
        sx = ndimage.map_coordinates(gx, coords, order=3, prefilter=False).reshape(pos.shape[:2])
        sy = ndimage.map_coordinates(gy, coords, order=3, prefilter=False).reshape(pos.shape[:2])
        gn = np.abs(sx * n[0] + sy * n[1])
        j = np.argmax(gn[:, 1:-1], axis=1) + 1                       # interior peaks only
        rows = np.arange(len(t))
        peak = gn[rows, j]
        gmag = np.hypot(sx[rows, j], sy[rows, j])
        with np.errstate(divide="ignore", invalid="ignore"):
            aligned = peak >= cos_max * gmag
        strong = peak >= 0.25 * np.median(peak[inside]) if inside.any() else inside
        keep = inside & aligned & strong & (peak > 0)
        if keep.sum() < min_points:
            continue
        # the derivative of a blurred step edge is a Gaussian: a parabola through the logs of
        # the three samples around the peak finds its centre exactly
        tiny = 1e-12 * max(float(peak.max()), 1e-300)
        delta = parabola_peak(*(np.log(np.maximum(v, tiny))
                                for v in (gn[rows, j - 1], peak, gn[rows, j + 1])))
        edge = base + (offsets[j] + np.clip(delta, -0.5, 0.5))[:, None] * n
        pts = edge[keep]
        for _ in range(2):
            c = pts.mean(axis=0)
            _, _, vt = np.linalg.svd(pts - c)
            normal = vt[1]
            dist = (pts - c) @ normal
            mad = 1.4826 * np.median(np.abs(dist - np.median(dist)))
            inl = np.abs(dist) <= max(3 * mad, 1e-6)
            if inl.all() or inl.sum() < min_points:
                break
            pts = pts[inl]
        if len(pts) < min_points:
            continue
        c = pts.mean(axis=0)
        _, _, vt = np.linalg.svd(pts - c)
        normal = vt[1]
        out[k] = seg[k] - ((seg[k] - c) @ normal)[:, None] * normal
        counts[k] = len(pts)
        rms[k] = float(np.sqrt(np.mean(((pts - c) @ normal) ** 2)))
    return (out, counts, rms) if return_info else out


# ------------------------------------------------------------- localisation -> calibration


@dataclasses.dataclass(frozen=True, eq=False)
class CornerExperiment:
    """Outcome of :func:`corner_error_experiment`.

    Attributes
    ----------
    image : (h, w) ndarray
        The degraded image.
    truth, refined : (N, 2) ndarray
        Exact projections of the control points and their refined positions (NaN rows: refinement
        failed).
    errors : (N, 2) ndarray
        ``refined - truth``, px.
    rms : float
        RMS of the error vectors over the converged corners, px.
    failed : int
        Corners whose refinement failed.
    calibration : Calibration or None
        The projection matrix method (§3) on the refined corners (None if < 6 converged).
    focal_errors : dict
        Relative errors of ``fx`` and ``fy`` (estimate / truth - 1), NaN without a calibration.
    """

    image: np.ndarray
    truth: np.ndarray
    refined: np.ndarray
    errors: np.ndarray
    rms: float
    failed: int
    calibration: object
    focal_errors: dict


def corner_error_experiment(clean, camera, world, blur=0.0, noise=0.0, seed=0, start=None,
                            window=5, sigma=None):
    r"""From localisation error to calibration error, for one blur and noise level.

    Degrade a clean render (:func:`calibkit.beyond.render.degrade`), refine the corners from
    ``start``
    (default: the truth rounded to the nearest pixel, as a click would be), measure their error
    against the exact projections, and calibrate with the projection matrix method (§3) on them.
    A pure function: the same arguments give the same result (used by notebook 09's widget).

    Parameters
    ----------
    clean : (h, w) array_like
        A clean render, :func:`calibkit.beyond.render.render_target` with ``blur=noise=0``.
    camera : Camera
        The camera that made it (the ground truth).
    world : (N, 3) array_like
        Control points, ``target.points``.
    blur, noise, seed
        As for :func:`calibkit.beyond.render.degrade`.
    start : (N, 2) array_like, optional
        Starting points of the refinement.
    window : int
        Refinement half-window.
    sigma : float, optional
        Refinement smoothing; default ``max(1.0, blur)``.

    Returns
    -------
    CornerExperiment
    """
    from ..chapter.projection import calibrate_projection
    from .render import degrade

    image = degrade(clean, blur, noise, seed)
    world = as_points(world, "world", 3)
    truth = camera.project(world)
    start = np.round(truth) if start is None else np.asarray(start, float)
    sig = max(1.0, float(blur)) if sigma is None else sigma
    refined = refine_corners(image, start, window=window, sigma=sig)
    ok = np.all(np.isfinite(refined), axis=1)
    errors = refined - truth
    rms = float(np.sqrt(np.mean(np.sum(errors[ok] ** 2, axis=1)))) if ok.any() else float("nan")
    calibration, focal = None, {"fx": float("nan"), "fy": float("nan")}
    if ok.sum() >= 6:
        try:
            calibration = calibrate_projection(world[ok], refined[ok])
            focal = {"fx": calibration.camera.fx / camera.fx - 1.0,
                     "fy": calibration.camera.fy / camera.fy - 1.0}
        except ValueError:
            calibration = None
    return CornerExperiment(image=image, truth=truth, refined=refined, errors=errors, rms=rms,
                            failed=int((~ok).sum()), calibration=calibration, focal_errors=focal)
