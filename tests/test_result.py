"""Tests for calibkit.chapter.result: Calibration, parameter_errors and comparison_table."""

import re
from types import MappingProxyType

import numpy as np
import pytest
from hypothesis import given, settings
from scipy.spatial.transform import Rotation
from strategies import CUBE, cube_views

import calibkit as ck

LABELS = ["fx", "fy", "ox", "oy", "alpha = fx/fy", "rot. angle a", "rot. angle b", "rot. angle c",
          "Tx", "Ty", "Tz"]
KEYS = ["fx", "fy", "ox", "oy", "aspect_ratio", "alpha", "beta", "gamma", "Tx", "Ty", "Tz", "R"]


@pytest.fixture(scope="module")
def chapter():
    cam = ck.chapter_camera()
    image = cam.project(CUBE.points)
    return cam, ck.calibrate_projection(CUBE.points, image), \
        ck.calibrate_direct(CUBE.points, image, cam.center)


# -- Calibration -------------------------------------------------------------------------------

def test_from_fit_computes_residuals_and_rms():
    cam = ck.chapter_camera()
    image = cam.project(CUBE.points)
    offsets = np.zeros_like(image)
    offsets[0] = [3.0, 4.0]                                   # one point 5 px off
    result = ck.Calibration.from_fit(cam, CUBE.points, image + offsets, [4.0, 2.0, 1.0, 0.0],
                                     "direct", extra=1)
    np.testing.assert_allclose(result.residuals, offsets, atol=1e-12)
    assert result.rms == pytest.approx(np.sqrt(25 / 32))     # sqrt(mean(dx^2 + dy^2))
    assert result.condition_number == 4.0                     # sigma_1 / sigma_(n-1)
    assert result.method == "direct"
    assert isinstance(result.info, MappingProxyType) and result.info["extra"] == 1
    with pytest.raises(TypeError):
        result.info["extra"] = 2
    np.testing.assert_array_equal(result.singular_values, [4, 2, 1, 0])


def test_from_fit_condition_number_infinite_when_rank_is_lower():
    cam = ck.chapter_camera()
    result = ck.Calibration.from_fit(cam, CUBE.points, cam.project(CUBE.points), [1.0, 0.0, 0.0],
                                     "projection")
    assert result.condition_number == float("inf")


def test_calibration_repr(chapter):
    result = chapter[1]
    text = repr(result)
    assert text.startswith("Calibration(method='projection', rms=")
    assert "condition_number=" in text and "camera=Camera(fx=930.9" in text


def test_calibration_is_frozen(chapter):
    with pytest.raises(AttributeError):
        chapter[1].rms = 0.0


# -- parameter_errors --------------------------------------------------------------------------

@settings(deadline=None, max_examples=40)
@given(cube_views())
def test_parameter_errors_are_zero_on_the_truth(view):
    cam = view[0]
    errors = ck.parameter_errors(cam, cam)
    assert list(errors) == KEYS
    assert all(v == 0.0 for v in errors.values()), errors
    assert all(type(v) is float for v in errors.values())


def test_parameter_errors_accept_calibrations(chapter):
    cam, projection, direct = chapter
    for result in (projection, direct):
        errors = ck.parameter_errors(result, cam)
        assert max(abs(v) for v in errors.values()) < 1e-6
        assert ck.parameter_errors(result, result) == ck.parameter_errors(cam, cam)


def test_parameter_errors_are_estimate_minus_truth():
    cam = ck.chapter_camera()
    est = cam.replace(fx=cam.fx + 2.0, oy=cam.oy - 3.0, T=cam.T + [1.0, -2.0, 5.0])
    errors = ck.parameter_errors(est, cam)
    assert errors["fx"] == pytest.approx(2.0) and errors["oy"] == pytest.approx(-3.0)
    assert errors["aspect_ratio"] == pytest.approx(est.aspect_ratio - cam.aspect_ratio)
    assert (errors["Tx"], errors["Ty"], errors["Tz"]) == pytest.approx((1.0, -2.0, 5.0))
    assert errors["fy"] == 0.0 and errors["R"] == 0.0


def test_parameter_errors_wrap_angles():
    """179 deg against -179 deg is a 2 deg error, not 358."""
    T = [0.0, 0.0, 1000.0]
    a = ck.Camera(1, 1, 0, 0, ck.rotation_from_angles(179, 10, -179, degrees=True), T)
    b = ck.Camera(1, 1, 0, 0, ck.rotation_from_angles(-179, 10, 179, degrees=True), T)
    errors = ck.parameter_errors(a, b)
    assert errors["alpha"] == pytest.approx(-2.0) and errors["gamma"] == pytest.approx(2.0)
    assert errors["beta"] == pytest.approx(0.0, abs=1e-9)
    assert 0 < errors["R"] < 4


