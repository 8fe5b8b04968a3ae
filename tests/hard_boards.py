"""Photographs of a chessboard that are hard to search, rendered with their true corners.

:func:`render_photo` puts a board through a pinhole camera with OpenCV's radial distortion
``k1`` (``x_d = x_u (1 + k1 r_u^2)`` in normalised coordinates: ``k1 < 0`` is barrel), in front
of a cluttered desk, and then spoils the photo as a real one is spoilt: uneven light, motion
blur, noise, JPEG compression, an upscaling to a large size.  The board can be printed to the
edge of the paper (``margin=0``: black squares end at the desk) or with a white margin.  Every
case is a pure function of its arguments (the clutter and the noise come from ``seed``), so the
tests built on it are repeatable.

:data:`CASES` are the named hard cases of ``tests/test_chessboard.py`` and of
``tests/benchmarks/bench_chessboard.py --hard``.
"""

from __future__ import annotations

import io

import numpy as np
from scipy import ndimage


def _rotation(tilt_x, tilt_y, turn):
    ax, ay, az = np.radians([tilt_x, tilt_y, turn])
    rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    rz = np.array([[np.cos(az), -np.sin(az), 0], [np.sin(az), np.cos(az), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _clutter(shape, rng, level):
    """A desk: a mid-grey base with rectangles, bars and a keyboard-like block of keys."""
    h, w = shape
    desk = np.full(shape, level, float)
    ys, xs = np.mgrid[0:h, 0:w]
    for _ in range(14):
        x0, y0 = rng.uniform(-0.1, 1.0) * w, rng.uniform(-0.1, 1.0) * h
        a, b = rng.uniform(0.05, 0.35) * w, rng.uniform(0.05, 0.35) * h
        t = rng.uniform(0, np.pi)
        u = (xs - x0) * np.cos(t) + (ys - y0) * np.sin(t)
        v = -(xs - x0) * np.sin(t) + (ys - y0) * np.cos(t)
        desk[(np.abs(u) < a / 2) & (np.abs(v) < b / 2)] = rng.uniform(15, 245)
    # keys: small dark squares on a light base, their L corners in rows and columns
    kx, ky = rng.uniform(0, 0.6) * w, rng.uniform(0, 0.6) * h
    pitch = rng.uniform(0.03, 0.05) * w
    block = (xs > kx) & (xs < kx + 0.35 * w) & (ys > ky) & (ys < ky + 0.2 * h)
    desk[block] = 200
    keys = block & ((xs - kx) % pitch < 0.75 * pitch) & ((ys - ky) % pitch < 0.75 * pitch)
    desk[keys] = 40
    return desk


def render_photo(pattern=(13, 12), *, square_px=25.0, k1=-0.25, shape=(480, 640), tilt=(15, -10),
                 turn=5.0, centre=(0.5, 0.5), margin=0.0, desk=110.0, clutter=True, light=0.0,
                 motion=0.0, blur=0.7, noise=2.0, jpeg=None, upscale=1, seed=0, supersample=4):
    """A photo of a chessboard and its true inner corners, in find_chessboard's order.

    Parameters
    ----------
    pattern : (cols, rows)
        Inner corners; the board has ``(cols + 1) x (rows + 1)`` squares, black at its top left.
    square_px : float
        Side of a square near the board's centre, px (before ``upscale``).
    k1 : float
        OpenCV's first radial term, with the focal length 0.9 of the image width.
    shape : (h, w)
        Rendered size (before ``upscale``).
    tilt, turn : degrees
        The board's tilt about the camera's x and y axes, and its turn in the image.
    centre : (fx, fy)
        Where the board's centre lands, as fractions of the width and height.
    margin : float
        White paper around the squares, in squares (0: printed to the edge).
    desk, clutter
        The grey level of the desk, and whether it holds objects with corners.
    light : float
        Uneven light: the brightness falls by this fraction across the image (and a vignette).
    motion : float
        Length of a motion blur, px (a line at 30 degrees).
    blur, noise : float
        Gaussian blur (px) and noise (grey levels) of the sensor.
    jpeg : int, optional
        JPEG quality to compress with (Pillow).
    upscale : int
        Enlarge the photo by this factor (bicubic), as a large photo of a soft lens is.
    seed : int
        The clutter and the noise.

    Returns
    -------
    image : (h * upscale, w * upscale) uint8 ndarray
    corners : (cols * rows, 2) ndarray
        True corners ``(x, y)``; their first corner and direction follow find_chessboard's rule
        only up to the board's symmetries (compare with ``same_grid``).
    """
    from PIL import Image

    cols, rows = pattern
    h, w = shape
    rng = np.random.default_rng(seed)
    f = 0.9 * w
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    R = _rotation(*tilt, turn)
    z = f / square_px
    mid = np.array([(cols - 1) / 2, (rows - 1) / 2, 0.0])
    aim = np.array([(centre[0] * (w - 1) - c[0]) / f, (centre[1] * (h - 1) - c[1]) / f, 1.0])
    t = z * aim - R @ mid
    Hn = np.column_stack([R[:, 0], R[:, 1], t])              # board (u, v, 1) -> ray
    Hinv = np.linalg.inv(Hn)

    def board_coords(x, y):
        xd, yd = (x - c[0]) / f, (y - c[1]) / f
        xu, yu = xd.copy(), yd.copy()
        for _ in range(30):                                  # invert x_d = x_u (1 + k1 r_u^2)
            s = 1 + k1 * (xu * xu + yu * yu)
            xu, yu = xd / s, yd / s
        q = Hinv @ np.stack([xu.ravel(), yu.ravel(), np.ones(xu.size)])
        return (q[0] / q[2]).reshape(x.shape), (q[1] / q[2]).reshape(x.shape)

    def shade(x, y):
        u, v = board_coords(x, y)
        board = (u >= -1) & (u < cols) & (v >= -1) & (v < rows)
        paper = (u >= -1 - margin) & (u < cols + margin) & (v >= -1 - margin) & \
            (v < rows + margin)
        black = (np.floor(u) + np.floor(v)) % 2 == 0
        value = np.where(board & black, 25.0, 230.0)
        return value, paper.astype(float)

    ys, xs = np.mgrid[0:h, 0:w].astype(float)
    value, alpha = shade(xs, ys)
    mixed = (ndimage.maximum_filter(value * 2 + alpha, 3) != ndimage.minimum_filter(
        value * 2 + alpha, 3))
    o = (np.arange(supersample) + 0.5) / supersample - 0.5
    dx, dy = (a.ravel() for a in np.meshgrid(o, o))
    sv, sa = shade(xs[mixed][:, None] + dx, ys[mixed][:, None] + dy)
    value[mixed] = (sv * sa).sum(1) / np.maximum(sa.sum(1), 1e-9)
    alpha[mixed] = sa.mean(1)
    background = _clutter(shape, rng, desk) if clutter else np.full(shape, desk)
    image = alpha * value + (1 - alpha) * background
    if light:
        a = rng.uniform(0, 2 * np.pi)
        ramp = ((xs / w - 0.5) * np.cos(a) + (ys / h - 0.5) * np.sin(a)) + 0.5
        vignette = ((xs - c[0]) ** 2 + (ys - c[1]) ** 2) / (c ** 2).sum()
        image = image * (1 - light * ramp) * (1 - 0.3 * light * vignette)
    if motion:
        n = int(np.ceil(motion)) | 1
        kernel = np.zeros((n, n))
        for s in np.linspace(-motion / 2, motion / 2, 4 * n):
            kernel[int(round(n // 2 + s * np.sin(np.pi / 6))),
                   int(round(n // 2 + s * np.cos(np.pi / 6)))] += 1
        image = ndimage.convolve(image, kernel / kernel.sum(), mode="nearest")
    if blur:
        image = ndimage.gaussian_filter(image, blur, mode="nearest")
    image = image + rng.normal(0, noise, image.shape)
    image = np.clip(np.round(image), 0, 255).astype(np.uint8)
    j, i = np.mgrid[0:rows, 0:cols]
    ray = Hn @ np.stack([i.ravel(), j.ravel(), np.ones(i.size)])
    xu, yu = ray[0] / ray[2], ray[1] / ray[2]
    s = 1 + k1 * (xu * xu + yu * yu)
    corners = np.column_stack([f * xu * s + c[0], f * yu * s + c[1]])
    if upscale > 1:
        big = Image.fromarray(image).resize((w * upscale, h * upscale), Image.BICUBIC)
        image = np.asarray(big)
        corners = (corners + 0.5) * upscale - 0.5
    if jpeg:
        buffer = io.BytesIO()
        Image.fromarray(image).save(buffer, format="JPEG", quality=int(jpeg))
        image = np.asarray(Image.open(buffer).convert("L"))
    return image, corners


def same_grid(found, truth, pattern):
    """RMS distance (px) of found to the true corners, after checking that found is the true
    grid in one of its symmetric orders (rows to rows, never mislinked); raises AssertionError
    otherwise."""
    cols, rows = pattern
    d = np.hypot(*(found[:, None] - truth[None]).transpose(2, 0, 1))
    perm = d.argmin(axis=1).reshape(rows, cols)
    ref = np.arange(cols * rows).reshape(rows, cols)
    assert any(np.array_equal(perm, p) for p in (ref, ref[::-1], ref[:, ::-1], ref[::-1, ::-1])), \
        "the corners found are not the board's grid in any of its orders (mislinked)"
    return float(np.sqrt(np.mean(np.sum((found - truth[perm.ravel()]) ** 2, axis=1))))


#: Named hard cases: keyword arguments of render_photo.  The first is the issue's failing set:
#: 13 x 12 inner corners, 25 px squares, k1 = -0.25, printed to the edge, a cluttered desk.
CASES = {
    "issue set (13x12, 25 px, k1 -0.25, no margin)": {},
    "squares 15 px": dict(square_px=15.0, pattern=(9, 6)),
    "squares 20 px, 13x12": dict(square_px=20.0),
    "k1 -0.4": dict(k1=-0.4, square_px=22.0, pattern=(11, 8)),
    "k1 +0.2": dict(k1=0.2, square_px=22.0, pattern=(11, 8)),
    "touching the border": dict(centre=(0.28, 0.5), pattern=(9, 6), square_px=30.0, k1=-0.3,
                                tilt=(0, 0), turn=0.0),
    "uneven light": dict(light=0.7),
    "motion blur 4 px": dict(motion=4.0),
    "JPEG quality 30": dict(jpeg=30),
    "dark desk, no margin": dict(desk=35.0),
    "white margin": dict(margin=0.5),
    "strong tilt": dict(tilt=(45, 20), turn=20.0, square_px=28.0, pattern=(9, 6)),
    "6000x4000 (1200x800 upscaled x5)": dict(shape=(800, 1200), square_px=40.0, upscale=5),
}
