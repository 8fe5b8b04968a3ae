r"""Loaders for the real calibration data sets the course uses.

The data are third-party and are **not** part of this repository.  They live in a directory that
holds one folder per data set (``vgg-merton-college-1``, ``heikkila-cademo``,
``tsai-willson-v3.0b3``, ``bailus-tsai-cube``, ``opencv-chessboard-left-right``,
``zhang-msr``), each with a ``SOURCE.txt`` that gives its origin,
licence and column meanings.  Every loader takes ``data_dir=None``; :func:`data_directory` turns
that into a path:

1. ``data_dir`` when it is given;
2. otherwise the ``CALIBKIT_DATA`` environment variable;
3. otherwise ``shared/data`` beside the repository (``Path(__file__).resolve().parents[3] /
   "shared" / "data"``) when that exists, else ``Path.cwd().parent / "shared" / "data"``.

A missing directory raises :class:`FileNotFoundError` naming the path that was tried.

Conventions
-----------
Points are rows: world points ``(N, 3)`` in the data set's own units (mm for the targets,
arbitrary Euclidean units for the Merton College reconstruction), image points ``(N, 2)`` in
pixels with the origin at the top-left of the image, x to the right and y down.  Each loader
returns a small frozen dataclass of numpy arrays; the files are read again on every call, so the
arrays are the caller's to modify.

Published projection matrices (``MertonView.P``) follow the usual homogeneous rule
:math:`(u, v, w)^T = P (X, Y, Z, 1)^T`, :math:`x = u/w`, :math:`y = v/w` — the same rule as the
chapter's eq. (30), so they can be compared with an estimated :math:`M` after both are scaled to
unit norm and given the same sign (``det P[:, :3] > 0`` for all three Merton views).

Tsai's model (Willson's data) writes :math:`X_f = C_x + s_x f X_c / (d'_x Z_c)` without the
chapter's minus sign, with :math:`(X_c, Y_c, Z_c) = R P_w + T`; in the chapter's frame the same
camera has :math:`R_{ch} = D R`, :math:`T_{ch} = D T` with :math:`D = diag(-1, -1, 1)`, exactly
as for OpenCV (see :mod:`calibkit.chapter.camera`).

References
----------
.. [1] Visual Geometry Group, University of Oxford, "Merton College I" multi-view data,
       https://www.robots.ox.ac.uk/~vgg/data/data-mview.html
.. [2] J. Heikkilä and O. Silvén, "A four-step camera calibration procedure with implicit image
       correction", CVPR 1997.
.. [3] R. Willson, "Camera calibration using Tsai's method", release 3.0b3, 1995.
.. [4] S. Bailey, tsai-calibration, https://github.com/bailus/tsai-calibration (MIT).
.. [5] OpenCV, ``samples/data/left01.jpg`` ... (Bouguet's stereo example), and its regression test
       ``modules/python/test/test_calibration.py``.
.. [6] Z. Zhang, "A flexible new technique for camera calibration", MSR-TR-98-71, 1998; IEEE
       PAMI 22(11), 2000.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..chapter.errors import DegenerateConfigurationError

__all__ = [
    "DATA_ENV_VAR",
    "MERTON_LINE_TOLERANCE_DEG",
    "BailusCube",
    "ChessboardPhotos",
    "ZhangData",
    "HeikkilaTarget",
    "LineFamilies",
    "MertonView",
    "TsaiCamera",
    "WillsonData",
    "data_directory",
    "group_line_directions",
    "load_bailus",
    "load_heikkila",
    "load_merton",
    "load_opencv_chessboard",
    "load_zhang",
    "load_willson",
    "tsai_to_opencv",
    "merton_line_families",
]

#: Environment variable that points to the real-data directory.
DATA_ENV_VAR = "CALIBKIT_DATA"

#: Default angle tolerance (degrees) for grouping the Merton 3D lines by direction.  On the data
#: the grouped lines lie within 2.4 deg of their family's axis and the next-closest line is 6.3
#: deg away, so any tolerance between about 3 and 6 deg gives the same three families.
MERTON_LINE_TOLERANCE_DEG = 5.0

MERTON = "vgg-merton-college-1"
HEIKKILA = "heikkila-cademo"
WILLSON = "tsai-willson-v3.0b3"
BAILUS = "bailus-tsai-cube"
OPENCV_CHESSBOARD = "opencv-chessboard-left-right"
ZHANG = "zhang-msr"
DATASETS = (MERTON, HEIKKILA, WILLSON, BAILUS, OPENCV_CHESSBOARD, ZHANG)


# --------------------------------------------------------------------------------------------
# Where the data are
# --------------------------------------------------------------------------------------------


def _default_data_directory() -> Path:
    beside_repo = Path(__file__).resolve().parents[3] / "shared" / "data"
    if beside_repo.exists():
        return beside_repo
    return Path.cwd().parent / "shared" / "data"


def data_directory(data_dir=None) -> Path:
    """Return the directory that holds the real data sets.

    Parameters
    ----------
    data_dir : str or path-like, optional
        The directory to use.  When omitted, the ``CALIBKIT_DATA`` environment variable is used,
        and when that is unset or empty, ``shared/data`` beside the repository (see the module
        docstring).

    Returns
    -------
    pathlib.Path
        The directory, resolved to an absolute path.

    Raises
    ------
    FileNotFoundError
        If the directory does not exist.  The message starts with ``"real data not found at
        <path>"`` and says how to set ``CALIBKIT_DATA``.
    """
    if data_dir is not None:
        path, origin = Path(data_dir), "data_dir argument"
    elif os.environ.get(DATA_ENV_VAR):
        path, origin = Path(os.environ[DATA_ENV_VAR]), f"{DATA_ENV_VAR} environment variable"
    else:
        path, origin = _default_data_directory(), "default location"
    path = path.expanduser().resolve()
    if not path.is_dir():
        raise FileNotFoundError(
            f"real data not found at {path} ({origin}); set {DATA_ENV_VAR}=/path/to/data "
            f"(the folder that holds {', '.join(DATASETS)}) or pass data_dir=")
    return path


def _dataset_directory(name, data_dir) -> Path:
    path = data_directory(data_dir) / name
    if not path.is_dir():
        raise FileNotFoundError(
            f"real data not found at {path} (data set {name!r} is missing from the data "
            f"directory); set {DATA_ENV_VAR}=/path/to/data or pass data_dir=")
    return path


def _read_table(path, columns):
    """Read a whitespace/comma separated numeric table and check its column count."""
    text = Path(path).read_text().replace(",", " ")
    rows = [line.split() for line in text.splitlines() if line.strip()]
    bad = [i for i, row in enumerate(rows) if len(row) != columns]
    if bad:
        raise ValueError(
            f"{path}: expected {columns} columns per row; row {bad[0] + 1} has "
            f"{len(rows[bad[0]])}")
    return np.array(rows, dtype=float).reshape(len(rows), columns)


# --------------------------------------------------------------------------------------------
# VGG Merton College I
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MertonView:
    """One view of the VGG "Merton College I" data with its 3D-2D correspondences.

    Attributes
    ----------
    view : int
        View number, 1..3.
    world : ndarray, shape (N, 3)
        The 3D points seen in this view (rows of ``3D/p3d``), arbitrary Euclidean units.
    image : ndarray, shape (N, 2)
        Their image corners in pixels (rows of ``2D/00N.corners``).
    point_ids : ndarray of int, shape (N,)
        Row of ``3D/p3d`` of each pair.
    corner_ids : ndarray of int, shape (N,)
        Row of ``2D/00N.corners`` of each pair.
    P : ndarray, shape (3, 4)
        The published projection matrix ``2D/00N.P`` (maps ``world`` to ``image``).
    image_size : tuple of int
        ``(width, height)`` = ``(1024, 768)``.
    image_path : pathlib.Path
        The photo ``images/00N.jpg``.
    points3d : ndarray, shape (717, 3)
        All 3D points of the reconstruction.
    corners : ndarray, shape (C, 2)
        All detected corners of this view, matched or not.
    lines3d : ndarray, shape (L3, 2, 3)
        All 3D line segments of ``3D/l3d``; ``lines3d[i] = [[x0, y0, z0], [x1, y1, z1]]``.
    lines2d : ndarray, shape (L2, 2, 2)
        All 2D line segments of ``2D/00N.lines``; ``lines2d[j] = [[x0, y0], [x1, y1]]``.
    line3d_ids, line2d_ids : ndarray of int, shape (M,)
        The matched lines (``2D/nview-lines``): 3D segment ``lines3d[line3d_ids[k]]`` images
        onto ``lines2d[line2d_ids[k]]``.
    """

    view: int
    world: np.ndarray
    image: np.ndarray
    point_ids: np.ndarray
    corner_ids: np.ndarray
    P: np.ndarray
    image_size: tuple[int, int]
    image_path: Path
    points3d: np.ndarray
    corners: np.ndarray
    lines3d: np.ndarray
    lines2d: np.ndarray
    line3d_ids: np.ndarray
    line2d_ids: np.ndarray

    @property
    def image_extent(self) -> tuple[float, float, float, float]:
        """``extent`` for ``imshow(photo, extent=...)`` that puts the photo in the data's frame.

        The published corners lie one pixel up and left of the features they mark: corner
        ``(x, y)`` is photo pixel ``(x + 1, y + 1)`` (``tests/test_features.py`` measures
        0.93-0.95 px in x and y against Harris maxima in all three photos), although
        ``2D/README-2D`` calls the top-left pixel (0, 0).  So the photo is drawn one pixel up
        and left, and the corners, the published P and every camera fitted to them stay as
        stored.
        """
        w, h = self.image_size
        return (-1.5, w - 1.5, h - 1.5, -1.5)

    @property
    def matched_lines3d(self) -> np.ndarray:
        """The 3D segments that have a match in this view, shape (M, 2, 3)."""
        return self.lines3d[self.line3d_ids]

    @property
    def matched_lines2d(self) -> np.ndarray:
        """The 2D segments matched to ``matched_lines3d``, shape (M, 2, 2)."""
        return self.lines2d[self.line2d_ids]


def _read_matches(path, view, n_views=3):
    """Read a VGG n-view match file: one row per 3D feature, '*' where a view does not see it.

    Returns ``(feature_ids, view_ids)``, the rows that view ``view`` (1-based) sees and the
    0-based index of the feature in that view's file.
    """
    feature_ids, view_ids = [], []
    for row, line in enumerate(Path(path).read_text().splitlines()):
        fields = line.split()
        if not fields:
            continue
        if len(fields) != n_views:
            raise ValueError(
                f"{path}: expected {n_views} columns (one per view) in row {row + 1}; "
                f"got {len(fields)}")
        entry = fields[view - 1]
        if entry in ("*", "-1"):
            continue
        feature_ids.append(row)
        view_ids.append(int(entry))
    return np.array(feature_ids, dtype=int), np.array(view_ids, dtype=int)


def _check_view(view):
    if isinstance(view, bool) or not isinstance(view, int | np.integer) or not 1 <= view <= 3:
        raise ValueError(f"view must be 1, 2 or 3 (the Merton College I photos); got {view!r}")
    return int(view)


def load_merton(view, data_dir=None) -> MertonView:
    """Load one view of the VGG "Merton College I" data.

    ``2D/nview-corners`` has one row per 3D point of ``3D/p3d`` and one column per view; an entry
    is the 0-based row of ``2D/00N.corners`` that images the point, or ``*`` when the view does
    not see it.  ``2D/nview-lines`` pairs ``3D/l3d`` with ``2D/00N.lines`` the same way.

    Parameters
    ----------
    view : int
        1, 2 or 3.
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).

    Returns
    -------
    MertonView
        575, 626 and 474 point pairs in views 1-3.

    Raises
    ------
    ValueError
        If ``view`` is not 1, 2 or 3, or a file does not have the documented format.
    FileNotFoundError
        If the data directory or the data set is missing.

    Notes
    -----
    The published matrices reproduce the corners to about 0.15-0.19 px RMS.  Origin of image
    coordinates: the top-left pixel is (0, 0) (``2D/README-2D``).
    """
    view = _check_view(view)
    root = _dataset_directory(MERTON, data_dir)
    points3d = _read_table(root / "3D" / "p3d", 3)
    corners = _read_table(root / "2D" / f"{view:03d}.corners", 2)
    P = _read_table(root / "2D" / f"{view:03d}.P", 4)
    if P.shape != (3, 4):
        raise ValueError(f"{root / '2D' / f'{view:03d}.P'}: expected a 3x4 matrix; got {P.shape}")
    point_ids, corner_ids = _read_matches(root / "2D" / "nview-corners", view)
    if len(point_ids) and (point_ids.max() >= len(points3d) or corner_ids.max() >= len(corners)):
        raise ValueError("2D/nview-corners refers to points or corners beyond the end of p3d or "
                         f"{view:03d}.corners")
    lines3d = _read_table(root / "3D" / "l3d", 6).reshape(-1, 2, 3)
    lines2d = _read_table(root / "2D" / f"{view:03d}.lines", 4).reshape(-1, 2, 2)
    line3d_ids, line2d_ids = _read_matches(root / "2D" / "nview-lines", view)
    if len(line3d_ids) and (line3d_ids.max() >= len(lines3d) or line2d_ids.max() >= len(lines2d)):
        raise ValueError("2D/nview-lines refers to lines beyond the end of l3d or "
                         f"{view:03d}.lines")
    return MertonView(
        view=view,
        world=points3d[point_ids],
        image=corners[corner_ids],
        point_ids=point_ids,
        corner_ids=corner_ids,
        P=P,
        image_size=(1024, 768),
        image_path=root / "images" / f"{view:03d}.jpg",
        points3d=points3d,
        corners=corners,
        lines3d=lines3d,
        lines2d=lines2d,
        line3d_ids=line3d_ids,
        line2d_ids=line2d_ids,
    )


@dataclass(frozen=True)
class LineFamilies:
    """Image line segments grouped by the 3D direction of the line they image.

    Iterating (or unpacking) gives the three segment arrays, so
    ``v1, v2, v3 = merton_line_families(1)`` works.

    Attributes
    ----------
    segments : tuple of 3 ndarrays, shapes (K_i, 2, 2)
        Image segments of each family, ``[[x0, y0], [x1, y1]]`` in pixels.
    directions : ndarray, shape (3, 3)
        Unit 3D direction of each family (rows), fitted to its members; not forced orthogonal.
    line3d_ids : tuple of 3 ndarrays of int
        Rows of ``3D/l3d`` of each family's members.
    unassigned : ndarray of int
        Rows of ``3D/l3d`` matched in the view but further than ``tolerance_deg`` from every
        family (oblique lines).
    tolerance_deg : float
        The angle tolerance used for grouping.
    """

    segments: tuple
    directions: np.ndarray
    line3d_ids: tuple
    unassigned: np.ndarray
    tolerance_deg: float

    def __iter__(self):
        return iter(self.segments)

    def __len__(self):
        return len(self.segments)

    def __getitem__(self, index):
        return self.segments[index]

    def angles_deg(self) -> np.ndarray:
        """Angles (degrees) between the family directions: [(0, 1), (0, 2), (1, 2)]."""
        d = self.directions
        cos = np.abs([d[0] @ d[1], d[0] @ d[2], d[1] @ d[2]])
        return np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))


def _principal_direction(u):
    """Unit vector maximising sum (u_i . d)^2: the sign-free mean direction of the rows of u."""
    _, vecs = np.linalg.eigh(u.T @ u)
    return vecs[:, -1]


def group_line_directions(directions, tolerance_deg=MERTON_LINE_TOLERANCE_DEG):
    r"""Group 3D line directions into three dominant, mutually near-orthogonal families.

    Directions are sign-free (a segment and its reverse are the same line).  The first family
    is seeded by the direction with the most others within ``tolerance_deg``; the second by the
    best supported direction within ``tolerance_deg`` of perpendicular to the first; the third
    likewise perpendicular to both.  Each family's axis is refined as the principal direction of
    its members (the eigenvector of largest eigenvalue of :math:`\sum u_i u_i^T`) until the
    membership stops changing.  Finally every line joins the family whose axis is nearest, if it
    is within ``tolerance_deg``.  This is the grouping behind the vanishing points of §2.5.

    Parameters
    ----------
    directions : array_like, shape (M, 3)
        Direction vectors, any length except zero (e.g. ``end - start`` of each segment).
    tolerance_deg : float, optional
        Largest angle between a line and its family's axis, and largest departure from 90 deg
        allowed when seeding the second and third family.

    Returns
    -------
    axes : ndarray, shape (3, 3)
        Unit axis of each family (rows), ordered by the world axis each is closest to when they
        are three different ones, else by family size; sign chosen so the largest component is
        positive.
    labels : ndarray of int, shape (M,)
        Family 0, 1, 2 of each line, or -1 when it is not within ``tolerance_deg`` of any axis.

    Raises
    ------
    ValueError
        If ``directions`` is not (M, 3), has a zero or non-finite vector, or the tolerance is not
        in (0, 45) degrees.
    DegenerateConfigurationError
        If no line is left to seed one of the families (fewer than three directions).
    """
    u = np.asarray(directions, dtype=float)
    if u.ndim != 2 or u.shape[1] != 3:
        raise ValueError(f"directions must have shape (M, 3); got shape {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError("directions contains non-finite values")
    if not 0 < tolerance_deg < 45:
        raise ValueError(f"tolerance_deg must be in (0, 45) degrees; got {tolerance_deg}")
    norms = np.linalg.norm(u, axis=1)
    if np.any(norms == 0):
        raise ValueError(f"directions has {int(np.sum(norms == 0))} zero-length vector(s)")
    u = u / norms[:, None]
    cos_tol = np.cos(np.radians(tolerance_deg))
    sin_tol = np.sin(np.radians(tolerance_deg))

    axes = []
    for k in range(3):
        candidates = np.ones(len(u), dtype=bool)
        for axis in axes:
            candidates &= np.abs(u @ axis) < sin_tol
        # members of earlier families are excluded by the perpendicularity test above
        idx = np.flatnonzero(candidates)
        if idx.size == 0:
            raise DegenerateConfigurationError(
                f"no line direction is within {tolerance_deg} deg of perpendicular to the "
                f"{k} famil{'y' if k == 1 else 'ies'} found so far; cannot form family {k + 1}",
                quantity="candidate lines", value=0, threshold=1)
        support = (np.abs(u[idx] @ u[idx].T) > cos_tol).sum(axis=0)
        axis = u[idx[np.argmax(support)]]
        members = None
        for _ in range(50):
            new = candidates & (np.abs(u @ axis) > cos_tol)
            if members is not None and np.array_equal(new, members):
                break
            members = new
            axis = _principal_direction(u[members])
        axes.append(axis)
    axes = np.array(axes)

    cos = np.abs(u @ axes.T)
    labels = np.argmax(cos, axis=1)
    labels[cos[np.arange(len(u)), labels] <= cos_tol] = -1

    nearest_world_axis = np.argmax(np.abs(axes), axis=1)
    if len(set(nearest_world_axis.tolist())) == 3:
        order = np.argsort(nearest_world_axis)
    else:
        order = np.argsort(-np.bincount(labels[labels >= 0], minlength=3), kind="stable")
    axes = axes[order]
    relabel = np.full(4, -1)
    relabel[order] = np.arange(3)
    labels = np.where(labels >= 0, relabel[labels], -1)
    signs = np.sign(axes[np.arange(3), np.argmax(np.abs(axes), axis=1)])
    return axes * signs[:, None], labels


def merton_line_families(view, data_dir=None, tolerance_deg=MERTON_LINE_TOLERANCE_DEG):
    """Image line segments of one Merton view, grouped by the building's three directions.

    The 3D segments of ``3D/l3d`` are grouped by direction with :func:`group_line_directions`
    and each 3D segment's image in the view (``2D/nview-lines``) joins its family.  The three
    families are the parallel-line sets whose vanishing points give the image centre by the
    orthocenter theorem (§2.5.2).

    Parameters
    ----------
    view : int
        1, 2 or 3.
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).
    tolerance_deg : float, optional
        Angle tolerance for grouping, default :data:`MERTON_LINE_TOLERANCE_DEG` (5 deg).

    Returns
    -------
    LineFamilies
        Unpacks into three arrays of shape (K_i, 2, 2).  On this data set the families are the
        world X axis (vertical in the photos, 104 segments), the world Y axis (75) and the world
        Z axis (95); 21 oblique segments are left out.  The fitted directions are within 0.1 deg
        of mutually orthogonal.
    """
    data = load_merton(view, data_dir)
    seg3 = data.matched_lines3d
    axes, labels = group_line_directions(seg3[:, 1] - seg3[:, 0], tolerance_deg)
    seg2 = data.matched_lines2d
    return LineFamilies(
        segments=tuple(seg2[labels == k] for k in range(3)),
        directions=axes,
        line3d_ids=tuple(data.line3d_ids[labels == k] for k in range(3)),
        unassigned=data.line3d_ids[labels == -1],
        tolerance_deg=float(tolerance_deg),
    )


# --------------------------------------------------------------------------------------------
# Heikkilä's cademo target
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HeikkilaTarget:
    """Heikkilä's two-plane target with circular control points (``data3d`` of cademo.mat).

    Attributes
    ----------
    world : ndarray, shape (491, 3)
        Control points X, Y, Z in mm, on the planes X = 0 and Z = 0 (range 0..240 mm).
    image : ndarray, shape (491, 2)
        Their image positions x, y in pixels, origin at the top-left, y down (used as stored).
    normals : ndarray, shape (491, 3)
        Surface normal at each point (``snorm``): (-1, 0, 0) or (0, 0, -1).
    image_size : tuple of int
        ``(768, 576)`` pixels.
    sensor_size_mm : tuple of float
        Effective CCD size ``(6.2031, 4.6515)`` mm (toolbox configuration "sony").
    focal_length_mm : float
        Nominal focal length, 8.5 mm.
    circle_radius_mm : float
        Radius of the circular control points, 5 mm.
    """

    world: np.ndarray
    image: np.ndarray
    normals: np.ndarray
    image_size: tuple[int, int] = (768, 576)
    sensor_size_mm: tuple[float, float] = (6.2031, 4.6515)
    focal_length_mm: float = 8.5
    circle_radius_mm: float = 5.0

    @property
    def pixel_size_mm(self) -> tuple[float, float]:
        """Effective pixel size ``(s_x, s_y)`` in mm: sensor size / image size."""
        return (self.sensor_size_mm[0] / self.image_size[0],
                self.sensor_size_mm[1] / self.image_size[1])

    @property
    def nominal_focal_px(self) -> tuple[float, float]:
        """Nominal ``(f_x, f_y) = (f/s_x, f/s_y)`` in pixels (eq. 2): about 1052 px each."""
        sx, sy = self.pixel_size_mm
        return (self.focal_length_mm / sx, self.focal_length_mm / sy)

    @property
    def nominal_center(self) -> np.ndarray:
        """Nominal image centre ``((W - 1)/2, (H - 1)/2)`` = (383.5, 287.5) px.

        The centre of the pixel grid when the top-left pixel is (0, 0).  SOURCE.txt does not
        say whether the stored coordinates count from 0 or 1; half a pixel is far below the
        usual distance between a nominal and a calibrated centre.
        """
        return np.array([(self.image_size[0] - 1) / 2, (self.image_size[1] - 1) / 2])


def load_heikkila(data_dir=None) -> HeikkilaTarget:
    """Load the non-coplanar target of Heikkilä's calibration-toolbox demo (``cademo.mat``).

    Parameters
    ----------
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).

    Returns
    -------
    HeikkilaTarget
        491 point pairs and the nominal camera of the toolbox's "sony" configuration.

    Notes
    -----
    The .mat file stores big-endian doubles; they are converted to native floats.  The image
    coordinates are used as stored (no 1-based shift): Bouguet's demo script for these data
    passes them to his toolbox unchanged.  The three coplanar images (``data1..3``, a 512x512
    "pulnix" camera) are not loaded.
    """
    from scipy.io import loadmat

    root = _dataset_directory(HEIKKILA, data_dir)
    mat = loadmat(root / "cademo.mat")
    data = np.asarray(mat["data3d"], dtype=float)
    normals = np.asarray(mat["snorm"], dtype=float)
    if data.ndim != 2 or data.shape[1] != 5 or normals.shape != (data.shape[0], 3):
        raise ValueError(
            f"cademo.mat: expected data3d (N, 5) and snorm (N, 3); got {data.shape} and "
            f"{normals.shape}")
    return HeikkilaTarget(world=data[:, :3].copy(), image=data[:, 3:5].copy(), normals=normals)


# --------------------------------------------------------------------------------------------
# Willson's Tsai-method test data
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TsaiCamera:
    r"""A camera in Tsai's model as Willson's code prints it.

    World to camera: :math:`x_c = R x_w + T` with :math:`R = R_z(R_z) R_y(R_y) R_x(R_x)`.
    Camera to undistorted sensor (mm): :math:`X_u = f x_c/z_c`, :math:`Y_u = f y_c/z_c`.
    Radial distortion: :math:`X_u = X_d (1 + \kappa_1 r^2)` with :math:`r^2 = X_d^2 + Y_d^2`.
    Sensor to frame buffer (pixels): :math:`X_f = s_x X_d/d'_x + C_x`, :math:`Y_f = Y_d/d'_y +
    C_y`.

    Attributes
    ----------
    f : float
        Focal length, mm.
    kappa1 : float
        Radial distortion, 1/mm^2.
    T : ndarray, shape (3,)
        Translation (Tx, Ty, Tz), mm.
    angles_deg : ndarray, shape (3,)
        (Rx, Ry, Rz) in degrees.
    R : ndarray, shape (3, 3)
        Rotation built from ``angles_deg`` (agrees with the log's printed R to its 6 decimals).
    sx : float
        Horizontal scale factor (uncertainty factor).
    Cx, Cy : float
        Principal point, pixels.
    Ncx, Nfx : float
        Sensor elements in x and pixels per frame-buffer line.
    dx, dy : float
        Sensor element size, mm.
    dpx, dpy : float
        Effective pixel size :math:`d'_x = d_x N_{cx}/N_{fx}`, :math:`d'_y = d_y`, mm.
    """

    f: float
    kappa1: float
    T: np.ndarray
    angles_deg: np.ndarray
    R: np.ndarray
    sx: float
    Cx: float
    Cy: float
    Ncx: float
    Nfx: float
    dx: float
    dy: float
    dpx: float
    dpy: float

    def intrinsic_matrix(self) -> np.ndarray:
        """``K = [[sx f/dpx, 0, Cx], [0, f/dpy, Cy], [0, 0, 1]]`` (OpenCV-style, no minus sign)."""
        return np.array([[self.sx * self.f / self.dpx, 0.0, self.Cx],
                         [0.0, self.f / self.dpy, self.Cy],
                         [0.0, 0.0, 1.0]])

    def projection_matrix(self) -> np.ndarray:
        """The undistorted pinhole part as a 3x4 matrix ``K [R | T]``."""
        return self.intrinsic_matrix() @ np.column_stack([self.R, self.T])

    def project(self, world, distort=True) -> np.ndarray:
        r"""Frame-buffer pixels of world points (N, 3) in mm, with or without radial distortion.

        The distorted sensor point solves :math:`X_u = X_d (1 + \kappa_1 r_d^2)` by fixed-point
        iteration, which converges when :math:`|\kappa_1| r^2` is small (about 1 % here).
        """
        world = np.asarray(world, dtype=float)
        if world.ndim != 2 or world.shape[1] != 3:
            raise ValueError(f"world must have shape (N, 3); got shape {world.shape}")
        cam = world @ self.R.T + self.T
        und = self.f * cam[:, :2] / cam[:, 2:3]
        d = und.copy()
        if distort and self.kappa1 != 0:
            for _ in range(100):
                new = und / (1.0 + self.kappa1 * np.sum(d**2, axis=1, keepdims=True))
                done = np.max(np.abs(new - d)) < 1e-12
                d = new
                if done:
                    break
        return np.column_stack([self.sx * d[:, 0] / self.dpx + self.Cx,
                                d[:, 1] / self.dpy + self.Cy])


def tsai_to_opencv(kappa1, f):
    r"""OpenCV's radial terms ``(k1, k2)`` equivalent to Tsai's ``kappa1``, to second order.

    Tsai undistorts on the sensor, :math:`X_u = X_d (1 + \kappa_1 r_d^2)` with radii in mm;
    OpenCV distorts in normalised units, :math:`x_d = x_u (1 + k_1 r^2 + k_2 r^4)`. Inverting
    the series with :math:`r_{mm} = f r` gives :math:`k_1 = -\kappa_1 f^2`,
    :math:`k_2 = 3 \kappa_1^2 f^4` (notebook 08 derives it).

    Parameters
    ----------
    kappa1 : float
        Tsai's radial distortion, 1/mm^2.
    f : float
        Focal length, mm.

    Returns
    -------
    k1, k2 : float
    """
    return -kappa1 * f**2, 3 * kappa1**2 * f**4


@dataclass(frozen=True)
class WillsonData:
    """Willson's synthetic Tsai-method data with the generator's truth.

    Attributes
    ----------
    world : ndarray, shape (N, 3)
        World points in mm (300 non-coplanar on z = 0, 20, 40; or 100 coplanar on z = 0).
    image : ndarray, shape (N, 2)
        Frame-buffer pixels ``Xf, Yf`` (x right, y down), generated with distortion and noise.
    coplanar : bool
        Which file was read: ``CC_CD.DAT`` (True) or ``NCC_CD.DAT`` (False).
    truth : TsaiCamera
        The generator's parameters (first section of the log).
    fitted : TsaiCamera
        Willson's full-optimisation result (``*_CPCC.DAT``, the log's last section).
    camera_type : str
        ``"Photometrics Star I"``.
    truth_error_mean_px : float
        The log's "distorted image plane error" mean of the generator: the mean pixel distance
        between ``truth.project(world)`` and ``image``, i.e. the noise level.
    fitted_error_mean_px : float
        The log's "distorted image plane error" mean of the full optimisation (its
        "undistorted" figure, 0.079024 px for the non-coplanar data, is measured on the
        sensor after undoing the distortion).
    log_sections : dict
        Every number of every section of the log, by section title and name.
    """

    world: np.ndarray
    image: np.ndarray
    coplanar: bool
    truth: TsaiCamera
    fitted: TsaiCamera
    camera_type: str
    truth_error_mean_px: float
    fitted_error_mean_px: float
    log_sections: dict = field(repr=False)


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def _parse_willson_log(path):
    """Split a Willson run log into sections and read every ``name = value`` in each.

    Error statistics are stored as ``"<kind> error mean"`` etc., the rotation matrix as "R".
    """
    text = Path(path).read_text().replace("\r", "")
    sections = {}
    for chunk in re.split(r"^-{20,}$", text, flags=re.M):
        lines = [line.strip() for line in chunk.splitlines() if line.strip()]
        if not lines or not any("=" in line for line in lines):
            continue
        values, kind = {}, None
        for i, line in enumerate(lines):
            if line.startswith("camera type:"):
                values["camera type"] = line.split(":", 1)[1].strip()
                continue
            if line.startswith("data file:"):
                values["data file"] = line.split(":", 1)[1].strip()
                continue
            if line == "R":
                values["R"] = np.array([[float(v) for v in lines[i + j].split()]
                                        for j in (1, 2, 3)])
                continue
            if line.endswith("error:"):
                kind = line[:-1]
                continue
            for name, value in re.findall(rf"([A-Za-z][\w /]*?)\s*=\s*({_NUMBER})", line):
                name = name.strip()
                key = f"{kind} {name}" if kind and name in ("mean", "stddev", "max", "sse") \
                    else name
                values[key] = float(value)
        sections[lines[0].rstrip(":").strip()] = values
    return sections


def _tsai_camera(values, sensor):
    angles = np.array([values["Rx"], values["Ry"], values["Rz"]])
    R = Rotation.from_euler("ZYX", angles[::-1], degrees=True).as_matrix()
    return TsaiCamera(
        f=values["f"], kappa1=values["kappa1"],
        T=np.array([values["Tx"], values["Ty"], values["Tz"]]),
        angles_deg=angles, R=R, sx=values["sx"], Cx=values["Cx"], Cy=values["Cy"], **sensor)


def load_willson(data_dir=None, coplanar=False) -> WillsonData:
    """Load Reg Willson's synthetic Tsai-method data (release 3.0b3) and its ground truth.

    Parameters
    ----------
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).
    coplanar : bool, optional
        Read the 100 coplanar points (``CC_CD.DAT``, log ``CCAL.LOG``) instead of the 300
        non-coplanar ones (``NCC_CD.DAT``, ``NCCAL.LOG``).

    Returns
    -------
    WillsonData

    Notes
    -----
    The data are **synthetic**: the generator (``ncsyn``/``csyn``) projected the points with the
    truth camera, radial distortion ``kappa1 = -6e-4 / mm^2`` and Gaussian noise of about 0.1
    px.  A pinhole fit therefore cannot reach the noise level: the distortion alone moves the
    non-coplanar points by 0.73 px RMS (2.4 px at most).  The log does not print the sensor
    constants ``Ncx, Nfx, dx, dy, dpx, dpy`` of the camera type; they are the first six numbers
    of the calibrated model ``*_CPCC.DAT`` (576, 576, 0.023 mm x 4) and are the same for the
    truth.  Non-coplanar truth: f = 70 mm, T = (-100, -85, 2000) mm, (Rx, Ry, Rz) = (30, 1, 2)
    deg, sx = 1, (Cx, Cy) = (262, 212) px.
    """
    root = _dataset_directory(WILLSON, data_dir)
    prefix = "CC" if coplanar else "NCC"
    table = _read_table(root / f"{prefix}_CD.DAT", 5)
    cpcc = _read_table(root / f"{prefix}_CPCC.DAT", 1)[:, 0]
    if cpcc.size < 17:
        raise ValueError(f"{prefix}_CPCC.DAT: expected at least 17 numbers; got {cpcc.size}")
    names = ("Ncx", "Nfx", "dx", "dy", "dpx", "dpy")
    sensor = dict(zip(names, (float(v) for v in cpcc[:6]), strict=True))
    log_name = "CCAL.LOG" if coplanar else "NCCAL.LOG"
    sections = _parse_willson_log(root / log_name)
    generation = [s for t, s in sections.items() if "data generation" in t]
    full = [s for t, s in sections.items() if "full optimization" in t]
    if len(generation) != 1 or len(full) != 1:
        raise ValueError(f"{log_name}: expected one data-generation and one "
                         f"full-optimization section; found titles {list(sections)}")
    truth = _tsai_camera(generation[0], sensor)
    Cx, Cy, sx, f, kappa1, Tx, Ty, Tz, Rx, Ry, Rz = (float(v) for v in cpcc[6:17])
    angles = np.degrees([Rx, Ry, Rz])
    fitted = TsaiCamera(
        f=f, kappa1=kappa1, T=np.array([Tx, Ty, Tz]), angles_deg=angles,
        R=Rotation.from_euler("ZYX", angles[::-1], degrees=True).as_matrix(),
        sx=sx, Cx=Cx, Cy=Cy, **sensor)
    return WillsonData(
        world=table[:, :3], image=table[:, 3:5], coplanar=bool(coplanar), truth=truth,
        fitted=fitted, camera_type=str(generation[0].get("camera type", "")),
        truth_error_mean_px=generation[0]["distorted image plane error mean"],
        fitted_error_mean_px=full[0]["distorted image plane error mean"],
        log_sections=sections)


# --------------------------------------------------------------------------------------------
# Bailey's hand-labelled cube
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BailusCube:
    """Samuel Bailey's hand-labelled calibration cube, one stereo pair (messy on purpose).

    Attributes
    ----------
    world : ndarray, shape (26, 3)
        Points on two cube faces (13 with Z = 0, 13 with X = 0), mm.
    image_left, image_right : ndarray, shape (26, 2)
        Hand labels (half-pixel steps) in the 3000x3000 left and right photos, pixels.
    image_size : tuple of int
        ``(3000, 3000)``.
    pixel_size_mm : tuple of float
        ``(1.096e-3, 1.096e-3)`` mm (config.json).
    image_names : tuple of str
        The photos' file names (not kept with the data).
    label : str
        The camera's label in config.json, ``"7MP, 233mm"``.
    nominal_focal_length_mm, nominal_baseline_mm, nominal_distance_mm : float
        3 mm, 33 mm, 233 mm (the repository's README).
    reference : dict
        The repository's own Tsai fit (left, right): ``focal_length_mm`` (1.89, 1.93),
        ``kappa1_per_mm2`` (-0.244, -0.240), ``mean_error_px`` (2.51, 3.58), and
        ``baseline_mm`` 32.50.
    """

    world: np.ndarray
    image_left: np.ndarray
    image_right: np.ndarray
    image_size: tuple[int, int]
    pixel_size_mm: tuple[float, float]
    image_names: tuple[str, ...]
    label: str
    nominal_focal_length_mm: float = 3.0
    nominal_baseline_mm: float = 33.0
    nominal_distance_mm: float = 233.0
    reference: dict = field(default_factory=lambda: {
        "focal_length_mm": (1.89, 1.93),
        "kappa1_per_mm2": (-0.244, -0.240),
        "mean_error_px": (2.51, 3.58),
        "baseline_mm": 32.50,
    })

    def right_handed_world(self) -> np.ndarray:
        r"""The world points with Y negated, a right-handed frame for the stored image frame.

        As stored, the points lie in front of the camera only for a projection matrix with
        :math:`\det M_{:, :3} < 0`, i.e. the world axes are a mirror image of a right-handed
        frame (x right, y down in the image), and calibkit rightly rejects them.  Negating any
        one axis fixes that; Y is the axis both faces share.
        """
        return self.world * np.array([1.0, -1.0, 1.0])


def load_bailus(data_dir=None) -> BailusCube:
    r"""Load the hand-labelled cube of bailus/tsai-calibration (``points.csv``, ``config.json``).

    Parameters
    ----------
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).

    Returns
    -------
    BailusCube
        26 points seen by both cameras of a stereo pair.

    Notes
    -----
    ``points.csv`` has no header, CRLF line ends and seven columns ``X, Y, Z, x_left, y_left,
    x_right, y_right``.  The lens distortion is strong and the points are few: a pinhole fit
    leaves errors of several pixels (about 7.5 px RMS).

    The world frame is **left-handed** relative to the image frame (x right, y down): with the
    points as stored, every 3x4 matrix that puts them in front of the camera has
    :math:`\det M_{:, :3} < 0`, so the calibrations raise :class:`calibkit.MirrorImageError`
    (for a proper rotation every point comes out behind the camera; only a reflection puts them
    in front).  Use :meth:`BailusCube.right_handed_world` (Y negated) to calibrate.
    """
    root = _dataset_directory(BAILUS, data_dir)
    table = _read_table(root / "points.csv", 7)
    config = json.loads((root / "config.json").read_text())
    return BailusCube(
        world=table[:, :3], image_left=table[:, 3:5], image_right=table[:, 5:7],
        image_size=tuple(int(v) for v in config["resolution"]),
        pixel_size_mm=tuple(float(v) for v in config["pixelSize"]),
        image_names=tuple(config["images"]), label=str(config.get("label", "")))


# --------------------------------------------------------------------------------------------
# OpenCV's chessboard photographs (planar target, many views)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ChessboardPhotos:
    """OpenCV's sample chessboard photographs of one camera of Bouguet's stereo pair.

    Attributes
    ----------
    paths : tuple of Path
        The 13 JPEG files (``left01.jpg`` ... ``left14.jpg``; there is no 10), 640 x 480 grey.
    pattern_size : tuple of int
        ``(9, 6)`` inner corners (columns, rows), OpenCV's ``pattern_size``.
    square_mm : float
        Side of a square, 30 mm.
    image_size : tuple of int
        ``(640, 480)``.
    reference : dict
        OpenCV's regression test (``test_calibration.py``, flags 0, square size 1): ``rms``
        0.196334638034, ``K`` (3 x 3), ``dist`` (5); it accepts ``|rms - 0.196| < 0.01``,
        ``L1(K) < 10``, ``L1(dist) < 0.05``.  Only for the left camera; None for the right.
    """

    paths: tuple
    pattern_size: tuple[int, int] = (9, 6)
    square_mm: float = 30.0
    image_size: tuple[int, int] = (640, 480)
    reference: dict | None = None

    def object_points(self) -> np.ndarray:
        """The board's inner corners in mm, ``(rows*cols, 3)`` with Z = 0, in OpenCV's order.

        Row by row: x = ``square_mm * column``, y = ``square_mm * row``.
        """
        from .chessboard import board_points

        return board_points(self.pattern_size, self.square_mm)

    def read(self, i) -> np.ndarray:
        """Photo ``i`` as a (480, 640) uint8 array (read with Pillow)."""
        from PIL import Image

        with Image.open(self.paths[i]) as image:
            return np.asarray(image.convert("L"))


_OPENCV_REFERENCE = {
    "rms": 0.196334638034,
    "K": np.array([[532.80992189, 0.0, 342.4952186], [0.0, 532.93346422, 233.8879292],
                   [0.0, 0.0, 1.0]]),
    "dist": np.array([-2.81325576e-01, 2.91130406e-02, 1.21234330e-03, -1.40825372e-04,
                      1.54865844e-01]),
}


def load_opencv_chessboard(side="left", data_dir=None) -> ChessboardPhotos:
    """The 13 photographs of OpenCV's ``left`` (or ``right``) chessboard sample.

    Parameters
    ----------
    side : {"left", "right"}
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).

    Returns
    -------
    ChessboardPhotos
        The file paths (read them with :meth:`ChessboardPhotos.read`), the board and, for the
        left camera, the numbers OpenCV's own regression test expects.
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right'; got {side!r}")
    root = _dataset_directory(OPENCV_CHESSBOARD, data_dir)
    paths = tuple(sorted(root.glob(f"{side}[0-9][0-9].jpg")))
    if len(paths) != 13:
        raise ValueError(f"{root}: expected 13 {side}NN.jpg photographs; found {len(paths)}")
    reference = None
    if side == "left":
        reference = {k: (v.copy() if isinstance(v, np.ndarray) else v)
                     for k, v in _OPENCV_REFERENCE.items()}
    return ChessboardPhotos(paths=paths, reference=reference)


