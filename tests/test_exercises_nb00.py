"""Tests of calibkit.tooling.exercises.nb00: projecting with eq. (1), focal lengths from eq. (2)."""

import numpy as np
import pytest
from grading import both, run

import calibkit as ck
from calibkit.tooling.exercises import nb00


def _camera_coords(world, R, T):
    return world @ R.T + T


def project_right(world, fx, fy, ox, oy, R, T):
    X, Y, Z = _camera_coords(world, R, T).T
    return np.column_stack([ox - fx * X / Z, oy - fy * Y / Z])


def project_opencv_sign(world, fx, fy, ox, oy, R, T):
    X, Y, Z = _camera_coords(world, R, T).T
    return np.column_stack([ox + fx * X / Z, oy + fy * Y / Z])


def project_swapped_f(world, fx, fy, ox, oy, R, T):
    return project_right(world, fy, fx, ox, oy, R, T)


def project_no_center(world, fx, fy, ox, oy, R, T):
    return project_right(world, fx, fy, 0.0, 0.0, R, T)


def project_R_transposed(world, fx, fy, ox, oy, R, T):
    return project_right(world, fx, fy, ox, oy, R.T, T)


def project_y_sign(world, fx, fy, ox, oy, R, T):
    X, Y, Z = _camera_coords(world, R, T).T
    return np.column_stack([ox - fx * X / Z, oy + fy * Y / Z])


def project_columns_swapped(world, fx, fy, ox, oy, R, T):
    return project_right(world, fx, fy, ox, oy, R, T)[:, ::-1]


def project_transposed(world, fx, fy, ox, oy, R, T):
    return project_right(world, fx, fy, ox, oy, R, T).T


def project_unattempted(world, fx, fy, ox, oy, R, T):
    raise NotImplementedError()


@pytest.mark.parametrize("hidden", [False, True])
def test_right_projection_gets_full_marks(capsys, hidden):
    score, out = run(nb00.check_project_points, project_right, capsys, hidden)
    assert score == 3.0
    assert "✗" not in out and out.rstrip().endswith("Score: 3 / 3")


@pytest.mark.parametrize(("student", "message"), [
    (project_opencv_sign, "right up to the chapter's minus sign: you used OpenCV's x = +f X/Z"),
    (project_swapped_f, "f_x and f_y are swapped"),
    (project_no_center, "you forgot the image centre"),
    (project_R_transposed, "you used R^T: world to camera is P = R P_w + T"),
    (project_y_sign, "x_im is right but y_im has the wrong sign"),
    (project_columns_swapped, "the two columns are swapped"),
    (project_transposed, "expected shape (8, 2) — one row (x_im, y_im) per world point — got "
                         "(2, 8); did you forget to transpose?"),
])
def test_convention_mix_ups_are_named(capsys, student, message):
    score, out = run(nb00.check_project_points, student, capsys)
    assert score == 0.0
    assert message in out


def test_hidden_case_scores_over_all_cases(capsys):
    def right_except_big_fx(world, fx, fy, ox, oy, R, T):
        result = project_right(world, fx, fy, ox, oy, R, T)
        return result + 1.0 if fx > fy else result

    score, out = run(nb00.check_project_points, right_except_big_fx, capsys, hidden=True)
    assert score == 2.25                      # 3 of the 4 cases
    assert "hidden: camera below the cube" in out and "8 cube points" not in out


def test_unattempted_projection_scores_zero(capsys):
    score, out = run(nb00.check_project_points, project_unattempted, capsys)
    assert score == 0.0
    assert out == "Project world points with eq. (1): not attempted yet\n"


def test_projection_raising_or_nan_scores_zero_with_the_reason(capsys):
    def raises(world, fx, fy, ox, oy, R, T):
        return world @ R                          # (N, 3): wrong shape, no exception

    def nan(world, fx, fy, ox, oy, R, T):
        return np.full((len(world), 2), np.nan)

    score, out = run(nb00.check_project_points, raises, capsys)
    assert score == 0.0 and "expected shape (8, 2)" in out and "got (8, 3)" in out
    score, out = run(nb00.check_project_points, nan, capsys)
    assert score == 0.0 and "contains NaN (first at [0, 0])" in out


