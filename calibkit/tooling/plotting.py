r"""Drawing helpers shared by the course notebooks.

One style for every figure (:func:`use_style`), the virtual cube and camera in 3D
(:func:`draw_cube_3d`, Figure 1 of the chapter), the image the camera sees (:func:`draw_image`,
Figure 7), image line segments (:func:`draw_segments`, Figure 3) and singular value spectra
(:func:`plot_singular_values`, §2.2).

Every function draws into a matplotlib ``Axes`` that the caller made and returns it, so a
notebook decides the layout and ends the cell with ``plt.show()``.  Nothing here prints.
A widget draws into a :class:`LiveFigure` instead, which redraws only what a slider changes.

Conventions
-----------
World points are in mm, image points in pixels, rows are points (see
:mod:`calibkit.chapter.camera`).
Images are drawn the way a screen shows them: x to the right, y *down*, the frame
``0..width x 0..height`` with the origin in the top-left corner.  A camera stores no image
size, so by default the frame is ``(2 o_x, 2 o_y)``, twice the image centre (512 x 512 for
:func:`calibkit.chapter_camera`).

This is the library's one figure layer: besides the drawing helpers it holds the figures of
the Monte Carlo studies (:mod:`calibkit.beyond.experiments`: ``plot_error_histograms``,
``plot_study_figure``, ``plot_sweep``, ``plot_tolerance_grid``, ``plot_condition_vs_units``)
and of notebooks 03-04's studies (:mod:`calibkit.beyond.studies`: ``plot_center_shift_*``,
``plot_vanishing_lines``, ``plot_orthocenter_triangle``, ``plot_aspect_ratio_sweep``,
``plot_refinement_history``, ``plot_tilt_sweep``, ``plot_tilted_view``).  The modules of
methods and experiments draw nothing and import no matplotlib.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..beyond.experiments import LABELS, UNITS, UNITS_OF_LENGTH, MonteCarloResult, Sweep
from ..beyond.studies import _LABELS, _PLAIN, _VNAMES, FAMILIES, SHIFT_PARAMETERS, altitudes

#: The course palette: one colour per role, used by every helper. Okabe and Ito's colours, which
#: stay apart for colour-blind readers (``tests/test_site.py`` checks them, and
#: Figure 7, under a simulated deuteranopia).
COLORS = {
    "x": "#0072b2",        # blue: world X axis, the chessboard on the face X_w = 0, X-segments
    "y": "#d55e00",        # vermillion: world Y axis, the face Y_w = 0, Y-segments
    "z": "#009e73",        # bluish green: world Z axis, the top face, Z-segments
    "points": "#e69f00",   # orange: control points
    "measured": "#cc79a7",  # reddish purple: measured (noisy) image points
    "camera": "#444444",   # camera centre and frustum
    "edges": "#333333",    # the cube's edges
    "squares": "#111111",  # black squares of the chessboards
    "frame": "#888888",    # the image frame
    "accent": "#6b4226",   # dark brown
}

#: Colour of each face's chessboard and control points.
FACE_COLORS = {"x": COLORS["x"], "y": COLORS["y"], "z": COLORS["z"]}

#: The line colours, in order (Okabe and Ito's, then sky blue and black).
_CYCLE = ["#0072b2", "#d55e00", "#009e73", "#e69f00", "#cc79a7", "#56b4e9", "#000000"]

_STYLE = {
    "figure.figsize": (7.0, 4.5),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "figure.autolayout": False,
    "figure.constrained_layout.use": True,
    "font.size": 11,
    "axes.titlesize": 12,
    # A fixed title height: with the default (None) matplotlib measures every tick label of
    # every axes to place each title, which costs a four-panel widget ~0.1 s per redraw.
    "axes.titley": 1.0,
    "axes.labelsize": 11,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linestyle": "-",
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.6,
    "lines.markersize": 5,
    "image.cmap": "viridis",
    "legend.frameon": True,
    "legend.framealpha": 0.85,
}


def use_style():
    """Set the course's matplotlib style (size, fonts, grid, colours).

    Call it once in a notebook's first cell.  It changes ``matplotlib.rcParams`` only, prints
    nothing and returns None; calling it again is harmless.
    """
    import matplotlib as mpl
    from cycler import cycler

    mpl.rcParams.update(_STYLE)
    mpl.rcParams["axes.prop_cycle"] = cycler(color=_CYCLE)


#: Tick spacings of a :class:`LiveFigure`'s linear axes, times a power of ten (matplotlib's own).
_TICK_STEPS = [1, 2, 2.5, 5, 10]


class LiveFigure:
    """A widget's figure that keeps its frame drawn and redraws only what a slider changes.

    A slider move has 0.2 s for everything, and a plain matplotlib figure spends most of it
    on things that do not change:

    - the frame: axes, ticks, tick labels, axis labels, each a text that Agg renders glyph
      by glyph.  A ``LiveFigure`` keeps a picture of it (matplotlib's *blitting*), and
      :meth:`show` draws only the content, the artists that the plotting code added since the
      last show (bars, lines, images, texts, titles, legends), on top of that picture.  The
      picture is taken again whenever the frame changes: axes limits, scales, positions,
      axis labels or tick labels (only these are compared: a change to the axes of another
      kind, such as ``tick_params`` or the grid, belongs in the constructor's caller, before
      the first show).  The last :attr:`KEPT_FRAMES` pictures are kept, so that a
      slider moved back and forth between two ranges does not draw the frame at every move;
    - the layout: constrained layout measures every label before each draw, and the inline
      backend saves figures with ``bbox_inches="tight"``, which draws them twice.  Here the
      margins are fixed (``margins = (left, right, bottom, top)`` in figure fractions, which
      must leave room for every label) and the PNG is the figure's own frame;
    - ticks: linear axes get at most seven, at the usual round steps (a log scale brings its
      own locator).

    A widget callback uses it as it would a fresh figure::

        live = LiveFigure(1, 3, figsize=(10, 3.4))

        def show(dx=0.0):
            draw_something(live.axes, dx)       # sets limits and labels, adds the data
            live.show()                          # displays the PNG; the data are taken off

    After a show the content is removed, the titles are emptied, and the colour cycle and
    autoscaling start again, so that the next call starts from the empty frame; settings of
    the axes themselves (limits, labels, aspect) stay until they are set again.  The axes are
    drawn below the content (``set_axisbelow(True)``), as blitting draws them, so the picture
    equals a full draw of the same figure.  The figure is not known to pyplot: ``plt.show()``
    and the inline backend never show it; only :meth:`show` does.

    Parameters
    ----------
    nrows, ncols : int
        The grid of axes, as for ``plt.subplots``.
    figsize : (float, float)
        Inches; the PNG is ``figsize x rcParams["figure.dpi"]`` pixels.
    margins : (left, right, bottom, top)
        Figure fractions of the subplot area (``wspace``, ``hspace`` are 0.3 and 0.35; change
        them with ``live.figure.subplots_adjust``).
    **kwargs
        To ``Figure.subplots`` (``squeeze``, ``sharex``, ...).

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    axes : Axes or ndarray of Axes
        As ``plt.subplots`` returns them.
    frames_drawn : int
        How many times the frame was drawn (once, if the slider never changes it).
    """

    #: Frame pictures kept (each ``width x height x 4`` bytes).
    KEPT_FRAMES = 8

    def __init__(self, nrows=1, ncols=1, figsize=(5.5, 5.0),
                 margins=(0.13, 0.97, 0.1, 0.92), **kwargs):
        import matplotlib as mpl
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.ticker import MaxNLocator

        self.figure = Figure(figsize=figsize, dpi=mpl.rcParams["figure.dpi"], layout="none")
        FigureCanvasAgg(self.figure)
        self.axes = self.figure.subplots(nrows, ncols, **kwargs)
        for ax in self.figure.axes:
            ax.xaxis.set_major_locator(MaxNLocator(6, steps=_TICK_STEPS))
            ax.yaxis.set_major_locator(MaxNLocator(6, steps=_TICK_STEPS))
            ax.set_axisbelow(True)
        left, right, bottom, top = margins
        self.figure.subplots_adjust(left=left, right=right, bottom=bottom, top=top, wspace=0.3,
                                    hspace=0.35)
        self.frames_drawn = 0
        self._frames = {}           # frame key -> saved region, oldest first

    def _content(self):
        """The artists drawn over the frame, per axes and then the figure's own."""
        fig = self.figure
        content = []
        for ax in fig.axes:
            frame = {ax.patch, ax.xaxis, ax.yaxis, *ax.spines.values()}
            content.append((ax, [a for a in ax.get_children() if a not in frame]))
        content.append((None, [a for a in fig.get_children()
                               if a is not fig.patch and a not in fig.axes]))
        return content

    def _drawn_over_frame(self, content):
        """The content and the spines: Agg's strokes cannot be drawn twice on the same pixels."""
        return [(ax, artists + ([*ax.spines.values()] if ax is not None else []))
                for ax, artists in content]

    def _frame_key(self):
        """Everything the frame's picture depends on."""
        key = [tuple(self.figure.get_size_inches()), self.figure.dpi]
        for ax in self.figure.axes:
            key += [ax.get_position().bounds, ax.axison, ax.get_xlim(), ax.get_ylim(),
                    ax.get_xscale(), ax.get_yscale(), ax.get_xlabel(), ax.get_ylabel()]
            for axis in (ax.xaxis, ax.yaxis):
                locs = axis.get_majorticklocs()
                key += [tuple(locs), tuple(axis.get_major_formatter().format_ticks(locs))]
        return tuple(key)

    def render(self):
        """The figure as an (height, width, 4) RGBA array, content drawn over the frame.

        The array is a view of the canvas: copy it to keep it past the next draw.
        """
        canvas = self.figure.canvas
        over = self._drawn_over_frame(self._content())
        key = self._frame_key()
        if key in self._frames:
            self._frames[key] = self._frames.pop(key)      # now the newest
        else:
            visible = [(a, a.get_visible()) for _, artists in over for a in artists]
            for a, _ in visible:
                a.set_visible(False)
            canvas.draw()
            for a, v in visible:
                a.set_visible(v)
            self._frames[key] = canvas.copy_from_bbox(self.figure.bbox)
            self.frames_drawn += 1
            while len(self._frames) > self.KEPT_FRAMES:
                del self._frames[next(iter(self._frames))]
        canvas.restore_region(self._frames[key])
        renderer = canvas.get_renderer()
        for ax, artists in over:
            if ax is not None:
                ax._update_title_position(renderer)   # as Axes.draw does before drawing
            for a in sorted(artists, key=lambda a: a.get_zorder()):   # Axes.draw's order
                a.draw(renderer)
        return np.asarray(canvas.buffer_rgba())

    def png(self):
        """The figure as PNG bytes; then the content is removed for the next call."""
        import io

        from PIL import Image

        rgba = self.render()
        buffer = io.BytesIO()
        # compress_level 1: half the encoding time of PIL's default 6, 5-15 % more bytes
        Image.fromarray(rgba).save(buffer, format="png", compress_level=1)
        self.clear()
        return buffer.getvalue()

    def show(self):
        """Display the figure in the notebook (in a widget's output, if called there)."""
        from IPython.display import Image, display

        display(Image(data=self.png(), format="png"))

    def clear(self):
        """Take the content off, empty the titles, restart the colour cycle and autoscaling."""
        from matplotlib.transforms import Bbox

        titles = set()
        for ax in self.figure.axes:
            titles |= {ax.title, ax._left_title, ax._right_title}
        titles |= {self.figure._suptitle, self.figure._supxlabel, self.figure._supylabel}
        for ax, artists in self._content():
            for a in artists:
                if a in titles:
                    a.set_text("")
                else:
                    a.remove()
            if ax is not None:
                ax.containers.clear()
                ax.dataLim.set(Bbox.null())
                ax.ignore_existing_data_limits = True
                ax.set_autoscale_on(True)
                ax.set_prop_cycle(None)            # the next line is C0 again


def round_up(value, steps=(1, 2, 5)):
    """The smallest ``step x 10^k`` (``k`` an integer) that is at least ``value`` > 0.

    ``steps`` lie in [1, 10).

    A widget's axis range rounded up this way stays the same over many slider moves, so that
    a :class:`LiveFigure` keeps its frame, and the reader a fixed scale to compare with.
    """
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"round_up needs a positive finite value; got {value}")
    exponent = np.floor(np.log10(value))
    for k in (exponent - 1, exponent):           # k - 1: log10 may round up at a power of ten
        for step in sorted(steps):
            if step * 10.0 ** k >= value * (1 - 1e-12):
                return float(step * 10.0 ** k)
    return float(10.0 ** (exponent + 1))


