"""The result of a calibration, and a table that compares cameras with the truth."""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from .camera import Camera


def dot(a, b):
    """Dot products of the last axes of two stacks of vectors, (..., n) and (..., n) -> (...).

    Examples
    --------
    >>> from calibkit.chapter.result import dot
    >>> print(dot([[1.0, 2.0], [3.0, 4.0]], [1.0, 1.0]))
    [3. 7.]
    """
    return np.einsum("...i,...i->...", a, b)


def _rms(residuals):
    r"""RMS of residuals (..., N, 2) over the points,
    :math:`\sqrt{\mathrm{mean}_i(\Delta x_i^2 + \Delta y_i^2)}`: shape (...)."""
    return np.sqrt((residuals * residuals).sum(axis=(-2, -1)) / residuals.shape[-2])


@dataclasses.dataclass(frozen=True, eq=False)
class Cameras:
    """A stack of cameras: what a chapter method returns for a stack of data sets.

    The same attributes as :class:`calibkit.Camera`, each with the stack's leading axes:
    ``fx, fy, ox, oy, k1, k2`` (...,), ``R`` (..., 3, 3), ``T`` (..., 3).  Following the
    library's rule for stacks, an item whose single calibration would raise holds NaN
    everywhere; :attr:`ok` tells which items are cameras.  ``cameras[i]`` is item ``i`` as a
    :class:`calibkit.Camera`.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> images = cam.project(cube.points) + np.zeros((4, 1, 1))  # four identical data sets
    >>> cams = ck.calibrate_projection(np.broadcast_to(cube.points, (4, 32, 3)), images).camera
    >>> cams.shape, cams.ok.tolist()
    ((4,), [True, True, True, True])
    >>> print(round(cams[2].fx, 3))
    930.909
    """

    fx: np.ndarray
    fy: np.ndarray
    ox: np.ndarray
    oy: np.ndarray
    R: np.ndarray
    T: np.ndarray
    k1: np.ndarray | float = 0.0
    k2: np.ndarray | float = 0.0

    def __post_init__(self):
        shape = np.shape(self.fx)
        for name in ("fx", "fy", "ox", "oy", "k1", "k2"):
            object.__setattr__(self, name, np.broadcast_to(
                np.asarray(getattr(self, name), dtype=float), shape).copy())
        object.__setattr__(self, "R", np.asarray(self.R, dtype=float).copy())
        object.__setattr__(self, "T", np.asarray(self.T, dtype=float).copy())

    FIELDS = ("fx", "fy", "ox", "oy", "R", "T", "k1", "k2")

    @classmethod
    def stack(cls, cameras):
        """A stack of the given :class:`calibkit.Camera` objects (one axis)."""
        return cls(*(np.array([getattr(c, k) for c in cameras], dtype=float)
                     for k in cls.FIELDS))

    @property
    def shape(self):
        """The stack's batch shape."""
        return self.fx.shape

    def __len__(self):
        return len(self.fx)

    @property
    def ok(self):
        """Which items are cameras (False where the method failed, the NaN items)."""
        return np.isfinite(self.fx)

    def failing(self, bad):
        """A copy with the items where ``bad`` is True (and any non-finite item) set to NaN."""
        bad = np.asarray(bad) | ~np.isfinite(self.fx) | ~np.isfinite(self.fy) \
            | ~np.isfinite(self.R).all(axis=(-2, -1)) | ~np.isfinite(self.T).all(axis=-1)
        out = {}
        for k in self.FIELDS:
            v = getattr(self, k).copy()
            v[bad] = np.nan
            out[k] = v
        return Cameras(**out)

    def __getitem__(self, index):
        if np.ndim(self.fx[index]) != 0:
            return Cameras(*(getattr(self, k)[index] for k in self.FIELDS))
        return Camera(*(getattr(self, k)[index] for k in self.FIELDS))

    def as_dict(self):
        """The stacked arrays by name (``fx, fy, ox, oy, R, T, k1, k2``)."""
        return {k: getattr(self, k) for k in self.FIELDS}

    def to_camera(self, world):
        """Camera coordinates :math:`P = R P_w + T` of world points (N, 3) or (..., N, 3)."""
        return world @ np.swapaxes(self.R, -1, -2) + self.T[..., None, :]

    def depths(self, world):
        """Depth ``Z`` of each world point in each camera, (..., N)."""
        return dot(world, self.R[..., None, 2, :]) + self.T[..., 2, None]

    def project(self, world):
        """Pixels by eq. (1) (and radial distortion) for every camera: (..., N, 2); NaN for
        failed items and for points that are not in front of their camera."""
        P = self.to_camera(world)
        with np.errstate(divide="ignore", invalid="ignore"):
            Z = np.where(P[..., 2] > 0, P[..., 2], np.nan)
            xn, yn = P[..., 0] / Z, P[..., 1] / Z
        r2 = xn**2 + yn**2
        factor = 1 + r2 * (self.k1[..., None] + self.k2[..., None] * r2)
        return np.stack([self.ox[..., None] - self.fx[..., None] * xn * factor,
                         self.oy[..., None] - self.fy[..., None] * yn * factor], axis=-1)

    def __repr__(self):
        return f"Cameras(shape={self.shape}, ok={int(np.sum(self.ok))} of {self.fx.size})"


