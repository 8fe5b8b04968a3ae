r"""Render the calibration cube into a grey-level image, as a camera would see it (§1.1, Figure 1).

The chapter's project (§5.2 b) takes the image points straight from eq. (1).  A real calibration
starts one step earlier, from pixels: the control points must first be *found* in an image
(§1.1, question 2).  :func:`render_target` makes that image, so that the corner finder of
:mod:`calibkit.beyond.features` can be tested against an exact ground truth,
``camera.project(target.points)``.

The scene
---------
The cube :math:`[0, s]^3` of :func:`calibkit.calibration_cube` is a solid box with six faces.
Grey levels (0-255, float) are, by default (:data:`LEVELS`):

===================  =====  ================================================================
what                 level  where
===================  =====  ================================================================
``background``        60    everything that is not the cube (a dark, uniform room)
``surface``          150    the cube's blank paint: the margins around each chessboard and the
                            faces that carry no board (the top face by default)
``white``            235    the chessboard's board, between the margins
``black``             20    the black squares, ``target.squares``
===================  =====  ================================================================

The blank margin is a mid grey rather than white, so the outer edge of every board is a visible
line (the board edges are among the segments used for vanishing points); black and white stay
clear of 0 and 255, so noise of a few grey levels is not clipped.  There is no shading and no
lens distortion: every face of one material has one grey level.

How it is drawn
---------------
* **Visibility.**  A face is drawn only if its outward normal :math:`n` points towards the
  camera centre :math:`C`, :math:`n \cdot (C - p_0) > 0` for a point :math:`p_0` of the face
  (back-face culling).  Its board and squares are decals on it and share its visibility.
* **Depth order.**  The visible faces are painted far to near (mean depth of their vertices),
  each followed by its board and then its squares (painter's algorithm).  For a convex solid the
  visible faces never overlap, so this order is exact for the cube.
* **Near plane.**  Polygons are clipped in camera coordinates to :math:`Z \ge` ``near`` before
  projection (Sutherland-Hodgman), so a cube that surrounds or straddles the camera still
  renders.  Only convex polygons are supported (all of the cube's are, and perspective keeps them
  convex once clipped).
* **Anti-aliasing.**  Each pixel is sampled on a regular ``supersample x supersample`` grid, every
  sample takes the grey level of the nearest polygon that contains it, and the pixel is the mean
  of its samples: a box filter over the pixel's area, like a sensor element that integrates the
  light falling on it.  Polygons are rasterised only inside their bounding box, row by row
  (the span of a convex polygon on a row of samples is one interval).  The sampling itself
  limits how well the picture encodes an edge's position: on the chapter's image,
  :func:`calibkit.beyond.features.refine_corners` finds the clean corners to 0.03 px RMS with 4 x 4
  samples, 0.015 px with the default 8 x 8 (0.1 s) and 0.011 px with 16 x 16, where the fit's
  own limit is reached.
* **Pixel coordinates.**  Pixel ``image[i, j]`` covers :math:`x \in [j - 1/2, j + 1/2]`,
  :math:`y \in [i - 1/2, i + 1/2]`: integer coordinates are pixel *centres*, with x to the
  right and y down, as in :meth:`calibkit.Camera.project` and OpenCV.
* **Blur and noise** (:func:`degrade`).  Optional Gaussian blur of standard deviation ``blur``
  pixels (a defocused lens), then white Gaussian sensor noise of standard deviation ``noise``
  grey levels from ``numpy.random.default_rng(seed)``, then clipping to [0, 255].

References
----------
.. [1] J. D. Foley, A. van Dam, S. K. Feiner and J. F. Hughes, *Computer Graphics: Principles and
       Practice*, 2nd ed., Addison-Wesley, 1990: back-face culling, the painter's algorithm,
       supersampling (§15.4, §15.5, §14.10).
.. [2] I. E. Sutherland and G. W. Hodgman, "Reentrant polygon clipping", *Communications of the
       ACM* 17(1), 1974.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..chapter.camera import Camera
from ..chapter.target import Target, _face_frame

__all__ = ["LEVELS", "cube_polygons", "degrade", "render_target", "visible_faces"]

#: Default grey levels of the scene (0-255); see the module notes.
LEVELS = {"background": 60.0, "surface": 150.0, "white": 235.0, "black": 20.0}

#: Default samples per pixel along each axis (``supersample**2`` samples per pixel).
SUPERSAMPLE = 8

#: The six faces of the cube [0, s]^3: name, outward normal, axis and value of the plane.
_FACES = (("x", (-1, 0, 0), 0, 0), ("x_far", (1, 0, 0), 0, 1), ("y", (0, -1, 0), 1, 0),
          ("y_far", (0, 1, 0), 1, 1), ("z_bottom", (0, 0, -1), 2, 0), ("z", (0, 0, 1), 2, 1))


def _check_shape(shape):
    try:
        h, w = (int(v) for v in shape)
        ok = len(tuple(shape)) == 2 and all(int(v) == v for v in shape)
    except (TypeError, ValueError):
        ok = False
    if not ok or h < 1 or w < 1:
        raise ValueError(f"shape must be (height, width), two positive integers; got {shape!r}")
    return h, w


def _check_nonnegative(value, name):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a non-negative number; got {value!r}") from None
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be a non-negative number; got {value!r}")
    return v


def cube_polygons(target, levels=None):
    """The cube's faces, boards and squares as 3D polygons, grouped by face.

    Parameters
    ----------
    target : Target
        A cube of :func:`calibkit.calibration_cube`.
    levels : dict, optional
        Grey levels overriding :data:`LEVELS` (keys ``surface``, ``white``, ``black``).

    Returns
    -------
    list of dict
        One entry per cube face with keys ``name``, ``normal`` (outward, (3,)), ``point`` (a
        point of the face) and ``layers``: a list of ``(polygon (n, 3), level)`` in drawing
        order: the face itself, then its board and its black squares if it carries a
        chessboard.
    """
    if not isinstance(target, Target):
        raise ValueError(f"target must be a calibkit Target (from calibration_cube); got "
                         f"{type(target).__name__}")
    lv = {**LEVELS, **(levels or {})}
    s, m = target.size, target.margin
    boards = set(np.unique(target.face).tolist())
    squares = np.asarray(target.squares, dtype=float).reshape(-1, 4, 3)
    tol = 1e-9 * s
    out = []
    for name, normal, axis, side in _FACES:
        normal = np.array(normal, dtype=float)
        value = side * s
        others = [k for k in range(3) if k != axis]
        corners = []
        for a, b in ((0, 0), (1, 0), (1, 1), (0, 1)):
            p = np.zeros(3)
            p[axis], p[others[0]], p[others[1]] = value, a * s, b * s
            corners.append(p)
        layers = [(np.array(corners), lv["surface"])]
        if name in boards:
            origin, u, v = _face_frame(name, s)
            lo, hi = m, s - m
            board = np.array([origin + a * u + b * v
                              for a, b in ((lo, lo), (hi, lo), (hi, hi), (lo, hi))])
            layers.append((board, lv["white"]))
            on_face = np.all(np.abs(squares[:, :, axis] - value) <= tol, axis=1)
            layers.extend((sq, lv["black"]) for sq in squares[on_face])
        out.append({"name": name, "normal": normal, "point": corners[0], "layers": layers})
    return out


def _drawn_faces(camera, faces):
    """The faces that face the camera, far to near (painter's order)."""
    c = camera.position
    drawn = [(camera.depths(f["layers"][0][0]).mean(), f) for f in faces
             if f["normal"] @ (c - f["point"]) > 0]          # the others are seen from behind
    return [f for _, f in sorted(drawn, key=lambda item: -item[0])]


def visible_faces(camera, target):
    """Names of the cube's faces that the camera sees from the front, in drawing order.

    A face with outward normal ``n`` through ``p0`` faces the camera centre ``C`` when
    :math:`n \\cdot (C - p_0) > 0` (back-face culling); the others are not drawn.  The list
    runs far to near (decreasing mean depth of the face's corners), the order in which
    :func:`render_target` paints them.
    """
    return [f["name"] for f in _drawn_faces(camera, cube_polygons(target))]


def _clip_near(P, near):
    """Sutherland-Hodgman clip of a polygon in camera coordinates to Z >= near."""
    out = []
    n = len(P)
    for i in range(n):
        a, b = P[i], P[(i + 1) % n]
        a_in, b_in = a[2] >= near, b[2] >= near
        if a_in:
            out.append(a)
        if a_in != b_in:
            t = (near - a[2]) / (b[2] - a[2])
            out.append(a + t * (b - a))
    return np.array(out) if len(out) >= 3 else None


def _project_camera(camera, P):
    return np.column_stack([camera.ox - camera.fx * P[:, 0] / P[:, 2],
                            camera.oy - camera.fy * P[:, 1] / P[:, 2]])


def _rasterise(buffer, poly, level, ss):
    """Paint the samples of ``buffer`` (H*ss, W*ss) that fall inside a convex polygon (pixels).

    Sample ``(r, c)`` sits at ``x = (c + 1/2)/ss - 1/2``, ``y = (r + 1/2)/ss - 1/2``.  For each
    row of samples the polygon covers one interval ``[x_left, x_right]``, found from the
    crossings of the row with the polygon's edges.
    """
    H, W = buffer.shape
    xmin, ymin = poly.min(axis=0)
    xmax, ymax = poly.max(axis=0)
    c0 = max(int(np.ceil((xmin + 0.5) * ss - 0.5)), 0)
    c1 = min(int(np.floor((xmax + 0.5) * ss - 0.5)), W - 1)
    r0 = max(int(np.ceil((ymin + 0.5) * ss - 0.5)), 0)
    r1 = min(int(np.floor((ymax + 0.5) * ss - 0.5)), H - 1)
    if c1 < c0 or r1 < r0:
        return
    ys = (np.arange(r0, r1 + 1) + 0.5) / ss - 0.5
    a, b = poly, np.roll(poly, -1, axis=0)
    ya, yb = a[:, 1][:, None], b[:, 1][:, None]
    dy = yb - ya
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ys[None, :] - ya) / dy
        x = a[:, 0][:, None] + t * (b[:, 0] - a[:, 0])[:, None]
    crosses = (dy != 0) & (((ys >= ya) & (ys < yb)) | ((ys >= yb) & (ys < ya)))
    left = np.where(crosses, x, np.inf).min(axis=0)
    right = np.where(crosses, x, -np.inf).max(axis=0)
    rows = np.isfinite(left)
    if not rows.any():
        return
    # first and last sample column inside [left, right] on each row
    lo = np.clip(np.ceil((left + 0.5) * ss - 0.5), c0, c1 + 1)
    hi = np.clip(np.floor((right + 0.5) * ss - 0.5), c0 - 1, c1)
    cols = np.arange(c0, c1 + 1)
    inside = (cols[None, :] >= lo[:, None]) & (cols[None, :] <= hi[:, None]) & rows[:, None]
    block = buffer[r0:r1 + 1, c0:c1 + 1]
    block[inside] = level


