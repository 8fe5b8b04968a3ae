"""Tests of the exercise check of notebook 06 (calibkit.exercises.nb06): the Monte Carlo loop
written by a student, right, wrong, convention-confused and unattempted."""

import grading
import numpy as np
import pytest

import calibkit as ck
from calibkit.exercises import nb06


def loop(kind="right"):
    """A student's Monte Carlo loop, right or with one typical mistake."""

    def rms_error(camera, world, parameter, trials, seed, pixel_noise=0.5, world_noise=0.1):
        image = camera.project(world)
        rng = np.random.default_rng(seed)
        errors = []
        for _ in range(trials):
            if kind == "reseeded":
                rng = np.random.default_rng(seed)
            wn = 0.0 if kind == "no 3D noise" else world_noise
            w, i = ck.experiments.add_noise(world, image, wn, pixel_noise, rng)
            if kind == "own draws":
                w = world + rng.normal(0.0, world_noise, world.shape)
                i = image + rng.normal(0.0, pixel_noise, image.shape)
            if kind == "no noise":
                w, i = world, image
            if kind == "direct":
                result = ck.calibrate_direct(w, i, camera.center)
            else:
                result = ck.calibrate_projection(w, i)
            errors.append(ck.parameter_errors(result, camera)[parameter])
        e = np.array(errors)
        if kind == "std":
            return float(np.std(e))
        if kind == "mse":
            return float(np.mean(e**2))
        if kind == "mean abs":
            return float(np.mean(np.abs(e)))
        if kind == "radians":
            e = np.radians(e)
        if kind == "degrees twice":
            e = np.degrees(e)
        if kind == "tuple":
            return e
        return float(np.sqrt(np.mean(e**2)))

    return rms_error


def run(student, capsys, hidden=False):
    return grading.run(nb06.check_rms_error, student, capsys, hidden)


def test_right_loop_gets_all_points(capsys):
    score, out = run(loop(), capsys)
    assert score == 3.0 and "✗" not in out and out.endswith("Score: 3 / 3\n")
    score, out = run(loop(), capsys, hidden=True)
    assert score == 3.0 and "✗" not in out and out.count("✓ hidden:") == 2


def test_the_reference_is_the_batched_study():
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    value = loop()(cam, cube.points, "fx", 60, 4)
    assert value == pytest.approx(nb06.reference_rms_error(cam, cube.points, "fx", 60, 4),
                                  rel=1e-9)


@pytest.mark.parametrize("kind, words", [
    ("std", "that is the standard deviation of the error (its spread)"),
    ("mse", "that is the mean square error: take the square root"),
    ("mean abs", "that is the mean absolute error"),
    ("reseeded", "did every trial see the same noise?"),
    ("no 3D noise", "the 3D noise is missing"),
    ("direct", "that is the direct method's RMS error"),
    ("own draws", "Close, and statistically the same, but not the same draw"),
    ("no noise", "the error is zero, so no noise reached the data"),
])
def test_mistakes_are_named(kind, words, capsys):
    score, out = run(loop(kind), capsys)
    assert score == 0.0
    assert words in out


def test_radians_are_caught_on_the_angle_case(capsys):
    score, out = run(loop("radians"), capsys)
    assert "✗ the angle beta (degrees), 80 trials, seed 11: " in out
    assert "an angle in radians: ck.parameter_errors gives angle errors in degrees" in out
    score, out = run(loop("degrees twice"), capsys)
    assert "converted to degrees twice" in out


def test_wrong_type_and_unattempted(capsys):
    score, out = run(loop("tuple"), capsys)
    assert score == 0.0 and "expected a number" in out

    def unattempted(*args, **kwargs):
        raise NotImplementedError()

    score, out = run(unattempted, capsys, hidden=True)
    assert score == 0.0 and "not attempted yet" in out
