r"""Noise experiments: how measurement errors travel into the calibrated camera (§4, §5.2 c.iii).

The chapter's project asks what a 0.1 mm error in the 3D control points and a 0.5 px error in
their images do to the estimated parameters.  One noisy data set answers for one draw of the
noise; a *Monte Carlo study* repeats the calibration on many independent draws and looks at the
distribution of each parameter's error: its mean (the **bias**), its standard deviation (the
**spread**) and its root mean square (**RMSE**), with :math:`\mathrm{RMSE}^2 = \mathrm{bias}^2 +
\mathrm{spread}^2`.

Speed
-----
A study of thousands of trials has to be quick enough for a slider.  Calling
:func:`calibkit.calibrate_projection` in a Python loop costs a few tenths of a millisecond per
trial; the chapter's functions also take *stacks* of data sets (``world (trials, N, 3)``,
``image (trials, N, 2)``) and run every step on all of them at once, so a study calls
:func:`calibkit.calibrate_projection`, :func:`calibkit.calibrate_direct` and
:func:`calibkit.refine_center_and_aspect_ratio` themselves, once per chunk of trials.
``tests/test_experiments.py`` checks the stack against a loop over single data sets.

Noise model
-----------
Each measured coordinate is the true one plus an independent Gaussian error: standard deviation
``world_noise`` (mm) on every 3D coordinate of every control point (the target's construction
tolerance, §1.1) and ``pixel_noise`` (px) on every image coordinate (the localisation error).
The image is that of the *true* points; the methods see the noisy 3D coordinates and the noisy
image.  :func:`add_noise` draws, for each trial, the 3N world errors and then the 2N image
errors from one generator, so a loop that calls ``add_noise`` once per trial with the same
generator reproduces :func:`monte_carlo`'s data exactly.

For the direct method with a centre from the vanishing points (``center="refine"``), the end
points of the image line segments get ``segment_noise`` px (default: ``pixel_noise``) from a
second generator, ``numpy.random.default_rng([seed, 1])``, so that the control points' noise is
the same as in a study of the other methods with the same seed (common random numbers: the
methods are compared on identical data).

A trial whose calibration would raise in the library (a point behind the camera, a negative
focal length, a reflection, an orthocenter iteration that does not settle) is NaN in the
stack (the library's rule for stacks), marked in ``failed``; the summaries use the other
trials.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from ..chapter import direct as _direct
from ..chapter import projection as _projection
from ..chapter._validate import as_pairs, as_points, check_not_flat
from ..chapter.camera import Camera
from ..chapter.target import Target, calibration_cube
from ..chapter.vanishing import image_segments, refine_center_and_aspect_ratio, vanishing_point
from .refine import refine_batch

#: The parameters summarised by a study, in the order of :func:`calibkit.parameter_errors`.
PARAMETERS = ("fx", "fy", "ox", "oy", "aspect_ratio", "alpha", "beta", "gamma", "Tx", "Ty",
              "Tz", "R")

#: Units of each parameter's error (angles in degrees, as in :func:`calibkit.parameter_errors`).
UNITS = {"fx": "px", "fy": "px", "ox": "px", "oy": "px", "aspect_ratio": "", "alpha": "deg",
         "beta": "deg", "gamma": "deg", "Tx": "mm", "Ty": "mm", "Tz": "mm", "R": "deg"}

#: Labels for tables and figures.
LABELS = {"fx": "$f_x$", "fy": "$f_y$", "ox": "$o_x$", "oy": "$o_y$",
          "aspect_ratio": r"$\alpha = f_x/f_y$", "alpha": "rot. angle a",
          "beta": "rot. angle b", "gamma": "rot. angle c", "Tx": "$T_x$", "Ty": "$T_y$",
          "Tz": "$T_z$", "R": "rotation error"}

METHODS = ("direct", "projection", "refined")

#: The studies' figures live in :mod:`calibkit.tooling.plotting`; their old names here still work
#: (notebooks 05-06 call ``ex.plot_*``).
MOVED_TO_PLOTTING = (
    "METHOD_COLORS", "method_color", "_short", "plot_condition_vs_units",
    "plot_error_histograms", "plot_study_figure", "plot_sweep", "plot_tolerance_grid",
)


def __getattr__(name):
    # imported when first asked for: plotting imports this module, not the other way round
    if name in MOVED_TO_PLOTTING:
        from ..tooling import plotting
        return getattr(plotting, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: Trials processed per call: bounds the memory of the stacked systems (~6 MB per 1000
#: trials for the 32-point cube).
CHUNK = 4096

_NAN = float("nan")


# ------------------------------------------------------------------------------------ noise


def _noise_level(value, name):
    value = float(value)
    if not np.isfinite(value) or value < 0:
        raise ValueError(f"{name} must be a finite number >= 0; got {value}")
    return value


def _trials(trials):
    if isinstance(trials, bool) or int(trials) != trials or trials < 1:
        raise ValueError(f"trials must be a positive integer; got {trials!r}")
    return int(trials)


@functools.lru_cache(maxsize=8)
def _standard_normals(seed, count, size):
    """``default_rng(seed).standard_normal((count, size))``, read-only and kept (8 at most)."""
    z = np.random.default_rng(seed).standard_normal((count, size))
    z.flags.writeable = False
    return z


def add_noise(world, image, world_noise, pixel_noise, rng, trials=None):
    r"""Noisy measurements of control points: Gaussian errors on every coordinate (§5.2 c.iii).

    Parameters
    ----------
    world : (N, 3) array_like
        True control points (mm).
    image : (N, 2) array_like
        Their true images (px).
    world_noise : float
        Standard deviation of the error of each 3D coordinate (mm), e.g. 0.1.
    pixel_noise : float
        Standard deviation of the error of each image coordinate (px), e.g. 0.5.
    rng : numpy.random.Generator or int
        The generator (an int seeds a new one).  For each trial it draws 3N standard normals
        for the world points (row by row) and then 2N for the image points.  The draws of an
        int seed are kept for the next calls with the same seed and sizes (a widget's study
        at another noise level needs the same draws, only scaled).
    trials : int, optional
        Number of independent draws.  ``None`` (default): one draw, arrays of shape (N, 3) and
        (N, 2); otherwise stacks of shape (trials, N, 3) and (trials, N, 2), equal to
        ``trials`` successive calls with ``trials=None``.

    Returns
    -------
    world_noisy, image_noisy : ndarray
    """
    world, image = as_pairs(world, image, min_points=1, method="noise model")
    world_noise = _noise_level(world_noise, "world_noise")
    pixel_noise = _noise_level(pixel_noise, "pixel_noise")
    n = len(world)
    count = 1 if trials is None else _trials(trials)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        z = _standard_normals(int(rng), count, 5 * n)
    else:
        z = np.random.default_rng(rng).standard_normal((count, 5 * n))
    w = world + world_noise * z[:, :3 * n].reshape(count, n, 3)
    i = image + pixel_noise * z[:, 3 * n:].reshape(count, n, 2)
    return (w[0], i[0]) if trials is None else (w, i)


def add_segment_noise(segments, pixel_noise, rng, trials=None):
    """Noisy image segments: Gaussian errors of ``pixel_noise`` px on every end point coordinate.

    Parameters
    ----------
    segments : sequence of (K_i, 2, 2) array_like
        Image segments per family (e.g. the images of ``target.segments``).
    pixel_noise : float
    rng : numpy.random.Generator or int
    trials : int, optional
        ``None``: one draw, a list of (K_i, 2, 2) arrays; else a list of (trials, K_i, 2, 2)
        stacks.  Each trial draws the families in order.

    Returns
    -------
    list of ndarray
    """
    pixel_noise = _noise_level(pixel_noise, "pixel_noise")
    segs = [np.asarray(s, dtype=float) for s in segments]
    for k, s in enumerate(segs):
        if s.ndim != 3 or s.shape[1:] != (2, 2):
            raise ValueError(f"segments[{k}] must have shape (K, 2, 2); got shape {s.shape}")
    rng = np.random.default_rng(rng)
    count = 1 if trials is None else _trials(trials)
    sizes = [s.size for s in segs]
    z = rng.standard_normal((count, sum(sizes)))
    out, start = [], 0
    for s, size in zip(segs, sizes, strict=True):
        noisy = s + pixel_noise * z[:, start:start + size].reshape((count,) + s.shape)
        out.append(noisy[0] if trials is None else noisy)
        start += size
    return out


# ------------------------------------------------------------- the methods on stacks of trials


def _params(camera):
    """The stacked arrays of a :class:`calibkit.chapter.result.Cameras`, and which trials
    succeeded."""
    return {k: getattr(camera, k) for k in ("fx", "fy", "ox", "oy", "R", "T")}, camera.ok


def _refined(world, image, normalize, radial):
    """The projection matrix method, then :func:`calibkit.refine_batch`, on a stack of trials."""
    params, ok = _params(_projection.calibrate_projection(world, image, normalize).camera)
    if not np.any(ok):
        return params, ok
    refined = refine_batch({k: v[ok] for k, v in params.items()}, world[ok], image[ok], radial)
    params = {k: v.copy() for k, v in params.items()}
    for k in params:
        params[k][ok] = refined[k]
    ok = ok.copy()
    ok[ok] = refined["converged"]
    return {k: np.where(ok.reshape((-1,) + (1,) * (v.ndim - 1)), v, _NAN)
            for k, v in params.items()}, ok


# ----------------------------------------------------------------------------- the study


def _rotation_angles_deg(R):
    """Angles (alpha, beta, gamma) in degrees of a stack of rotations (NaN rows stay NaN)."""
    out = np.full((len(R), 3), _NAN)
    good = np.isfinite(R).all(axis=(1, 2))
    if good.any():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)     # scipy's gimbal-lock notice
            out[good] = Rotation.from_matrix(R[good]).as_euler("xyz", degrees=True)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class MonteCarloResult:
    """The estimates of every trial of a Monte Carlo study, and their errors.

    Attributes
    ----------
    method : str
        ``"direct"``, ``"direct (refined centre)"`` or ``"projection"``
        (``"projection (raw)"`` without Hartley normalisation).
    truth : Camera
        The camera that made the data.
    fx, fy, ox, oy : (trials,) ndarray
        Estimates per trial (px); NaN for failed trials.
    R : (trials, 3, 3) ndarray
    T : (trials, 3) ndarray
        Estimated pose per trial (mm).
    failed : (trials,) bool ndarray
        Trials where the library's calibration would have raised.
    pixel_noise, world_noise : float
        Standard deviations of the noise (px, mm).
    n_points : int
    seed : int or None
    center : (2,) ndarray or None
        The fixed centre given to the direct method (None for ``"refine"`` and the projection
        method).
    """

    method: str
    truth: Camera
    fx: np.ndarray
    fy: np.ndarray
    ox: np.ndarray
    oy: np.ndarray
    R: np.ndarray
    T: np.ndarray
    failed: np.ndarray
    pixel_noise: float
    world_noise: float
    n_points: int
    seed: int | None = None
    center: np.ndarray | None = None

    @property
    def trials(self):
        """Number of trials."""
        return len(self.fx)

    @property
    def n_failed(self):
        """Number of failed trials."""
        return int(np.count_nonzero(self.failed))

    def errors(self):
        """Estimate minus truth per trial, for each name of :data:`PARAMETERS`.

        Same definitions and units as :func:`calibkit.parameter_errors`: angles and the
        rotation error ``R`` (the angle of :math:`R_{est} R_{true}^T`) in degrees.

        Returns
        -------
        dict of str -> (trials,) ndarray
        """
        cached = self.__dict__.get("_errors")
        if cached is not None:
            return cached
        tru = self.truth
        d = (_rotation_angles_deg(self.R) - np.degrees(tru.angles()) + 180.0) % 360.0 - 180.0
        cos_r = np.clip((np.einsum("tij,ij->t", self.R, tru.R) - 1) / 2, -1.0, 1.0)
        out = {"fx": self.fx - tru.fx, "fy": self.fy - tru.fy, "ox": self.ox - tru.ox,
               "oy": self.oy - tru.oy,
               "aspect_ratio": self.fx / self.fy - tru.aspect_ratio,
               "alpha": d[:, 0], "beta": d[:, 1], "gamma": d[:, 2],
               "Tx": self.T[:, 0] - tru.T[0], "Ty": self.T[:, 1] - tru.T[1],
               "Tz": self.T[:, 2] - tru.T[2], "R": np.degrees(np.arccos(cos_r))}
        object.__setattr__(self, "_errors", out)
        return out

    def _reduce(self, fn):
        ok = ~self.failed
        if not ok.any():
            return {k: _NAN for k in PARAMETERS}
        return {k: float(fn(v[ok])) for k, v in self.errors().items()}

    @property
    def bias(self):
        """Mean error of each parameter over the successful trials (dict)."""
        return self._reduce(np.mean)

    @property
    def spread(self):
        """Standard deviation (ddof=0) of each parameter's error (dict); RMSE² = bias² + spread²."""
        return self._reduce(np.std)

    @property
    def rmse(self):
        """Root mean square error of each parameter (dict)."""
        return self._reduce(lambda e: np.sqrt(np.mean(e**2)))

    def summary(self, parameters=PARAMETERS, digits=3):
        """A plain-text table: bias, spread and RMSE of each parameter's error."""
        bias, spread, rmse = self.bias, self.spread, self.rmse
        head = f"{'parameter':<14}{'unit':<5}{'bias':>11}{'spread':>11}{'RMSE':>11}"
        lines = [f"{self.method}: {self.trials} trials, {self.n_points} points, "
                 f"{self.world_noise:g} mm 3D noise, {self.pixel_noise:g} px image noise"
                 + (f", {self.n_failed} failed" if self.n_failed else ""),
                 head, "-" * len(head)]
        for k in parameters:
            vals = [_clean(x, digits) for x in (bias[k], spread[k], rmse[k])]
            name = "alpha = fx/fy" if k == "aspect_ratio" else k
            lines.append(f"{name:<14}{UNITS[k]:<5}"
                         + "".join(f"{x:>11.{digits}f}" for x in vals))
        return "\n".join(lines)


