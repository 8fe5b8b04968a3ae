r"""Pure functions behind the interactive widgets of notebooks 00-02.

A widget in the course is ``ipywidgets.interact`` over a small callback that calls one of these
functions and draws what it returns.  The functions compute; they neither draw nor print, so
they are tested on their own (``tests/test_widgets.py``) and are fast enough for a redraw well
under 0.2 s.

==========================  ===========================================================  ====
function                    what the widget shows                                        nb
==========================  ===========================================================  ====
:func:`posed_camera`        turn and move the chapter's camera                           00
:func:`cube_view`           ... and what it sees of the cube (or why it sees nothing)    00
:func:`perturbed_spectrum`  singular values and condition number of a perturbed matrix   01
:func:`direct_spectrum`     singular values of the direct method's ``A`` (eq. 6) against 02
                            number of points, coplanarity and noise
==========================  ===========================================================  ====
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from .camera import Camera, chapter_camera
from .direct import direct_system
from .svd import RANK_RTOL
from .target import Target, calibration_cube

# -- notebook 00: the camera and its image -------------------------------------------------------


def posed_camera(distance=4400.0, tilt=30.0, azimuth=40.0, pan=0.0, pitch=0.0, roll=0.0,
                 target=(500.0, 500.0, 450.0)):
    r"""The chapter's camera moved around the cube and turned about its own axes.

    First the camera is placed as :func:`calibkit.chapter_camera` does: ``distance`` mm from
    ``target``, looking down at it by ``tilt`` degrees from an ``azimuth`` between the two
    chessboard faces.  Then, keeping its centre, it turns by ``pan`` about its own Y axis (left
    / right), ``pitch`` about its own X axis (up / down) and ``roll`` about its optical axis,
    all in degrees: :math:`R' = R_{turn} R` with :math:`R_{turn} = R_z(roll) R_x(pitch)
    R_y(pan)` in camera coordinates, and :math:`T' = -R' c` for the unchanged centre ``c``.

    Returns
    -------
    Camera
        The intrinsic parameters are the chapter's (f = 16 mm, 512 x 512, 8.8 x 6.6 mm).
    """
    cam = chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth, target=target)
    if pan == 0 and pitch == 0 and roll == 0:
        return cam
    turn = np.asarray(Rotation.from_euler("z", roll, degrees=True).as_matrix()
                      @ Rotation.from_euler("x", pitch, degrees=True).as_matrix()
                      @ Rotation.from_euler("y", pan, degrees=True).as_matrix())
    R = turn @ cam.R
    return cam.replace(R=R, T=-R @ cam.position)


@dataclasses.dataclass(frozen=True)
class CubeView:
    """What a camera sees of a target (see :func:`cube_view`).

    Attributes
    ----------
    camera : Camera
    in_front : bool
        Whether the whole cube is in front of the camera (every corner has ``Z > 0``).
    message : str or None
        Why there is no image (None when ``in_front``).
    depths : (N,) ndarray
        Depth Z (mm) of each control point in the camera frame.
    image_points : (N, 2) ndarray or None
        The control points' pixels by eq. (1); None unless ``in_front``.
    inside : (N,) ndarray of bool
        Which control points fall inside the image frame (all False unless ``in_front``).
    size : tuple
        The frame ``(width, height)`` in pixels.
    """

    camera: Camera
    in_front: bool
    message: str | None
    depths: np.ndarray
    image_points: np.ndarray | None
    inside: np.ndarray
    size: tuple

    @property
    def n_inside(self):
        """How many control points are inside the image frame."""
        return int(np.count_nonzero(self.inside))

    def summary(self):
        """One line for a figure title, e.g. ``"32 of 32 points in the frame"``."""
        if not self.in_front:
            return "no image: part of the cube is behind the camera"
        return f"{self.n_inside} of {self.inside.size} points in the frame"


def cube_view(camera, target=None, size=None):
    """Project a target's control points, if the whole cube is in front of the camera.

    :meth:`Camera.project` refuses points with ``Z <= 0`` (eq. (1) gives them no image), so this
    looks at the depths first and, when part of the cube is behind the camera, returns a view
    with a message instead of raising.

    Parameters
    ----------
    camera : Camera
    target : Target, optional
        Defaults to :func:`calibkit.calibration_cube`.
    size : (2,) optional
        Image frame in pixels; default twice the image centre.

    Returns
    -------
    CubeView
    """
    from .plotting import behind_message, image_size

    target = calibration_cube() if target is None else target
    if not isinstance(target, Target):
        raise ValueError(f"target must be a calibkit.Target; got {type(target).__name__}")
    w, h = image_size(camera, size)
    depths = camera.depths(target.points)
    message = behind_message(camera, target)
    if message is not None:
        return CubeView(camera, False, message, depths, None,
                        np.zeros(len(depths), dtype=bool), (w, h))
    xy = camera.project(target.points)
    inside = (xy[:, 0] >= 0) & (xy[:, 0] <= w) & (xy[:, 1] >= 0) & (xy[:, 1] <= h)
    return CubeView(camera, True, None, depths, xy, inside, (w, h))


# -- notebook 01: perturbing a matrix -----------------------------------------------------------

#: The matrices of the widget of notebook 01: one singular (rank 2), one well conditioned.
BASE_MATRICES = {
    "singular": np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]),
    "well-conditioned": np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]]),
}


@dataclasses.dataclass(frozen=True)
class Spectrum:
    """Singular values of a matrix and what they say.

    Attributes
    ----------
    A : ndarray
        The matrix.
    singular_values : ndarray
        In decreasing order.
    condition_number : float
        :math:`\\sigma_1/\\sigma_n` (eq. 8); ``inf`` if :math:`\\sigma_n = 0`.
    rank : int
        Number of singular values above ``RANK_RTOL * sigma_1``.
    """

    A: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    rank: int


def _spectrum(A, rtol=RANK_RTOL):
    s = np.linalg.svd(A, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    rank = int(np.count_nonzero(s > rtol * s[0])) if s[0] > 0 else 0
    return s, cond, rank


def perturbed_spectrum(log10_eps=-6.0, matrix="singular", seed=0):
    r"""Singular values of ``A0 + eps E`` for a fixed random direction ``E``.

    Parameters
    ----------
    log10_eps : float
        :math:`\log_{10}` of the perturbation size ``eps``; ``None`` or ``-inf`` for none.
    matrix : {"singular", "well-conditioned"}
        The base matrix ``A0`` (:data:`BASE_MATRICES`).
    seed : int
        Seed of the direction ``E`` (entries standard normal, scaled to unit Frobenius norm).

    Returns
    -------
    Spectrum
    """
    if matrix not in BASE_MATRICES:
        raise ValueError(f"matrix must be one of {sorted(BASE_MATRICES)}; got {matrix!r}")
    A0 = BASE_MATRICES[matrix]
    E = np.random.default_rng(seed).standard_normal(A0.shape)
    E /= np.linalg.norm(E)
    eps = 0.0 if log10_eps is None or np.isneginf(log10_eps) else 10.0 ** float(log10_eps)
    A = A0 + eps * E
    s, cond, rank = _spectrum(A)
    return Spectrum(A, s, cond, rank)


# -- notebook 02: the spectrum of the direct method's A -----------------------------------------


@dataclasses.dataclass(frozen=True)
class DirectSpectrum(Spectrum):
    """A :class:`Spectrum` of the matrix ``A`` of eq. (6), with the data it came from.

    Attributes
    ----------
    world : (N, 3) ndarray
    image : (N, 2) ndarray
        The (possibly noisy) image points.
    coplanar : bool
    noise : float
        Standard deviation of the pixel noise.
    note : str or None
        Set when fewer points were available than asked for.
    """

    world: np.ndarray = None
    image: np.ndarray = None
    coplanar: bool = False
    noise: float = 0.0
    note: str | None = None

    @property
    def ratio(self):
        r""":math:`\sigma_8/\sigma_7`: near 0 when the smallest singular value stands apart."""
        s = self.singular_values
        return float(s[-1] / s[-2]) if s[-2] > 0 else float("nan")


def direct_spectrum(n_points=32, coplanar=False, noise=0.0, seed=0, camera=None, target=None):
    r"""Singular values of the direct method's ``A`` (eq. 4-6) for a choice of control points.

    Parameters
    ----------
    n_points : int
        How many control points to use, chosen at random (seeded) from the cube's 32; at most
        16 when ``coplanar``.  At least 1.
    coplanar : bool
        Use only the points of the chessboard on the face :math:`X_w = 0`.
    noise : float
        Standard deviation (px) of Gaussian noise added to the image points.
    seed : int
        Seed of the choice of points and of the noise.
    camera, target : optional
        Default: :func:`calibkit.chapter_camera` and :func:`calibkit.calibration_cube`.

    Returns
    -------
    DirectSpectrum
        With 8 singular values (zeros appended when there are fewer than 8 points).
    """
    camera = chapter_camera() if camera is None else camera
    target = calibration_cube() if target is None else target
    n_points = int(n_points)
    if n_points < 1:
        raise ValueError(f"n_points must be at least 1; got {n_points}")
    if noise < 0 or not np.isfinite(noise):
        raise ValueError(f"noise must be a non-negative number of pixels; got {noise}")
    rng = np.random.default_rng(seed)
    pool = np.flatnonzero(np.asarray(target.face) == "x") if coplanar \
        else np.arange(len(target.points))
    note = None
    if n_points > pool.size:
        note = (f"only {pool.size} {'coplanar ' if coplanar else ''}points are available; "
                f"using {pool.size}")
        n_points = pool.size
    chosen = np.sort(rng.permutation(pool)[:n_points])
    world = target.points[chosen]
    image = camera.project(world)
    image = image + float(noise) * rng.standard_normal(image.shape)
    A = direct_system(world, image, camera.center)
    s, cond, rank = _spectrum(A)
    s = np.concatenate([s, np.zeros(8 - s.size)])
    if s.size and s[-1] == 0:
        cond = float("inf")
    return DirectSpectrum(A, s, cond, rank, world=world, image=image, coplanar=bool(coplanar),
                          noise=float(noise), note=note)
