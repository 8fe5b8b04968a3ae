"""The result of a calibration, and a table that compares cameras with the truth."""

from __future__ import annotations

import dataclasses
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from .camera import Camera


@dataclasses.dataclass(frozen=True, eq=False)
class Calibration:
    """A calibrated camera together with how well it explains the data.

    Attributes
    ----------
    camera : Camera
        The estimate.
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
        cond = float(s[0] / s[-2]) if s[-2] > 0 else float("inf")
        return cls(camera=camera, rms=float(np.sqrt(np.mean(np.sum(residuals**2, axis=1)))),
                   residuals=residuals, singular_values=s, condition_number=cond,
                   method=method, info=MappingProxyType(dict(info)))

    def __repr__(self):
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
         ("aspect_ratio", "alpha = fx/fy", ""), ("alpha", "angle alpha", "deg"),
         ("beta", "angle beta", "deg"), ("gamma", "angle gamma", "deg"), ("Tx", "Tx", "mm"),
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