def summary_table(results, parameters=("fx", "fy", "ox", "oy", "Tz", "R"), stats=("bias",
                  "spread"), digits=2):
    """A plain-text table that compares studies: one row per parameter, one column per statistic
    and study.

    Parameters
    ----------
    results : dict of str -> MonteCarloResult
    parameters : sequence of str
    stats : sequence of {"bias", "spread", "rmse"}
    digits : int

    Returns
    -------
    str
    """
    names = list(results)
    width = max(9, digits + 7)
    group = {n: max(len(stats) * width, len(n) + 3) for n in names}
    head = f"{'parameter':<11}{'unit':<5}" + "".join(f"{n:>{group[n]}}" for n in names)
    sub = " " * 16 + "".join(
        " " * (group[n] - len(stats) * width) + "".join(f"{st:>{width}}" for st in stats)
        for n in names)
    lines = [head, sub, "-" * len(sub)]
    for k in parameters:
        row = f"{k:<11}{UNITS[k]:<5}"
        for n in names:
            row += " " * (group[n] - len(stats) * width)
            for st in stats:
                row += f"{_clean(getattr(results[n], st)[k], digits):>{width}.{digits}f}"
        lines.append(row)
    failed = [results[n].n_failed for n in names]
    if any(failed):
        lines.append(f"{'failed trials':<16}" + "".join(
            f"{f:>{group[n]}d}" for f, n in zip(failed, names, strict=True)))
    return "\n".join(lines)


