r"""The course's interact, and the pure functions behind the widgets of notebooks 00-02.

A widget in the course is :func:`interact` (``ipywidgets.interact`` with the callback's output
handed over as data, so that headless runs finish) over a small callback that calls one of
these functions and draws what it returns.  The functions compute; they neither draw nor print,
so they are tested on their own (``tests/test_widgets.py``) and are fast enough for a redraw
well under 0.2 s.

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

import base64
import dataclasses
import functools
import io
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from ..chapter.camera import Camera, chapter_camera
from ..chapter.direct import direct_system
from ..chapter.svd import RANK_RTOL
from ..chapter.target import Target, calibration_cube

# -- the widgets themselves ---------------------------------------------------------------------


def interact(function, **controls):
    """Show ``controls`` and what ``function(**values)`` displays; redraw it at every change.

    The same controls, abbreviations and redraws as ``ipywidgets.interact``, and the same
    return value (``function``, with the widget as ``function.widget``), but the callback's
    output reaches the widget as data rather than by capture.

    ``ipywidgets.interact`` runs the callback inside ``with out:`` for an ``Output`` widget
    ``out``, which asks the front end to route the cell's output messages into that widget.
    nbclient (behind ``jupyter nbconvert --execute``, nbgrader and ``calibkit.course``) mirrors
    an Output widget by sending each captured output back to the kernel on the shell channel,
    while it waits on that same channel for the cell's reply; now and then the reply is lost
    and the run hangs until its timeout (jupyter/nbclient#312, jupyter/nbconvert#1921).  Here
    the callback runs with its stdout, stderr and displays recorded in order, and the record is
    set as the Output widget's ``outputs`` from the kernel, as ``Output.append_display_data``
    does: a live front end shows it the same way, and nbclient has nothing to echo.

    Parameters
    ----------
    function : callable
        The callback; its keyword arguments are the controls.
    **controls
        Widgets or abbreviations, as for ``ipywidgets.interact``.

    Returns
    -------
    callable
        ``function`` itself, with the ``ipywidgets.interactive`` box as ``.widget``.
    """
    from IPython.display import display

    box = _data_interactive()(function, **controls)
    display(box)
    function.widget = box
    return function


@functools.cache
def _data_interactive():
    import ipywidgets

    class interactive(ipywidgets.interactive):   # noqa: N801 -- the same name, the same repr
        """``ipywidgets.interactive`` whose update sets the output instead of capturing it."""

        def update(self, *args):
            self.kwargs = {w._kwarg: w.get_interact_value() for w in self.kwargs_widgets}
            outputs, self.result = record_outputs(self.f, **self.kwargs)
            self.out.outputs = tuple(outputs)

    return interactive


def record_outputs(function, **kwargs):
    """Call ``function(**kwargs)`` and record what it prints and displays, in order.

    Returns
    -------
    outputs : list of dict
        nbformat outputs (``stream``, ``display_data``, ``error``), as an Output widget's
        ``outputs`` holds them; matplotlib figures left open are shown (inline backend) and
        recorded too.  An exception becomes an ``error`` output, as a cell shows it.
    result
        What ``function`` returned (None if it raised).
    """
    from IPython import get_ipython
    from IPython.core.displaypub import DisplayPublisher

    outputs = []

    class Publisher(DisplayPublisher):
        def publish(self, data, metadata=None, *args, **kw):
            data = {k: base64.b64encode(v).decode("ascii") if isinstance(v, bytes) else v
                    for k, v in data.items()}
            outputs.append({"output_type": "display_data", "data": data,
                            "metadata": metadata or {}})

        def clear_output(self, wait=False):
            outputs.clear()

    class Stream(io.TextIOBase):
        def __init__(self, name):
            self.name = name

        def writable(self):
            return True

        def write(self, text):
            if outputs and outputs[-1]["output_type"] == "stream" \
                    and outputs[-1]["name"] == self.name:
                outputs[-1]["text"] += text
            else:
                outputs.append({"output_type": "stream", "name": self.name, "text": text})
            return len(text)

    shell = get_ipython()
    saved = sys.stdout, sys.stderr, getattr(shell, "display_pub", None)
    sys.stdout, sys.stderr = Stream("stdout"), Stream("stderr")
    if shell is not None:
        shell.display_pub = Publisher(shell=shell)
    result = None
    try:
        result = function(**kwargs)
        _show_open_figures()
    except Exception as error:                       # shown to the student, as a cell would
        import traceback

        outputs.append({"output_type": "error", "ename": type(error).__name__,
                        "evalue": str(error),
                        "traceback": "".join(traceback.format_exception(error)).splitlines()})
    finally:
        sys.stdout, sys.stderr = saved[0], saved[1]
        if shell is not None:
            shell.display_pub = saved[2]
    return outputs, result


def _show_open_figures():
    """Show figures the callback left open, as ``ipywidgets.interact`` does (inline backend)."""
    if "matplotlib" not in sys.modules:
        return
    from ipywidgets.widgets.interaction import show_inline_matplotlib_plots

    show_inline_matplotlib_plots()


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
