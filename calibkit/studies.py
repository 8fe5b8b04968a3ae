r"""Numerical studies of notebooks 03-04 and the figures drawn from them.

Each study is a pure function: it takes a camera (or a setting such as a tilt) and returns
numbers in a dict, never draws and never prints, so it is tested on its own
(``tests/test_studies.py``) and a widget can call it on every slider move.  The ``plot_*``
functions draw what a study returned into axes that the caller made, return them, and leave
``plt.show()`` to the notebook, like :mod:`calibkit.plotting`.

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

Conventions are the library's (see :mod:`calibkit.camera`): image points in pixels with y
pointing down, :math:`\alpha = f_x / f_y`.  The orthocenter theorem holds for square pixels, so
vanishing points are compared in the rescaled coordinates :math:`(x, \alpha y)`, in which both
axes have the focal length :math:`f_x` (see :func:`calibkit.image_center_from_vanishing_points`).
"""

from __future__ import annotations

import numpy as np

from .camera import chapter_camera
from .direct import calibrate_direct
from .errors import CalibrationError, DegenerateConfigurationError
from .plotting import COLORS, draw_segments
from .result import parameter_errors
from .target import calibration_cube
from .vanishing import image_center_from_vanishing_points, image_segments, vanishing_point

__all__ = [
    "SHIFT_PARAMETERS", "altitudes", "camera_vanishing_points", "center_shift_errors",
    "center_shift_limits", "center_shift_sweep", "centers_for_aspect_ratios", "image_view_limits",
    "plot_aspect_ratio_sweep", "plot_center_shift_bars", "plot_center_shift_sweep",
    "plot_orthocenter_triangle", "plot_refinement_history", "plot_tilt_sweep",
    "plot_tilted_view", "plot_vanishing_lines", "refinement_history", "refinement_table",
    "tilt_sweep", "tilted_view",
]

#: Family index -> (name, colour key) of the cube's three families of parallel segments.
FAMILIES = (("X", "x"), ("Y", "y"), ("Z", "z"))

#: What :func:`center_shift_errors` reports, grouped by unit for the bar chart.
SHIFT_PARAMETERS = {
    "px": ("fx", "fy"),
    "deg": ("alpha", "beta", "gamma", "R"),
    "mm": ("Tx", "Ty", "Tz"),
}

_LABELS = {
    "fx": "$f_x$", "fy": "$f_y$", "aspect_ratio": r"$\alpha$", "alpha": "angle α",
    "beta": "angle β", "gamma": "angle γ", "R": "rotation", "Tx": "$T_x$", "Ty": "$T_y$",
    "Tz": "$T_z$", "rms": "RMS",
}
#: Names of the three vanishing points (Unicode subscripts: no mathtext needed).
_VNAMES = ("v₁", "v₂", "v₃")

# Plain-text names for the widget's bar chart: mathtext costs redraw time.
_PLAIN = {"fx": "fx", "fy": "fy", "alpha": "angle α", "beta": "angle β", "gamma": "angle γ",
          "R": "rotation", "Tx": "Tx", "Ty": "Ty", "Tz": "Tz"}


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


def plot_center_shift_sweep(axes, sweeps):
    r"""Errors of the direct method against a shift of the assumed centre (four panels).

    Parameters
    ----------
    axes : sequence of 4 Axes
        Focal lengths (px), rotation (deg), translation (mm), reprojection RMS (px).
    sweeps : sequence of dicts from :func:`center_shift_sweep`
        Drawn solid for a shift of ``o_x``, dashed for ``o_y``.

    Returns
    -------
    axes
    """
    axes = np.asarray(axes).ravel()
    panels = [(("fx", "fy"), "focal length error (px)", "focal lengths"),
              (("R",), "rotation error (deg)", "rotation $R$"),
              (("Tx", "Ty", "Tz"), "translation error (mm)", "translation $T$"),
              (("rms",), "reprojection RMS (px)", "how well the image is fitted")]
    colors = {"fx": COLORS["x"], "fy": COLORS["y"], "R": COLORS["accent"], "Tx": COLORS["x"],
              "Ty": COLORS["y"], "Tz": COLORS["z"], "rms": COLORS["measured"]}
    for ax, (keys, ylabel, title) in zip(axes, panels, strict=True):
        for sweep in sweeps:
            style = "-" if sweep["axis"] == "x" else "--"
            for k in keys:
                ax.plot(sweep["shift"], sweep[k], style, color=colors[k],
                        label=f"{_LABELS[k]}, shift of $o_{sweep['axis']}$")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set_xlabel("shift of the assumed centre (px)")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend(fontsize=8)
    return axes


