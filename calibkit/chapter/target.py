r"""The virtual calibration cube (chapter §1.1, Figure 1; project §5.2 a).

World frame: the cube occupies :math:`[0, s]^3` (mm) with its corner at the origin and
:math:`Z_w` pointing up.  Chessboards are printed on the faces :math:`X_w = 0` and
:math:`Y_w = 0` (the two faces seen in Figure 7) and, optionally, on the top face
:math:`Z_w = s`.  Each board has ``squares x squares`` squares inside a ``margin``; its control
points are the inner corners where four squares meet, ``(squares - 1)^2`` per face: 16 + 16 for
the default 5 x 5 boards.  The edges of the squares give three families of parallel 3D segments,
one along each world axis, whose images meet in the vanishing points of §2.5.
"""

from __future__ import annotations

import dataclasses

import numpy as np

FACES = ("x", "y", "z")


@dataclasses.dataclass(frozen=True, eq=False)
class Target:
    """Control points and line segments of a calibration target.

    Attributes
    ----------
    points : (N, 3) ndarray
        Control points in mm, face by face, row-major within a face.
    face : (N,) ndarray of str
        Which face each point lies on: ``"x"`` (:math:`X_w = 0`), ``"y"`` (:math:`Y_w = 0`) or
        ``"z"`` (top, :math:`Z_w = s`).
    segments : tuple of three (K_i, 2, 3) ndarrays
        Segments parallel to the world X, Y and Z axes: each is a pair of 3D end points.
    squares : (M, 4, 3) ndarray
        Corners of the black squares, for drawing.
    size, square, margin : float
        Cube edge, chessboard square and margin, in mm.

    Examples
    --------
    >>> import calibkit as ck
    >>> cube = ck.calibration_cube(faces=('x', 'y', 'z'))
    >>> cube.points.shape
    (48, 3)
    >>> len(cube.segments), [s.shape for s in cube.segments]
    (3, [(12, 2, 3), (12, 2, 3), (12, 2, 3)])
    """

    points: np.ndarray
    face: np.ndarray
    segments: tuple
    squares: np.ndarray
    size: float
    square: float
    margin: float

    @property
    def corners(self):
        """The cube's eight vertices, (8, 3)."""
        s = self.size
        return np.array([[x, y, z] for x in (0, s) for y in (0, s) for z in (0, s)], float)

    @property
    def edges(self):
        """The cube's twelve edges as (12, 2, 3) end points."""
        c = self.corners
        pairs = [(i, j) for i in range(8) for j in range(i + 1, 8)
                 if np.count_nonzero(c[i] != c[j]) == 1]
        return np.array([[c[i], c[j]] for i, j in pairs])


def _face_frame(face, size):
    """Origin and the two in-plane unit axes (u, v) of a face, and the axis of v-lines."""
    e = np.eye(3)
    if face == "x":   # plane X = 0, spanned by Y (u) and Z (v)
        return np.zeros(3), e[1], e[2]
    if face == "y":   # plane Y = 0, spanned by X (u) and Z (v)
        return np.zeros(3), e[0], e[2]
    return np.array([0.0, 0.0, size]), e[0], e[1]   # top, spanned by X (u) and Y (v)


def calibration_cube(size=1000.0, squares=5, margin=100.0, faces=("x", "y")):
    r"""A cube with a chessboard on each of the given faces (Figure 1).

    Parameters
    ----------
    size : float
        Edge of the cube in mm (the chapter suggests 1 m).
    squares : int
        Squares per side of each chessboard (at least 2, so there is an inner corner).
    margin : float
        Blank border between the chessboard and the cube's edges, in mm.
    faces : sequence of {"x", "y", "z"}
        Faces that carry a board; ``("x", "y", "z")`` adds the top face.

    Returns
    -------
    Target
        ``len(faces) * (squares - 1)**2`` control points.

    Examples
    --------
    >>> import calibkit as ck
    >>> cube = ck.calibration_cube()
    >>> cube.points.shape                  # 4 x 4 inner corners on each of two faces
    (32, 3)
    >>> print(cube.points[0], cube.points[-1])
    [  0. 260. 260.] [740.   0. 740.]
    """
    size = float(size)
    margin = float(margin)
    if not np.isfinite(size) or size <= 0:
        raise ValueError(f"size must be positive; got {size}")
    if int(squares) != squares or squares < 2:
        raise ValueError(f"squares must be an integer >= 2; got {squares}")
    squares = int(squares)
    if not 0 <= margin < size / 2:
        raise ValueError(f"margin must lie in [0, size/2) = [0, {size / 2:g}); got {margin}")
    faces = tuple(faces)
    if not faces or any(f not in FACES for f in faces) or len(set(faces)) != len(faces):
        raise ValueError(f"faces must be distinct names from {FACES}; got {faces}")
    square = (size - 2 * margin) / squares
    ticks = margin + square * np.arange(squares + 1)      # grid lines of the board
    inner = ticks[1:-1]
    points, face_of, boxes = [], [], []
    families = {0: [], 1: [], 2: []}
    for f in faces:
        origin, u, v = _face_frame(f, size)
        for b in inner:                                     # rows of constant v
            for a in inner:
                points.append(origin + a * u + b * v)
                face_of.append(f)
        lo, hi = ticks[0], ticks[-1]
        for t in ticks:                                     # board edges, both directions
            families[int(np.argmax(u))].append([origin + lo * u + t * v, origin + hi * u + t * v])
            families[int(np.argmax(v))].append([origin + t * u + lo * v, origin + t * u + hi * v])
        for i in range(squares):
            for j in range(squares):
                if (i + j) % 2 == 0:
                    a0, a1, b0, b1 = ticks[i], ticks[i + 1], ticks[j], ticks[j + 1]
                    boxes.append([origin + a * u + b * v
                                  for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))])
    segments = tuple(np.array(families[k], dtype=float).reshape(-1, 2, 3) for k in range(3))
    return Target(points=np.array(points), face=np.array(face_of), segments=segments,
                  squares=np.array(boxes), size=size, square=square, margin=margin)