_SUPERSCRIPTS = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076"
                              "\u2077\u2078\u2079")


def power_of_ten_formatter():
    """Tick labels ``10⁻³, 10⁰, 10³`` for a log axis, in plain Unicode text.

    matplotlib's default log labels are mathtext, which it parses on every draw: on a widget's
    log-log plot that is about a third of the redraw.  Ticks that are not powers of ten get no
    label.

    Returns
    -------
    matplotlib.ticker.FuncFormatter
    """
    from matplotlib.ticker import FuncFormatter

    def label(value, _pos=None):
        if not (np.isfinite(value) and value > 0):
            return ""
        exponent = int(np.round(np.log10(value)))
        if not np.isclose(value, 10.0 ** exponent, rtol=1e-9, atol=0.0):
            return ""
        return "10" + str(exponent).translate(_SUPERSCRIPTS)

    return FuncFormatter(label)


# -- helpers ----------------------------------------------------------------------------------

def image_size(camera, size=None):
    """Image frame ``(width, height)`` in pixels: ``size`` or, by default, twice the centre."""
    if size is not None:
        w, h = (float(v) for v in size)
    else:
        w, h = 2.0 * camera.ox, 2.0 * camera.oy
    if not (w > 0 and h > 0):
        raise ValueError(f"image size must be positive; got ({w}, {h})")
    return w, h


def frustum_corners(camera, depth, size=None):
    """World coordinates of the four image corners back-projected to depth ``depth`` (mm).

    Inverts eq. (1): the pixel ``(u, v)`` at depth ``Z`` is the camera point
    ``X = -(u - o_x) Z / f_x``, ``Y = -(v - o_y) Z / f_y``.  Corners in the order top-left,
    top-right, bottom-right, bottom-left of the image.

    Returns
    -------
    (4, 3) ndarray
    """
    w, h = image_size(camera, size)
    uv = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
    Z = float(depth)
    P = np.column_stack([-(uv[:, 0] - camera.ox) * Z / camera.fx,
                         -(uv[:, 1] - camera.oy) * Z / camera.fy,
                         np.full(4, Z)])
    return (P - camera.T) @ camera.R          # R^T (P - T), row-wise


