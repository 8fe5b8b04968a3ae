r"""Numerical studies of notebooks 03-04 (their figures are in :mod:`calibkit.tooling.plotting`).

Each study is a pure function: it takes a camera (or a setting such as a tilt) and returns
numbers in a dict, never draws and never prints, so it is tested on its own
(``tests/test_studies.py``) and a widget can call it on every slider move.  The ``plot_*``
functions (in :mod:`calibkit.tooling.plotting`, the figure layer;
``calibkit.beyond.studies.plot_*`` still
finds them) draw what a study returned into axes that the caller made, return them, and leave
``plt.show()`` to the notebook.

=====================================  =====================================================  ==
study                                  what it measures                                       nb
=====================================  =====================================================  ==
:func:`center_shift_errors`            the direct method's parameter errors when the assumed  03
                                       image centre is off by ``(dx, dy)`` (§5.2 c.ii)
:func:`center_shift_sweep`             the same along one axis, for a figure                  03
:func:`camera_vanishing_points`        the three vanishing points of the cube's line          04
                                       families seen by a camera (§2.5.1)
:func:`altitudes`                      the altitudes of a triangle and its orthocenter        04
                                       (§2.5.2, Figure 4)
:func:`centers_for_aspect_ratios`      the "centre" the orthocenter gives under an assumed    04
                                       aspect ratio (Figure 6)
:func:`refinement_history`             the iterates of the centre / aspect-ratio refinement   04
                                       (§2.6.2)
:func:`tilted_view`                    vanishing points and centre error for one tilt of the  04
                                       camera, from noisy segment end points (§5.2 c.iii)
:func:`tilt_sweep`                     the centre error's spread against the tilt             04
=====================================  =====================================================  ==

Conventions are the library's (see :mod:`calibkit.chapter.camera`): image points in pixels with y
pointing down, :math:`\alpha = f_x / f_y`.  The orthocenter theorem holds for square pixels, so
vanishing points are compared in the rescaled coordinates :math:`(x, \alpha y)`, in which both
axes have the focal length :math:`f_x` (see :func:`calibkit.image_center_from_vanishing_points`).
"""

from __future__ import annotations

import numpy as np

from ..chapter.camera import chapter_camera
from ..chapter.direct import calibrate_direct
from ..chapter.errors import CalibrationError, DegenerateConfigurationError
from ..chapter.result import parameter_errors
from ..chapter.target import calibration_cube
from ..chapter.vanishing import image_center_from_vanishing_points, image_segments, vanishing_point

__all__ = [
    "SHIFT_PARAMETERS", "altitudes", "camera_vanishing_points", "center_shift_errors",
    "center_shift_limits", "center_shift_sweep", "centers_for_aspect_ratios",
    "refinement_history", "refinement_table", "tilt_sweep", "tilted_view",
]

#: The figures of these studies live in :mod:`calibkit.tooling.plotting`; their old names here still
#: work (notebooks 03-04 call ``ck.studies.plot_*``).
MOVED_TO_PLOTTING = (
    "image_view_limits", "plot_aspect_ratio_sweep", "plot_center_shift_bars",
    "plot_center_shift_sweep", "plot_orthocenter_triangle", "plot_refinement_history",
    "plot_tilt_sweep", "plot_tilted_view", "plot_vanishing_lines",
)


