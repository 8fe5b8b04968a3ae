r"""Exercise checks of notebook 06, comparison and noise (§4, §5.2 c.iii).

``check_rms_error(rms_error_student)``
    A Monte Carlo experiment written as a loop: the RMS error of one parameter of the projection
    matrix method over ``trials`` noisy copies of the data, with the noise drawn by
    :func:`calibkit.experiments.add_noise` from ``numpy.random.default_rng(seed)``.  The answer
    must equal :func:`calibkit.experiments.monte_carlo`'s ``rmse`` for the same seed.  3 points.

Mix-ups that are named: the standard deviation (spread) or the mean error (bias) instead of the
RMS error, the mean absolute error, the mean square (no square root), an angle in radians
(:func:`calibkit.parameter_errors` gives degrees) or converted to degrees a second time, a
relative error, the generator made again inside the loop (every trial then sees the same noise),
one of the two noise sources left out, no noise at all, the direct method instead of the
projection matrix method, and a result that is statistically right but drawn differently.
"""

from __future__ import annotations

import functools

import numpy as np

from ..camera import chapter_camera
from ..experiments import PARAMETERS, UNITS, monte_carlo
from ..target import calibration_cube
from ._core import Case, _as_number, grade

__all__ = ["check_rms_error"]

#: Relative tolerance: the batched study equals a loop to about 1e-12.
RTOL = 1e-6

_ANGLES = ("alpha", "beta", "gamma", "R")


def _close(a, b, rtol=RTOL):
    return bool(np.isclose(a, b, rtol=rtol, atol=1e-12))


def _camera(distance, tilt, azimuth, fx, alpha, center):
    cam = chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth)
    return cam.replace(fx=fx, fy=fx / alpha, ox=center[0], oy=center[1])


def _variants(camera, world, parameter, trials, seed, pixel_noise, world_noise):
    """The reference RMSE and the values that common mistakes give, with their messages."""
    r = monte_carlo(camera, world, "projection", pixel_noise, world_noise, trials, seed)
    e = r.errors()[parameter][~r.failed]
    rmse = r.rmse[parameter]
    unit = UNITS[parameter] or "(no unit)"
    truth = {"fx": camera.fx, "fy": camera.fy, "ox": camera.ox, "oy": camera.oy,
             "aspect_ratio": camera.aspect_ratio, "Tx": camera.T[0], "Ty": camera.T[1],
             "Tz": camera.T[2]}.get(parameter)
    out = [
        (r.spread[parameter],
         "that is the standard deviation of the error (its spread). The RMS error also counts "
         "the bias: sqrt(mean(e**2)), not np.std(e)"),
        (abs(r.bias[parameter]),
         "that is the mean error (the bias), not the RMS error sqrt(mean(e**2))"),
        (float(np.mean(np.abs(e))),
         "that is the mean absolute error mean(|e|); the RMS error is sqrt(mean(e**2))"),
        (rmse**2, "that is the mean square error: take the square root"),
        (float(np.abs(e[0])),
         "that is the error of a single noisy data set: did every trial see the same noise? "
         "Make the generator once, before the loop, and call add_noise once per trial"),
    ]
    if parameter in _ANGLES:
        out += [(np.radians(rmse), "an angle in radians: ck.parameter_errors gives angle errors "
                                   "in degrees already; keep them in degrees"),
                (np.degrees(rmse), "converted to degrees twice: ck.parameter_errors gives angle "
                                   "errors in degrees already")]
    if truth:
        out.append((rmse / abs(truth), f"a relative error (error / true value); return it in "
                                       f"the parameter's unit, {unit}"))
    if world_noise > 0:
        w0 = monte_carlo(camera, world, "projection", pixel_noise, 0.0, trials, seed)
        out.append((w0.rmse[parameter], "the 3D noise is missing: add world_noise to the world "
                                        "points too (add_noise does both)"))
    if pixel_noise > 0:
        p0 = monte_carlo(camera, world, "projection", 0.0, world_noise, trials, seed)
        out.append((p0.rmse[parameter], "the image noise is missing: add pixel_noise to the "
                                        "image points too (add_noise does both)"))
    d = monte_carlo(camera, world, "direct", pixel_noise, world_noise, trials, seed)
    out.append((d.rmse[parameter], "that is the direct method's RMS error; calibrate with "
                                   "ck.calibrate_projection"))
    return rmse, out