@pytest.mark.parametrize("angle", [1e-12, 1e-9, 1e-7, 1e-3, 0.5, 3.0])
def test_regression_rotation_error_is_accurate_for_tiny_angles(angle):
    """Regression: the R error was arccos((trace - 1) / 2), which cannot resolve angles below
    ~1.5e-8 rad: a 1e-9 rad error read as 0 or as up to 40 times its size."""
    cam = ck.chapter_camera()
    turned = cam.replace(R=Rotation.from_rotvec(angle * np.array([0.6, -0.8, 0.0])).as_matrix()
                         @ cam.R)
    assert ck.parameter_errors(turned, cam)["R"] == pytest.approx(np.degrees(angle), rel=1e-3)


# -- comparison_table --------------------------------------------------------------------------

def test_comparison_table_has_every_parameter_row(chapter):
    cam, projection, direct = chapter
    table = ck.comparison_table(cam, {"projection": projection, "direct": direct})
    lines = table.splitlines()
    assert lines[0].split() == ["parameter", "unit", "truth", "projection", "error", "direct",
                                "error"]
    assert set(lines[1]) == {"-"}
    labels = [line[:16].strip() for line in lines[2:-1]]
    assert labels == LABELS
    assert lines[-1].startswith("reprojection RMS")
    assert len({len(line.rstrip()) for line in lines[:-1]}) == 1       # aligned columns


def test_comparison_table_values(chapter):
    cam, projection, _ = chapter
    table = ck.comparison_table(cam, {"p": projection})
    row = {line[:16].strip(): line[21:].split() for line in table.splitlines()[2:-1]}
    assert row["fx"] == [f"{cam.fx:.4f}"] * 2 + ["0.0000"]
    assert row["Tz"] == [f"{cam.T[2]:.4f}"] * 2 + ["0.0000"]
    assert row["alpha = fx/fy"] == ["0.7500", "0.7500", "0.0000"]
    assert table.splitlines()[-1].split() == ["reprojection", "RMS", "px", "0.0000"]


def test_comparison_table_no_negative_zero(chapter):
    cam, projection, direct = chapter
    table = ck.comparison_table(cam, {"projection": projection, "direct": direct})
    assert "-0.0000" not in table
    assert not re.search(r"-0\.0+\b(?![1-9])", table)


def test_regression_comparison_table_no_negative_zero_in_value_columns():
    """Regression: only the error columns were cleaned, so a true T_y of -1.4e-13 (rounding in
    look_at, for a camera aimed at the world origin) printed as "-0.0000" in the truth column."""
    R, T = ck.look_at([-3000.0, -4000.0, 2500.0], [0.0, 0.0, 0.0])
    cam = ck.Camera(1000.0, 1000.0, 300.0, 250.0, R, T)
    assert abs(cam.T[0]) < 1e-9 and abs(cam.T[1]) < 1e-9 and min(cam.T[:2]) < 0
    image = cam.project(CUBE.points)
    estimates = {"projection": ck.calibrate_projection(CUBE.points, image),
                 "direct": ck.calibrate_direct(CUBE.points, image, cam.center),
                 "camera": cam.replace(T=cam.T - [1e-9, 1e-9, 0])}
    for digits in (2, 4, 6):
        table = ck.comparison_table(cam, estimates, digits=digits)
        assert "-0." + "0" * digits + " " not in table + " ", table
        assert f"0.{'0' * digits}" in table


def test_comparison_table_camera_estimates_have_no_rms(chapter):
    cam = chapter[0]
    table = ck.comparison_table(cam, {"same": cam})
    assert table.splitlines()[-1].split() == ["reprojection", "RMS", "px"]


def test_comparison_table_digits_and_wide_names(chapter):
    cam, projection, _ = chapter
    table = ck.comparison_table(cam, {"a rather long column title": projection}, digits=2)
    assert "a rather long column title" in table.splitlines()[0]
    assert f"{cam.fx:.2f}" in table and f"{cam.fx:.3f}" not in table
    assert len({len(line.rstrip()) for line in table.splitlines()[:-1]}) == 1


def test_comparison_table_shows_errors(chapter):
    cam = chapter[0]
    table = ck.comparison_table(cam, {"off": cam.replace(fx=cam.fx + 1.5)})
    fx_row = next(line for line in table.splitlines() if line.startswith("fx "))
    assert fx_row.split()[-1] == "1.5000"
    alpha_row = next(line for line in table.splitlines() if line.startswith("alpha = fx/fy"))
    assert float(alpha_row.split()[-1]) == pytest.approx(1.5 / cam.fy, abs=1e-4)