def _set_equal_3d(ax, points, pad=0.05):
    """Equal scale on the three axes of a 3D ``ax`` around ``points`` (N, 3)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = (lo + hi) / 2
    half = (hi - lo).max() / 2 * (1 + pad)
    if half == 0:
        half = 1.0
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1, 1, 1))


def _check_3d(ax):
    if getattr(ax, "name", "") != "3d":
        raise ValueError("ax must be a 3D axes: make it with "
                         "fig.add_subplot(projection='3d') or plt.subplots("
                         "subplot_kw={'projection': '3d'})")


# -- 3D ---------------------------------------------------------------------------------------

def draw_camera_3d(ax, camera, *, depth=None, axis_length=None, size=None, color=None,
                   label="camera"):
    """Draw a camera in a 3D axes: its centre, its X, Y, Z axes and a small viewing frustum.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
    camera : calibkit.Camera
    depth : float, optional
        Depth (mm) of the frustum's far rectangle; defaults to a quarter of the distance from
        the camera to the world origin (at least 100 mm).
    axis_length : float, optional
        Length of the drawn camera axes (mm); defaults to ``0.6 * depth``.
    size : (2,) optional
        Image size in pixels (default: twice the centre).
    color : optional
        Colour of the centre and frustum.
    label : str or None
        Text next to the centre.

    Returns
    -------
    list of numpy arrays
        The points drawn, (M, 3), for setting limits.
    """
    _check_3d(ax)
    color = COLORS["camera"] if color is None else color
    c = camera.position
    if depth is None:
        depth = max(0.25 * float(np.linalg.norm(c)), 100.0)
    axis_length = 0.6 * depth if axis_length is None else float(axis_length)
    far = frustum_corners(camera, depth, size)
    ax.scatter(*c, color=color, s=30, depthshade=False)
    for p in far:
        ax.plot(*np.vstack([c, p]).T, color=color, lw=0.9)
    loop = np.vstack([far, far[:1]])
    ax.plot(*loop.T, color=color, lw=1.2)
    # a small mark on the top edge, so the image's "up" is visible
    top = (far[0] + far[1]) / 2
    ax.plot(*np.vstack([top, top + 0.15 * (top - (far[2] + far[3]) / 2)]).T, color=color,
            lw=1.2)
    names = ("X_c", "Y_c", "Z_c")
    for k, key in enumerate(("x", "y", "z")):
        end = c + axis_length * camera.R[k]
        ax.plot(*np.vstack([c, end]).T, color=COLORS[key], lw=2.0)
        ax.text(*end, f"${names[k]}$", color=COLORS[key], fontsize=9)
    if label:
        ax.text(*c, f"  {label}", color=color, fontsize=9)
    ends = [c + axis_length * camera.R[k] for k in range(3)]
    return [c[None], far, np.array(ends)]


def draw_cube_3d(ax, target, camera=None, *, show_squares=True, show_points=True,
                 show_axes=True, show_faces=False, frustum_depth=None, size=None, elev=22.0,
                 azim=None, title=None, labels=True):
    """The calibration cube in 3D (the chapter's Figure 1), optionally with the camera.

    Draws the cube's twelve edges, the black squares of the chessboards as filled polygons,
    the control points (coloured by face), the world axes at the origin and, when ``camera``
    is given, the camera's centre, axes and a small viewing frustum (see
    :func:`draw_camera_3d`).  The three axes get the same scale, so the cube looks like a cube.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        Make it with ``fig.add_subplot(projection="3d")``.
    target : calibkit.Target
    camera : calibkit.Camera, optional
    show_squares, show_points, show_axes, show_faces : bool
        What to draw; ``show_faces`` shades the faces that carry a board.
    frustum_depth : float, optional
        Passed to :func:`draw_camera_3d` as ``depth``.
    size : (2,) optional
        Image size for the frustum.
    elev, azim : float
        Viewing angles in degrees (``ax.view_init``).  By default ``azim`` is -125 (looking at
        the two chessboard faces, as in Figure 1), or -160 with a camera, so that the camera
        and the cube do not hide each other.
    title : str, optional
    labels : bool
        Label the axes ``X_w (mm)`` etc.

    Returns
    -------
    ax
    """
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    _check_3d(ax)
    s = target.size
    extent = [target.corners]
    ax.add_collection3d(Line3DCollection(target.edges, colors=COLORS["edges"], linewidths=1.2))
    faces = list(dict.fromkeys(np.asarray(target.face).tolist()))
    if show_faces:
        quads = {"x": [[0, 0, 0], [0, s, 0], [0, s, s], [0, 0, s]],
                 "y": [[0, 0, 0], [s, 0, 0], [s, 0, s], [0, 0, s]],
                 "z": [[0, 0, s], [s, 0, s], [s, s, s], [0, s, s]]}
        polys = [quads[f] for f in faces if f in quads]
        ax.add_collection3d(Poly3DCollection(polys, facecolors="#f2efe6", edgecolors="none",
                                             alpha=0.3))
    if show_squares and len(target.squares):
        ax.add_collection3d(Poly3DCollection(target.squares, facecolors=COLORS["squares"],
                                             edgecolors=COLORS["squares"], linewidths=0.3))
    if show_points and len(target.points):
        face = np.asarray(target.face)
        for f in faces:
            p = target.points[face == f]
            ax.scatter(p[:, 0], p[:, 1], p[:, 2], color=FACE_COLORS.get(f, COLORS["points"]),
                       edgecolors="white", linewidths=0.6, s=30, depthshade=False,
                       label=f"control points on face {f.upper()}", zorder=5)
    if show_axes:
        L = 0.35 * s
        for k, name in enumerate(("X_w", "Y_w", "Z_w")):
            tip = np.zeros(3)
            tip[k] = s + L
            ax.plot(*np.vstack([np.zeros(3), tip]).T, color=COLORS["xyz"[k]], lw=1.8)
            ax.text(*tip, f" ${name}$", color=COLORS["xyz"[k]], fontsize=10)
        ax.scatter(0, 0, 0, color="k", s=12, depthshade=False)
        ax.text(0, 0, 0, "  O", fontsize=9)
        extent.append(np.eye(3) * (s + L))
    if camera is not None:
        extent.extend(draw_camera_3d(ax, camera, depth=frustum_depth, size=size))
    _set_equal_3d(ax, np.vstack(extent))
    if azim is None:
        azim = -125.0 if camera is None else -160.0
    ax.view_init(elev=elev, azim=azim)
    if labels:
        ax.set_xlabel("$X_w$ (mm)")
        ax.set_ylabel("$Y_w$ (mm)")
        ax.set_zlabel("$Z_w$ (mm)")
    if title:
        ax.set_title(title)
    return ax


# -- 2D ---------------------------------------------------------------------------------------

def setup_image_axes(ax, camera=None, *, size=None, title=None, show_center=True):
    """Make ``ax`` an image frame: 0..width by 0..height, y down, equal scale, px labels."""
    if camera is None and size is None:
        raise ValueError("setup_image_axes needs a camera or an image size")
    w, h = image_size(camera, size) if size is None else (float(size[0]), float(size[1]))
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)                       # y grows downwards, as in an image
    ax.set_aspect("equal")
    ax.set_xlabel("$x_{im}$ (px)")
    ax.set_ylabel("$y_{im}$ (px)")
    ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color=COLORS["frame"], lw=1.0)
    if show_center and camera is not None:
        ax.plot(camera.ox, camera.oy, marker="+", color=COLORS["accent"], ms=10, mew=1.5,
                ls="none", label="image centre $(o_x, o_y)$")
    if title:
        ax.set_title(title)
    return ax


def behind_message(camera, target, points=None):
    """None if the whole cube (and ``points``) is in front of the camera, else a message.

    The cube is convex, so it is in front when its eight corners are (``Z > 0``).
    """
    pts = [target.corners, target.points]
    if points is not None:
        pts.append(np.asarray(points, dtype=float).reshape(-1, 3))
    Z = camera.depths(np.vstack(pts))
    n_behind = int(np.count_nonzero(Z[:8] <= 0))
    n_points = int(np.count_nonzero(Z[8:] <= 0))
    if n_behind == 0 and n_points == 0:
        return None
    return (f"Part of the cube is behind the camera (Z <= 0):\n"
            f"{n_behind} of 8 cube corners and {n_points} of {Z.size - 8} control points.\n"
            f"They have no image; turn or move the camera back.")


def draw_image(ax, camera, target, points=None, *, size=None, show_squares=True,
               show_points=True, show_edges=True, show_center=True, title=None, legend=True,
               point_labels=False):
    """The image of the cube as the camera sees it (the chapter's Figure 7).

    The frame ``0..width x 0..height`` with y pointing down, the cube's edges, the black
    chessboard squares filled, the control points marked (coloured by face) and the image
    centre.  If part of the cube lies behind the camera (``Z <= 0``, where eq. (1) gives no
    image) nothing is projected and a message is written in the frame instead.

    Parameters
    ----------
    ax : matplotlib Axes (2D)
    camera : calibkit.Camera
    target : calibkit.Target
    points : (N, 2) array_like, optional
        Image points to mark *instead of* the exact projections of ``target.points``, e.g.
        noisy measurements; drawn in the "measured" colour.
    size : (2,) optional
        Image size in pixels; default twice the image centre.
    show_squares, show_points, show_edges, show_center, legend, point_labels : bool
        ``point_labels`` numbers the control points.
    title : str, optional

    Returns
    -------
    ax
    """
    from matplotlib.collections import LineCollection, PolyCollection

    w, h = image_size(camera, size)
    setup_image_axes(ax, camera, size=(w, h), title=title, show_center=show_center)
    message = behind_message(camera, target)
    if message is not None:
        ax.text(w / 2, h / 2, message, ha="center", va="center", fontsize=10,
                color=COLORS["y"],
                bbox=dict(boxstyle="round", facecolor="white", edgecolor=COLORS["y"]))
        return ax
    if show_edges:
        e = camera.project(target.edges.reshape(-1, 3)).reshape(-1, 2, 2)
        ax.add_collection(LineCollection(e, colors=COLORS["edges"], linewidths=1.0))
    if show_squares and len(target.squares):
        q = camera.project(target.squares.reshape(-1, 3)).reshape(-1, 4, 2)
        ax.add_collection(PolyCollection(q, facecolors=COLORS["squares"],
                                         edgecolors=COLORS["squares"], linewidths=0.3,
                                         alpha=0.85))
    if show_points:
        face = np.asarray(target.face)
        if points is None:
            xy = camera.project(target.points)
            for f in dict.fromkeys(face.tolist()):
                p = xy[face == f]
                ax.plot(p[:, 0], p[:, 1], "o", color=FACE_COLORS.get(f, COLORS["points"]),
                        mec="white", mew=0.6, ms=5, label=f"control points, face {f.upper()}")
        else:
            xy = np.asarray(points, dtype=float).reshape(-1, 2)
            ax.plot(xy[:, 0], xy[:, 1], "o", color=COLORS["measured"], mec="white", mew=0.6,
                    ms=5, label="measured points")
        if point_labels:
            for i, (x, y) in enumerate(xy):
                ax.annotate(str(i), (x, y), xytext=(3, -3), textcoords="offset points",
                            fontsize=7)
    if legend:
        ax.legend(loc="lower right")
    return ax


def draw_segments(ax, segments, *, color=None, extend=0.0, label=None, lw=1.4, **kwargs):
    """Draw image line segments, optionally extended along their lines (Figure 3).

    Parameters
    ----------
    ax : matplotlib Axes (2D)
    segments : (K, 2, 2) array_like
        Pairs of end points ``(x, y)`` in pixels, e.g. from :func:`calibkit.image_segments`.
    color : optional
    extend : float
        Lengthen each segment by this multiple of its own length at *both* ends, drawn dashed
        and thin: with a large value the lines reach their vanishing point.
    label : str, optional
        Legend label (given once for the whole family).
    lw : float
        Line width of the segments.
    **kwargs
        Passed to the ``LineCollection`` of the segments.

    Returns
    -------
    ax
    """
    from matplotlib.collections import LineCollection

    seg = np.asarray(segments, dtype=float)
    if seg.ndim != 3 or seg.shape[1:] != (2, 2):
        raise ValueError(f"segments must have shape (K, 2, 2), a pair of end points (x, y) per "
                         f"segment; got shape {seg.shape}")
    color = COLORS["accent"] if color is None else color
    ax.add_collection(LineCollection(seg, colors=color, linewidths=lw, label=label, **kwargs))
    if extend:
        d = seg[:, 1] - seg[:, 0]
        longer = np.stack([seg[:, 0] - extend * d, seg[:, 1] + extend * d], axis=1)
        ax.add_collection(LineCollection(longer, colors=color, linewidths=0.6,
                                         linestyles="--", alpha=0.7))
    ax.autoscale_view()
    return ax


def plot_singular_values(ax, s, *, label=None, floor=None, marker="o", color=None,
                         annotate=False, title=None, plain_ticks=False):
    r"""Singular values :math:`\sigma_1 \ge \dots \ge \sigma_n` against their index, log scale.

    Exact zeros (and values below ``floor``) cannot be shown on a log axis; they are drawn at
    ``floor`` with an open marker pointing down, so a rank deficiency stays visible.

    Parameters
    ----------
    ax : matplotlib Axes
    s : (n,) array_like
        Singular values (any order; they are sorted decreasingly).
    label : str, optional
    floor : float, optional
        Smallest value shown; default :math:`10^{-16} \sigma_1`.
    marker, color : optional
    annotate : bool
        Write the values (3 significant digits) next to the markers; "≈ 0" for those below
        ``floor``, whose digits are rounding noise.
    title : str, optional
    plain_ticks : bool
        Label the log axis ``1e-08`` instead of :math:`10^{-8}`: mathtext tick labels cost a
        widget redraw about 40 ms.

    Returns
    -------
    ax
    """
    s = np.sort(np.abs(np.asarray(s, dtype=float).ravel()))[::-1]
    if s.size == 0:
        raise ValueError("s must hold at least one singular value")
    if not np.all(np.isfinite(s)):
        raise ValueError("s contains non-finite values (NaN or inf)")
    top = s[0] if s[0] > 0 else 1.0
    floor = 1e-16 * top if floor is None else float(floor)
    i = np.arange(1, s.size + 1)
    low = s < floor
    shown = np.where(low, floor, s)
    lines = ax.semilogy(i, shown, marker=marker, color=color, label=label, lw=1.2, ms=6)
    c = lines[0].get_color()
    if np.any(low):
        ax.plot(i[low], shown[low], "v", mfc="white", mec=c, ms=9, ls="none")
    if annotate:
        for k, v, is_low in zip(i, s, low, strict=True):
            text = "≈ 0" if is_low else f"{v:.3g}"      # below the floor: rounding noise
            ax.annotate(text, (k, max(v, floor)), xytext=(4, 4),
                        textcoords="offset points", fontsize=8, color=c)
    ax.set_xticks(i)
    if plain_ticks:
        from matplotlib.ticker import LogFormatter

        ax.yaxis.set_major_formatter(LogFormatter())
    ax.set_xlabel("index $i$")
    ax.set_ylabel(r"singular value $\sigma_i$")
    if title:
        ax.set_title(title)
    return ax


def draw_vanishing_triangle(ax, segments, vanishing_points, *, center=None, camera=None,
                            size=None, aspect_ratio=1.0, title=None, legend=True):
    r"""Three families of image segments, their vanishing points, triangle and altitudes.

    The chapter's Figures 3 and 4: each family of parallel cube edges is drawn with dashed
    extensions to its vanishing point; the three vanishing points form a triangle whose
    altitudes meet in the orthocenter, the estimate of the image centre (§2.5.2).  With an
    ``aspect_ratio`` other than 1 the altitudes are those of the triangle in the stretched
    coordinates :math:`(x, \alpha y)` (Figure 6), mapped back to pixels.

    Parameters
    ----------
    ax : matplotlib Axes (2D)
    segments : sequence of three (K_i, 2, 2) arrays
        Image segments of the X, Y and Z families, in pixels.
    vanishing_points : (3, 2) array_like
        Their vanishing points, in the same order.
    center : (2,) array_like, optional
        A centre to mark (e.g. the estimate the calibration used).
    camera : calibkit.Camera, optional
        Draws the image frame and marks the camera's true centre.
    size : (2,) optional
        Image size in pixels, for the frame (default twice the camera's centre).
    aspect_ratio : float
        The assumed :math:`\alpha` of the orthocenter construction.
    title : str, optional
    legend : bool

    Returns
    -------
    (2,) ndarray
        The centre estimate: the orthocenter, in pixels.
    """
    from ..chapter.vanishing import image_center_from_vanishing_points

    V = np.asarray(vanishing_points, dtype=float)
    if V.shape != (3, 2):
        raise ValueError(f"vanishing_points must have shape (3, 2); got {V.shape}")
    if len(segments) != 3:
        raise ValueError(f"segments must hold three families (X, Y, Z); got {len(segments)}")
    a = float(aspect_ratio)
    estimate = image_center_from_vanishing_points(*V, aspect_ratio=a)
    keys = ("x", "y", "z")
    for k, (family, vp) in enumerate(zip(segments, V, strict=True)):
        seg = np.asarray(family, dtype=float)
        draw_segments(ax, seg, color=COLORS[keys[k]], lw=1.4,
                      label=f"{keys[k].upper()}-edges, vanishing point $v_{k + 1}$")
        ends = seg.reshape(-1, 2)
        rays = np.stack([ends, np.broadcast_to(vp, ends.shape)], axis=1)
        from matplotlib.collections import LineCollection

        ax.add_collection(LineCollection(rays, colors=COLORS[keys[k]], linewidths=0.5,
                                         linestyles="--", alpha=0.5))
        ax.plot(*vp, "o", color=COLORS[keys[k]], ms=8, mec="black")
        ax.annotate(f"$v_{k + 1}$", vp, xytext=(6, 6), textcoords="offset points")
    loop = np.vstack([V, V[:1]])
    ax.plot(loop[:, 0], loop[:, 1], "-", color=COLORS["camera"], lw=1.2, label="triangle")
    S = V * [1.0, a]                                   # stretched coordinates
    for i in range(3):
        p, q = S[(i + 1) % 3], S[(i + 2) % 3]
        d = q - p
        foot = p + d * ((S[i] - p) @ d) / (d @ d)
        line = np.vstack([S[i], foot]) / [1.0, a]
        ax.plot(line[:, 0], line[:, 1], ":", color=COLORS["accent"], lw=1.2,
                label="altitudes" if i == 0 else None)
    ax.plot(*estimate, "*", color=COLORS["accent"], ms=14, mec="black",
            label=f"orthocenter ({estimate[0]:.1f}, {estimate[1]:.1f})")
    pts = [V, estimate[None]]
    if camera is not None:
        w, h = image_size(camera, size)
        ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color=COLORS["frame"], lw=1.0,
                label="image frame")
        ax.plot(camera.ox, camera.oy, "+", color="black", ms=12, mew=2,
                label=f"true centre ({camera.ox:.0f}, {camera.oy:.0f})")
        pts.append(np.array([[0.0, 0.0], [w, h]]))
    if center is not None:
        c = np.asarray(center, dtype=float)
        ax.plot(*c, "x", color=COLORS["measured"], ms=10, mew=2,
                label=f"centre used ({c[0]:.1f}, {c[1]:.1f})")
        pts.append(c[None])
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.08 * (hi - lo).max()
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(hi[1] + pad, lo[1] - pad)              # y down, as in an image
    ax.set_aspect("equal")
    ax.set_xlabel("$x_{im}$ (px)")
    ax.set_ylabel("$y_{im}$ (px)")
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(loc="best", fontsize=8)
    return estimate


def plot_corner_errors(run, window=(110, 410, 170, 420), magnify=300, live=None):
    """The figure of notebook 09's widget: corner error vectors on the image, and their scatter.

    Parameters
    ----------
    run : calibkit.CornerExperiment
        The result of :func:`calibkit.corner_error_experiment`.
    window : (x0, x1, y0, y1)
        Part of the image shown (pixels); only the boards' part keeps the redraw fast.
    magnify : float
        Scale of the error vectors drawn on the image.
    live : LiveFigure, optional
        A ``LiveFigure(1, 2, figsize=(10, 4.4))`` to draw into (a widget's), instead of a new
        figure.  The scatter's range is a round number (:func:`round_up`), so that it stays
        the same over many slider moves.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Circle

    ok = np.isfinite(run.refined[:, 0])
    if live is None:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), layout="none")
    else:
        fig, axes = live.figure, np.ravel(live.axes)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.9)
    x0, x1, y0, y1 = window
    axes[0].imshow(run.image[y0:y1 + 1, x0:x1 + 1], cmap="gray", vmin=0, vmax=255,
                   extent=(x0 - 0.5, x1 + 0.5, y1 + 0.5, y0 - 0.5), interpolation="nearest")
    axes[0].quiver(*run.truth[ok].T, *run.errors[ok].T, angles="xy", scale_units="xy",
                   scale=1 / magnify, color="c", width=0.006)
    axes[0].set(xlim=(x0 - 0.5, x1 + 0.5), ylim=(y1 + 0.5, y0 - 0.5), xlabel="x (px)",
                ylabel="y (px)", title=f"Corner errors, magnified {magnify:g} times")
    axes[0].grid(False)
    axes[1].plot(*run.errors[ok].T, "o", ms=5)
    axes[1].add_patch(Circle((0, 0), run.rms, fill=False, ec="r"))
    lim = max(0.05, 1.3 * np.abs(run.errors[ok]).max())
    lim = lim if live is None else round_up(lim)
    axes[1].set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", xlabel="dx (px)",
                ylabel="dy (px)",
                title=f"RMS {run.rms:.3f} px (red circle); fx {100 * run.focal_errors['fx']:+.2f} "
                      f"%, fy {100 * run.focal_errors['fy']:+.2f} %")
    return fig


