r"""A printed chessboard in real photographs: find its inner corners, and print one at exact scale.

:func:`find_chessboard` takes notebook 09's saddle-point detector (:mod:`calibkit.beyond.features`)
from
rendered images to photographs, where the light is uneven, the lens bends straight lines, the
board may be blurred or close to the image border, and the background is full of other corners:

1. **Candidates.**  Peaks of the saddle response (:func:`calibkit.detect_corners`, at scale
   ``sigma`` 1.5 px, keeping responses down to 2 % of the strongest, so corners of a seventh of
   the best contrast, in shadow, stay), refined by the saddle fit (:func:`calibkit.refine_corners`);
   what is no saddle (most L and T corners of the background and of the board's outer edge)
   drops out.  Each candidate also gets its two edge directions: the lines through it where the
   smoothed image keeps the corner's grey level, the null directions of its Hessian (for an X
   corner of lines with normals ``n1, n2`` the smoothed image is about
   :math:`k (n_1 \cdot d)(n_2 \cdot d)` near it).
2. **Growing a grid.**  From a seed (a candidate, its nearest neighbours along each of its edge
   lines, and the fourth corner they predict) the grid grows ring by ring: a homography fitted
   (normalised DLT) to the corners already found within two cells, among them a whole 2 x 2
   block, predicts where each next corner should be.  The nearest candidate is taken only when
   it lies within 0.3 of the local spacing, clearly nearer than any other (the second nearest at
   least twice as far, plus a tenth of the spacing), claimed by no other cell, and when one of
   its edge lines points at each of its neighbours in the grid (within 25°); a cell closed in
   by three or four found neighbours needs no edge lines (on a steeply foreshortened board
   they are poor, and the neighbours place it well).  Homographies follow perspective exactly,
   and over two cells they follow lens distortion closely enough.
3. **Checks.**  A grid without holes must be exactly ``pattern_size`` (either way round): a
   larger one is a board with more corners than asked for, a smaller one a board cut by the
   image border or covered in part; both are passed over, never cut to size.  Every row and
   column must be a smooth curve (bending below 0.15 of the span of three neighbours, ratios of
   neighbouring intervals in [0.5, 2]), every cell a convex quadrilateral of one winding, and the
   squares' grey levels must alternate like a chessboard's.  A board printed to the edge of the
   paper meets the desk in junctions that can look like corners, and the growth may take a few
   of them: a grid with holes or one that fails the checks is the board when exactly one
   window of ``pattern_size`` in it is complete, passes the checks and has at most half-filled
   lines of cells around it (more would be a larger board).  Other seeds are tried until a grid
   passes, then the search again at ``sigma`` 3 px (blurred photos), unless the first search saw
   a consistent board of other counts (the scale was right, the pattern size is not); if none
   passes, ``None``: never a wrongly ordered or mislinked grid.
4. **Order and sub-pixel positions.**  The corners are put in OpenCV's order (below) and refined
   at full resolution by ``cv2.cornerSubPix``'s own iteration
   (:func:`calibkit.beyond.features.corner_subpix`: raw pixels, bilinear samples, central
   differences,
   its Gaussian mask; ``winSize=(5, 5)`` as OpenCV's own calibration test, criteria
   ``(EPS + COUNT, 30, 0.001)``), or, with ``refine="saddle"``, by the saddle fit.  Where it
   finds no fixed point in that window (a blurred photo) the whole board is refined again with
   a larger one (7, 9, 13, 17, 25 px half-width, at most a third of a square).  A corner closer
   than the window to the image border gets a window that fits.  Photos larger than 1280 px
   are searched reduced by an integer factor (a 12 MP photo at a quarter, 1000 x 750), and
   refined at full resolution.

Conventions
-----------
``pattern_size = (cols, rows)`` counts **inner corners**, as OpenCV's ``patternSize``: a board of
10 x 7 squares is ``(9, 6)``.  The result has ``cols * rows`` rows ``(x, y)`` (pixel centres at
integer coordinates, x right, y down, as OpenCV and :mod:`calibkit.beyond.features`) in the order of
``cv2.findChessboardCornersSB``: ``rows`` rows of ``cols`` corners each, so corner ``(i, j)``
(``i`` along a row, ``j`` the row) is ``corners[j * cols + i]`` and its board coordinates are
``(i * square, j * square, 0)`` (:func:`board_points`).  Corner 0 is the one whose square
``(0, 0)``-``(1, 1)`` is **white** (lighter), and the rows turn clockwise on the screen into the
columns: the cross product of ``corners[1] - corners[0]`` and ``corners[cols] - corners[0]`` is
positive in image coordinates (y down).  On OpenCV's 26 sample photographs, turned by quarter
turns and mirrored too, this is exactly ``findChessboardCornersSB``'s order; the classic
``cv2.findChessboardCorners`` returns the same corners in the reverse order there (``[::-1]``: a
half turn of the board frame in its own plane, which calibrates the same camera).  For a board
with ``cols + rows`` odd (one count even, the other odd) these two rules fix the order uniquely;
a board with ``cols + rows`` even looks the same after a half turn, and there corner 0 is the
one of the two candidates nearer the image's top left corner (smaller ``x + y``): repeatable,
but tied to the image, not to the board.  OpenCV advises boards of the first kind for that
reason.

Accuracy and reach (``tests/test_chessboard.py`` checks them, ``python
tests/benchmarks/bench_chessboard.py`` prints them per photo).  Against
``findChessboardCornersSB(..., CALIB_CB_NORMALIZE_IMAGE | CALIB_CB_ACCURACY)`` +
``cornerSubPix(winSize=(5, 5))`` on the real sets of the data directory: OpenCV's 26 samples
26 found (SB 26), corners 0.000-0.001 px RMS from OpenCV's (the same iteration from the same
start); the dash camera (1280 x 720, strong barrel distortion, boards at the border) 18 of 20
(SB 17 in the benchmark, 18 in its SOURCE.txt; both miss calibration1 and 5, cut by the
border), 0.000-0.001 px; the webcam 14 of 14 (SB 14), 0.004-0.006 px; the iPhone video frames
14 of 14 (SB 14), 0.004-0.008 px (there Pillow's and OpenCV's grey levels of the colour PNGs
differ by a level); the 12 MP phone photos 14 of 15 (SB 13 in the benchmark, 14 in its
SOURCE.txt; both miss BURST027), 0.000-0.003 px, except BURST041, blurred, where OpenCV's
cornerSubPix gives up (it moves more than its window) and keeps SB's own corners while this
refinement settles in a 17 px window, 2.0 px RMS away (both fit one homography equally well,
1.22 and 1.20 px RMS).  ``cv2.calibrateCamera`` on OpenCV's samples gives the same
RMS from these corners as from OpenCV's (0.1954 and 0.2070 px for the left and right camera).
With ``refine="saddle"`` the corners land 0.1-0.2 px from cornerSubPix's and calibrate with a
lower RMS (0.164 and 0.162 px): the point symmetry of an X corner locates it better than edge
gradients do.  Per photo the search and refinement take 0.42-0.52 of the time of SB +
cornerSubPix at 640 x 480 to 1280 x 720 (medians per set), and 0.03 of it at 12 MP (2.0 s
against 76 s on a shared, loaded machine; SOURCE.txt times SB alone at 1.8 s on an idle core).

On rendered photos with known corners (``tests/hard_boards.py``: 13 x 12 corners of 25 px
squares printed to the paper's edge, k1 = -0.25, a cluttered desk, and one hardship at a time;
3 seeds each, ``bench_chessboard.py --hard``) every board is found, in order, never mislinked,
and where SB finds it: squares of 5-25 px (0.05-0.10 px RMS from the truth), k1 from -0.5 to
+0.2 (0.05 px), boards touching the image border (0.11 px; SB finds 2 of 3), light falling by
90 % across the image (0.07 px), motion blur up to 12 px (0.05-0.20 px), Gaussian blur 4 px
with noise (0.12 px, through the saddle-fit fallback), JPEG quality down to 5 (0.10 px at
quality 30, 0.41 px at 5), a dark desk against the black edge squares, tilts up to 70 degrees
(0.12 px; SB finds none of 3 at 70), and 6000 x 4000 photos (a 1200 x 800 render upscaled 5
times, 0.22 px at full size).  The 20 views of the issue's failing set, re-made, are all
found (SB 20).  Where cornerSubPix's 11 x 11 window is too small for the blur (motion blur 12
px, JPEG quality 5, Gaussian blur 2.5 px) SB's own ``CALIB_CB_ACCURACY`` corners are 2-4.5 times
nearer the truth than cornerSubPix's and ours.

What defeats it, measured: motion blur of 20 px (0 of 3; SB 3 of 3, at 0.15 px), a hard shadow
edge running through corners (those corners are no saddles; a soft one, as cast by a hand or a
lamp, is fine), and two boards of the asked size in one photo (the first that passes is
returned).  These give ``None`` or the other board, never a mislinked grid.

:func:`chessboard_pattern` writes such a board as a PDF to print at 100 %, with a 100 mm ruler
to check the print.

References
----------
.. [1] OpenCV, ``findChessboardCornersSB``, ``cornerSubPix`` (Camera Calibration and 3D
       Reconstruction; Feature Detection), https://docs.opencv.org/.
.. [2] L. Lucchese and S. K. Mitra, "Using saddle points for subpixel feature detection in camera
       calibration targets", Asia-Pacific Conference on Circuits and Systems, 2002.
.. [3] A. Geiger, F. Moosmann, Ö. Car and B. Schuster, "Automatic camera and range sensor
       calibration using a single shot", ICRA 2012 (growing a chessboard from a seed).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from .features import corner_subpix, detect_corners, refine_corners

__all__ = ["HEIC_SUFFIXES", "ORIENTATIONS", "PAGES", "board_points", "chessboard_pattern",
           "find_chessboard", "load_photo", "orient_pixels", "pattern_figure", "read_image",
           "to_grey"]

#: Luma weights of ITU-R BT.601, as ``cv2.cvtColor(..., COLOR_RGB2GRAY)`` and Pillow's "L".
_LUMA = np.array([0.299, 0.587, 0.114])


# ------------------------------------------------------------------------------------ input


#: What the EXIF orientation tag (274) asks a viewer to do with the stored pixels (as
#: ``PIL.ImageOps.exif_transpose`` and ``cv2.imread`` do); 1 (or no tag) is none of these.
ORIENTATIONS = {2: "mirrored left-right", 3: "turned 180 degrees", 4: "mirrored top-bottom",
                5: "mirrored about the main diagonal", 6: "turned 90 degrees clockwise",
                7: "mirrored about the other diagonal", 8: "turned 90 degrees anticlockwise"}

#: File endings of HEIC/HEIF photos (iPhones' default), read through the package pillow-heif.
HEIC_SUFFIXES = (".heic", ".heif")


def orient_pixels(pixels, orientation):
    """The stored pixels as a viewer shows them under an EXIF ``orientation`` (1-8).

    The same arrays as ``PIL.ImageOps.exif_transpose`` gives, on numpy arrays.
    """
    a = np.asarray(pixels)
    turn = {1: lambda x: x, 2: lambda x: x[:, ::-1], 3: lambda x: x[::-1, ::-1],
            4: lambda x: x[::-1], 5: lambda x: x.swapaxes(0, 1),
            6: lambda x: np.rot90(x, -1), 7: lambda x: x[::-1, ::-1].swapaxes(0, 1),
            8: lambda x: np.rot90(x, 1)}
    if orientation not in turn:
        raise ValueError(f"orientation must be an EXIF orientation 1-8; got {orientation!r}")
    return np.ascontiguousarray(turn[orientation](a))


def load_photo(source, name=None):
    """A photo's stored grey pixels and its EXIF orientation (1 when it has none).

    Parameters
    ----------
    source : str, path-like or file object
    name : str, optional
        The file name (for messages, and to know a HEIC photo given as a file object).

    Returns
    -------
    pixels : (h, w) ndarray
        uint8 for 8-bit photos (colour by BT.601 luma, Pillow's "L", as ``cv2.imread``'s
        ``IMREAD_GRAYSCALE``), float for 16-bit and float images; the stored pixel grid, not
        turned.
    orientation : int

    Raises
    ------
    ValueError
        If it cannot be read as an image, or is a HEIC photo and pillow-heif is not installed
        (the message names the file and the fix).
    """
    from PIL import Image, UnidentifiedImageError

    name = str(name if name is not None else source)
    if Path(name).suffix.lower() in HEIC_SUFFIXES:
        try:
            from pillow_heif import register_heif_opener
        except ImportError:
            raise ValueError(f"{name} is a HEIC photo: reading it needs the package "
                             f"pillow-heif (python -m pip install pillow-heif), or export the "
                             f"photos as JPEG") from None
        register_heif_opener()
    try:
        with Image.open(source) as im:
            im.load()
            orientation = int(im.getexif().get(274, 1) or 1)
            if im.mode in ("I;16", "I;16B", "I;16L", "I", "F"):
                pixels = np.asarray(im, dtype=float)
            else:
                pixels = np.asarray(im.convert("L"))
    except (UnidentifiedImageError, OSError) as exc:
        raise ValueError(f"cannot read {name} as an image ({exc}); give a JPEG, PNG or another "
                         f"format Pillow reads") from exc
    return pixels, orientation if orientation in ORIENTATIONS else 1


def read_image(path, orient=True):
    """Read a photograph with Pillow as a float grey-level array (0-255), as viewers show it.

    Colour is converted by BT.601 luma (Pillow's "L", as OpenCV's ``IMREAD_GRAYSCALE``).  The
    EXIF orientation tag is applied (``orient=True``: the photo as every viewer and
    ``cv2.imread`` show it, so a photo taken in portrait is taller than wide); with
    ``orient=False`` the stored pixel grid comes back as it is.  HEIC photos are read where the
    package pillow-heif is installed.

    Parameters
    ----------
    path : str or path-like
    orient : bool

    Returns
    -------
    (h, w) ndarray of float

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If Pillow cannot read it as an image, or it is a HEIC photo without pillow-heif (the
        message names the file and the fix).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"image file not found: {path}")
    pixels, orientation = load_photo(path)
    if orient:
        pixels = orient_pixels(pixels, orientation)
    return to_grey(pixels)