@dataclasses.dataclass(frozen=True, eq=False)
class Calibration:
    """A calibrated camera together with how well it explains the data.

    Attributes
    ----------
    camera : Camera
        The estimate.  For a stack of data sets every field is stacked: ``camera`` is a
        :class:`Cameras`, ``rms`` and ``condition_number`` have the stack's shape, and so on.
    rms : float
        Reprojection RMS in pixels, :math:`\\sqrt{\\mathrm{mean}_i(\\Delta x_i^2 + \\Delta y_i^2)}`
        (the same definition as OpenCV's ``calibrateCamera``).
    residuals : (N, 2) ndarray
        Observed minus reprojected image points, per point.
    singular_values : ndarray
        Singular values of the homogeneous system that was solved (eq. 6 or eq. 33).
    condition_number : float
        :math:`\\sigma_1 / \\sigma_{n-1}` of that system: for a homogeneous system the smallest
        singular value is (ideally) zero, so the next one measures how well the solution is
        separated from the rest.
    method : str
        ``"direct"`` or ``"projection"``.
    info : mapping
        Intermediate quantities of the method (e.g. the solution vector, the sign ``s``, the
        estimated ``M``), for teaching and inspection.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> result = ck.calibrate_projection(cube.points, cam.project(cube.points))
    >>> result.method, result.residuals.shape, result.singular_values.shape
    ('projection', (32, 2), (12,))
    """

    camera: Camera
    rms: float
    residuals: np.ndarray
    singular_values: np.ndarray
    condition_number: float
    method: str
    info: MappingProxyType = dataclasses.field(default_factory=lambda: MappingProxyType({}))

    @classmethod
    def from_fit(cls, camera, world, image, singular_values, method, **info):
        """Build a result, computing the reprojection residuals of ``camera`` on the data."""
        residuals = image - camera.project(world)
        s = np.asarray(singular_values, dtype=float)
        rms = _rms(residuals)
        cond = np.divide(s[..., 0], s[..., -2], out=np.full(s.shape[:-1], np.inf),
                         where=s[..., -2] > 0)                  # inf where sigma_n-1 = 0
        if isinstance(camera, Camera):
            rms, cond = float(rms), float(cond)
        return cls(camera=camera, rms=rms, residuals=residuals, singular_values=s,
                   condition_number=cond, method=method, info=MappingProxyType(dict(info)))

    def __repr__(self):
        if isinstance(self.camera, Cameras):
            return f"Calibration(method={self.method!r}, camera={self.camera!r})"
        return (f"Calibration(method={self.method!r}, rms={self.rms:.3g} px, "
                f"condition_number={self.condition_number:.3g}, camera={self.camera!r})")