def _clean(x, digits):
    """Round away a '-0.000'."""
    return 0.0 if abs(x) < 0.5 * 10.0**-digits else x


def _as_world(world):
    if isinstance(world, Target):
        return world.points, world.segments
    return as_points(world, "world", 3), None


def monte_carlo(camera, world, method="direct", pixel_noise=0.5, world_noise=0.1, trials=2000,
                seed=0, center=None, *, segments=None, segment_noise=None, normalize=True,
                initial_aspect_ratio=1.0, radial=0):
    r"""A Monte Carlo study of one calibration method under measurement noise (§5.2 c.iii).

    ``trials`` times: perturb the true 3D points and their true images (:func:`add_noise`),
    calibrate, and record every parameter; all trials run at once on stacked arrays.

    Parameters
    ----------
    camera : Camera
        The true camera; it makes the images.
    world : (N, 3) array_like or Target
        The true control points (mm).  A :class:`calibkit.Target` also supplies its line
        segments for ``center="refine"``.
    method : {"direct", "projection", "refined"}
        ``"refined"``: the projection matrix method, then the nonlinear refinement of all ten
        parameters (and ``radial`` distortion terms) by :func:`calibkit.refine_batch`.
    pixel_noise : float
        Standard deviation of the image error per coordinate (px).
    world_noise : float
        Standard deviation of the 3D error per coordinate (mm).
    trials : int
    seed : int or None
        Seed of ``numpy.random.default_rng``; with the same seed, every method sees the same
        noisy control points.
    center : None, (2,) array_like or "refine"
        Direct method only: the image centre it is given.  ``None``: the true centre (an
        idealisation: the direct method *assumes* a known centre, §4); an array: that fixed
        centre; ``"refine"``: in each trial, the orthocenter of the vanishing points of noisy
        image segments, refined with the estimated aspect ratio
        (:func:`calibkit.refine_center_and_aspect_ratio`, starting from α = 1).
    segments : sequence of three (K, 2, 3) arrays, optional
        3D segments for ``"refine"`` when ``world`` is an array.
    segment_noise : float, optional
        Image noise (px) on the segments' end points; default ``pixel_noise``.
    normalize : bool
        Projection method only: Hartley normalisation (default True).
    initial_aspect_ratio : float
        ``center="refine"`` only: the α assumed for the first orthocenter (the chapter suggests
        1, or the data sheet's value).
    radial : {0, 1, 2}
        ``method="refined"`` only: how many radial distortion terms to estimate.

    Returns
    -------
    MonteCarloResult

    Examples
    --------
    >>> import calibkit as ck
    >>> from calibkit.beyond.experiments import monte_carlo
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> study = monte_carlo(cam, cube, method="projection", trials=200, seed=1)
    >>> study.trials, study.n_failed
    (200, 0)
    >>> round(study.spread["fx"])          # px: how far f_x scatters over the trials
    29
    >>> monte_carlo(cam, cube, method="dlt")
    Traceback (most recent call last):
        ...
    ValueError: method must be one of ('direct', 'projection', 'refined'); got 'dlt'
    """
    world, segments, trials = _check_study(camera, world, method, trials, center, radial,
                                           segments)
    image = camera.project(world)
    W, I = add_noise(world, image, world_noise, pixel_noise, seed, trials=trials)
    fixed_center = None
    if method == "projection":
        label = "projection" if normalize else "projection (raw)"
        run = lambda w, i, _s: _params(                                      # noqa: E731
            _projection.calibrate_projection(w, i, normalize).camera)
    elif method == "refined":
        label = "refined" if radial == 0 else f"refined (radial={radial})"
        run = lambda w, i, _s: _refined(w, i, normalize, radial)            # noqa: E731
    elif isinstance(center, str):
        label = "direct (refined centre)"
        run = _refined_centre_runner(camera, image, segments, pixel_noise, segment_noise, seed,
                                     trials, initial_aspect_ratio)
    else:
        fixed_center = camera.center if center is None else np.asarray(center, dtype=float)
        if fixed_center.shape != (2,) or not np.all(np.isfinite(fixed_center)):
            raise ValueError(f"center must be a finite (ox, oy) pair; got {center!r}")
        label = "direct"
        run = lambda w, i, _s: _params(                                      # noqa: E731
            _direct.calibrate_direct(w, i, fixed_center).camera)
    params, ok = _run_in_chunks(run, W, I, trials)
    return MonteCarloResult(method=label, truth=camera, failed=~ok, pixel_noise=float(pixel_noise),
                            world_noise=float(world_noise), n_points=len(world), seed=seed,
                            center=fixed_center, **params)