# --------------------------------------------------------------------------------------------
# Zhang's own data
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ZhangData:
    r"""Zhang's five views of his planar pattern (MSR-TR-98-71), with his detected corners.

    Attributes
    ----------
    model : ndarray, shape (256, 3)
        The pattern's corners in inches, Z = 0 (``Model.txt``: 64 squares x 4 corners).
    image : ndarray, shape (5, 256, 2)
        Their detected image positions in each photo, pixels (``data1..5.txt``).
    paths : tuple of Path
        ``CalibIm1.tif`` ... ``CalibIm5.tif`` (640 x 480).
    image_size : tuple of int
        ``(640, 480)``.
    published : dict
        Zhang's result: ``alpha`` 832.50, ``beta`` 832.53, ``gamma`` (skew) 0.204494, ``u0``
        303.959, ``v0`` 206.585, ``k1`` -0.228601, ``k2`` 0.190353, and per image ``R``
        (5, 3, 3) and ``t`` (5, 3) (inches) in his (OpenCV-like) frame
        :math:`u = \alpha x + \gamma y + u_0`, :math:`v = \beta y + v_0`, radial distortion
        :math:`x (1 + k_1 r^2 + k_2 r^4)` of normalised coordinates.
    """

    model: np.ndarray
    image: np.ndarray
    paths: tuple
    image_size: tuple[int, int] = (640, 480)
    published: dict = field(default_factory=dict)