# -- eq. (2) ------------------------------------------------------------------------------------


def focal_right(f, sensor, image):
    return f / (sensor[0] / image[0]), f / (sensor[1] / image[1])


@pytest.mark.parametrize("hidden", [False, True])
def test_right_focal_lengths_get_full_marks(capsys, hidden):
    score, out = run(nb00.check_effective_focal_lengths, focal_right, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def test_a_numpy_array_is_accepted(capsys):
    score, _ = run(nb00.check_effective_focal_lengths,
                   lambda f, s, i: np.array(focal_right(f, s, i)), capsys)
    assert score == 2.0


@pytest.mark.parametrize(("student", "message"), [
    (lambda f, s, i: focal_right(f, s, i)[::-1], "f_x and f_y are swapped"),
    (lambda f, s, i: (s[0] / i[0] / f, s[1] / i[1] / f), "you returned 1/f_x and 1/f_y"),
    (lambda f, s, i: (f * s[0] / i[0], f * s[1] / i[1]), "you multiplied"),
    (lambda f, s, i: (s[0] / i[0], s[1] / i[1]), "you returned the pixel sizes"),
    (lambda f, s, i: (f / s[0], f / s[1]), "you divided by the sensor size"),
    (lambda f, s, i: (f * i[1] / s[0], f * i[0] / s[1]), "the wrong image dimension"),
])
def test_focal_length_mix_ups_are_named(capsys, student, message):
    score, out = run(nb00.check_effective_focal_lengths, student, capsys)
    assert score < 2.0
    assert message in out


def test_focal_lengths_in_the_wrong_form(capsys):
    score, out = run(nb00.check_effective_focal_lengths, lambda f, s, i: f / s[0] * i[0], capsys)
    assert score == 0.0 and "(f_x, f_y): expected shape (2,)" in out
    score, out = run(nb00.check_effective_focal_lengths,
                     lambda f, s, i: {"fx": 1.0, "fy": 2.0}, capsys)
    assert score == 0.0 and "returned a dict" in out


def test_unattempted_focal_lengths_score_zero(capsys):
    def unattempted(f, s, i):
        raise NotImplementedError()

    score, out = run(nb00.check_effective_focal_lengths, unattempted, capsys)
    assert score == 0.0 and out.endswith("not attempted yet\n")


def test_cases_differ_from_the_notebook_and_are_in_front_of_their_cameras():
    for case in nb00._projection_cases():
        world, fx, fy, ox, oy, R, T = case.args
        assert np.all(_camera_coords(world, R, T)[:, 2] > 0)
        assert (fx, fy) != pytest.approx((930.909, 1241.212), rel=1e-3)
    assert any(case.hidden for case in nb00._focal_cases())


# -- R from the angles and back -------------------------------------------------------------


def rotation_right(alpha, beta, gamma):
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("xyz", [alpha, beta, gamma]).as_matrix()


def angles_right(R):
    R = np.asarray(R)
    cos_beta = np.hypot(R[0, 0], R[1, 0])
    if cos_beta > 1e-9:
        return (np.arctan2(R[2, 1], R[2, 2]), np.arctan2(-R[2, 0], cos_beta),
                np.arctan2(R[1, 0], R[0, 0]))
    side = 1.0 if R[2, 0] < 0 else -1.0
    return np.arctan2(side * R[0, 1], side * R[0, 2]), side * np.pi / 2, 0.0


@pytest.mark.parametrize("hidden", [False, True])
@pytest.mark.parametrize("student", [rotation_right,
                                     lambda a, b, g: rotation_right(a, b, g).tolist(),
                                     lambda a, b, g: rotation_right(a, b, g).astype(np.float32)])
def test_right_rotations_get_full_marks(capsys, student, hidden):
    score, out = run(nb00.check_rotation_from_angles, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


@pytest.mark.parametrize(("student", "message"), [
    (lambda a, b, g: rotation_right(g, b, a), "alpha and gamma are swapped"),
    (lambda a, b, g: rotation_right(a, b, g).T, "you returned R^T"),
    (lambda a, b, g: rotation_right(-a, -b, -g), "each elementary turn goes the wrong way"),
    (lambda a, b, g: rotation_right(*np.radians([a, b, g])), "you treated the angles as degrees"),
    (lambda a, b, g: (rotation_right(a, 0, 0) @ rotation_right(0, b, 0)
                      @ rotation_right(0, 0, g)), "you multiplied in the other order"),
])
def test_rotation_mistakes_are_named_in_every_visible_case(capsys, student, message):
    score, out = run(nb00.check_rotation_from_angles, student, capsys)
    assert score == 0.0
    assert out.count(message) == 2


@pytest.mark.parametrize("hidden", [False, True])
def test_right_angles_get_full_marks(capsys, hidden):
    score, out = run(nb00.check_angles_from_rotation, angles_right, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def test_angles_without_gimbal_lock_care_lose_the_locked_cases(capsys):
    def naive(R):
        return np.arctan2(R[2, 1], R[2, 2]), np.arcsin(-R[2, 0]), np.arctan2(R[1, 0], R[0, 0])

    score, out = run(nb00.check_angles_from_rotation, naive, capsys)
    assert score == 1.0
    assert out.count("at gimbal lock cos(beta) = 0") == 2
    score, _ = run(nb00.check_angles_from_rotation, naive, capsys, hidden=True)
    assert score <= 1.5


@pytest.mark.parametrize(("student", "message"), [
    (lambda R: np.degrees(angles_right(R)), "your angles are in degrees"),
    (lambda R: angles_right(np.asarray(R).T), "your angles rebuild R^T"),
    (lambda R: (np.arctan(R[2, 1] / R[2, 2]), np.arcsin(-R[2, 0]), np.arctan(R[1, 0] / R[0, 0])),
     "you used arctan(y / x)"),
])
def test_angle_mistakes_are_named(capsys, student, message):
    score, out = run(nb00.check_angles_from_rotation, student, capsys)
    assert score < 2.0 and message in out


def test_locked_cases_have_exact_zeros_and_both_signs_of_beta():
    locked = [case for case in nb00._angle_cases() if "gimbal lock" in case.label]
    signs = {np.sign(-case.args[0][2, 0]) for case in locked if not case.hidden}
    assert signs == {-1.0, 1.0}
    for case in locked:
        R = case.args[0]
        assert R[2, 1] == R[2, 2] == R[1, 0] == R[0, 0] == 0.0
        assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)


# -- the cube's control points ----------------------------------------------------------------


def cube_right(size, squares, margin):
    step = (size - 2 * margin) / squares
    t = margin + step * np.arange(1, squares)
    a, b = (g.ravel() for g in np.meshgrid(t, t))
    zero = np.zeros_like(a)
    return np.vstack([np.column_stack([zero, a, b]), np.column_stack([a, zero, b])])


@pytest.mark.parametrize("hidden", [False, True])
@pytest.mark.parametrize("student", [cube_right, lambda *a: cube_right(*a)[::-1].tolist()])
def test_right_cubes_get_full_marks_in_any_order(capsys, student, hidden):
    score, out = run(nb00.check_cube_points, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


@pytest.mark.parametrize(("student", "message"), [
    (lambda s, n, m: cube_right(s, n, 0.0), "you left out the margin"),
    (lambda s, n, m: cube_right(s, n, m)[:-1], "rows, expected"),
    (lambda s, n, m: cube_right(s, n, m).T, "did you forget to transpose?"),
    (lambda s, n, m: cube_right(s, n, m) + [0, 0, 1.0], "of the"),
])
def test_cube_mistakes_are_named(capsys, student, message):
    score, out = run(nb00.check_cube_points, student, capsys)
    assert score == 0.0 and message in out


def test_cube_with_the_wrong_square_size_is_named(capsys):
    def wrong_step(size, squares, margin):
        t = margin + size / squares * np.arange(1, squares)
        a, b = (g.ravel() for g in np.meshgrid(t, t))
        zero = np.zeros_like(a)
        return np.vstack([np.column_stack([zero, a, b]), np.column_stack([a, zero, b])])

    score, out = run(nb00.check_cube_points, wrong_step, capsys)
    assert score == 0.0 and "not size / squares" in out


def _sheet(f, s, i):
    c = ck.Camera.from_sensor(f, (s[0] / i[0], s[1] / i[1]), i, np.eye(3), [0, 0, 1])
    return c.fx, c.fy


@pytest.mark.parametrize("check, library, name", [
    (nb00.check_project_points, lambda w, fx, fy, ox, oy, R, T:
     ck.Camera(fx, fy, ox, oy, R, T).project(w), "Camera.project"),
    (nb00.check_effective_focal_lengths, lambda f, s, i: _sheet(f, s, i), "Camera.from_sensor"),
    (nb00.check_rotation_from_angles, ck.rotation_from_angles, "rotation_from_angles"),
    (nb00.check_angles_from_rotation, ck.angles_from_rotation, "angles_from_rotation"),
    (nb00.check_cube_points, lambda s, n, m: ck.calibration_cube(s, n, m).points,
     "calibration_cube"),
])
def test_calling_the_library_earns_nothing(check, library, name, capsys):
    visible, hidden, out = both(check, library, capsys)
    assert (visible, hidden) == (0.0, 0.0)
    assert f"calls calibkit's own {name}" in out


# -- issue 23: cases that decide, messages that are true ---------------------------------------


def angles_lock_plus_only(R):
    """Handles gimbal lock at beta = +90° only; at -90° it falls back on atan2(0, 0)."""
    R = np.asarray(R)
    if np.isclose(R[2, 0], -1.0):
        return np.arctan2(R[0, 1], R[0, 2]), np.pi / 2, 0.0
    return np.arctan2(R[2, 1], R[2, 2]), np.arcsin(-R[2, 0]), np.arctan2(R[1, 0], R[0, 0])


def angles_lock_sign_slip(R):
    """Handles the lock, but reads alpha with the wrong sign (atan2(-r12, r13) at +90°)."""
    R = np.asarray(R)
    if np.isclose(abs(R[2, 0]), 1.0):
        side = 1.0 if R[2, 0] < 0 else -1.0
        return np.arctan2(-side * R[0, 1], side * R[0, 2]), side * np.pi / 2, 0.0
    return angles_right(R)


def test_a_lock_handled_at_plus_90_only_keeps_at_most_three_quarters(capsys):
    from grading import assert_caught

    out = assert_caught(nb00.check_angles_from_rotation, angles_lock_plus_only, capsys, 2,
                        "beta = -90° is right, but at gimbal lock")
    assert "beta = +90° is right" not in out


def test_a_lock_sign_slip_is_told_the_sign_not_atan2(capsys):
    from grading import assert_caught

    out = assert_caught(nb00.check_angles_from_rotation, angles_lock_sign_slip, capsys, 2,
                        "the sign is flipped")
    assert "atan2(0, 0)" not in out


def test_at_least_three_hidden_cases_per_lock_and_for_ordinary_angles():
    cases = [c for c in nb00._angle_cases() if c.hidden]
    plus = [c for c in cases if "beta = +90°" in c.label]
    minus = [c for c in cases if "beta = -90°" in c.label]
    assert len(plus) >= 3 and len(minus) >= 3 and len(cases) - len(plus) - len(minus) >= 3


@pytest.mark.parametrize("hidden", [False, True])
def test_cube_points_in_float32_get_full_marks(capsys, hidden):
    score, out = run(nb00.check_cube_points,
                     lambda *a: cube_right(*a).astype(np.float32), capsys, hidden)
    assert score == 2.0 and "✗" not in out


def test_a_point_off_by_a_millimetre_is_told_how_far(capsys):
    def one_off(size, squares, margin):
        points = cube_right(size, squares, margin)
        points[0, 2] += 1.0
        return points

    score, out = run(nb00.check_cube_points, one_off, capsys)
    assert score == 0.0 and "1 of the" in out and "is 1 mm from the nearest of yours" in out