def _check_rms(actual, expected, *, parameter):
    rmse, variants = expected
    value, message = _as_number(actual, f"RMS error of {parameter}")
    if message:
        return message
    if _close(value, rmse):
        return None
    unit = UNITS[parameter]
    found = f"your value is {value:.6g}, expected {rmse:.6g} {unit}".rstrip()
    if rmse > 1e-9 and abs(value) < 1e-9 * max(1.0, rmse) + 1e-12:
        return (f"{found}: the error is zero, so no noise reached the data: add world_noise to "
                f"the world points and pixel_noise to the image points (add_noise does both)")
    if value < 0:
        return f"{found}: an RMS error is never negative"
    for other, why in variants:
        if _close(value, other) and not _close(other, rmse):
            return f"{found}: {why}"
    if abs(value - rmse) <= 0.2 * rmse:
        return (f"{found}. Close, and statistically the same, but not the same draw: make "
                f"rng = np.random.default_rng(seed) once, then for each trial call "
                f"ck.experiments.add_noise(world, image, world_noise, pixel_noise, rng) with "
                f"image = camera.project(world) the true image, calibrate the noisy pair with "
                f"ck.calibrate_projection and take ck.parameter_errors(result, camera)"
                f"[{parameter!r}]")
    return found


@functools.lru_cache(maxsize=1)
def _cases():
    cube = calibration_cube()
    other = calibration_cube(squares=4)
    cases = []

    def add(label, camera, world, parameter, trials, seed, pixel_noise=0.5, world_noise=0.1,
            hidden=False):
        expected = _variants(camera, world, parameter, trials, seed, pixel_noise, world_noise)
        cases.append(Case(label, (camera, world.copy(), parameter, trials, seed),
                          kwargs={"pixel_noise": pixel_noise, "world_noise": world_noise},
                          expected=expected,
                          check=functools.partial(_check_rms, parameter=parameter),
                          hidden=hidden))

    chapter = chapter_camera()
    add("f_x of the chapter's camera, 120 trials, seed 1", chapter, cube.points, "fx", 120, 1)
    add("T_z (mm), another camera, 80 trials, seed 7",
        _camera(3800, 35, 50, 1100, 0.9, (300, 250)), cube.points, "Tz", 80, 7)
    add("the angle beta (degrees), 80 trials, seed 11", chapter, cube.points, "beta", 80, 11)
    add("hidden: o_y with 3D noise only (2 mm, no image noise), 18 points",
        _camera(5000, 25, 35, 1000, 1.2, (260, 280)), other.points, "oy", 60, 5,
        pixel_noise=0.0, world_noise=2.0, hidden=True)
    add("hidden: the rotation error R (degrees) at 2 px", chapter, cube.points, "R", 60, 3,
        pixel_noise=2.0, hidden=True)
    return tuple(cases)


def check_rms_error(student, hidden=False):
    """Grade ``student(camera, world, parameter, trials, seed, pixel_noise, world_noise)``.

    3 points.
    """
    return grade("Monte Carlo: the RMS error of one parameter", student, list(_cases()), 3,
                 hidden=hidden)


def reference_rms_error(camera, world, parameter="fx", trials=200, seed=0, pixel_noise=0.5,
                        world_noise=0.1):
    """The answer, from :func:`calibkit.experiments.monte_carlo` (for the notebook's narrative)."""
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {PARAMETERS}; got {parameter!r}")
    return monte_carlo(camera, world, "projection", pixel_noise, world_noise, trials,
                       seed).rmse[parameter]
