"""Tests of the exercise check of notebook 06 (calibkit.tooling.exercises.nb06): the statistics of a
Monte Carlo experiment written by a student, right, wrong, convention-confused, unattempted."""

import grading
import numpy as np
import pytest

import calibkit as ck
from calibkit.tooling.exercises import nb06


def stats(kind="right"):
    """A student's loop over the K data sets, right or with one typical mistake."""

    def error_statistics(camera, worlds, images, parameter):
        errors = []
        for w, i in zip(worlds, images, strict=True):
            if kind == "first only":
                w, i = worlds[0], images[0]
            if kind == "direct":
                result = ck.calibrate_direct(w, i, camera.center)
            else:
                result = ck.calibrate_projection(w, i)
            errors.append(ck.parameter_errors(result, camera)[parameter])
        e = np.array(errors)
        if kind == "truth minus estimate":
            e = -e
        if kind == "radians":
            e = np.radians(e)
        if kind == "degrees twice":
            e = np.degrees(e)
        bias, spread, rmse = e.mean(), e.std(), np.sqrt(np.mean(e**2))
        if kind == "ddof":
            spread = e.std(ddof=1)
        if kind == "abs bias":
            bias = abs(bias)
        if kind == "rmse is std":
            rmse = spread
        if kind == "mse":
            rmse = np.mean(e**2)
        if kind == "mean abs":
            rmse = np.mean(np.abs(e))
        if kind == "order":
            return rmse, bias, spread
        if kind == "list":
            return [float(bias), float(spread), float(rmse)]
        if kind == "one number":
            return rmse
        return bias, spread, rmse

    return error_statistics


def run(student, capsys, hidden=False):
    return grading.run(nb06.check_rms_error, student, capsys, hidden)


@pytest.mark.parametrize("kind", ["right", "list"])
def test_right_answers_get_all_points(kind, capsys):
    score, out = run(stats(kind), capsys)
    assert score == 3.0 and "✗" not in out and out.endswith("Score: 3 / 3\n")
    score, out = run(stats(kind), capsys, hidden=True)
    assert score == 3.0 and "✗" not in out and out.count("✓ hidden:") == 2


@pytest.mark.parametrize("kind, words", [
    ("ddof", "the notebook's spread divides by K"),
    ("abs bias", "the bias has the wrong sign"),
    ("truth minus estimate", "the bias has the wrong sign"),
    ("rmse is std", "that is the spread; the RMS error also counts the bias"),
    ("mse", "that is the mean square error: take the square root"),
    ("mean abs", "that is the mean absolute error"),
    ("first only", "you calibrated the first data set K times"),
    ("direct", "these are the direct method's statistics"),
    ("order", "the right three numbers in the wrong order"),
    ("radians", "angles in radians"),
    ("degrees twice", "converted to degrees twice"),
])
def test_mistakes_are_named_and_lose_a_quarter(kind, words, capsys):
    visible, hidden, out = grading.both(nb06.check_rms_error, stats(kind), capsys)
    assert visible < 3.0 and hidden <= 2.25
    assert words in out


def test_the_batched_study_earns_nothing(capsys):
    def batched(camera, worlds, images, parameter):
        r = ck.experiments.monte_carlo(camera, worlds[0], "projection", 0.5, 0.1, len(worlds))
        return r.bias[parameter], r.spread[parameter], r.rmse[parameter]

    score, out = run(batched, capsys)
    assert score == 0.0 and "calls calibkit's own monte_carlo" in out


def test_wrong_type_and_unattempted(capsys):
    score, out = run(stats("one number"), capsys)
    assert score == 0.0 and "return the three numbers (bias, spread, rmse)" in out
    score, out = run(grading.not_attempted, capsys, hidden=True)
    assert score == 0.0 and "not attempted yet" in out


def test_building_the_cases_warns_nothing():
    """A SkewWarning while the grader computes the expected numbers would reach stderr, and
    nbgrader scores a grading cell that writes to stderr 0."""
    import warnings

    nb06._cases.cache_clear()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(nb06._cases()) == 5