def to_grey(image, name="image"):
    """An image as a 2D float array: grey levels as they are, RGB(A) by BT.601 luma.

    Raises
    ------
    ValueError
        For anything but a 2D array or an (h, w, 3) / (h, w, 4) colour array of real numbers,
        for non-finite values and for images smaller than 16 x 16 pixels.
    """
    arr = np.asarray(image)
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer)
                                 or np.issubdtype(arr.dtype, np.floating)):
        raise ValueError(f"{name} must hold integer or floating-point grey levels (e.g. uint8 or "
                         f"float); got dtype {arr.dtype}")
    if arr.ndim == 3 and arr.shape[2] in (3, 4):
        arr = arr[..., :3].astype(float) @ _LUMA
    elif arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[..., 0]
    elif arr.ndim != 2:
        raise ValueError(f"{name} must be a grey-level (h, w) array or an RGB (h, w, 3) array; "
                         f"got shape {arr.shape}")
    arr = np.asarray(arr, dtype=float)
    if min(arr.shape) < 16:
        raise ValueError(f"{name} must be at least 16 x 16 pixels; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf); replace them first")
    return arr


def _pattern_size(pattern_size):
    try:
        cols, rows = pattern_size
    except (TypeError, ValueError):
        raise ValueError(f"pattern_size must be two integers (cols, rows) of inner corners, as "
                         f"OpenCV's patternSize, e.g. (9, 6) for a board of 10 x 7 squares; got "
                         f"{pattern_size!r}") from None
    ok = all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (cols, rows))
    if not ok or cols < 2 or rows < 2:
        raise ValueError(f"pattern_size must be two integers >= 2 (cols, rows) counting inner "
                         f"corners, as OpenCV's patternSize, e.g. (9, 6) for a board of 10 x 7 "
                         f"squares; got {pattern_size!r}")
    return int(cols), int(rows)