# =============================================================================================
# The Monte Carlo studies' figures (calibkit.beyond.experiments, notebooks 05-06)
# =============================================================================================

def plot_condition_vs_units(ax, curve, *, current=None, title=None):
    """Log-log plot of :func:`condition_vs_units`: raw and normalised condition numbers.

    Parameters
    ----------
    ax : matplotlib Axes
    curve : dict
        The output of :func:`condition_vs_units`.
    current : float, optional
        A scale to mark on both curves (the widget's slider).
    title : str, optional

    Returns
    -------
    ax
    """
    s = curve["scale"]
    mm_per_unit = 1.0 / s
    ax.loglog(mm_per_unit, curve["raw"], "-", color="#d62728", label="raw system (eq. 33)")
    ax.loglog(mm_per_unit, curve["normalized"], "-", color="#1f77b4",
              label="Hartley-normalised")
    if current is not None:
        i = int(np.argmin(np.abs(np.log(s) - np.log(current))))
        for key, c in (("raw", "#d62728"), ("normalized", "#1f77b4")):
            ax.plot(mm_per_unit[i], curve[key][i], "o", color=c, ms=8)
            ax.annotate(f"{curve[key][i]:.3g}", (mm_per_unit[i], curve[key][i]),
                        xytext=(6, 6), textcoords="offset points", color=c)
    along = ax.get_xaxis_transform()          # x in data units, y in axes units
    for name, mm in UNITS_OF_LENGTH.items():
        if mm_per_unit.min() <= mm <= mm_per_unit.max():
            ax.axvline(mm, color="#888888", lw=0.6, ls=":")
            ax.text(mm, 1.01, name, transform=along, ha="center", va="bottom", fontsize=9)
    # no minor ticks, and 10³ in plain text rather than mathtext: both cost a redraw dearly
    ax.minorticks_off()
    ax.xaxis.set_major_formatter(power_of_ten_formatter())
    ax.yaxis.set_major_formatter(power_of_ten_formatter())
    ax.set_xlabel("size of the world unit (mm), log scale")
    ax.set_ylabel(r"condition number $\sigma_1/\sigma_{11}$")
    ax.set_title(title or "Condition number of eq. (33) against the world's units", pad=18)
    ax.legend(loc="upper center")
    return ax


#: One colour per method in every figure of the studies.
METHOD_COLORS = {"direct (true centre)": "#1f77b4", "direct": "#1f77b4",
                 "direct (refined centre)": "#2ca02c", "projection": "#d62728",
                 "projection (raw)": "#ff7f0e"}


_FALLBACK_COLORS = ["#9467bd", "#8c564b", "#e377c2", "#7f7f7f"]


def method_color(name, index=0):
    """The colour of a method (by its name in :data:`METHOD_COLORS`, else a spare one)."""
    return METHOD_COLORS.get(name, _FALLBACK_COLORS[index % len(_FALLBACK_COLORS)])


def _short(x):
    """A number with as many digits as a legend needs: -183, -41, 0.16, 0.0021."""
    return f"{x:.0f}" if abs(x) >= 10 else f"{x:.2g}"


def _error_label(key):
    unit = UNITS[key]
    text = "rotation error" if key == "R" else f"error of {LABELS[key]}"
    return text + (f" ({unit})" if unit else "")


def plot_error_histograms(axes, results, parameters=("fx", "fy", "ox", "oy", "Tz", "R"),
                          bins=40, colors=None, legend=True, round_range=False):
    """Histograms of each parameter's error, one axes per parameter, one colour per study.

    A study whose error is identically zero (the direct method's centre, when it is given)
    is drawn as a vertical line.  The bins cover the central 99 % of all the studies' errors.

    Parameters
    ----------
    axes : sequence of matplotlib Axes
        At least ``len(parameters)``.
    results : MonteCarloResult or dict of str -> MonteCarloResult
    parameters : sequence of str
    bins : int
    colors : dict of str -> colour, optional
        Default :data:`METHOD_COLORS`.
    legend : bool or "short"
        A legend in every axes with each study's bias and spread, labelled by the study's name
        (True) or, to save room, by the numbers only ("short"; the colours of
        :data:`METHOD_COLORS` name the methods).
    round_range : bool
        Bins over ``-L..L`` and counts up to ``C``, both round numbers
        (:func:`calibkit.tooling.plotting.round_up`): axes that stay the same over many moves of a
        widget's slider (a :class:`calibkit.tooling.plotting.LiveFigure` then keeps its frame).

    Returns
    -------
    axes
    """
    from matplotlib.colors import to_rgba

    if isinstance(results, MonteCarloResult):
        results = {results.method: results}
    axes = np.ravel(axes)
    colors = {} if colors is None else dict(colors)
    for ax, key in zip(axes, parameters, strict=False):
        errs = {name: r.errors()[key][~r.failed] for name, r in results.items()}
        finite = np.concatenate([e for e in errs.values() if e.size] or [np.zeros(0)])
        if finite.size and np.ptp(finite) > 0:
            lo, hi = np.percentile(finite, [0.5, 99.5])
            if round_range:
                half = round_up(max(abs(lo), abs(hi)))
                lo, hi = -half, half
            edges = np.linspace(lo, hi, bins + 1) if hi > lo else None
        else:
            edges = None
        top = 0
        for i, (name, e) in enumerate(errs.items()):
            r, c = results[name], colors.get(name, method_color(name, i))
            prefix = "" if legend == "short" else f"{name}: "
            if e.size == 0 or edges is None or r.spread[key] == 0:
                ax.axvline(float(np.mean(e)) if e.size else 0.0, color=c, lw=2,
                           label=f"{prefix}fixed" if r.spread[key] == 0 else name)
                continue
            counts, _ = np.histogram(e, bins=edges)
            top = max(top, counts.max())
            ax.stairs(counts, edges, fill=True, facecolor=to_rgba(c, 0.3), edgecolor=c, lw=1.0,
                      label=f"{prefix}bias {_short(r.bias[key])}, sd {_short(r.spread[key])}")
        ax.axvline(0.0, color="k", lw=0.8)
        if round_range and edges is not None:
            ax.set(xlim=(edges[0], edges[-1]), ylim=(0, round_up(1.05 * max(top, 1))))
        ax.set_xlabel(_error_label(key))
        ax.set_ylabel("trials")
        ax.set_title(LABELS[key])
        if legend:
            ax.legend(fontsize=7, loc="upper right")
    return axes