def parameter_errors(estimate, truth):
    """Errors of every camera parameter of ``estimate`` against ``truth``.

    Returns
    -------
    dict
        ``fx, fy, ox, oy`` (pixels), ``aspect_ratio``, ``alpha, beta, gamma`` (degrees; angle
        differences wrapped to (-180, 180]), ``Tx, Ty, Tz`` (mm) and ``R`` (the angle of the
        rotation :math:`R_{est} R_{true}^T`, degrees), each as estimate minus truth.

    Examples
    --------
    >>> import calibkit as ck
    >>> cam = ck.chapter_camera()
    >>> errors = ck.parameter_errors(cam.replace(fx=cam.fx + 2.0), cam)
    >>> round(errors['fx'], 6), round(errors['fy'], 6)
    (2.0, 0.0)
    """
    est, tru = _camera(estimate), _camera(truth)
    d_angles = (np.degrees(est.angles()) - np.degrees(tru.angles()) + 180.0) % 360.0 - 180.0
    # The angle of R_est R_true^T from its quaternion: arccos((trace - 1) / 2) cannot resolve
    # angles below ~sqrt(eps) = 1.5e-8 rad (it read a 1e-9 rad error as 0 or as 40 times more).
    angle_r = Rotation.from_matrix(est.R @ tru.R.T).magnitude()
    errors = {
        "fx": est.fx - tru.fx, "fy": est.fy - tru.fy, "ox": est.ox - tru.ox,
        "oy": est.oy - tru.oy, "aspect_ratio": est.aspect_ratio - tru.aspect_ratio,
        "alpha": d_angles[0], "beta": d_angles[1], "gamma": d_angles[2],
        "Tx": est.T[0] - tru.T[0], "Ty": est.T[1] - tru.T[1], "Tz": est.T[2] - tru.T[2],
        "R": float(np.degrees(angle_r)),
    }
    return {k: float(v) for k, v in errors.items()}


def _camera(obj):
    return obj.camera if isinstance(obj, Calibration) else obj


_ROWS = [("fx", "fx", "px"), ("fy", "fy", "px"), ("ox", "ox", "px"), ("oy", "oy", "px"),
         ("aspect_ratio", "alpha = fx/fy", ""), ("alpha", "rot. angle a", "deg"),
         ("beta", "rot. angle b", "deg"), ("gamma", "rot. angle c", "deg"), ("Tx", "Tx", "mm"),
         ("Ty", "Ty", "mm"), ("Tz", "Tz", "mm")]


def _values(cam):
    a = np.degrees(cam.angles())
    return {"fx": cam.fx, "fy": cam.fy, "ox": cam.ox, "oy": cam.oy,
            "aspect_ratio": cam.aspect_ratio, "alpha": a[0], "beta": a[1], "gamma": a[2],
            "Tx": cam.T[0], "Ty": cam.T[1], "Tz": cam.T[2]}


def _number(value, width, digits):
    """``value`` right-aligned with ``digits`` decimals, never as "-0.0000".

    A value that rounds to zero prints as zero whatever its sign: a true ``T_x = -3e-13`` (from
    rounding in :func:`calibkit.look_at`) or an estimate's ``-1e-12`` is not negative.
    """
    text = f"{value:.{digits}f}"
    if text.startswith("-") and float(text) == 0:
        text = text[1:]
    return f"{text:>{width}}"


def comparison_table(truth, estimates, digits=4):
    """A plain-text table of every parameter: the truth, then each estimate and its error.

    Parameters
    ----------
    truth : Camera
    estimates : dict of str -> Camera or Calibration
        Column title -> estimate.
    digits : int
        Decimals printed.  Keep this modest: digits beyond the data's accuracy are noise.

    Returns
    -------
    str

    Examples
    --------
    >>> import calibkit as ck
    >>> cam = ck.chapter_camera()
    >>> table = ck.comparison_table(cam, {'shifted fx': cam.replace(fx=cam.fx + 2.0)})
    >>> print(table.splitlines()[0])
    parameter       unit         truth   shifted fx        error
    """
    true_vals = _values(_camera(truth))
    cols = {name: (_values(_camera(e)), parameter_errors(e, truth))
            for name, e in estimates.items()}
    width = max(12, digits + 9, *(len(name) + 2 for name in estimates))
    head = f"{'parameter':<16}{'unit':<5}{'truth':>{width}}"
    for name in cols:
        head += f"{name:>{width}}{'error':>{width}}"
    lines = [head, "-" * len(head)]
    for key, label, unit in _ROWS:
        row = f"{label:<16}{unit:<5}{_number(true_vals[key], width, digits)}"
        for vals, errs in cols.values():
            row += _number(vals[key], width, digits) + _number(errs[key], width, digits)
        lines.append(row)
    rms = [f"{e.rms:>{width}.{digits}f}{'':>{width}}" if isinstance(e, Calibration)
           else f"{'':>{2 * width}}" for e in estimates.values()]
    lines.append(f"{'reprojection RMS':<17}{'px':<4}{'':>{width}}" + "".join(rms))
    return "\n".join(lines)