def board_points(pattern_size, square=1.0):
    """The board's corners in its own frame, in :func:`find_chessboard`'s order.

    Corner ``j * cols + i`` is at ``(i * square, j * square, 0)``.

    Returns
    -------
    (cols * rows, 3) ndarray
    """
    cols, rows = _pattern_size(pattern_size)
    square = float(square)
    if not np.isfinite(square) or square <= 0:
        raise ValueError(f"square must be a positive side length (e.g. mm); got {square!r}")
    j, i = np.mgrid[0:rows, 0:cols]
    return np.column_stack([i.ravel() * square, j.ravel() * square, np.zeros(cols * rows)])


# ------------------------------------------------------------------------------- candidates


def _edge_directions(hxx, hxy, hyy):
    """Unit vectors (K, 2, 2) of the two null directions of each saddle Hessian."""
    tr, det = hxx + hyy, hxx * hyy - hxy * hxy
    disc = np.sqrt(np.maximum(tr * tr / 4 - det, 0))
    l1, l2 = tr / 2 + disc, tr / 2 - disc                   # l1 > 0 > l2 at a saddle
    theta = 0.5 * np.arctan2(2 * hxy, hxx - hyy)            # direction of e1 (eigenvalue l1)
    e1 = np.column_stack([np.cos(theta), np.sin(theta)])
    e2 = np.column_stack([-np.sin(theta), np.cos(theta)])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.sqrt(np.clip(-l1 / np.where(l2 < 0, l2, -np.inf), 0, None))
    c, s = 1 / np.sqrt(1 + t * t), t / np.sqrt(1 + t * t)
    d1 = c[:, None] * e1 + s[:, None] * e2
    d2 = c[:, None] * e1 - s[:, None] * e2
    return np.stack([d1, d2], axis=1)


#: Saddle responses kept, as a fraction of the strongest (a corner of a third of the strongest
#: contrast has a ninth of its response), and at most this many candidates, strongest first.
_THRESHOLD, _MAX_CANDIDATES = 0.02, 800