def degrade(image, blur=0.0, noise=0.0, seed=0):
    """Blur an image with a Gaussian and add sensor noise, like a real camera.

    Parameters
    ----------
    image : (h, w) array_like
        Grey levels 0-255.
    blur : float
        Standard deviation of the Gaussian blur, in pixels (0: none).
    noise : float
        Standard deviation of additive white Gaussian noise, in grey levels (0: none).
    seed : int
        Seed of ``numpy.random.default_rng`` for the noise.

    Returns
    -------
    (h, w) ndarray of float
        Clipped to [0, 255].  A new array; ``image`` is not changed.
    """
    img = np.array(image, dtype=float)
    if img.ndim != 2:
        raise ValueError(f"image must be a 2D grey-level array (h, w); got shape {img.shape}")
    blur = _check_nonnegative(blur, "blur")
    noise = _check_nonnegative(noise, "noise")
    if blur > 0:
        img = ndimage.gaussian_filter(img, blur, mode="nearest")
    if noise > 0:
        img += np.random.default_rng(seed).normal(0.0, noise, img.shape)
    return np.clip(img, 0.0, 255.0)


def render_target(camera, target, shape=(512, 512), blur=0.0, noise=0.0, seed=0, *,
                  supersample=SUPERSAMPLE, levels=None, near=1.0):
    """A grey-level image of the calibration cube seen by ``camera`` (Figure 1, Figure 7).

    Parameters
    ----------
    camera : Camera
        Any camera of the chapter's model (eq. 1).
    target : Target
        The cube, from :func:`calibkit.calibration_cube`.
    shape : (int, int)
        ``(height, width)`` of the image in pixels; the chapter's camera has 512 x 512.
    blur : float
        Gaussian blur, standard deviation in pixels (see :func:`degrade`).
    noise : float
        Sensor noise, standard deviation in grey levels of 255.
    seed : int
        Seed of the noise.
    supersample : int
        Samples per pixel along each axis for anti-aliasing (``supersample**2`` per pixel).
    levels : dict, optional
        Grey levels overriding :data:`LEVELS` (``background``, ``surface``, ``white``,
        ``black``).
    near : float
        Near clipping plane, mm in front of the camera.

    Returns
    -------
    (h, w) ndarray of float
        Grey levels in [0, 255].  Pixel ``[i, j]`` is centred on ``(x, y) = (j, i)``; the true
        image of control point ``k`` is ``camera.project(target.points)[k]``.

    Examples
    --------
    >>> import calibkit as ck
    >>> from calibkit.beyond.render import render_target
    >>> img = render_target(ck.chapter_camera(), ck.calibration_cube())
    >>> img.shape, float(img.min()) >= 0, float(img.max()) <= 255
    ((512, 512), True, True)
    """
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be a calibkit Camera; got {type(camera).__name__}")
    h, w = _check_shape(shape)
    if int(supersample) != supersample or supersample < 1:
        raise ValueError(f"supersample must be a positive integer; got {supersample!r}")
    ss = int(supersample)
    near = float(near)
    if not np.isfinite(near) or near <= 0:
        raise ValueError(f"near must be a positive distance in mm; got {near!r}")
    lv = {**LEVELS, **(levels or {})}
    unknown = set(lv) - set(LEVELS)
    if unknown:
        raise ValueError(f"levels has unknown keys {sorted(unknown)}; expected some of "
                         f"{sorted(LEVELS)}")
    drawn = _drawn_faces(camera, cube_polygons(target, lv))
    buffer = np.full((h * ss, w * ss), lv["background"], dtype=np.float32)
    for face in drawn:
        for poly3, level in face["layers"]:
            P = _clip_near(camera.to_camera(poly3), near)
            if P is None:
                continue
            _rasterise(buffer, _project_camera(camera, P), np.float32(level), ss)
    image = buffer.reshape(h, ss, w, ss).mean(axis=(1, 3), dtype=np.float64)
    return degrade(image, blur, noise, seed)