def __getattr__(name):
    # imported when first asked for: plotting imports this module, not the other way round
    if name in MOVED_TO_PLOTTING:
        from ..tooling import plotting
        return getattr(plotting, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: Family index -> (name, colour key) of the cube's three families of parallel segments.
FAMILIES = (("X", "x"), ("Y", "y"), ("Z", "z"))

#: What :func:`center_shift_errors` reports, grouped by unit for the bar chart.
SHIFT_PARAMETERS = {
    "px": ("fx", "fy"),
    "deg": ("alpha", "beta", "gamma", "R"),
    "mm": ("Tx", "Ty", "Tz"),
}

_LABELS = {
    "fx": "$f_x$", "fy": "$f_y$", "aspect_ratio": r"$\alpha$", "alpha": "rot. angle a",
    "beta": "rot. angle b", "gamma": "rot. angle c", "R": "rotation", "Tx": "$T_x$", "Ty": "$T_y$",
    "Tz": "$T_z$", "rms": "RMS",
}
#: Names of the three vanishing points (Unicode subscripts: no mathtext needed).
_VNAMES = ("v₁", "v₂", "v₃")

# Plain-text names for the widget's bar chart: mathtext costs redraw time.
_PLAIN = {"fx": "fx", "fy": "fy", "alpha": "rot. angle a", "beta": "rot. angle b",
          "gamma": "rot. angle c", "R": "rotation", "Tx": "Tx", "Ty": "Ty", "Tz": "Tz"}


# =============================================================================================
# §5.2 c.ii -- the direct method with a wrong image centre
# =============================================================================================

def center_shift_errors(world, image, truth, shift):
    r"""Parameter errors of the direct method when the assumed centre is off by ``shift``.

    Runs :func:`calibkit.calibrate_direct` with the centre ``truth.center + shift`` and compares
    the result with ``truth`` by :func:`calibkit.parameter_errors` (estimate minus truth).

    Parameters
    ----------
    world : (N, 3) array_like
        Control points (mm).
    image : (N, 2) array_like
        Their images (pixels).
    truth : Camera
        The camera that took the image.
    shift : (2,) array_like
        ``(dx, dy)`` in pixels added to the true centre.

    Returns
    -------
    dict
        The keys of :func:`calibkit.parameter_errors` (``fx, fy, ox, oy, aspect_ratio, alpha,
        beta, gamma, Tx, Ty, Tz, R``), plus ``rms`` (the reprojection RMS in pixels of the
        wrongly centred camera) and ``failed`` (``None``, or the message of the
        :class:`calibkit.CalibrationError` when no physical camera fits that centre; then every
        number is NaN).
    """
    shift = np.asarray(shift, dtype=float)
    if shift.shape != (2,) or not np.all(np.isfinite(shift)):
        raise ValueError(f"shift must be a finite (dx, dy) pair; got {shift!r}")
    try:
        result = calibrate_direct(world, image, truth.center + shift)
    except CalibrationError as exc:
        keys = ("fx", "fy", "ox", "oy", "aspect_ratio", "alpha", "beta", "gamma", "Tx", "Ty",
                "Tz", "R", "rms")
        return {**dict.fromkeys(keys, float("nan")), "failed": str(exc)}
    errors = parameter_errors(result, truth)
    errors["rms"] = result.rms
    errors["failed"] = None
    return errors


def center_shift_sweep(world, image, truth, shifts, axis="x"):
    """:func:`center_shift_errors` for a range of shifts of ``o_x`` or of ``o_y``.

    Parameters
    ----------
    world, image, truth
        As for :func:`center_shift_errors`.
    shifts : (n,) array_like
        Shifts in pixels.
    axis : {"x", "y"}
        Which coordinate of the centre is shifted.

    Returns
    -------
    dict of str -> (n,) ndarray
        ``shift`` and every numeric key of :func:`center_shift_errors`.
    """
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y'; got {axis!r}")
    shifts = np.asarray(shifts, dtype=float).ravel()
    rows = [center_shift_errors(world, image, truth, (d, 0.0) if axis == "x" else (0.0, d))
            for d in shifts]
    keys = [k for k in rows[0] if k != "failed"] if rows else []
    out = {"shift": shifts, "axis": axis}
    for k in keys:
        out[k] = np.array([r[k] for r in rows])
    return out


def center_shift_limits(world, image, truth, max_shift):
    """Bar-chart limits for shifts up to ``max_shift`` px: the largest |error| per unit group.

    Evaluates :func:`center_shift_errors` at the eight points of the square of half-side
    ``max_shift`` (corners and edge midpoints) and returns, for each group of
    :data:`SHIFT_PARAMETERS` and for ``"rms"``, 1.1 times the largest absolute value, so that
    a widget's axes stay fixed while its sliders move.

    Returns
    -------
    dict of str -> float
    """
    m = float(max_shift)
    corners = [(a * m, b * m) for a in (-1, 0, 1) for b in (-1, 0, 1) if (a, b) != (0, 0)]
    found = {group: 0.0 for group in SHIFT_PARAMETERS}
    found["rms"] = 0.0
    for c in corners:
        e = center_shift_errors(world, image, truth, c)
        for group, keys in SHIFT_PARAMETERS.items():
            found[group] = max(found[group], np.nanmax([abs(e[k]) for k in keys]))
        found["rms"] = max(found["rms"], e["rms"])
    return {k: 1.1 * v if v > 0 else 1.0 for k, v in found.items()}


# =============================================================================================
# §2.5 -- vanishing points and the orthocenter
# =============================================================================================

def camera_vanishing_points(camera, target=None):
    """The vanishing points of the target's three segment families (X, Y, Z) in ``camera``.

    Parameters
    ----------
    camera : Camera
    target : Target, optional
        Default :func:`calibkit.calibration_cube`.

    Returns
    -------
    (3, 2) ndarray
        One row ``(x, y)`` per family, in pixels (:func:`calibkit.vanishing_point` of the
        segments' images).

    Raises
    ------
    DegenerateConfigurationError
        If a family is parallel to the image plane (its vanishing point is at infinity).
    """
    target = calibration_cube() if target is None else target
    return np.array([vanishing_point(image_segments(camera, s)) for s in target.segments])


def altitudes(v1, v2, v3):
    r"""The three altitudes of the triangle :math:`v_1 v_2 v_3` and their common point.

    The altitude from :math:`v_i` is the line through :math:`v_i` perpendicular to the opposite
    side; its *foot* is where it meets the line of that side.

    Returns
    -------
    dict
        ``vertices`` (3, 2); ``feet`` (3, 2), the foot of the altitude from each vertex;
        ``orthocenter`` (2,), the point where the three altitudes meet (for an obtuse triangle
        it lies outside it).

    Raises
    ------
    DegenerateConfigurationError
        If the points are collinear (from :func:`calibkit.orthocenter`).
    """
    from ..chapter.vanishing import orthocenter

    V = np.array([v1, v2, v3], dtype=float)
    h = orthocenter(*V)
    feet = []
    for i in range(3):
        a, b = V[(i + 1) % 3], V[(i + 2) % 3]
        d = b - a
        t = (V[i] - a) @ d / (d @ d)
        feet.append(a + t * d)
    return {"vertices": V, "feet": np.array(feet), "orthocenter": h}


# =============================================================================================
# Figure 6 -- a wrong aspect ratio
# =============================================================================================

def centers_for_aspect_ratios(vanishing_points, aspect_ratios):
    r"""The image centre the orthocenter theorem gives for each assumed aspect ratio.

    Parameters
    ----------
    vanishing_points : (3, 2) array_like
    aspect_ratios : (n,) array_like
        Assumed values of :math:`\alpha = f_x/f_y`, all positive.

    Returns
    -------
    (n, 2) ndarray
        :func:`calibkit.image_center_from_vanishing_points` for each.
    """
    v = np.asarray(vanishing_points, dtype=float)
    if v.shape != (3, 2):
        raise ValueError(f"vanishing_points must have shape (3, 2); got {v.shape}")
    return np.array([image_center_from_vanishing_points(*v, aspect_ratio=a)
                     for a in np.asarray(aspect_ratios, dtype=float).ravel()])


# =============================================================================================
# §2.6.2 -- alternating centre and aspect ratio
# =============================================================================================

def refinement_history(refinement, truth):
    """The iterates of :func:`calibkit.refine_center_and_aspect_ratio` as arrays.

    Parameters
    ----------
    refinement : CenterRefinement
    truth : Camera

    Returns
    -------
    dict of str -> ndarray
        ``iteration`` (0 is the initial guess), ``ox``, ``oy``, ``aspect_ratio``,
        ``center_error`` (distance from the true centre, px) and ``aspect_error``
        (|α - α_true|).
    """
    centers = np.array([c for c, _ in refinement.history], dtype=float)
    alphas = np.array([a for _, a in refinement.history], dtype=float)
    return {
        "iteration": np.arange(len(alphas)),
        "ox": centers[:, 0], "oy": centers[:, 1], "aspect_ratio": alphas,
        "center_error": np.linalg.norm(centers - truth.center, axis=1),
        "aspect_error": np.abs(alphas - truth.aspect_ratio),
    }


def refinement_table(history, rows=None, floor=1e-9):
    """A plain-text table of :func:`refinement_history`, one line per iteration.

    Values below ``floor`` print as ``< floor`` (below it they are rounding noise).

    Parameters
    ----------
    history : dict
    rows : int, optional
        Print only the first ``rows`` iterations.
    floor : float

    Returns
    -------
    str
    """
    def small(x, fmt):
        return f"< {floor:.0e}" if x < floor else format(x, fmt)

    n = len(history["iteration"]) if rows is None else min(rows, len(history["iteration"]))
    lines = [f"{'iteration':>9} {'o_x':>9} {'o_y':>9} {'alpha':>8} {'centre error':>13} "
             f"{'alpha error':>12}"]
    for i in range(n):
        lines.append(f"{history['iteration'][i]:>9d} {history['ox'][i]:>9.3f} "
                     f"{history['oy'][i]:>9.3f} {history['aspect_ratio'][i]:>8.5f} "
                     f"{small(history['center_error'][i], '.3f'):>13} "
                     f"{small(history['aspect_error'][i], '.2e'):>12}")
    return "\n".join(lines)


# =============================================================================================
# §5.2 c.iii -- the pose makes the orthocenter unstable
# =============================================================================================

def _noise_pattern(target, seed):
    """One fixed unit-variance pattern of end-point noise per family (same for every tilt)."""
    rng = np.random.default_rng(seed)
    return [rng.standard_normal(np.shape(s)[:2] + (2,)) for s in target.segments]


def tilted_view(tilt, noise_px=0.5, seed=0, target=None, **camera_kwargs):
    r"""The chapter's camera tilted by ``tilt`` degrees: vanishing points and centre error.

    The camera is ``chapter_camera(tilt=tilt, **camera_kwargs)``; at ``tilt = 0`` it looks
    horizontally, so the cube's vertical edges are parallel to the image plane and their images
    are parallel.  Gaussian noise of ``noise_px`` pixels (one fixed pattern, from ``seed``) is
    added to the segments' end points; the centre is the orthocenter under the camera's true
    aspect ratio.

    Returns
    -------
    dict
        ``tilt``; ``camera``; ``segments`` (list of three noisy (K, 2, 2) arrays);
        ``exact_vanishing_points`` ((3, 2), or None when a family is exactly parallel in the
        image); ``exact_message`` (None, or the text of that
        :class:`calibkit.DegenerateConfigurationError`); ``vanishing_points`` ((3, 2) from the
        noisy segments, or None); ``center`` (the estimate, (2,), or None); ``center_error``
        (its distance from the true centre, px, or NaN); ``message`` (None, or why the noisy
        estimate failed).
    """
    target = calibration_cube() if target is None else target
    camera = chapter_camera(tilt=float(tilt), **camera_kwargs)
    exact = [image_segments(camera, s) for s in target.segments]
    noisy = [s + noise_px * n for s, n in zip(exact, _noise_pattern(target, seed), strict=True)]
    out = {"tilt": float(tilt), "camera": camera, "segments": noisy,
           "exact_vanishing_points": None, "exact_message": None, "vanishing_points": None,
           "center": None, "center_error": float("nan"), "message": None}
    try:
        out["exact_vanishing_points"] = np.array([vanishing_point(s) for s in exact])
    except DegenerateConfigurationError as exc:
        out["exact_message"] = str(exc)
    try:
        vps = np.array([vanishing_point(s) for s in noisy])
        center = image_center_from_vanishing_points(*vps, aspect_ratio=camera.aspect_ratio)
    except DegenerateConfigurationError as exc:
        out["message"] = str(exc)
        return out
    out.update(vanishing_points=vps, center=center,
               center_error=float(np.linalg.norm(center - camera.center)))
    return out


def tilt_sweep(tilts, noise_px=0.5, trials=100, seed=0, target=None):
    """Spread of the orthocenter's centre error against the camera's tilt (§5.2 c.iii).

    For each tilt, ``trials`` independent draws of end-point noise (``noise_px`` pixels) on
    the segments of :func:`tilted_view`'s camera.

    Returns
    -------
    dict of str -> ndarray
        ``tilt``; ``median``, ``q25``, ``q75`` of the centre error (px); ``failures``, the
        number of draws for which no centre could be found (parallel lines or collinear
        vanishing points).
    """
    target = calibration_cube() if target is None else target
    tilts = np.asarray(tilts, dtype=float).ravel()
    rng = np.random.default_rng(seed)
    med, q25, q75, failures = [], [], [], []
    for tilt in tilts:
        camera = chapter_camera(tilt=float(tilt))
        exact = [image_segments(camera, s) for s in target.segments]
        errors, failed = [], 0
        for _ in range(int(trials)):
            try:
                vps = [vanishing_point(s + rng.normal(0.0, noise_px, s.shape)) for s in exact]
                c = image_center_from_vanishing_points(*vps, aspect_ratio=camera.aspect_ratio)
            except DegenerateConfigurationError:
                failed += 1
                continue
            errors.append(np.linalg.norm(c - camera.center))
        errors = np.array(errors) if errors else np.array([np.nan])
        med.append(np.median(errors))
        q25.append(np.percentile(errors, 25))
        q75.append(np.percentile(errors, 75))
        failures.append(failed)
    return {"tilt": tilts, "median": np.array(med), "q25": np.array(q25),
            "q75": np.array(q75), "failures": np.array(failures), "noise_px": float(noise_px),
            "trials": int(trials)}