def _candidates(img, smooth, sigma):
    """Saddle points of the image: positions (K, 2) and edge directions (K, 2, 2).

    ``smooth`` is the image smoothed at ``sigma``; its Hessian at each candidate is taken by
    central differences of bilinear samples.
    """
    found = detect_corners(img, sigma=sigma, threshold=_THRESHOLD,
                           min_distance=max(2, round(2 * sigma)), max_corners=_MAX_CANDIDATES)
    pts = refine_corners(img, found, window=max(2, round(1.5 * sigma)), sigma=max(1.0, sigma / 2),
                         tol=0.01)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts):                                            # two peaks, one saddle: keep one
        keep = np.ones(len(pts), bool)
        for a, b in cKDTree(pts).query_pairs(1.0):
            keep[max(a, b)] = False
        pts = pts[keep]
    h = 1.0
    offsets = np.array([[0, 0], [h, 0], [-h, 0], [0, h], [0, -h], [h, h], [-h, -h], [h, -h],
                        [-h, h]])
    where = pts[:, None, :] + offsets[None]
    s = ndimage.map_coordinates(smooth, [where[..., 1].ravel(), where[..., 0].ravel()], order=1,
                                mode="nearest").reshape(where.shape[:2])
    hxx = s[:, 1] - 2 * s[:, 0] + s[:, 2]
    hyy = s[:, 3] - 2 * s[:, 0] + s[:, 4]
    hxy = (s[:, 5] + s[:, 6] - s[:, 7] - s[:, 8]) / 4
    return pts, _edge_directions(hxx, hxy, hyy)


# -------------------------------------------------------------------------------- the grid

#: Cell offsets (di, dj) of the 5 x 5 window whose corners predict the window's centre.
_WIN = np.array([(di, dj) for dj in range(-2, 3) for di in range(-2, 3)], float)
_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def _predict(points, mask):
    """Where the centre cell of each 5 x 5 window lies: local homographies, batched.

    ``points`` (F, 25, 2) are the corners of the window's cells (``_WIN`` order), ``mask`` (F, 25)
    which are there.  A homography from the cells' offsets to their image points is fitted to
    each window by the normalised DLT (rows of absent cells are zero, which leaves the null space
    unchanged).  Returns the predicted centres (F, 2) and the local spacing (F,): the shortest
    distance from the centre to its four predicted neighbours.
    """
    w = mask.astype(float)
    n = np.maximum(w.sum(1), 1)
    points = np.where(mask[..., None], points, 0.0)
    c = points.sum(1) / n[:, None]
    d = np.where(mask[..., None], points - c[:, None], 0.0)
    scale = np.sqrt(2) / np.maximum(np.sqrt((d**2).sum(-1)).sum(1) / n, 1e-12)
    d = d * scale[:, None, None]
    u, v = _WIN[:, 0] / 2, _WIN[:, 1] / 2                       # cell offsets, in [-1, 1]
    F = len(points)
    A = np.zeros((F, 25, 2, 9))
    A[:, :, 0, 0], A[:, :, 0, 1], A[:, :, 0, 2] = u, v, 1
    A[:, :, 0, 6], A[:, :, 0, 7], A[:, :, 0, 8] = -d[..., 0] * u, -d[..., 0] * v, -d[..., 0]
    A[:, :, 1, 3], A[:, :, 1, 4], A[:, :, 1, 5] = u, v, 1
    A[:, :, 1, 6], A[:, :, 1, 7], A[:, :, 1, 8] = -d[..., 1] * u, -d[..., 1] * v, -d[..., 1]
    A = (A * w[:, :, None, None]).reshape(F, 50, 9)
    H = np.linalg.eigh(np.einsum("fki,fkj->fij", A, A))[1][..., 0].reshape(F, 3, 3)
    q = np.array([[0, 0, 1]] + [[di / 2, dj / 2, 1] for di, dj in _STEPS], float)   # (5, 3)
    img = np.einsum("fij,kj->fki", H, q)
    with np.errstate(divide="ignore", invalid="ignore"):
        img = img[..., :2] / img[..., 2:]
    img = img / scale[:, None, None] + c[:, None]
    step = np.hypot(*(img[:, 1:] - img[:, :1]).transpose(2, 0, 1)).min(axis=1)
    return img[:, 0], step