def plot_center_shift_bars(axes, errors, shift, limits=None):
    """Bar chart of each parameter's error for one assumed-centre shift (the widget's figure).

    Parameters
    ----------
    axes : sequence of 3 Axes
        Errors in px (focal lengths), in degrees (angles and the rotation), in mm (translation).
    errors : dict
        From :func:`center_shift_errors`.
    shift : (2,) array_like
        The shift, for the title.
    limits : dict, optional
        From :func:`center_shift_limits`; fixes the y ranges.

    Returns
    -------
    axes
    """
    from matplotlib.ticker import MaxNLocator

    axes = np.asarray(axes).ravel()
    units = {"px": "error (px)", "deg": "error (deg)", "mm": "error (mm)"}
    titles = {"px": "focal lengths", "deg": "rotation", "mm": "translation"}
    for ax, (group, keys) in zip(axes, SHIFT_PARAMETERS.items(), strict=True):
        values = [errors[k] for k in keys]
        colors = [COLORS["x"] if v >= 0 else COLORS["y"] for v in np.nan_to_num(values)]
        ax.bar(range(len(keys)), np.nan_to_num(values), color=colors)
        ax.set_xticks(range(len(keys)), [_PLAIN[k] for k in keys])
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(units[group])
        ax.set_title(titles[group], fontsize=10)
        ax.yaxis.set_major_locator(MaxNLocator(5))
        if limits is not None:
            ax.set_ylim(-limits[group], limits[group])
        for i, v in enumerate(values):
            if np.isfinite(v):
                text = f"{v:+.1f}" if round(v, 1) != 0 else "0.0"
                ax.annotate(text, (i, v), ha="center", fontsize=8,
                            va="bottom" if v >= 0 else "top")
    dx, dy = (float(v) for v in shift)
    fig = axes[0].figure
    if errors.get("failed"):
        status = "no physical camera fits this centre"
    else:
        status = (f"reprojection RMS {errors['rms']:.2f} px, "
                  f"α error {errors['aspect_ratio']:+.4f}")
    fig.suptitle(f"assumed centre = true centre + ({dx:+.0f}, {dy:+.0f}) px: {status}",
                 fontsize=11)
    return axes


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


def _stretch(points, aspect_ratio):
    return np.asarray(points, dtype=float) * np.array([1.0, float(aspect_ratio)])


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
    from .vanishing import orthocenter

    V = np.array([v1, v2, v3], dtype=float)
    h = orthocenter(*V)
    feet = []
    for i in range(3):
        a, b = V[(i + 1) % 3], V[(i + 2) % 3]
        d = b - a
        t = (V[i] - a) @ d / (d @ d)
        feet.append(a + t * d)
    return {"vertices": V, "feet": np.array(feet), "orthocenter": h}