def plot_study_figure(results, parameters=("fx", "ox", "Tz", "R"), *, title=None, bins=40,
                      width=15.0, height=4.4, live=None):
    """One row of error histograms for a few studies, with a line of numbers per method.

    A light layout (fixed margins, no legend: each method's bias and spread in a line of text
    in its colour) so that the notebook 06 widget redraws quickly.

    Parameters
    ----------
    results : dict of str -> MonteCarloResult
    parameters : sequence of str
    title : str, optional
    bins : int
    width, height : float
        Figure size in inches.
    live : calibkit.tooling.plotting.LiveFigure, optional
        A widget's figure of ``len(parameters)`` axes, ``width`` x ``height`` inches, to draw
        into instead of a new one; the histograms then get round ranges
        (``round_range=True`` of :func:`plot_error_histograms`), which keep its frame.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    # margins in inches, so that the labels fit whatever the width
    margins = dict(left=0.7 / width, right=1 - 0.15 / width, bottom=0.6 / height,
                   top=1 - (0.75 + 0.17 * len(results)) / height)
    if live is None:
        fig, axes = plt.subplots(1, len(parameters), figsize=(width, height), squeeze=False,
                                 layout="none")
    else:
        fig, axes = live.figure, np.reshape(live.axes, (1, -1))
        if axes.shape[1] != len(parameters) or tuple(fig.get_size_inches()) != (width, height):
            raise ValueError(f"live must have {len(parameters)} axes and size ({width}, "
                             f"{height}) inches; it has {axes.shape[1]} and "
                             f"{tuple(fig.get_size_inches().tolist())}")
    fig.subplots_adjust(**margins, wspace=0.25)
    # no legend: a line of text per method, in its colour, with its bias and spread, is much
    # cheaper to draw than a legend per axes, or even one for the figure
    plot_error_histograms(axes[0], results, parameters, bins=bins, legend=False,
                          round_range=live is not None)
    for i, (name, r) in enumerate(results.items()):
        stats = "; ".join(f"{key} fixed" if r.spread[key] == 0 else
                          f"{key} bias {_short(r.bias[key])}, sd {_short(r.spread[key])}"
                          for key in parameters)
        fig.text(0.1 / width, 1 - (0.35 + 0.17 * i) / height, f"\u25a0 {name} ({stats})",
                 color=method_color(name, i), fontsize=8.5, va="top")
    if title:
        fig.suptitle(title, x=0.1 / width, y=1 - 0.05 / height, ha="left", va="top",
                     fontsize=11)
    return fig


def plot_sweep(ax, sweeps, parameter="fx", *, show="rmse", logx=False, logy=True,
               title=None):
    """Error of one parameter against the swept quantity, one line per sweep (method).

    Parameters
    ----------
    ax : matplotlib Axes
    sweeps : Sweep or dict of str -> Sweep
    parameter : str
    show : {"rmse", "spread", "bias"}
    logx, logy : bool
    title : str, optional

    Returns
    -------
    ax
    """
    if isinstance(sweeps, Sweep):
        sweeps = {sweeps.method: sweeps}
    for i, (name, sw) in enumerate(sweeps.items()):
        y = getattr(sw, show)[parameter]
        ax.plot(sw.x, np.abs(y) if show == "bias" else y, "o-", label=name,
                color=method_color(name, i))
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    unit = UNITS[parameter]
    first = next(iter(sweeps.values()))
    what = {"rmse": "RMSE", "spread": "spread (sd)", "bias": "|bias|"}[show]
    ax.set_xlabel(first.x_label)
    ax.set_ylabel(f"{what} of {LABELS[parameter]}" + (f" ({unit})" if unit else ""))
    ax.set_title(title or f"{what} of {LABELS[parameter]} against {first.x_label}")
    ax.legend()
    return ax


def plot_tolerance_grid(ax, grid, world_noises, pixel_noises, *, parameter="fx", levels=None,
                        title=None):
    """Contours of a :func:`tolerance_grid`: RMSE over 3D tolerance x image error.

    Returns
    -------
    ax
    """
    grid = np.asarray(grid, dtype=float)
    P, Wn = np.meshgrid(pixel_noises, world_noises)
    filled = ax.contourf(P, Wn, grid, levels=levels or 12, cmap="viridis")
    lines = ax.contour(P, Wn, grid, levels=filled.levels[::2], colors="white", linewidths=0.7)
    ax.clabel(lines, fmt="%.0f" if np.nanmax(grid) >= 10 else "%.2g", fontsize=8)
    cb = ax.figure.colorbar(filled, ax=ax)
    unit = UNITS[parameter]
    cb.set_label(f"RMSE of {LABELS[parameter]}" + (f" ({unit})" if unit else ""))
    ax.set_xlim(min(pixel_noises), max(pixel_noises))
    ax.set_ylim(min(world_noises), max(world_noises))
    ax.set_xlabel("image localisation error (px)")
    ax.set_ylabel("3D tolerance of the target (mm)")
    ax.set_title(title or f"RMSE of {LABELS[parameter]}: 3D tolerance against 2D error")
    return ax


# =============================================================================================
# The figures of notebooks 03-04's studies (calibkit.beyond.studies)
# =============================================================================================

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


def _stretch(points, aspect_ratio):
    return np.asarray(points, dtype=float) * np.array([1.0, float(aspect_ratio)])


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
        moves, which lets a :class:`calibkit.tooling.plotting.LiveFigure` keep its frame (one new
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
# --------------------------------------------------------------------------------------------
# Planar calibration from photos (notebook 10, ``python -m calibkit calibrate --report``)
# --------------------------------------------------------------------------------------------


# The report of a calibration (``--report`` and notebook 10 draw the same figures): per-photo
# errors with the photos not used, residuals (arrows with a scale, histogram, against radius),
# coverage, the boards in the camera's frame, the distortion, the correlation of the terms and
# the projection uncertainty.  ``report_figures`` makes them all.

def _grid(image_size, columns=64):
    """Pixel centres of a grid of about ``columns`` cells across the frame: (X, Y) meshes."""
    w, h = image_size
    step = max(w, h) / columns
    xs = np.linspace(0, w - 1, max(2, int(round(w / step)) + 1))
    ys = np.linspace(0, h - 1, max(2, int(round(h / step)) + 1))
    return np.meshgrid(xs, ys)


def _frame_axes(ax, image_size, title=None):
    w, h = image_size
    ax.set_xlim(0, w)
    ax.set_ylim(h, 0)
    ax.set_aspect("equal")
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")
    ax.grid(False)
    if title:
        ax.set_title(title, fontsize=10)


def _thumbnail(image, max_pixels):
    """``image`` reduced by a whole factor until its larger side is at most ``max_pixels``
    (each pixel the mean of a block, Pillow's ``Image.reduce``: no aliasing of the squares)."""
    k = int(np.ceil(max(image.shape[:2]) / max_pixels))
    if k <= 1:
        return image
    from PIL import Image

    if image.dtype != np.uint8:
        image = np.clip(image, 0, 255).astype(np.uint8)
    return np.asarray(Image.fromarray(np.ascontiguousarray(image)).reduce(k))


def draw_detection(ax, image, corners, pattern_size=None, *, title=None, max_pixels=480):
    """A photo in grey with the detected corners, the first row in red and the first corner
    ringed, so the order of the grid shows; ``corners=None`` writes "board not found".  Photos
    larger than ``max_pixels`` are shown reduced (averaged over blocks of pixels; the corners
    stay exact)."""
    image = np.asarray(image)
    h, w = image.shape[:2]
    ax.imshow(_thumbnail(image, max_pixels), cmap="gray", vmin=0, vmax=255,
              extent=(-0.5, w - 0.5, h - 0.5, -0.5))
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    if corners is None:
        ax.text(0.5, 0.5, "board not found", transform=ax.transAxes, ha="center",
                va="center", color="white", bbox=dict(facecolor=COLORS["y"], alpha=0.8))
    else:
        corners = np.asarray(corners)
        cols = pattern_size[0] if pattern_size else len(corners)
        ax.plot(corners[:, 0], corners[:, 1], "-", color=COLORS["x"], lw=0.8)
        ax.plot(corners[:, 0], corners[:, 1], "+", color="#ffbf00", ms=5)
        ax.plot(corners[:cols, 0], corners[:cols, 1], "-", color=COLORS["y"], lw=2)
        ax.plot(*corners[0], "o", mfc="none", mec=COLORS["y"], ms=10, mew=2)
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def plot_view_rms(ax, view_rms, names=None, *, overall=None, rejected=None):
    """Bars of the reprojection RMS per view, the worst in red, with the overall RMS as a line.

    ``rejected`` (``{photo: reason}``) adds the photos that were not used after the bars: a
    grey cross on the axis, the name in grey and the reason written up the column.
    """
    view_rms = np.asarray(view_rms, dtype=float)
    names = list(names) if names is not None else [str(i) for i in range(len(view_rms))]
    rejected = dict(rejected or {})
    colors = [COLORS["x"]] * len(view_rms)
    colors[int(np.argmax(view_rms))] = COLORS["y"]
    x = np.arange(len(view_rms))
    ax.bar(x, view_rms, color=colors)
    top = round_up(1.15 * view_rms.max())
    xr = len(view_rms) + np.arange(len(rejected))
    for xi, reason in zip(xr, rejected.values(), strict=True):
        ax.plot(xi, 0, "x", color=COLORS["frame"], ms=8, mew=2, clip_on=False)
        ax.text(xi, 0.04 * top, f"not used: {reason}", rotation=90, ha="center", va="bottom",
                fontsize=7, color=COLORS["frame"])
    ax.set_xticks(np.concatenate([x, xr]))
    ax.set_xticklabels(names + list(rejected), rotation=60, ha="right", fontsize=8)
    for label in ax.get_xticklabels()[len(names):]:
        label.set_color(COLORS["frame"])
    if overall is not None:
        ax.axhline(overall, color="k", lw=1, ls="--", label=f"overall {overall:.3f} px")
        ax.legend(loc="upper left")
    ax.set_ylabel("reprojection RMS (px)")
    ax.set_ylim(0, top)
    used = f"{len(view_rms)} photos used"
    ax.set_title(used + (f", {len(rejected)} not used" if rejected else ""), fontsize=10)
    return ax


def plot_residual_vectors(ax, result, corners, *, magnify=None):
    """Every view's residuals (measured minus predicted) as arrows over the whole frame.

    ``corners`` are the measured points of the views used, in ``result``'s order.  Arrows are
    magnified (``magnify``, by default so the largest is 40 px long); an arrow of known length
    above the frame gives the scale.
    """
    points = np.concatenate([np.asarray(c, dtype=float) for c in corners])
    res = np.concatenate(result.residuals)
    if magnify is None:
        magnify = 40.0 / max(np.abs(res).max(), 1e-12)
    arrows = ax.quiver(points[:, 0], points[:, 1], res[:, 0], res[:, 1], angles="xy",
                       scale_units="xy", scale=1 / magnify, width=0.0025)
    key = round_up(np.percentile(np.hypot(*res.T), 90))
    ax.quiverkey(arrows, 0.88, 1.03, key, f"{key:g} px", labelpos="W", coordinates="axes",
                 color="k")
    _frame_axes(ax, result.image_size, f"residuals x {magnify:.0f} ({len(points)} corners, "
                                       f"RMS {result.rms:.3f} px)")
    return ax


def plot_residual_histogram(ax, result, *, bins=40):
    r"""Histogram of every residual coordinate (x and y), against the normal distribution of the
    noise the fit estimated, :math:`N(0, \hat\sigma)`: a good fit matches it, tails beyond
    :math:`3\hat\sigma` are corners to look at."""
    res = np.concatenate(result.residuals)
    sigma = result.sigma
    limit = max(4 * sigma, np.abs(res).max())
    edges = np.linspace(-limit, limit, bins + 1)
    ax.hist(res[:, 0], bins=edges, density=True, alpha=0.55, color=COLORS["x"], label="x")
    ax.hist(res[:, 1], bins=edges, density=True, alpha=0.55, color=COLORS["y"], label="y")
    t = np.linspace(-limit, limit, 400)
    ax.plot(t, np.exp(-0.5 * (t / sigma) ** 2) / (sigma * np.sqrt(2 * np.pi)), "k-", lw=1.5,
            label=f"N(0, {sigma:.3f} px)")
    outside = int(np.sum(np.abs(res) > 3 * sigma))
    expected = 0.0027 * res.size
    ax.set_xlabel("residual (px)")
    ax.set_ylabel("density (1/px)")
    ax.set_title(f"residuals against the noise the fit estimated: {outside} beyond "
                 f"3 sigma (normal: {expected:.0f})", fontsize=10)
    ax.legend(fontsize=8)
    return ax


def plot_residual_radius(ax, result, corners, *, bins=10):
    """Length of every residual against the corner's distance from the principal point, with
    the RMS per ring: a rise towards the edge means the distortion model is too simple there."""
    points = np.concatenate([np.asarray(c, dtype=float) for c in corners])
    length = np.hypot(*np.concatenate(result.residuals).T)
    radius = np.hypot(points[:, 0] - result.K[0, 2], points[:, 1] - result.K[1, 2])
    ax.plot(radius, length, ".", ms=2, color=COLORS["x"], alpha=0.5, label="one corner")
    edges = np.linspace(0, radius.max() * (1 + 1e-9), bins + 1)
    ring = np.digitize(radius, edges) - 1
    rms = [np.sqrt(np.mean(length[ring == i] ** 2)) if np.any(ring == i) else np.nan
           for i in range(bins)]
    ax.plot((edges[:-1] + edges[1:]) / 2, rms, "o-", color=COLORS["y"], label="RMS per ring")
    ax.axhline(np.sqrt(2) * result.sigma, color="k", ls="--", lw=1,
               label=f"expected RMS {np.sqrt(2) * result.sigma:.3f} px")
    ax.set_xlabel("distance from the principal point (px)")
    ax.set_ylabel("residual length (px)")
    ax.set_xlim(0, edges[-1])
    ax.set_ylim(0, None)
    ax.set_title("residuals against radius", fontsize=10)
    ax.legend(fontsize=8)
    return ax


def plot_coverage(ax, corners, image_size, *, cells=(8, 6)):
    """Where the board's corners fell: a count per cell of a grid over the frame, with every
    corner on top.  Empty cells (especially the corners of the frame) are where distortion is
    least constrained; take more photos there.  Returns the image (for a colour bar)."""
    w, h = image_size
    points = np.concatenate([np.asarray(c, dtype=float) for c in corners if c is not None])
    counts, xe, ye = np.histogram2d(points[:, 0], points[:, 1], bins=cells,
                                    range=[[0, w], [0, h]])
    im = ax.imshow(counts.T, extent=(0, w, h, 0), cmap="Greens", vmin=0, alpha=0.8)
    ax.plot(points[:, 0], points[:, 1], ".", color="k", ms=1.5)
    empty = int(np.sum(counts == 0))
    _frame_axes(ax, image_size, f"coverage: corners per cell ({empty} of {counts.size} cells "
                                f"empty)")
    return im


def plot_board_poses(ax, result, board, names=None):
    """The boards where the calibration put them, in the camera's frame (MATLAB's "show
    extrinsics", camera-centred): the camera at the origin with its field of view, each board
    outlined and numbered.  Drawn with depth Z along the axes' second direction and the image's
    "up" (-Y) upwards."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    _check_3d(ax)
    board = np.asarray(board, dtype=float)
    R = _rotations(result.rvecs)
    outline = _board_outline(board)

    def show(P):                                     # camera (X, Y, Z) -> drawn (X, Z, -Y)
        return P[..., 0], P[..., 2], -P[..., 1]

    w, h = result.image_size
    ab = np.array([[0, 0], [w, 0], [w, h], [0, h], [0, 0]], dtype=float)
    ray = np.column_stack([(ab[:, 0] - result.K[0, 2]) / result.K[0, 0],
                           (ab[:, 1] - result.K[1, 2]) / result.K[1, 1], np.ones(5)])
    far = 0.5 * float(result.tvecs[:, 2].min()) * ray
    for p in far[:4]:
        ax.plot(*show(np.vstack([np.zeros(3), p])), color="k", lw=1.2)
    ax.plot(*show(far), color="k", lw=1.5)
    ax.scatter(0, 0, 0, color="k", s=25, depthshade=False)
    ax.text(0, 0, 0, "camera  ", fontsize=9, ha="right")
    everything = [np.zeros((1, 3)), far]
    colors = [_CYCLE[i % len(_CYCLE)] for i in range(len(R))]
    for i, (Ri, ti) in enumerate(zip(R, result.tvecs, strict=True)):
        corners = outline @ Ri.T + ti
        ax.plot(*show(np.vstack([corners, corners[:1]])), color=colors[i], lw=1.5)
        ax.text(*show(corners[0]), str(i if names is None else names[i]), fontsize=7,
                color=colors[i])
        everything.append(corners)
    faces = [np.column_stack(show(c)) for c in everything[2:]]       # one collection: sorted
    ax.add_collection3d(Poly3DCollection(faces, facecolors=colors, edgecolors="none",
                                         alpha=0.25))
    _set_equal_3d(ax, np.vstack([np.column_stack(show(p)) for p in everything]))
    ax.set_xlabel("X (right)")
    ax.set_ylabel("Z (depth)")
    ax.set_zlabel("-Y (up)")
    ax.view_init(elev=18, azim=-65)
    ax.set_title(f"the {len(R)} boards in the camera's frame (board units)", fontsize=10)
    return ax


def _rotations(rvecs):
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(np.asarray(rvecs, dtype=float)).as_matrix()


def _board_outline(board):
    """The four corners of the board points' bounding rectangle, in order (Z = 0)."""
    lo, hi = board[:, :2].min(axis=0), board[:, :2].max(axis=0)
    return np.array([[lo[0], lo[1], 0], [hi[0], lo[1], 0], [hi[0], hi[1], 0], [lo[0], hi[1], 0]])


def plot_distortion(ax, result, *, columns=48):
    """The lens distortion as a map: how far (px) it moves the image of each point from where a
    pinhole camera with the same K would put it, over the frame, with arrows for the direction.
    Returns the image (for a colour bar)."""
    from ..chapter.camera import distort_normalized

    X, Y = _grid(result.image_size, columns)
    K = result.K
    a, b = (X - K[0, 2]) / K[0, 0], (Y - K[1, 2]) / K[1, 1]
    ad, bd = distort_normalized(a.ravel(), b.ravel(), result.dist)
    dx = (K[0, 0] * ad + K[0, 2]).reshape(X.shape) - X
    dy = (K[1, 1] * bd + K[1, 2]).reshape(X.shape) - Y
    size = np.hypot(dx, dy)
    w, h = result.image_size
    im = ax.imshow(size, extent=(0, w, h, 0), cmap="viridis", vmin=0, interpolation="bilinear")
    levels = _nice_levels(size)
    if len(levels) > 1:
        cs = ax.contour(X, Y, size, levels=levels, colors="w", linewidths=0.6)
        ax.clabel(cs, fmt="%g", fontsize=7)
    k = max(1, X.shape[1] // 12)
    ax.quiver(X[::k, ::k], Y[::k, ::k], dx[::k, ::k], dy[::k, ::k], angles="xy",
              color="w", width=0.003)
    _frame_axes(ax, result.image_size, f"distortion: how far the lens moves a point (px), "
                                       f"up to {np.nanmax(size):.1f} px in the frame")
    return im


def _nice_levels(values, count=6):
    """Contour levels at 1-2-5 steps spanning the finite values."""
    finite = values[np.isfinite(values)]
    if finite.size == 0 or finite.max() <= 0:
        return []
    step = round_up(finite.max() / count)
    return list(np.arange(step, finite.max(), step))


def plot_correlation(ax, result, undetermined=None):
    """The correlation matrix of the intrinsics and distortion terms, each entry written in;
    ``undetermined`` (:func:`calibkit.beyond.photos.undetermined_terms`) names the terms the views
    do
    not determine in the title.  Returns the image (for a colour bar)."""
    names = result.intrinsic_names
    cov = result.intrinsic_covariance
    se = np.sqrt(np.diag(cov))
    corr = cov / np.outer(se, se)
    im = ax.imshow(corr, cmap="RdBu_r", vmin=-1, vmax=1)
    for i in range(len(names)):
        for j in range(len(names)):
            strong = abs(corr[i, j]) > 0.99 and i != j
            ax.text(j, i, f"{corr[i, j]:.2f}", ha="center", va="center", fontsize=7,
                    color="w" if abs(corr[i, j]) > 0.6 else "k",
                    fontweight="bold" if strong else "normal")
    ax.set_xticks(range(len(names)))
    ax.set_yticks(range(len(names)))
    ax.set_xticklabels(names)
    ax.set_yticklabels(names)
    ax.grid(False)
    if undetermined:
        ax.set_title(f"correlation of the terms; NOT determined by the views: "
                     f"{', '.join(undetermined)}", fontsize=10, color=COLORS["y"])
    else:
        ax.set_title("correlation of the terms (every term determined)", fontsize=10)
    return im


def plot_projection_uncertainty(ax, result, *, columns=64, distance=None, fixed_poses=False):
    """Map of :func:`calibkit.beyond.planar.projection_uncertainty` (px, 1 sigma, worst direction)
    over
    the frame, with contours; blank where the model has no ray.  Returns the image."""
    from matplotlib.colors import LogNorm

    from ..beyond.planar import projection_uncertainty

    X, Y = _grid(result.image_size, columns)
    sigma = projection_uncertainty(result, np.column_stack([X.ravel(), Y.ravel()]), distance,
                                   fixed_poses=fixed_poses).reshape(X.shape)
    finite = sigma[np.isfinite(sigma) & (sigma > 0)]
    lo, hi = (finite.min(), finite.max()) if finite.size else (1e-3, 1.0)
    w, h = result.image_size
    im = ax.imshow(sigma, extent=(0, w, h, 0), cmap="magma_r",
                   norm=LogNorm(lo, max(hi, 1.01 * lo)), interpolation="bilinear")
    levels = [v for v in (0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50) if lo < v < hi]
    if levels:
        cs = ax.contour(X, Y, sigma, levels=levels, colors="k", linewidths=0.6)
        ax.clabel(cs, fmt="%g", fontsize=7)
    where = "at infinity" if distance is None else f"at {distance:g} board units"
    how = "poses held (intrinsics alone)" if fixed_poses else "tied to the boards, as mrcal"
    _frame_axes(ax, result.image_size, f"projection uncertainty (px, 1 sigma, worst direction),"
                                       f"\na point {where}, {how}")
    return im


def _text_inches(strings, fontsize):
    """Width (inches) of the widest of ``strings`` in the default font at ``fontsize`` points,
    measured by Agg (how a fixed layout makes room for tick labels of any length)."""
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.font_manager import FontProperties

    renderer, font = RendererAgg(1, 1, 72), FontProperties(size=fontsize)
    return max((renderer.get_text_width_height_descent(str(t), font, ismath=False)[0]
                for t in strings), default=0.0) / 72


def _agg_figure(size, dpi=100):
    """A :class:`Figure` of ``size`` inches at ``dpi`` with no layout engine, on an Agg canvas
    of its own (so text measured while drawing, such as contour labels, reuses one renderer
    instead of making a new one each time, as a canvas-less figure does)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=size, dpi=dpi, layout="none")
    FigureCanvasAgg(fig)
    return fig


def figure_png(fig):
    """``fig`` drawn by Agg at its own dpi, as the bytes of a PNG file: RGB (a figure is
    opaque; a quarter less to compress than matplotlib's RGBA) at zlib level 1 (several times
    faster than the default 6, for files about a third larger)."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    buffer = io.BytesIO()
    Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB").save(
        buffer, format="png", compress_level=1)
    return buffer.getvalue()


def _fit_text(text, inches, fontsize):
    """``text`` shortened in the middle (``IMG_2026…mode.jpg``) until it is at most ``inches``
    wide at ``fontsize`` points."""
    text = short = str(text)
    keep = len(text)
    while keep > 2 and _text_inches([short], fontsize) > inches:
        keep -= 1
        short = text[:(keep + 1) // 2] + "\u2026" + text[-(keep // 2):]
    return short


def _fixed_figure(axes_size, *, left=0.8, right=0.3, bottom=0.6, top=0.45, colorbar=False,
                  **kwargs):
    """A figure laid out by hand: one axes of ``axes_size`` (width, height, inches) with these
    margins (inches) and, with ``colorbar``, a colour bar's axes at its right (0.8 of its
    height).  Returns ``(figure, axes, colour bar axes or None)``.

    The report's figures are laid out this way rather than by matplotlib's constrained layout,
    which measures every artist of a figure before each save (a third of the report's time);
    an image axes sized to the frame's aspect fills its box exactly."""
    aw, ah = axes_size
    bar = (0.2, 0.2, 0.95) if colorbar else (0.0, 0.0, 0.0)   # gap, bar, its ticks and label
    fw, fh = left + aw + sum(bar) + right, bottom + ah + top
    fig = _agg_figure((fw, fh))
    ax = fig.add_axes((left / fw, bottom / fh, aw / fw, ah / fh), **kwargs)
    cax = None
    if colorbar:
        cax = fig.add_axes(((left + aw + bar[0]) / fw, (bottom + 0.1 * ah) / fh, bar[1] / fw,
                            0.8 * ah / fh))
    return fig, ax, cax


def _frame_inches(image_size, longest=6.0, narrowest=None):
    """Size (inches) of an axes showing the whole frame at its aspect, the longer side
    ``longest``, but at least ``narrowest`` wide (a tall frame's title still fits above it)."""
    w, h = image_size
    width = longest if w >= h else longest * w / h
    width = max(width, narrowest or 0.0)
    return width, width * h / w


def _label_log_colorbar(bar):
    """A log colour bar's ticks at the 1-2-5 values inside its range, written plainly (0.2, 1,
    5) rather than as powers of ten in mathtext (parsed on every draw), and no minor ticks."""
    from matplotlib.ticker import NullLocator

    lo, hi = bar.norm.vmin, bar.norm.vmax
    ticks = [m * 10.0 ** e for e in range(int(np.floor(np.log10(lo))),
                                          int(np.ceil(np.log10(hi))) + 1) for m in (1, 2, 5)]
    ticks = [t for t in ticks if lo <= t <= hi]
    if len(ticks) >= 2:
        bar.set_ticks(ticks, labels=[f"{t:g}" for t in ticks])
        bar.ax.yaxis.set_minor_locator(NullLocator())
    return bar


def plot_detection_sheet(names, images, corners, pattern_size=None, *, columns=4, size=2.4):
    """A sheet of every photo read, small (the longer side ``size`` inches, ``100 * size``
    pixels), each with its detection (:func:`draw_detection`) and its name (shortened to fit):
    a :class:`Figure` of ``columns`` columns (fewer for fewer photos), one axes per cell."""
    n = len(names)
    cols = max(1, min(columns, n))
    rows = -(-n // cols)
    h, w = np.asarray(images[0]).shape[:2]
    cw, ch = _frame_inches((w, h), size)           # a cell's picture
    gap, title = 0.1, 0.25
    fw, fh = cols * cw + (cols + 1) * gap, rows * (ch + title) + gap
    fig = _agg_figure((fw, fh))
    axes = fig.subplots(rows, cols, squeeze=False)
    fig.subplots_adjust(left=gap / fw, right=1 - gap / fw, bottom=gap / fh, top=1 - title / fh,
                        wspace=gap / cw, hspace=title / ch)
    pixels = int(round(100 * size))
    for ax, name, image, c in zip(axes.flat, names, images, corners, strict=False):
        draw_detection(ax, image, c, pattern_size, title=_fit_text(name, cw, 9),
                       max_pixels=pixels)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    return fig


def report_figures(result, corners, board, *, names=None, rejected=None, undetermined=None,
                   photos=None, pattern_size=None):
    """Every figure of the report, as ``{file stem: Figure}`` (matplotlib's object-oriented
    figures: nothing is shown, nothing depends on pyplot's state).

    ``corners`` are the measured points of the views used (``result``'s order), ``board`` the
    board points, ``names`` the photos used, ``rejected`` ``{photo: reason}`` for the others;
    with ``photos`` (``(names, images, corners_or_None)`` of every photo read) a sheet of the
    detections is added (:func:`plot_detection_sheet`).  Each figure has a fixed layout
    (:func:`_fixed_figure`), measured for the report's longest texts.
    """
    names = list(names) if names is not None else [str(i) for i in range(len(corners))]
    rejected = dict(rejected or {})
    frame = _frame_inches(result.image_size, narrowest=4.5)
    figures = {}

    labels = names + list(rejected)               # tick labels up 60 degrees, 8 pt
    long = _text_inches(labels, 8)
    fig, ax, _ = _fixed_figure((7.0, 3.0), left=max(0.8, 0.5 * long + 0.1),
                               bottom=0.87 * long + 0.2, top=0.35)
    plot_view_rms(ax, result.view_rms, names, overall=result.rms, rejected=rejected)
    figures["view_rms"] = fig
    fig, ax, _ = _fixed_figure(frame, top=0.5)
    plot_residual_vectors(ax, result, corners)
    figures["residuals"] = fig
    fig, ax, _ = _fixed_figure((5.9, 3.0), top=0.4)
    plot_residual_histogram(ax, result)
    figures["residual_histogram"] = fig
    fig, ax, _ = _fixed_figure((5.9, 3.0), top=0.4)
    plot_residual_radius(ax, result, corners)
    figures["residual_radius"] = fig
    fig, ax, cax = _fixed_figure(frame, colorbar=True)
    fig.colorbar(plot_coverage(ax, corners, result.image_size), cax=cax,
                 label="corners per cell")
    figures["coverage"] = fig
    fig = _agg_figure((7, 6))
    ax = fig.add_axes((0.0, 0.02, 0.95, 0.93), projection="3d")
    plot_board_poses(ax, result, board, names=[str(i) for i in range(len(names))])
    figures["board_poses"] = fig
    fig, ax, cax = _fixed_figure(frame, colorbar=True)
    fig.colorbar(plot_distortion(ax, result, columns=32), cax=cax, label="displacement (px)")
    figures["distortion"] = fig
    side = max(4.5, 0.45 * len(result.intrinsic_names))
    fig, ax, cax = _fixed_figure((side, side), left=0.5, bottom=0.4, top=0.4, colorbar=True)
    fig.colorbar(plot_correlation(ax, result, undetermined), cax=cax)
    figures["correlation"] = fig
    fig, ax, cax = _fixed_figure(frame, top=0.65, colorbar=True)
    _label_log_colorbar(fig.colorbar(plot_projection_uncertainty(ax, result, columns=64),
                                     cax=cax, label="px (1 sigma)"))
    figures["projection_uncertainty"] = fig
    if photos is not None:
        figures["detections"] = plot_detection_sheet(*photos, pattern_size)
    return figures


def draw_cube_on_board(ax, image, camera, size, origin=(0.0, 0.0)):
    """A photo with a virtual cube of side ``size`` standing on the board at ``origin``.

    The board's plane is Z = 0 and the cube rises towards the camera (Z < 0 in the board's
    frame, which points into the board).  ``camera`` is that view's calibkit Camera.
    """
    x0, y0 = origin
    s = float(size)
    base = np.array([[x0, y0, 0], [x0 + s, y0, 0], [x0 + s, y0 + s, 0], [x0, y0 + s, 0]])
    top = base - [0, 0, s]
    pix_base, pix_top = camera.project(base), camera.project(top)
    ax.imshow(image, cmap="gray", vmin=0, vmax=255)
    ax.fill(*pix_base.T, color=COLORS["z"], alpha=0.35)
    for a, b in ((pix_base, pix_base), (pix_top, pix_top)):
        ax.plot(*np.vstack([a, b[:1]]).T, "-", color=COLORS["y"], lw=2)
    for p, q in zip(pix_base, pix_top, strict=True):
        ax.plot([p[0], q[0]], [p[1], q[1]], "-", color=COLORS["x"], lw=2)
    ax.set_xlim(-0.5, image.shape[1] - 0.5)
    ax.set_ylim(image.shape[0] - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    return ax


# =============================================================================================
# Figures the chapter lacks (issue 24, helper "text"): Figure 2 and Figure 5.
# Other helpers: append your sections below this one, not inside it.
# =============================================================================================

def draw_image_frames(ax, camera=None, *, size=None, pixel_scale=None):
    r"""Figure 2 of the chapter: the image plane (mm) against the pixel frame (px).

    The pixel frame has its origin in the top-left corner, :math:`x_{im}` to the right and
    :math:`y_{im}` down.  The image plane has its origin at the image centre
    :math:`o = (o_x, o_y)` and, in the chapter's model (eq. 1 with
    :math:`x = -(x_{im} - o_x) s_x`, :math:`y = -(y_{im} - o_y) s_y`), its :math:`x` axis
    points left and its :math:`y` axis up.  One pixel, drawn enlarged, shows :math:`s_x` and
    :math:`s_y`.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        A 2D axes.
    camera : Camera, optional
        Gives the centre and the frame size (default: :func:`calibkit.chapter_camera`).
    size : (width, height), optional
        The frame in pixels (default ``(2 o_x, 2 o_y)``).
    pixel_scale : (s_x, s_y), optional
        Pixel size in mm, printed next to the enlarged pixel when given.

    Returns
    -------
    ax
    """
    if camera is None:
        from ..chapter.camera import chapter_camera
        camera = chapter_camera()
    width, height = image_size(camera, size)
    ox, oy = camera.ox, camera.oy
    arrow = max(width, height) * 0.22
    ax.plot([0, width, width, 0, 0], [0, 0, height, height, 0], "-", color=COLORS["frame"],
            lw=1.4)
    kw = dict(arrowstyle="-|>", lw=1.8, mutation_scale=14)
    # the pixel frame: origin top-left, x_im right, y_im down
    ax.annotate("", xy=(arrow, 0), xytext=(0, 0), arrowprops=dict(color=COLORS["x"], **kw))
    ax.annotate("", xy=(0, arrow), xytext=(0, 0), arrowprops=dict(color=COLORS["y"], **kw))
    ax.text(arrow, -0.03 * height, r"$x_{im}$ (px)", color=COLORS["x"], ha="center",
            va="bottom")
    ax.text(-0.03 * width, arrow, r"$y_{im}$ (px)", color=COLORS["y"], ha="right",
            va="center")
    ax.text(-0.02 * width, -0.02 * height, "(0, 0)", ha="right", va="bottom", fontsize=9)
    # the image plane: origin at o, x left, y up (the chapter's signs)
    ax.annotate("", xy=(ox - arrow, oy), xytext=(ox, oy),
                arrowprops=dict(color=COLORS["x"], linestyle="--", **kw))
    ax.annotate("", xy=(ox, oy - arrow), xytext=(ox, oy),
                arrowprops=dict(color=COLORS["y"], linestyle="--", **kw))
    ax.text(ox - arrow, oy + 0.03 * height, r"$x$ (mm)", color=COLORS["x"], ha="center",
            va="top")
    ax.text(ox + 0.02 * width, oy - arrow, r"$y$ (mm)", color=COLORS["y"], ha="left",
            va="center")
    ax.plot([ox], [oy], "o", color=COLORS["camera"])
    ax.text(ox + 0.02 * width, oy + 0.02 * height, r"$o$: the optical axis meets the sensor",
            ha="left", va="top", fontsize=9)
    # o_x and o_y measured from the pixel origin
    dim = dict(arrowstyle="<->", lw=1.0, color=COLORS["accent"])
    ax.annotate("", xy=(ox, 0.93 * height), xytext=(0, 0.93 * height), arrowprops=dim)
    ax.text(ox / 2, 0.92 * height, rf"$o_x = {ox:g}$ px", ha="center", va="bottom",
            color=COLORS["accent"])
    ax.annotate("", xy=(0.93 * width, oy), xytext=(0.93 * width, 0), arrowprops=dim)
    ax.text(0.92 * width, oy / 2, rf"$o_y = {oy:g}$ px", ha="right", va="center",
            color=COLORS["accent"], rotation=90)
    # one pixel, enlarged, with s_x and s_y
    px = 0.07 * width
    corner = (0.68 * width, 0.12 * height)
    aspect = (camera.fx / camera.fy)                      # s_y / s_x
    box_w, box_h = px, px * aspect
    ax.fill([corner[0], corner[0] + box_w, corner[0] + box_w, corner[0]],
            [corner[1], corner[1], corner[1] + box_h, corner[1] + box_h],
            color=COLORS["points"], alpha=0.5)
    sx = sy = ""
    if pixel_scale is not None:
        sx, sy = (f" = {1000 * v:.1f} µm" for v in pixel_scale)
    ax.text(corner[0] + box_w / 2, corner[1] - 0.01 * height, rf"$s_x${sx}", ha="center",
            va="bottom", fontsize=9)
    ax.text(corner[0] + box_w + 0.01 * width, corner[1] + box_h / 2, rf"$s_y${sy}", ha="left",
            va="center", fontsize=9)
    ax.text(corner[0] + box_w / 2, corner[1] + box_h + 0.015 * height, "one pixel, enlarged",
            ha="center", va="top", fontsize=8)
    pad = 0.12 * max(width, height)
    ax.set_xlim(-pad, width + 0.05 * width)
    ax.set_ylim(height + 0.05 * height, -pad)
    ax.set_aspect("equal")
    ax.set_xticks([0, ox, width])
    ax.set_yticks([0, oy, height])
    ax.grid(False)
    ax.set_title("Figure 2: the pixel frame (px) and the image plane (mm)")
    return ax


def orthocenter_proof_geometry(R=None, focal=1.0):
    r"""The points of the orthocentre proof (§2.5.2), for a camera at O looking along +Z.

    ``R`` (default: a view into a cube's corner, each axis 47-61° off the optical axis) gives
    three orthogonal directions, its rows, in camera coordinates.  Each vanishing point is
    where the ray from O along a direction meets the image plane :math:`Z = f`:
    :math:`V_i = f d_i / d_{i,z}`.

    Returns
    -------
    dict
        ``O`` (origin), ``o`` (:math:`(0, 0, f)`), ``V`` (3, 3) the vanishing points, ``h``
        (3, 3) the feet of the altitudes (``h[i]`` on the side opposite ``V[i]``).
    """
    if R is None:                   # rows whose Z components are 0.68, 0.55, 0.48
        c = np.array([0.68, 0.55, 0.48]) / np.linalg.norm([0.68, 0.55, 0.48])
        u = np.cross(c, [0.0, 0.0, 1.0])
        u /= np.linalg.norm(u)
        R = np.column_stack([u, np.cross(c, u), c])
    R = np.asarray(R, dtype=float)
    if np.any(np.abs(R[:, 2]) < 1e-6):
        raise ValueError("orthocenter_proof_geometry: a direction of R is parallel to the "
                         "image plane (its Z component is 0), so its vanishing point is at "
                         "infinity; choose R with every row's third entry non-zero")
    V = focal * R / R[:, 2:3]
    h = np.empty((3, 3))
    for i in range(3):
        a, b = V[(i + 1) % 3], V[(i + 2) % 3]
        t = np.dot(V[i] - a, b - a) / np.dot(b - a, b - a)
        h[i] = a + t * (b - a)
    return {"O": np.zeros(3), "o": np.array([0.0, 0.0, focal]), "V": V, "h": h}


def draw_orthocenter_proof(ax, R=None, *, focal=1.0, altitude=0):
    r"""Figure 5 of the chapter (missing there): the geometry of the orthocentre proof.

    Draws the centre of projection O, the image plane, the vanishing points
    :math:`V_1 V_2 V_3` and their triangle, the rays :math:`OV_i` (mutually perpendicular),
    the image centre o (the foot of the perpendicular from O), the three altitudes, and one
    *altitude plane*: the plane through O and the altitude from ``V[altitude]``.  That plane
    contains :math:`OV_i` and :math:`Oo`, both perpendicular to the opposite side, so the
    side is perpendicular to the whole plane and the altitude passes through o.

    ``ax`` must be a 3D axes.  Returns ``ax``.
    """
    _check_3d(ax)
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    g = orthocenter_proof_geometry(R, focal)
    O, o, V, h = g["O"], g["o"], g["V"], g["h"]
    tri = np.vstack([V, V[:1]])
    lo, hi = V[:, :2].min(axis=0), V[:, :2].max(axis=0)
    pad = 0.25 * (hi - lo)
    plane = [[lo[0] - pad[0], lo[1] - pad[1], focal], [hi[0] + pad[0], lo[1] - pad[1], focal],
             [hi[0] + pad[0], hi[1] + pad[1], focal], [lo[0] - pad[0], hi[1] + pad[1], focal]]
    ax.add_collection3d(Poly3DCollection([plane], facecolor="#dddddd", alpha=0.25,
                                         edgecolor=COLORS["frame"]))
    i = int(altitude)
    ax.add_collection3d(Poly3DCollection([[O, V[i], h[i]]], facecolor=COLORS["points"],
                                         alpha=0.3, edgecolor="none"))
    ax.plot(*tri.T, "-", color=COLORS["edges"], lw=1.8)
    axis_colors = (COLORS["x"], COLORS["y"], COLORS["z"])
    for k in range(3):
        ax.plot(*np.vstack([O, V[k]]).T, "-", color=axis_colors[k], lw=1.4)
        ax.plot(*np.vstack([V[k], h[k]]).T, "--", color=COLORS["accent"], lw=1.0)
        ax.scatter(*V[k], color=axis_colors[k], s=30)
        ax.text(*V[k], f"  $V_{k + 1}$", color=axis_colors[k])
        ax.text(*h[k], f" $h_{k + 1}$", fontsize=9)
    ax.plot(*np.vstack([O, o]).T, ":", color=COLORS["camera"], lw=1.4)
    ax.scatter(*O, color="k", s=30)
    ax.text(*O, "  $O$")
    ax.scatter(*o, color=COLORS["camera"], s=30)
    ax.text(*o, "  $o$")
    _set_equal_3d(ax, np.vstack([O, V, plane]), pad=-0.2)
    ax.view_init(elev=22, azim=-115)
    ax.set_axis_off()
    ax.set_title(f"Figure 5: the orthocentre proof (altitude plane through O and $V_{i + 1}$)",
                 fontsize=10)
    return ax