class _Grower:
    """Grows one grid of candidates from a seed on a canvas of cells (index -1: empty)."""

    def __init__(self, pts, dirs, max_extent):
        self.pts, self.dirs, self.tree = pts, dirs, cKDTree(pts)
        self.pts_pad = np.vstack([pts, [np.nan, np.nan]])          # index -1: no point
        self.max_extent = max_extent
        self.cos_tol = np.cos(np.radians(25))

    def seeds(self):
        """Every seed, (S, 4) candidate indices: a candidate, its nearest neighbour along each
        of its edge lines, and the candidate at the fourth corner they predict."""
        pts, dirs = self.pts, self.dirs
        K = len(pts)
        dist, nb = self.tree.query(pts, k=min(9, K))
        dist, nb = dist[:, 1:], nb[:, 1:]
        v = pts[np.minimum(nb, K - 1)] - pts[:, None]
        picks = []
        for e in range(2):
            along = np.isfinite(dist) & (np.abs(np.einsum("knd,kd->kn", v, dirs[:, e])) >=
                                         self.cos_tol * dist)
            first = np.argmax(along, axis=1)
            picks.append(np.where(along.any(axis=1), nb[np.arange(K), first], -1))
        a, b = picks
        k = np.nonzero((a >= 0) & (b >= 0) & (a != b))[0]
        a, b = a[k], b[k]
        fourth = pts[a] + pts[b] - pts[k]
        r = 0.3 * np.minimum(np.hypot(*(pts[a] - pts[k]).T), np.hypot(*(pts[b] - pts[k]).T))
        dd, m = self.tree.query(fourth)
        ok = (dd <= r) & (m != k) & (m != a) & (m != b)
        return np.column_stack([k, a, b, m])[ok]

    def grow(self, seed):
        """The grid grown from a seed: an (n, n) canvas of candidate indices (-1: empty)."""
        size = 2 * self.max_extent + 7
        idx = np.full((size, size), -1)            # idx[j, i]
        o = size // 2
        idx[o, o], idx[o, o + 1], idx[o + 1, o], idx[o + 1, o + 1] = seed
        used = np.zeros(len(self.pts), bool)
        used[list(seed)] = True
        while True:
            jj, ii, win = self._frontier(idx)
            if len(jj) == 0:
                break
            m, near = self._nearest_candidates(win, used)
            # a cell closed in by three or four found neighbours is placed well enough by
            # them: there the candidate's edge lines (poor on a steeply foreshortened board)
            # are not asked for
            closed = sum((idx[jj + dj, ii + di] >= 0).astype(int) for di, dj in _STEPS) >= 3
            ok = near & (closed | self._edges_point_at_neighbours(idx, jj, ii, m))
            if not ok.any():
                break
            idx[jj[ok], ii[ok]] = m[ok]
            used[m[ok]] = True
            rows, cols = np.nonzero(idx >= 0)
            if max(np.ptp(rows), np.ptp(cols)) + 1 > self.max_extent:
                break                                # larger than the board asked for
        return idx

    def _frontier(self, idx):
        """The empty cells next to the grid whose 5 x 5 window holds a whole 2 x 2 block of
        found cells (a well-posed homography): their rows, columns and windows (F, 25)."""
        size = len(idx)
        filled = idx >= 0
        frontier = np.zeros_like(filled)
        frontier[1:] |= filled[:-1]
        frontier[:-1] |= filled[1:]
        frontier[:, 1:] |= filled[:, :-1]
        frontier[:, :-1] |= filled[:, 1:]
        frontier &= ~filled
        jj, ii = np.nonzero(frontier)
        inside = (jj >= 2) & (jj < size - 2) & (ii >= 2) & (ii < size - 2)
        jj, ii = jj[inside], ii[inside]
        win = idx[jj[:, None] + _WIN[None, :, 1].astype(int),
                  ii[:, None] + _WIN[None, :, 0].astype(int)]
        f = (win >= 0).reshape(-1, 5, 5)
        block = (f[:, :-1, :-1] & f[:, 1:, :-1] & f[:, :-1, 1:] & f[:, 1:, 1:]).any((1, 2))
        return jj[block], ii[block], win[block]

    def _nearest_candidates(self, win, used):
        """For each frontier cell, the candidate nearest to where its window's homography puts
        it, and whether to take it: within 0.3 of the local spacing, the second nearest at least
        twice as far (plus a tenth of the spacing), not in the grid yet, wanted by no other
        cell."""
        pred, step = _predict(self.pts_pad[win], win >= 0)
        ok = np.all(np.isfinite(pred), axis=1) & (step > 0)
        dd, m = self.tree.query(np.where(ok[:, None], pred, 0.0), k=2)
        ok &= (dd[:, 0] <= 0.3 * step) & (dd[:, 1] >= 2 * dd[:, 0] + 0.1 * step)
        m = m[:, 0]
        ok &= ~used[m]
        counts = np.bincount(m[ok], minlength=len(self.pts))
        return m, ok & (counts[m] == 1)

    def _edges_point_at_neighbours(self, idx, jj, ii, m):
        """Whether an edge line of each candidate m points at each of its cell's neighbours
        already in the grid (within the angle tolerance)."""
        ok = np.ones(len(m), bool)
        for di, dj in _STEPS:
            nb = idx[jj + dj, ii + di]
            v = self.pts_pad[nb] - self.pts[m]
            length = np.hypot(v[:, 0], v[:, 1])
            with np.errstate(divide="ignore", invalid="ignore"):
                cos = np.abs(np.einsum("fkd,fd->fk", self.dirs[m], v)).max(1) / length
            ok &= (nb < 0) | (cos >= self.cos_tol)
        return ok


def _bounding_grid(idx):
    """The grown canvas cut to the grid's bounding box (-1: a hole)."""
    rows, cols = np.nonzero(idx >= 0)
    return idx[rows.min():rows.max() + 1, cols.min():cols.max() + 1]


def _pattern_windows(sub, cols, rows):
    """The hole-free windows of exactly (cols, rows) corners (either way round) in a grown
    grid with holes or spurious cells, as index arrays, each only when the lines of cells just
    outside it are at most half filled (else the board is larger than the window)."""
    filled = sub >= 0
    out = []
    for r, c in {(rows, cols), (cols, rows)}:
        for j in range(sub.shape[0] - r + 1):
            for i in range(sub.shape[1] - c + 1):
                if not filled[j:j + r, i:i + c].all():
                    continue
                around = [filled[j - 1, i:i + c] if j > 0 else None,
                          filled[j + r, i:i + c] if j + r < sub.shape[0] else None,
                          filled[j:j + r, i - 1] if i > 0 else None,
                          filled[j:j + r, i + c] if i + c < sub.shape[1] else None]
                if all(a is None or 2 * a.sum() <= len(a) for a in around):
                    out.append(sub[j:j + r, i:i + c])
    return out


def _smooth_and_convex(g):
    """Rows and columns smooth curves, every cell convex with one winding."""
    for lines in (g, g.transpose(1, 0, 2)):
        if lines.shape[1] < 3:
            continue
        a, b, c = lines[:, :-2], lines[:, 1:-1], lines[:, 2:]
        span = c - a
        length = np.linalg.norm(span, axis=-1)
        second = a - 2 * b + c
        normal = np.stack([-span[..., 1], span[..., 0]], -1) / length[..., None]
        if np.any(np.abs((second * normal).sum(-1)) > 0.15 * length):
            return False
        ratio = np.linalg.norm(c - b, axis=-1) / np.linalg.norm(b - a, axis=-1)
        if np.any(ratio < 0.5) or np.any(ratio > 2):
            return False
    p00, p10, p01, p11 = g[:-1, :-1], g[:-1, 1:], g[1:, :-1], g[1:, 1:]

    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    turns = np.stack([cross(p10 - p00, p11 - p10), cross(p11 - p10, p01 - p11),
                      cross(p01 - p11, p00 - p01), cross(p00 - p01, p10 - p00)])
    return bool(np.all(turns > 0) or np.all(turns < 0))