def image_view_limits(points, frame=(512.0, 512.0), pad=0.08, max_extent=None, center=None,
                      square=False):
    """Axis limits showing the image frame and ``points`` (e.g. vanishing points) together.

    Parameters
    ----------
    points : (K, 2) array_like
        Points that should be visible, in the drawing's coordinates.
    frame : (2,) array_like
        The frame's ``(width, height)``; its corner ``(0, 0)`` is always included.
    pad : float
        Margin as a fraction of the larger side.
    max_extent : float, optional
        Points farther than this from ``center`` (default the frame's middle) are left out,
        so that a vanishing point near infinity does not shrink everything else to a dot.
    square : bool
        Widen the shorter side so that both sides are equally long.

    Returns
    -------
    xlim, ylim : tuple
        ``ylim`` runs from bottom to top of the screen (larger y first), as for an image.
    """
    w, h = (float(v) for v in frame)
    c = np.array([w / 2, h / 2]) if center is None else np.asarray(center, dtype=float)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if max_extent is not None and len(pts):
        pts = pts[np.linalg.norm(pts - c, axis=1) <= max_extent]
    box = np.vstack([pts, [[0.0, 0.0], [w, h]]])
    lo, hi = box.min(axis=0), box.max(axis=0)
    if square:
        mid, half = (lo + hi) / 2, (hi - lo).max() / 2
        lo, hi = mid - half, mid + half
    m = pad * (hi - lo).max()
    return (lo[0] - m, hi[0] + m), (hi[1] + m, lo[1] - m)


def _round_square_view(xlim, ylim):
    """A square view with a round side and corner that contains ``xlim`` x ``ylim``."""
    from .plotting import round_up

    (x0, x1), (y1, y0) = xlim, ylim            # ylim runs from the bottom of the screen up
    side = round_up(max(x1 - x0, y1 - y0), steps=(1, 1.5, 2, 3, 5, 7.5))
    step = side / 10
    corner = np.floor(np.array([x0 + x1 - side, y0 + y1 - side]) / 2 / step) * step
    if corner[0] + side < x1 or corner[1] + side < y1:   # the floor moved it too far
        side += step
    return (corner[0], corner[0] + side), (corner[1] + side, corner[1])


def _frame(ax, frame, aspect_ratio=1.0, label="image frame"):
    w, h = (float(v) for v in frame)
    a = float(aspect_ratio)
    ax.plot([0, w, w, 0, 0], [0, 0, a * h, a * h, 0], color=COLORS["frame"], lw=1.2,
            label=label)


def _mark_outside(ax, points, names, xlim, ylim):
    """An arrow at the border towards each point outside the limits, labelled with its place."""
    x0, x1 = sorted(xlim)
    y0, y1 = sorted(ylim)
    c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    for p, name in zip(np.asarray(points, dtype=float), names, strict=True):
        if x0 <= p[0] <= x1 and y0 <= p[1] <= y1:
            continue
        d = p - c
        scale = min(((x1 - x0) / 2 * 0.9) / abs(d[0]) if d[0] else np.inf,
                    ((y1 - y0) / 2 * 0.9) / abs(d[1]) if d[1] else np.inf)
        tip = c + scale * d
        ax.annotate(f"{name}\n(off the plot)", tip,
                    xytext=c + 0.75 * scale * d, ha="center", fontsize=8,
                    arrowprops=dict(arrowstyle="->", color=COLORS["camera"]))