def _zhang_published():
    R = np.array([
        [[0.992759, -0.026319, 0.117201], [0.0139247, 0.994339, 0.105341],
         [-0.11931, -0.102947, 0.987505]],
        [[0.997397, -0.00482564, 0.0719419], [0.0175608, 0.983971, -0.17746],
         [-0.0699324, 0.178262, 0.981495]],
        [[0.915213, -0.0356648, 0.401389], [-0.00807547, 0.994252, 0.106756],
         [-0.402889, -0.100946, 0.909665]],
        [[0.986617, -0.0175461, -0.16211], [0.0337573, 0.994634, 0.0977953],
         [0.159524, -0.101959, 0.981915]],
        [[0.967585, -0.196899, -0.158144], [0.191542, 0.980281, -0.0485827],
         [0.164592, 0.0167167, 0.98622]]])
    t = np.array([[-3.84019, 3.65164, 12.791], [-3.71693, 3.76928, 13.1974],
                  [-2.94409, 3.77653, 14.2456], [-3.40697, 3.6362, 12.4551],
                  [-4.07238, 3.21033, 14.3441]])
    return {"alpha": 832.5, "gamma": 0.204494, "beta": 832.53, "u0": 303.959, "v0": 206.585,
            "k1": -0.228601, "k2": 0.190353, "R": R, "t": t}


def load_zhang(data_dir=None) -> ZhangData:
    """Zhang's model points, his detected corners in five photographs and his published result.

    Parameters
    ----------
    data_dir : str or path-like, optional
        The real-data directory (see :func:`data_directory`).

    Returns
    -------
    ZhangData

    Notes
    -----
    Each line of ``Model.txt`` and ``data<i>.txt`` holds the four corners of one square as
    ``x y`` pairs; they are read row by row, so point ``4 j + c`` is corner ``c`` of square
    ``j`` in both files.
    """
    root = _dataset_directory(ZHANG, data_dir)
    model = _read_table(root / "Model.txt", 8).reshape(-1, 2)
    image = np.stack([_read_table(root / f"data{i}.txt", 8).reshape(-1, 2) for i in range(1, 6)])
    if image.shape[1] != len(model):
        raise ValueError(f"{root}: Model.txt has {len(model)} corners but data1..5.txt have "
                         f"{image.shape[1]}")
    model = np.column_stack([model, np.zeros(len(model))])
    paths = tuple(root / f"CalibIm{i}.tif" for i in range(1, 6))
    return ZhangData(model=model, image=image, paths=paths, published=_zhang_published())