def _cell_colours(smooth, g):
    """+1 (light) / -1 (dark) per cell (nj-1, ni-1) if they alternate as a chessboard, else None."""
    centre = 0.25 * (g[:-1, :-1] + g[:-1, 1:] + g[1:, :-1] + g[1:, 1:])
    level = ndimage.map_coordinates(smooth, [centre[..., 1].ravel(), centre[..., 0].ravel()],
                                    order=1, mode="nearest").reshape(centre.shape[:2])
    parity = (-1.0) ** np.add.outer(np.arange(level.shape[0]), np.arange(level.shape[1]))
    # cell (0, 0) light (s = +1) or dark (s = -1): each step to a neighbouring cell changes the
    # grey level by the sign -s * parity of the cell it starts from
    steps = np.concatenate([(np.sign(np.diff(level, axis=1)) * -parity[:, :-1]).ravel(),
                            (np.sign(np.diff(level, axis=0)) * -parity[:-1]).ravel()])
    if len(steps) == 0:          # a single cell: lighter or darker than its corners
        corner = ndimage.map_coordinates(smooth, [g[..., 1].ravel(), g[..., 0].ravel()], order=1,
                                         mode="nearest")
        steps = np.sign(level.ravel() - corner.mean())
    if not (np.all(steps == 1) or np.all(steps == -1)):
        return None
    return steps[0] * parity


def _opencv_order(g, colours, cols, rows):
    """The complete grid g (nj, ni, 2) as (rows, cols, 2) in findChessboardCornersSB's order."""
    options = []
    for transpose in (False, True):
        a, c = (g.transpose(1, 0, 2), colours.T) if transpose else (g, colours)
        if a.shape[:2] != (rows, cols):
            continue
        for fj in (False, True):
            for fi in (False, True):
                b, cc = a, c
                if fj:
                    b, cc = b[::-1], cc[::-1]
                if fi:
                    b, cc = b[:, ::-1], cc[:, ::-1]
                u, v = b[0, 1] - b[0, 0], b[1, 0] - b[0, 0]
                if u[0] * v[1] - u[1] * v[0] > 0:
                    options.append((cc[0, 0] < 0, float(b[0, 0].sum()), b))
    if not options:
        return None
    options.sort(key=lambda o: (o[0], o[1]))
    return options[0][2]


# --------------------------------------------------------------------------------- finding