def _check_study(camera, world, method, trials, center, radial, segments):
    """:func:`monte_carlo`'s arguments checked: the world points (N, 3), the segments to use
    (a Target's own unless given) and the number of trials."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}; got {method!r}")
    if not isinstance(camera, Camera):
        raise ValueError(f"camera must be a calibkit.Camera; got {type(camera).__name__}")
    world, target_segments = _as_world(world)
    segments = target_segments if segments is None else segments
    trials = _trials(trials)
    if isinstance(center, str) and center != "refine":
        raise ValueError(f"center must be None, an (ox, oy) pair or 'refine'; got {center!r}")
    if method != "refined" and radial != 0:
        raise ValueError(f"radial applies to method='refined' only; got radial={radial!r} with "
                         f"method={method!r}")
    if method != "direct" and center is not None:
        raise ValueError("center applies to the direct method only; the projection matrix "
                         "method estimates the centre itself")
    minimum = _direct.MIN_POINTS if method == "direct" else _projection.MIN_POINTS
    if len(world) < minimum:
        raise ValueError(f"the {method} method needs at least {minimum} points; got "
                         f"{len(world)}")
    check_not_flat(world)
    return world, segments, trials


def _refined_centre_runner(camera, image, segments, pixel_noise, segment_noise, seed, trials,
                           initial_aspect_ratio):
    """The direct method with the centre refined from vanishing points (``center="refine"``):
    the noisy image segments of every trial, drawn once, and the function that runs a chunk
    of trials (``run(world, image, trial_slice)``)."""
    if segments is None:
        raise ValueError("center='refine' needs line segments: pass a Target as world or "
                         "segments=target.segments")
    seg_rng = np.random.default_rng(None if seed is None else [seed, 1])
    noise = pixel_noise if segment_noise is None else segment_noise
    S = add_segment_noise([image_segments(camera, s) for s in segments], noise, seg_rng,
                          trials=trials)
    alpha0 = float(initial_aspect_ratio)
    if not np.isfinite(alpha0) or alpha0 <= 0:
        raise ValueError(f"initial_aspect_ratio must be positive; got {initial_aspect_ratio}")
    return lambda w, i, s: _params(refine_center_and_aspect_ratio(           # noqa: E731
        w, i, [vanishing_point(f[s]) for f in S], alpha0).calibration.camera)


def _run_in_chunks(run, W, I, trials):
    """``run`` on the trials :data:`CHUNK` at a time; the stacked parameters and ``ok``."""
    parts = []
    for start in range(0, trials, CHUNK):
        sl = slice(start, min(start + CHUNK, trials))
        parts.append(run(W[sl], I[sl], sl))
    params = {k: np.concatenate([p[0][k] for p in parts])
              for k in ("fx", "fy", "ox", "oy", "R", "T")}
    return params, np.concatenate([p[1] for p in parts])


# ----------------------------------------------------------------------------- the sweeps


@dataclasses.dataclass(frozen=True, eq=False)
class Sweep:
    """Summaries of a series of Monte Carlo studies against one varied quantity.

    Attributes
    ----------
    x : (K,) ndarray
        The varied quantity (noise level, number of points, ...).
    x_label : str
        Its name with unit, for a figure's axis.
    method : str
    bias, spread, rmse : dict of str -> (K,) ndarray
        Per parameter of :data:`PARAMETERS`.
    failed : (K,) int ndarray
        Failed trials per study.
    trials : int
    """

    x: np.ndarray
    x_label: str
    method: str
    bias: dict
    spread: dict
    rmse: dict
    failed: np.ndarray
    trials: int


def _sweep(x, x_label, results):
    keys = PARAMETERS
    return Sweep(x=np.asarray(x, dtype=float), x_label=x_label, method=results[0].method,
                 bias={k: np.array([r.bias[k] for r in results]) for k in keys},
                 spread={k: np.array([r.spread[k] for r in results]) for k in keys},
                 rmse={k: np.array([r.rmse[k] for r in results]) for k in keys},
                 failed=np.array([r.n_failed for r in results]), trials=results[0].trials)


def error_vs_noise(camera, world, levels, kind="pixel", method="projection", *, pixel_noise=0.5,
                   world_noise=0.1, trials=1000, seed=0, **kwargs):
    """Monte Carlo summaries against the level of one noise source, the other held fixed.

    Parameters
    ----------
    camera, world, method, trials, seed, **kwargs
        As for :func:`monte_carlo`.
    levels : sequence of float
        The noise levels: px for ``kind="pixel"``, mm for ``kind="world"``.
    kind : {"pixel", "world"}
    pixel_noise, world_noise : float
        The level of the noise source that is not varied.

    Returns
    -------
    Sweep
    """
    if kind not in ("pixel", "world"):
        raise ValueError(f"kind must be 'pixel' or 'world'; got {kind!r}")
    results = []
    for level in levels:
        p, w = (level, world_noise) if kind == "pixel" else (pixel_noise, level)
        results.append(monte_carlo(camera, world, method, p, w, trials, seed, **kwargs))
    label = "image noise (px)" if kind == "pixel" else "3D noise (mm)"
    return _sweep(levels, label, results)


def error_vs_points(camera, squares=(3, 4, 5, 6, 8, 10), method="projection", *,
                    pixel_noise=0.5, world_noise=0.1, trials=1000, seed=0, cube=None, **kwargs):
    """Monte Carlo summaries against the number of control points.

    The cube stays the same size; only its chessboards get finer: ``squares`` squares per side
    give ``2 (squares - 1)^2`` inner corners on the two faces (8, 18, 32, 50, 98, 162 for the
    default), spread over the same area of the image.

    Parameters
    ----------
    camera : Camera
    squares : sequence of int
        Board sizes (at least 3, so that the direct method has 8 >= 7 points).
    method, pixel_noise, world_noise, trials, seed, **kwargs
        As for :func:`monte_carlo`.
    cube : dict, optional
        Other arguments of :func:`calibkit.calibration_cube` (size, margin, faces).

    Returns
    -------
    Sweep
        ``x`` holds the number of points.
    """
    cube = {} if cube is None else dict(cube)
    results, counts = [], []
    for k in squares:
        target = calibration_cube(squares=k, **cube)
        counts.append(len(target.points))
        results.append(monte_carlo(camera, target, method, pixel_noise, world_noise, trials,
                                   seed, **kwargs))
    return _sweep(counts, "number of control points", results)


def tolerance_grid(camera, world, world_noises, pixel_noises, parameter="fx",
                   method="projection", *, trials=500, seed=0, **kwargs):
    """RMSE of one parameter over a grid of 3D tolerances and 2D localisation errors.

    Returns
    -------
    (len(world_noises), len(pixel_noises)) ndarray
        ``grid[i, j]`` is the RMSE with ``world_noises[i]`` mm and ``pixel_noises[j]`` px.
    """
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {PARAMETERS}; got {parameter!r}")
    return np.array([[monte_carlo(camera, world, method, p, w, trials, seed, **kwargs)
                      .rmse[parameter] for p in pixel_noises] for w in world_noises])


def cube_study(pixel_noise=0.5, world_noise=0.1, squares=5, trials=2000, seed=0, camera=None,
               methods=("direct (true centre)", "direct (refined centre)", "projection")):
    """The notebook 06 widget's data: one study per method on the chapter's cube and camera.

    Parameters
    ----------
    pixel_noise, world_noise : float
    squares : int
        Chessboard squares per side (``2 (squares - 1)^2`` control points).
    trials, seed : int
    camera : Camera, optional
        Default :func:`calibkit.chapter_camera`.
    methods : sequence of str
        Any of ``"direct (true centre)"``, ``"direct (refined centre)"``, ``"projection"``.

    Returns
    -------
    dict of str -> MonteCarloResult
    """
    from ..chapter.camera import chapter_camera

    camera = chapter_camera() if camera is None else camera
    target = calibration_cube(squares=squares)
    spec = {"direct (true centre)": ("direct", None),
            "direct (refined centre)": ("direct", "refine"),
            "projection": ("projection", None)}
    out = {}
    for name in methods:
        if name not in spec:
            raise ValueError(f"unknown method {name!r}; choose from {tuple(spec)}")
        m, c = spec[name]
        out[name] = monte_carlo(camera, target, m, pixel_noise, world_noise, trials, seed, c)
    return out


# ----------------------------------------------------------- condition number and the units


#: Units of length and their size in mm, for the notebook 05 widget.
UNITS_OF_LENGTH = {"µm": 1e-3, "mm": 1.0, "cm": 10.0, "dm": 100.0, "m": 1e3, "km": 1e6}


def condition_vs_units(world, image, scales):
    r"""Condition number of eq. (33), raw and Hartley-normalised, as the world's units change.

    Writing the same points in another unit multiplies their coordinates by ``scale``
    (mm -> m is ``scale = 1e-3``).  The raw system's columns then change size against the
    image columns and the constant column, and its condition number :math:`\sigma_1/\sigma_{11}`
    moves; the normalised one does not (normalisation removes any scale).

    Parameters
    ----------
    world : (N, 3) array_like
        Points in mm.
    image : (N, 2) array_like
    scales : sequence of float
        Factors applied to the world coordinates.

    Returns
    -------
    dict
        ``"scale"``, ``"raw"``, ``"normalized"``: (K,) arrays.
    """
    world, image = as_pairs(world, image, min_points=_projection.MIN_POINTS,
                            method="projection matrix method")
    scales = np.asarray(scales, dtype=float).ravel()
    if np.any(~np.isfinite(scales)) or np.any(scales <= 0):
        raise ValueError("scales must be positive and finite")
    c = [_projection.projection_condition_numbers(world * s, image) for s in scales]
    return {"scale": scales, "raw": np.array([x["raw"] for x in c]),
            "normalized": np.array([x["normalized"] for x in c])}


# ------------------------------------------------------------------------------------ plots


