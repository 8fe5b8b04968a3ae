r"""Exercise checks of notebook 06, comparison and noise (§4, §5.2 c.iii).

``check_rms_error(error_statistics_student)``
    The statistics of a Monte Carlo experiment: ``error_statistics_student(camera, worlds,
    images, parameter)`` calibrates each of the K noisy data sets ``worlds[k], images[k]`` by
    the projection matrix method and returns ``(bias, spread, rmse)`` of one parameter's error
    (estimate minus truth), with the notebook's definitions: the mean, the standard deviation
    with 1/K, and the root mean square.  3 points.

Mix-ups that are named: the spread with 1/(K - 1) (``ddof=1``: the text divides by K), the
three numbers in another order, the size of the bias instead of its sign, truth minus estimate,
the mean absolute error or the mean square for the RMS error, an angle in radians
(:func:`calibkit.parameter_errors` gives degrees) or converted to degrees a second time, a
relative error, the direct method instead of the projection matrix method, and one data set used
K times.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

from ...beyond.experiments import UNITS, add_noise, monte_carlo
from ...chapter.camera import chapter_camera
from ...chapter.direct import calibrate_direct
from ...chapter.projection import calibrate_projection
from ...chapter.result import parameter_errors
from ...chapter.target import calibration_cube
from ._core import Case, _as_items, _as_numbers, grade

__all__ = ["check_rms_error"]

RTOL = 1e-6

_ANGLES = ("alpha", "beta", "gamma", "R")
_NAMES = ("bias", "spread", "rmse")


def _camera(distance, tilt, azimuth, fx, alpha, center):
    cam = chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth)
    return cam.replace(fx=fx, fy=fx / alpha, ox=center[0], oy=center[1])


def _stats(e):
    e = np.asarray(e, dtype=float)
    return float(np.mean(e)), float(np.std(e)), float(np.sqrt(np.mean(e**2)))


def _truth_value(camera, parameter):
    return {"fx": camera.fx, "fy": camera.fy, "ox": camera.ox, "oy": camera.oy,
            "aspect_ratio": camera.aspect_ratio, "Tx": camera.T[0], "Ty": camera.T[1],
            "Tz": camera.T[2]}.get(parameter)


def _expected(camera, worlds, images, parameter):
    """The right statistics and, per statistic, what common mistakes give, with messages."""
    def errors(calibrate):
        with warnings.catch_warnings():              # a SkewWarning of a noisy trial is no
            warnings.simplefilter("ignore")          # news here, and stderr must stay empty
            return np.array([parameter_errors(calibrate(w, i), camera)[parameter]
                             for w, i in zip(worlds, images, strict=True)])

    e = errors(calibrate_projection)
    bias, spread, rmse = _stats(e)
    unit = UNITS[parameter] or "(no unit)"
    whole = []          # (bias, spread, rmse) triples that a whole wrong method gives
    whole.append((_stats(errors(lambda w, i: calibrate_direct(w, i, camera.center))),
                  "these are the direct method's statistics; calibrate each data set with "
                  "ck.calibrate_projection"))
    whole.append((_stats(np.full(len(e), e[0])),
                  "every trial gave the same error: you calibrated the first data set K times; "
                  "loop over worlds[k], images[k]"))
    whole.append((_stats(-e), "the bias has the wrong sign: it is the signed mean of the "
                              "errors, estimate minus truth (not truth minus estimate, and not "
                              "the size of the bias)"))
    if parameter in _ANGLES:
        whole.append((_stats(np.radians(e)), "angles in radians: ck.parameter_errors gives "
                                             "angle errors in degrees already"))
        whole.append((_stats(np.degrees(e)), "converted to degrees twice: ck.parameter_errors "
                                             "gives angle errors in degrees already"))
    truth = _truth_value(camera, parameter)
    if truth:
        whole.append((_stats(e / abs(truth)), f"relative errors (error / true value); keep "
                                              f"them in the parameter's unit, {unit}"))
    single = {
        "bias": [(abs(bias), "that is the size of the bias; keep its sign (mean of the "
                             "errors)")],
        "spread": [(float(np.std(e, ddof=1)),
                    "that is the standard deviation with 1/(K - 1) (ddof=1); the notebook's "
                    "spread divides by K (np.std's default)"),
                   (rmse, "that is the RMS error; the spread is taken about the bias")],
        "rmse": [(spread, "that is the spread; the RMS error also counts the bias, "
                          "sqrt(mean(e**2))"),
                 (float(np.mean(np.abs(e))), "that is the mean absolute error; the RMS error "
                                             "is sqrt(mean(e**2))"),
                 (rmse**2, "that is the mean square error: take the square root")],
    }
    return (bias, spread, rmse), whole, single


def _close(a, b):
    return bool(np.isclose(a, b, rtol=RTOL, atol=1e-12))


def _check_stats(actual, expected, *, parameter):
    right, whole, single = expected
    actual, message = _as_items(actual, 3, "return the three numbers (bias, spread, rmse)")
    if message:
        return message
    got, message = _as_numbers(actual, _NAMES)
    if message:
        return message
    if all(_close(g, r) for g, r in zip(got, right, strict=True)):
        return None
    for triple, why in whole:
        if all(_close(g, t) for g, t in zip(got, triple, strict=True)):
            return why
    if all(_close(g, r) for g, r in zip(sorted(got), sorted(right), strict=True)):
        return "the right three numbers in the wrong order: return (bias, spread, rmse)"
    unit = UNITS[parameter]
    parts = []
    for name, g, r in zip(_NAMES, got, right, strict=True):
        if _close(g, r):
            continue
        why = next((w for value, w in single[name] if _close(g, value) and not _close(value, r)),
                   None)
        found = f"{name} is {g:.6g}, expected {r:.6g} {unit}".rstrip()
        parts.append(f"{found}: {why}" if why else found)
    return "; ".join(parts)


@functools.lru_cache(maxsize=1)
def _cases():
    cube = calibration_cube()
    other = calibration_cube(squares=4)
    cases = []

    def add(label, camera, world, parameter, trials, seed, pixel_noise=0.5, world_noise=0.1,
            hidden=False):
        rng = np.random.default_rng(seed)
        image = camera.project(world)
        worlds, images = add_noise(world, image, world_noise, pixel_noise, rng, trials=trials)
        worlds, images = np.asarray(worlds), np.asarray(images)
        cases.append(Case(label, (camera, worlds, images, parameter),
                          expected=_expected(camera, worlds, images, parameter),
                          check=functools.partial(_check_stats, parameter=parameter),
                          hidden=hidden))

    chapter = chapter_camera()
    add("f_x of the chapter's camera, 30 data sets with 0.1 mm and 0.5 px", chapter,
        cube.points, "fx", 30, 1)
    add("T_z (mm) of another camera, 25 data sets", _camera(3800, 35, 50, 1100, 0.9, (300, 250)),
        cube.points, "Tz", 25, 7)
    add("the angle beta (degrees), 25 data sets at 1 px", chapter, cube.points, "beta", 25, 12,
        pixel_noise=1.0)
    add("hidden: o_y with 3D noise only (2 mm, no image noise), 18 points",
        _camera(5000, 25, 35, 1000, 1.2, (260, 280)), other.points, "oy", 25, 7,
        pixel_noise=0.0, world_noise=2.0, hidden=True)
    add("hidden: the rotation error R (degrees) at 2 px", chapter, cube.points, "R", 25, 3,
        pixel_noise=2.0, hidden=True)
    return tuple(cases)


def check_rms_error(student, hidden=False):
    """Grade ``student(camera, worlds, images, parameter) -> (bias, spread, rmse)``.  3 points."""
    return grade("Monte Carlo: bias, spread and RMS error of one parameter", student,
                 list(_cases()), 3, hidden=hidden, reference=monte_carlo)