def find_chessboard(image, pattern_size, *, refine="gradient", sigma=None):
    r"""The inner corners of a chessboard in a photograph, in OpenCV's order, or None.

    Parameters
    ----------
    image : (h, w) or (h, w, 3) array_like, str or path-like
        Grey levels (uint8, float, any range) or RGB(A), converted by BT.601 luma; a file name is
        read with Pillow (:func:`read_image`).
    pattern_size : (int, int)
        ``(cols, rows)`` **inner corners**, as OpenCV's ``patternSize``: ``(9, 6)`` for a board
        of 10 x 7 squares.  Both at least 2.
    refine : {"gradient", "saddle"}
        Sub-pixel method: ``"gradient"`` is ``cv2.cornerSubPix``'s own iteration with its
        ``winSize=(5, 5)`` (:func:`calibkit.beyond.features.corner_subpix`: OpenCV's corners to a
        few thousandths of a pixel); ``"saddle"`` the point-symmetric fit of notebook 09
        (:func:`calibkit.refine_corners`), which calibrates with a lower RMS on OpenCV's
        samples (module notes).  The window shrinks to a third of the square side on boards
        imaged smaller than 15 px a square, to what fits at the image border, and grows where
        the gradient method finds no fixed point in it (a blurred photo; where it finds none
        in any window, the saddle fit is used).
    sigma : float, optional
        Scale of the corner detector, px.  By default 1.5 and then 3 (for blurred photos and
        large squares) on images up to 1280 px wide; larger photos are first reduced by an
        integer factor for the search (never for the sub-pixel step).

    Returns
    -------
    (cols * rows, 2) ndarray or None
        Corner ``j * cols + i`` is inner corner ``i`` of row ``j`` (see the module notes for
        which corner is first); its board point is ``board_points(pattern_size, square)[j *
        cols + i]``.  None when no complete, consistent grid of exactly that size is in the
        image: the board is not there, is cut by the border or covered in part, or has another
        number of corners.

    Raises
    ------
    ValueError
        Bad ``image`` (shape, dtype, non-finite values), ``pattern_size`` or ``refine``.

    Examples
    --------
    A board of 10 x 7 squares of 20 px on a white page (pixel centres at whole numbers):

    >>> import numpy as np, calibkit as ck
    >>> board = np.kron(np.indices((7, 10)).sum(0) % 2 * 255.0, np.ones((20, 20)))
    >>> image = np.pad(board, 40, constant_values=255.0)
    >>> corners = ck.find_chessboard(image, (9, 6))
    >>> corners.shape
    (54, 2)
    >>> print(np.round(corners[[0, 1, -1]], 2))
    [[219.5 159.5]
     [199.5 159.5]
     [ 59.5  59.5]]
    >>> print(ck.find_chessboard(image, (8, 6)))        # not the board's inner corners
    None
    """
    if isinstance(image, (str, os.PathLike)):
        img = read_image(image)
    else:
        img = to_grey(image)
    cols, rows = _pattern_size(pattern_size)
    if refine not in ("gradient", "saddle"):
        raise ValueError(f"refine must be 'gradient' (as cv2.cornerSubPix) or 'saddle' (the "
                         f"saddle fit of notebook 09); got {refine!r}")
    if sigma is not None:
        s = float(sigma)
        if not np.isfinite(s) or s <= 0:
            raise ValueError(f"sigma must be a positive scale in px, or None; got {sigma!r}")
    factor = max(1, int(np.ceil(max(img.shape) / 1280)))
    small = img
    if factor > 1:
        h, w = (np.array(img.shape) // factor) * factor
        small = img[:h, :w].reshape(h // factor, factor, w // factor, factor).mean((1, 3))
    # a contrast-free image (blank, or noise-free flat) has no board
    if np.ptp(small) <= 1e-9 * max(1.0, np.abs(small).max()):
        return None
    scale = np.ptp(small)
    small = (small - small.min()) * (255.0 / scale)
    sigmas = (float(sigma),) if sigma is not None else (1.5, 3.0)
    for s in sigmas:
        grid, other_board = _search(small, s, cols, rows)
        if grid is not None:
            break
        if other_board:                  # the scale was right: the board has other counts
            return None
    else:
        return None
    coarse = (grid.reshape(-1, 2) + 0.5) * factor - 0.5
    return _subpixel(img, coarse, grid, factor, refine)


def _search(img, sigma, cols, rows):
    """The first grid of exactly (cols, rows) corners that passes every check, or None; and
    whether a consistent board of at least half that many corners but other counts was seen."""
    smooth = ndimage.gaussian_filter(img, sigma, mode="nearest")
    pts, dirs = _candidates(img, smooth, sigma)
    if len(pts) < cols * rows:
        return None, False
    grower = _Grower(pts, dirs, max(cols, rows) + 2)
    tried = np.zeros(len(pts), bool)
    other_board = False
    for seed in grower.seeds():
        if tried[seed[0]]:
            continue
        idx = grower.grow(seed)
        tried[idx[idx >= 0]] = True
        if 2 * np.count_nonzero(idx >= 0) < cols * rows:
            continue                     # a part of a board, or clutter
        grid, other = _checked_grid(_bounding_grid(idx), pts, smooth, cols, rows)
        other_board |= other
        if grid is not None:
            return grid, other_board
    return None, other_board


def _checked_grid(sub, pts, smooth, cols, rows):
    """The board in a grown grid, in OpenCV's order, or None; and whether the grid is a
    consistent board of other counts.

    A hole-free grid that passes the checks is the board when it has exactly the asked size and
    a board of other counts otherwise.  A grid with holes, or one that fails them (the squares
    printed to the paper's edge give junctions with the desk that the growth may take), is the
    board when exactly one window of the asked size in it is hole-free, passes the checks and
    has no more than half filled lines around it.
    """
    if np.all(sub >= 0):
        g = pts[sub]
        colours = _cell_colours(smooth, g) if _smooth_and_convex(g) else None
        if colours is not None:
            if sorted(g.shape[:2]) == sorted((rows, cols)):
                return _opencv_order(g, colours, cols, rows), False
            return None, True
    found = []
    for window in _pattern_windows(sub, cols, rows):
        g = pts[window]
        colours = _cell_colours(smooth, g) if _smooth_and_convex(g) else None
        if colours is not None:
            found.append((g, colours))
    if len(found) != 1:
        return None, False
    return _opencv_order(*found[0], cols, rows), False


#: Sub-pixel iterations stop when no corner moves more than this, px (cv2.cornerSubPix's EPS).
_TOL = 1e-3


def _subpixel(img, coarse, grid, factor, refine):
    """Refine the (n, 2) corners at full resolution; None if any fails or jumps in every
    window."""
    g = grid * factor
    step = min(np.linalg.norm(np.diff(g, axis=0), axis=-1).min(),
               np.linalg.norm(np.diff(g, axis=1), axis=-1).min())
    window = int(max(2, min(5, step // 3)))
    # a blurred photo (or a large one, whose blur spans more pixels) can leave the gradient
    # method without a fixed point in the 11 x 11 window: then the whole board again with a
    # larger one, while the squares allow it
    windows = [window] + [v for v in (7, 9, 13, 17, 25) if window < v <= step // 3]
    wide = int(min(step // 3, 5 * factor))              # a large photo's blur, searched reduced
    h, w = img.shape
    # only the board's part of the image (the filters' reach beyond it is a few px)
    pad = max(windows[-1], wide) + 12
    x0, y0 = (max(0, int(np.floor(v)) - pad) for v in coarse.min(axis=0))
    x1, y1 = (int(np.ceil(v)) + pad + 1 for v in coarse.max(axis=0))
    part, start = img[y0:min(y1, h), x0:min(x1, w)], coarse - (x0, y0)
    # near the image border the window shrinks so that it stays inside the image
    room = np.floor(np.minimum.reduce([coarse[:, 0], coarse[:, 1], w - 1 - coarse[:, 0],
                                       h - 1 - coarse[:, 1]])).astype(int) - 2
    # a corner that jumps further than the search's own precision went astray: larger
    # windows are tried then too (the search's window among them); where the gradient method
    # finds no fixed point in any window (a strongly blurred photo: OpenCV's cornerSubPix then
    # returns where it stopped), the saddle fit, whose fixed point a blur does not move
    jump = max(2.0, 0.5 * factor)
    ladder = sorted(set(windows) | ({wide} if wide > window else set()))
    tries = [(refine, v) for v in ladder] + ([("saddle", v) for v in ladder]
                                             if refine == "gradient" else [])
    for method, largest in tries:
        out = _refine_in_windows(part, start, np.clip(room, 2, largest), method)
        if np.all(np.hypot(*(out - start).T) <= jump):          # NaN compares False
            break
    else:
        return None
    # a blurred photo (the first window failed) settles in a window that sees enough of each
    # edge: the next larger one (by more than 2 px) is taken while it moves the corners by
    # more than a quarter px RMS (a photo upscaled 3.5 times: 9 -> 13 px half-width, 0.63 ->
    # 0.32 px from the truth)
    while largest > window and method == refine:
        larger = [v for v in windows if v > largest + 2]
        if not larger:
            break
        more = _refine_in_windows(part, start, np.clip(room, 2, larger[0]), method)
        if not (np.all(np.hypot(*(more - start).T) <= jump)
                and np.sqrt(np.mean(np.sum((more - out) ** 2, 1))) > 0.25):
            break
        largest, out = larger[0], more
    if wide > largest and method == refine:
        # on a large, soft photo (a phone's 12 MP, an upscaled one) the 11 x 11 window can see
        # too little of each edge and settle off the corner: where a window of the search's
        # reduction factor disagrees with it by more than half a pixel RMS, that one is taken
        # (on the 12 MP phone photos the two differ by 0.2-0.25 px, and OpenCV's window is
        # kept; on a photo upscaled five times, by 0.7 px, the larger window is 4 times nearer
        # the truth)
        alt = _refine_in_windows(part, start, np.clip(room, 2, wide), refine)
        if np.all(np.hypot(*(alt - start).T) <= jump) and \
                np.sqrt(np.mean(np.sum((alt - out) ** 2, 1))) > 0.5:
            out = alt
    return out + (x0, y0)


def _refine_in_windows(part, start, own, refine):
    """Each corner refined with its own half-width ``own``; NaN where it fails."""
    out = np.full_like(start, np.nan)
    for win in np.unique(own):
        todo = own == win
        if refine == "gradient":
            out[todo] = corner_subpix(part, start[todo], window=int(win), eps=_TOL)
        else:
            out[todo] = refine_corners(part, start[todo], window=int(win), sigma=1.0,
                                       method="saddle", tol=_TOL)
    return out


# ----------------------------------------------------------------------------- the pattern


#: Page sizes (width, height) in mm, portrait.
PAGES = {"A4": (210.0, 297.0), "Letter": (215.9, 279.4), "A3": (297.0, 420.0)}

#: Height of the ruler and the caption under the board, mm.
_FOOTER = 26.0


def _pattern_layout(pattern, square, page, margin):
    cols, rows = _pattern_size(pattern)
    square = float(square)
    if not np.isfinite(square) or square <= 0:
        raise ValueError(f"square must be a positive side length in mm; got {square!r}")
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0:
        raise ValueError(f"margin must be a non-negative length in mm; got {margin!r}")
    names = ("A4", "A3") if page == "auto" else (page,)
    if any(n not in PAGES for n in names):
        raise ValueError(f"page must be 'auto', {', '.join(map(repr, PAGES))}; got {page!r}")
    bw, bh = (cols + 1) * square, (rows + 1) * square        # the squares, mm
    for name in names:
        for w, h in (PAGES[name], PAGES[name][::-1]):
            if bw <= w - 2 * margin and bh + _FOOTER <= h - 2 * margin and 100 <= w - 2 * margin:
                return cols, rows, square, name, w, h
    w, h = PAGES[names[-1]]
    fit = max(min((a - 2 * margin) / (cols + 1), (b - 2 * margin - _FOOTER) / (rows + 1))
              for a, b in ((w, h), (h, w)))
    raise ValueError(f"a board of {cols + 1} x {rows + 1} squares of {square:g} mm "
                     f"({bw:g} x {bh:g} mm) and its ruler do not fit on {names[-1]} with "
                     f"{margin:g} mm margins; use square <= {np.floor(fit * 10) / 10:g} mm, or a "
                     f"larger page")


def pattern_figure(pattern=(9, 6), square=30.0, *, page="auto", margin=15.0):
    """The page of :func:`chessboard_pattern` as a matplotlib Figure at exact size.

    The axes fill the figure and their data units are millimetres from the page's bottom left
    corner, so rendering it at ``dpi`` gives ``square * dpi / 25.4`` px squares.

    Returns
    -------
    fig : matplotlib.figure.Figure
        Figure size = page size in inches.
    layout : dict
        ``page`` (name), ``size_mm`` (w, h), ``board_mm`` (x0, y0, x1, y1 of the squares,
        y up), ``ruler_mm`` (x0, y, x1 of the 100 mm scale bar).
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    cols, rows, square, name, w, h = _pattern_layout(pattern, square, page, margin)
    fig = Figure(figsize=(w / 25.4, h / 25.4), layout="none")  # not the course style's constrained
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, w)
    ax.set_ylim(0, h)
    ax.set_axis_off()
    bw, bh = (cols + 1) * square, (rows + 1) * square
    x0 = (w - bw) / 2
    y0 = margin + _FOOTER + (h - 2 * margin - _FOOTER - bh) / 2     # board centred above footer
    for j in range(rows + 1):
        for i in range(cols + 1):
            if (i + j) % 2 == 0:   # the top left square is black, as on OpenCV's sample board
                ax.add_patch(Rectangle((x0 + i * square, y0 + bh - (j + 1) * square), square,
                                       square, facecolor="black", edgecolor="none", lw=0))
    # ruler: 100 mm with a tick every mm, longer every 5 and 10 mm
    rx0, ry = (w - 100) / 2, margin + 14.0
    ax.plot([rx0, rx0 + 100], [ry, ry], color="black", lw=0.6, solid_capstyle="butt")
    for k in range(101):
        length = 4.0 if k % 10 == 0 else 2.5 if k % 5 == 0 else 1.5
        ax.plot([rx0 + k, rx0 + k], [ry, ry + length], color="black", lw=0.3)
        if k % 10 == 0:
            ax.text(rx0 + k, ry + 5, f"{k}", ha="center", va="bottom", fontsize=5)
    ax.text(rx0 + 100 + 3, ry, "mm", ha="left", va="center", fontsize=6)
    caption = (f"chessboard {cols} x {rows} inner corners ({cols + 1} x {rows + 1} squares), "
               f"square {square:g} mm, page {name}\n"
               f"print at 100 % (no 'fit to page'); the ruler must measure 100 mm and a square "
               f"{square:g} mm\n"
               f"python -m calibkit calibrate PHOTOS --pattern {cols}x{rows} --square {square:g}")
    ax.text(w / 2, margin, caption, ha="center", va="bottom", fontsize=6, linespacing=1.4)
    layout = {"page": name, "size_mm": (w, h), "board_mm": (x0, y0, x0 + bw, y0 + bh),
              "ruler_mm": (rx0, ry, rx0 + 100)}
    return fig, layout


def chessboard_pattern(path, pattern=(9, 6), square=30.0, *, page="auto", margin=15.0):
    """Write a chessboard to print at 100 % as a one-page PDF, with a ruler and a caption.

    Parameters
    ----------
    path : str or path-like
        The PDF to write.
    pattern : (int, int)
        Inner corners ``(cols, rows)`` as OpenCV counts them: ``(9, 6)`` is 10 x 7 squares.
    square : float
        Side of one square, mm.
    page : {"auto", "A4", "Letter", "A3"}
        Page size (portrait or landscape, whichever holds the board).  ``"auto"`` takes A4 when
        the board fits there and A3 otherwise: the default 10 x 7 squares of 30 mm (300 x 210
        mm, OpenCV's sample board) need A3; on A4 squares up to 22 mm fit with the ruler.
    margin : float
        Free border on the page, mm (printers cannot print to the edge).

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        Bad ``pattern``, ``square``, ``page`` or ``margin``, or a board that does not fit on the
        page with its ruler (the message gives the largest square that fits).
    """
    fig, _ = pattern_figure(pattern, square, page=page, margin=margin)
    path = Path(path)
    if path.suffix.lower() != ".pdf":
        raise ValueError(f"path must name a .pdf file; got {str(path)!r}")
    from matplotlib.transforms import Bbox

    # the whole page, whatever the rcParams say (savefig.bbox "tight" would crop and rescale)
    fig.savefig(path, format="pdf", bbox_inches=Bbox([[0, 0], list(fig.get_size_inches())]),
                facecolor="white", transparent=False)
    return path