def plot_vanishing_lines(ax, segments, vanishing_points, *, frame=(512.0, 512.0), names=None,
                         limits=None, title=None):
    """Image segments extended to their vanishing point (the chapter's Figure 3).

    Each segment is drawn solid; a dashed line continues it to the family's vanishing point,
    which is marked and named.

    Parameters
    ----------
    ax : Axes
    segments : sequence of (K_i, 2, 2) arrays
        One array of image segments per family.
    vanishing_points : (F, 2) array_like
        One vanishing point per family.
    frame : (2,) array_like
        Image size, drawn as a rectangle.
    names : sequence of str, optional
        Default ``v1, v2, ...``.
    limits : (xlim, ylim), optional
        Default :func:`image_view_limits` of the frame and the vanishing points.
    title : str, optional

    Returns
    -------
    ax
    """
    from matplotlib.collections import LineCollection

    vps = np.asarray(vanishing_points, dtype=float).reshape(-1, 2)
    names = list(_VNAMES[:len(vps)]) if names is None else list(names)
    keys = [FAMILIES[i % 3][1] for i in range(len(vps))]
    _frame(ax, frame)
    for seg, v, name, key in zip(segments, vps, names, keys, strict=True):
        seg = np.asarray(seg, dtype=float)
        color = COLORS[key]
        far = np.where(np.linalg.norm(seg[:, 0] - v, axis=1, keepdims=True)
                       > np.linalg.norm(seg[:, 1] - v, axis=1, keepdims=True),
                       seg[:, 0], seg[:, 1])
        rays = np.stack([far, np.broadcast_to(v, far.shape)], axis=1)
        ax.add_collection(LineCollection(rays, colors=color, linewidths=0.7, linestyles="--",
                                         alpha=0.75))
        draw_segments(ax, seg, color=color, lw=1.8,
                      label=f"{FAMILIES[keys.index(key)][0]}-lines and {name}")
        ax.plot(*v, "o", color=color, ms=8, mec="k")
        ax.annotate(f"{name} ({v[0]:.0f}, {v[1]:.0f})", v, xytext=(6, 6),
                    textcoords="offset points", fontsize=9, color=color)
    xlim, ylim = image_view_limits(vps, frame) if limits is None else limits
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xlabel("$x_{im}$ (px)")
    ax.set_ylabel("$y_{im}$ (px)")
    ax.legend(loc="center right", fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def plot_orthocenter_triangle(ax, vanishing_points, *, center=None, aspect_ratio=1.0,
                              frame=(512.0, 512.0), limits=None, title=None, legend=True,
                              plain=False):
    r"""The vanishing triangle, its altitudes and their meeting point (Figures 4 and 6).

    Everything is drawn in the coordinates :math:`(x_{im}, a\, y_{im})` with ``a`` the assumed
    aspect ratio: for ``a = 1`` the plain pixel grid; for the camera's true
    :math:`\alpha = f_x/f_y` a grid with square pixels, where the orthocenter theorem holds.

    Parameters
    ----------
    ax : Axes
    vanishing_points : (3, 2) array_like
        In pixels.
    center : (2,) array_like, optional
        The true image centre (pixels), marked for comparison.
    aspect_ratio : float
        The assumed α by which the y axis is scaled.
    frame : (2,) array_like
        Image size (pixels), drawn as a (rescaled) rectangle.
    limits : (xlim, ylim), optional
        Default: the frame, the triangle and the orthocenter.
    title : str, optional
    legend : bool
    plain : bool
        Plain-text axis labels instead of mathtext (quicker to draw, for widgets).

    Returns
    -------
    dict
        The :func:`altitudes` of the rescaled triangle (``orthocenter`` in rescaled
        coordinates) and ``center_estimate``, the orthocenter brought back to pixels.
    """
    a = float(aspect_ratio)
    V = _stretch(vanishing_points, a)
    alt = altitudes(*V)
    h = alt["orthocenter"]
    tri = np.vstack([V, V[:1]])
    _frame(ax, frame, a)
    ax.plot(tri[:, 0], tri[:, 1], "-", color=COLORS["camera"], lw=1.6, label="triangle")
    for i in range(3):
        # the altitude from vertex i: from the vertex through the foot, on to the orthocenter
        # if that lies beyond the foot (an obtuse triangle)
        pts = np.array([V[i], alt["feet"][i], h])
        d = alt["feet"][i] - V[i]
        t = (pts - V[i]) @ d / (d @ d)
        seg = V[i] + np.array([t.min(), t.max()])[:, None] * d
        ax.plot(seg[:, 0], seg[:, 1], ":", color=COLORS["accent"], lw=1.4,
                label="altitudes" if i == 0 else None)
        ax.plot(*alt["feet"][i], "s", color=COLORS["accent"], ms=4)
    for i, key in enumerate(("x", "y", "z")):
        ax.plot(*V[i], "o", color=COLORS[key], ms=8, mec="k")
        ax.annotate(_VNAMES[i], V[i], xytext=(6, 6), textcoords="offset points",
                    fontsize=11, color=COLORS[key])
    ax.plot(*h, "*", color=COLORS["points"], ms=14, mec="k", label="orthocenter", zorder=5)
    extra = [h]
    if center is not None:
        c = _stretch(center, a)
        ax.plot(*c, "+", color="k", ms=14, mew=2.0, label="true image centre", zorder=6)
        extra.append(c)
    if limits is None:
        xlim, ylim = image_view_limits(np.vstack([V, *extra]), (frame[0], a * frame[1]))
    else:
        xlim, ylim = limits
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    if plain:
        ax.set_xlabel("x_im (px)")
        ax.set_ylabel("y_im (px)" if a == 1.0 else f"{a:g} · y_im (px, y scaled by α)")
    else:
        ax.set_xlabel("$x_{im}$ (px)")
        ax.set_ylabel("$y_{im}$ (px)" if a == 1.0
                      else rf"${a:g}\,y_{{im}}$ (px, $y$ scaled by $\alpha$)")
    if legend:
        ax.legend(loc="lower left", fontsize=8)
    if title:
        ax.set_title(title)
    return {**alt, "center_estimate": h / np.array([1.0, a])}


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


def plot_aspect_ratio_sweep(ax, aspect_ratios, centers, true_center, true_aspect_ratio):
    """Distance of the orthocenter's centre from the true centre against the assumed α.

    Returns
    -------
    ax
    """
    a = np.asarray(aspect_ratios, dtype=float)
    err = np.linalg.norm(np.asarray(centers) - np.asarray(true_center), axis=1)
    ax.plot(a, err, "-", color=COLORS["x"])
    ax.axvline(true_aspect_ratio, color=COLORS["z"], ls="--",
               label=f"true α = {true_aspect_ratio:.2f}")
    ax.axvline(1.0, color=COLORS["y"], ls=":", label="α = 1 (square pixels)")
    ax.set_xlabel(r"assumed aspect ratio $\alpha = f_x/f_y$")
    ax.set_ylabel("centre error (px)")
    ax.set_title("centre from the orthocenter under an assumed α")
    ax.legend()
    return ax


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


def plot_refinement_history(axes, histories, floor=1e-12):
    """Centre error and aspect-ratio error per iteration, log scale (two panels).

    Parameters
    ----------
    axes : sequence of 2 Axes
    histories : dict of str -> dict
        Label -> :func:`refinement_history`.
    floor : float
        Errors below it are drawn at ``floor`` (the log axis has no zero).

    Returns
    -------
    axes
    """
    axes = np.asarray(axes).ravel()
    for label, hist in histories.items():
        for ax, key in zip(axes, ("center_error", "aspect_error"), strict=True):
            ax.semilogy(hist["iteration"], np.maximum(hist[key], floor), "o-", label=label)
    axes[0].set_ylabel("distance from the true centre (px)")
    axes[0].set_title("image centre")
    axes[1].set_ylabel(r"$|\alpha - \alpha_{true}|$")
    axes[1].set_title("aspect ratio")
    for ax in axes:
        ax.set_xlabel("iteration")
        ax.axhline(floor, color=COLORS["frame"], lw=0.8, ls=":")
        ax.legend()
    return axes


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


def plot_tilt_sweep(ax, sweep, current=None):
    """Median centre error (and its interquartile band) against the tilt, log scale.

    Parameters
    ----------
    ax : Axes
    sweep : dict
        From :func:`tilt_sweep`.
    current : dict, optional
        A :func:`tilted_view`, marked on the curve.

    Returns
    -------
    ax
    """
    t = sweep["tilt"]
    ax.fill_between(t, sweep["q25"], sweep["q75"], color=COLORS["x"], alpha=0.2,
                    label="middle half of the trials")
    ax.semilogy(t, sweep["median"], "o-", color=COLORS["x"], ms=3,
                label=f"median of {sweep['trials']} trials")
    if current is not None and np.isfinite(current["center_error"]):
        ax.plot(current["tilt"], current["center_error"], "*", color=COLORS["points"], ms=14,
                mec="k", label=f"this view: {current['center_error']:.1f} px", zorder=5)
    from matplotlib.ticker import FuncFormatter, NullFormatter

    # plain tick labels, none on the minor ticks: mathtext labels cost redraw time
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("camera tilt (deg)")
    ax.set_ylabel("centre error (px)")
    ax.set_title(f"centre error, {sweep['noise_px']:g} px noise on the end points")
    ax.legend(loc="upper center", fontsize=8)
    return ax


def plot_tilted_view(ax, view, frame=(512.0, 512.0), max_extent=6000.0, sweep=None,
                     round_limits=False):
    r"""The vanishing triangle of a :func:`tilted_view` with the true and estimated centre.

    Drawn in square-pixel coordinates :math:`(x_{im}, \alpha y_{im})` (see
    :func:`plot_orthocenter_triangle`) together with the image frame.  A vertex farther than
    ``max_extent`` px from the centre is left off the plot and marked by an arrow that gives its
    pixel coordinates.

    Parameters
    ----------
    ax : Axes
    view : dict
        From :func:`tilted_view`.
    frame : (2,) array_like
        Image size in pixels.
    max_extent : float
    sweep : dict, optional
        A :func:`tilt_sweep`; its median error at the view's tilt (interpolated) is added to
        the title, so one noisy draw is seen against the typical one.
    round_limits : bool
        Widen the square view to a round side (1, 1.5, 2, 3, 5 or 7.5 times a power of ten)
        with its corner on a tenth of it: the limits then stay the same over several slider
        moves, which lets a :class:`calibkit.plotting.LiveFigure` keep its frame (one new
        frame in about seven moves of the notebook 04 widget).

    Returns
    -------
    ax
    """
    cam = view["camera"]
    typical = ""
    if sweep is not None:
        median = float(np.interp(view["tilt"], sweep["tilt"], sweep["median"]))
        typical = f"\n(median of {sweep['trials']} draws at this tilt: {median:.0f} px)"
    a = cam.aspect_ratio
    if view["vanishing_points"] is None:
        _frame(ax, frame, a)
        ax.text(0.5, 0.5, view["message"], transform=ax.transAxes, ha="center", va="center",
                wrap=True, fontsize=9)
        ax.set_title(f"tilt {view['tilt']:.1f}°: no triangle{typical}")
        return ax
    V = _stretch(view["vanishing_points"], a)
    c = _stretch(cam.center, a)
    xlim, ylim = image_view_limits(np.vstack([V, c]), (frame[0], a * frame[1]),
                                   max_extent=max_extent, center=c, square=True)
    if round_limits:
        xlim, ylim = _round_square_view(xlim, ylim)
    plot_orthocenter_triangle(ax, view["vanishing_points"], center=cam.center, aspect_ratio=a,
                              frame=frame, limits=(xlim, ylim), legend=False, plain=True)
    names = [f"{_VNAMES[i]} at ({p[0]:.0f}, {p[1]:.0f}) px"
             for i, p in enumerate(view["vanishing_points"])]
    _mark_outside(ax, V, names, xlim, ylim)
    ax.set_title(f"tilt {view['tilt']:.1f}°: this draw's centre error "
                 f"{view['center_error']:.1f} px{typical}")
    ax.legend(loc="lower left", fontsize=8)   # the upper left is where v2 sits at mid tilts
    return ax
