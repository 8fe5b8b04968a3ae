"""Tests of the exercise checks of notebook 05 (calibkit.tooling.exercises.nb05): right, wrong,
convention-confused and unattempted answers get the expected points and messages."""

import numpy as np
import pytest
from grading import both, not_attempted, run

import calibkit as ck
from calibkit.tooling.exercises import nb05

# ------------------------------------------------------------------ the 2N x 12 system (eq. 33)


def system_right(world, image):
    world, image = np.asarray(world, float), np.asarray(image, float)
    rows = []
    for (X, Y, Z), (x, y) in zip(world, image, strict=True):
        rows.append([X, Y, Z, 1, 0, 0, 0, 0, -x * X, -x * Y, -x * Z, -x])
        rows.append([0, 0, 0, 0, X, Y, Z, 1, -y * X, -y * Y, -y * Z, -y])
    return np.array(rows)


def system_blocks(world, image):
    A = system_right(world, image)
    return np.vstack([A[0::2], A[1::2]])


def system_y_first(world, image):
    A = system_right(world, image)
    return A.reshape(-1, 2, 12)[:, ::-1].reshape(-1, 12)


def system_no_minus(world, image):
    A = system_right(world, image)
    A[:, 8:] *= -1
    return A


def system_negated(world, image):
    return -system_right(world, image)


def system_misprint(world, image):
    A = system_right(world, image)
    A[1::2, 10] = -np.asarray(image)[:, 1] * np.asarray(world)[:, 1]
    return A


def system_transposed(world, image):
    return system_right(world, image).T


def system_one_row_per_point(world, image):
    return system_right(world, image).reshape(len(world), 24)


def system_unattempted(world, image):
    raise NotImplementedError()


def test_system_right_answer_gets_all_points(capsys):
    score, out = run(nb05.check_projection_system, system_right, capsys)
    assert score == 3.0 and "✗" not in out and out.endswith("Score: 3 / 3\n")
    score, out = run(nb05.check_projection_system, system_right, capsys, hidden=True)
    assert score == 3.0 and "hidden:" in out and "✗" not in out


def test_calling_the_library_earns_nothing(capsys):
    renamed = ck.projection_system
    score, out = run(nb05.check_projection_system, renamed, capsys, hidden=True)
    assert score == 0.0 and "calls calibkit's own projection_system" in out


@pytest.mark.parametrize("student, expected_score, words", [
    (system_blocks, 0.0, "your rows are in block order, all N x equations first"),
    (system_y_first, 0.0, "within each pair the y equation comes first"),
    (system_no_minus, 0.0, "the last four columns have the wrong sign"),
    (system_negated, 0.0, "every entry has the opposite sign. -A has the same solutions"),
    (system_misprint, 0.0, "the 11th column of the y rows holds -yY; it must be -yZ"),
    (system_one_row_per_point, 0.0, "each point gives two rows"),
])
def test_system_mistakes_are_named(student, expected_score, words, capsys):
    score, out = run(nb05.check_projection_system, student, capsys)
    assert score == expected_score
    assert words in out


def test_block_order_says_both_systems_are_valid(capsys):
    _, out = run(nb05.check_projection_system, system_blocks, capsys)
    assert "just as valid" in out and "row 2i is point i's x equation" in out
    # no visible case has the same rows in both orders (a single point would)
    assert "✓" not in out


def test_transposed_system_is_recognised_even_when_square(capsys):
    _, out = run(nb05.check_projection_system, system_transposed, capsys)
    assert "your matrix is the transpose of A (with 6 points both are 12 x 12)" in out
    assert "did you forget to transpose?" in out


def test_system_unattempted_scores_zero(capsys):
    score, out = run(nb05.check_projection_system, system_unattempted, capsys)
    assert score == 0.0 and out == "The 2N x 12 system A m = 0 (eq. 33): not attempted yet\n"


def test_system_other_errors_name_the_row_and_column(capsys):
    def drops_the_one(world, image):
        A = system_right(world, image)
        A[0::2, 3] = 0.0
        return A

    _, out = run(nb05.check_projection_system, drops_the_one, capsys)
    assert ("the first is the 1st row (the x equation of the 1st point), 4th column "
            "(coefficient of m14)") in out


# -------------------------------------------------------------------- the decomposition (§3.2)


def _decompose(M, sign_rule="det", orthogonalize=True, opencv=False, swap_center=False,
               squared=False, scale=True):
    M = np.asarray(M, float)
    if sign_rule == "det":
        sign = np.sign(np.linalg.det(M[:, :3]))
    else:                                          # the chapter's m34 = T_z > 0
        sign = np.sign(M[2, 3])
    s = sign * np.linalg.norm(M[2, :3]) if scale else sign
    M = M / s
    q1, q2, q3 = M[0, :3], M[1, :3], M[2, :3]
    ox, oy = q1 @ q3, q2 @ q3
    fx2, fy2 = q1 @ q1 - ox**2, q2 @ q2 - oy**2
    fx, fy = (fx2, fy2) if squared else (np.sqrt(abs(fx2)), np.sqrt(abs(fy2)))
    Tz = M[2, 3]
    R = np.vstack([(ox * q3 - q1) / fx, (oy * q3 - q2) / fy, q3])
    T = np.array([(ox * Tz - M[0, 3]) / fx, (oy * Tz - M[1, 3]) / fy, Tz])
    if opencv:
        D = np.diag([-1.0, -1.0, 1.0])
        R, T = D @ R, D @ T
    if orthogonalize:
        U, _, Vt = np.linalg.svd(R)
        R = U @ Vt
    if swap_center:
        ox, oy = oy, ox
    return fx, fy, ox, oy, R, T


def decompose_right(M):
    return _decompose(M)


def decompose_tz_rule(M):
    return _decompose(M, sign_rule="tz")


def decompose_tz_rule_with_library(M):
    fx, fy, ox, oy, R, T = _decompose(M, sign_rule="tz", orthogonalize=False)
    return fx, fy, ox, oy, ck.nearest_orthogonal(R), T


def decompose_swapped_center(M):
    return _decompose(M, swap_center=True)


def decompose_opencv(M):
    return _decompose(M, opencv=True)


def decompose_no_step_7(M):
    return _decompose(M, orthogonalize=False)


def decompose_squared(M):
    return _decompose(M, squared=True)


def decompose_keeps_scale(M):
    return _decompose(M, scale=False)


def decompose_camera(M):
    return ck.decompose_projection_matrix(M)


def decompose_dict(M):
    return dict(zip(("fx", "fy", "ox", "oy", "R", "T"), decompose_right(M), strict=True))


def decompose_unattempted(M):
    raise NotImplementedError()


def test_decomposition_right_answer_gets_all_points(capsys):
    score, out = run(nb05.check_decomposition, decompose_right, capsys)
    assert score == 4.0 and "✗" not in out
    score, out = run(nb05.check_decomposition, decompose_right, capsys, hidden=True)
    assert score == 4.0 and "✗" not in out


def test_a_camera_is_accepted_as_well_as_the_tuple(capsys):
    def as_camera(M):
        return ck.Camera(*decompose_right(M))

    assert nb05.check_decomposition(as_camera, hidden=True) == 4.0


def test_calling_the_library_decomposition_earns_nothing(capsys):
    score, out = run(nb05.check_decomposition, decompose_camera, capsys, hidden=True)
    assert score == 0.0 and "calls calibkit's own decompose_projection_matrix" in out


def test_tz_sign_rule_fails_a_visible_case_and_a_quarter_of_all(capsys):
    score, out = run(nb05.check_decomposition, decompose_tz_rule, capsys)
    assert score == 3.0
    assert "✗ the world origin lies behind the camera (T_z < 0)" in out
    assert "you chose the sign of s by T_z > 0" in out and "det(M[:, :3])" in out
    visible, hidden, _ = both(nb05.check_decomposition, decompose_tz_rule, capsys)
    assert hidden <= 3.0


def test_tz_sign_rule_is_named_even_when_nearest_orthogonal_raises(capsys):
    score, out = run(nb05.check_decomposition, decompose_tz_rule_with_library, capsys)
    assert score == 3.0
    assert "your function raised ValueError" in out
    assert "Most likely you chose the sign of s by T_z > 0" in out


def decompose_transposed_R(M):
    fx, fy, ox, oy, R, T = _decompose(M)
    return fx, fy, ox, oy, R.T, T


@pytest.mark.parametrize("student, expected_score, words", [
    (decompose_swapped_center, 0.0, "o_x and o_y are swapped"),
    (decompose_opencv, 0.0, "that is OpenCV's +f convention (R_cv = D R, t_cv = D T)"),
    (decompose_no_step_7, 1.0, "step 7 makes R orthogonal by SVD"),
    (decompose_squared, 0.0, "you returned f² for f"),
    (decompose_keeps_scale, 0.0, "o_x and o_y come out multiplied by s²"),
    (decompose_dict, 0.0, "returned a dict; return the tuple (fx, fy, ox, oy, R, T)"),
    (decompose_transposed_R, 0.0, "R is transposed: R1, R2, R3 are the ROWS of R"),
])
def test_decomposition_mistakes_are_named(student, expected_score, words, capsys):
    score, out = run(nb05.check_decomposition, student, capsys)
    assert score == expected_score
    assert words in out
    _, hidden, _ = both(nb05.check_decomposition, student, capsys)
    assert hidden <= 3.0


def test_decomposition_unattempted_scores_zero(capsys):
    score, out = run(nb05.check_decomposition, decompose_unattempted, capsys, hidden=True)
    assert score == 0.0 and "not attempted yet" in out


def test_camera_behind_origin_keeps_the_pixels_and_makes_tz_negative():
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    moved, world = nb05.camera_behind_origin(cam, cube.points)
    assert moved.T[2] == pytest.approx(-2000.0)
    assert np.allclose(moved.project(world), cam.project(cube.points), atol=1e-9)
    assert np.allclose(moved.depths(world), cam.depths(cube.points))


# ------------------------------------------------------- debug this: which step went wrong?


def step_right(fx, fy, R, T, world):
    R, T, world = np.asarray(R), np.asarray(T), np.asarray(world)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-8):
        return 7
    depths = world @ R[2] + T[2]
    if (depths < 0).all() or min(fx, fy) < 0:
        return 2
    return 6 if np.linalg.det(R) < 0 else 0


def step_det_only(fx, fy, R, T, world):
    return 2 if np.linalg.det(R) < 0 else 0


def step_tz_for_depth(fx, fy, R, T, world):
    R = np.asarray(R)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-8):
        return 7
    if T[2] < 0 or min(fx, fy) < 0:
        return 2
    return 6 if np.linalg.det(R) < 0 else 0


def step_exact_orthogonality(fx, fy, R, T, world):
    R = np.asarray(R)
    if not (R @ R.T == np.eye(3)).all():
        return 7
    return step_right(fx, fy, R, T, world)


def step_ignores_focal_sign(fx, fy, R, T, world):
    return step_right(abs(fx), abs(fy), R, T, world)


def test_which_step_right_answer_and_the_reference_get_all_points(capsys):
    visible, hidden, out = both(nb05.check_which_step, step_right, capsys)
    assert (visible, hidden) == (3.0, 3.0) and "✗" not in out
    assert nb05.check_which_step(nb05.which_step, hidden=True) == 0.0


@pytest.mark.parametrize("student, words", [
    (step_det_only, "every control point is in front (depths"),
    (step_tz_for_depth, "T_z = -2064 mm < 0 only says that the world origin is behind"),
    (step_exact_orthogonality, "is rounding; compare with a tolerance"),
    (step_ignores_focal_sign, "a negative focal length is what is left of a wrong sign of s"),
])
def test_which_step_mistakes_lose_visible_points_and_a_quarter(student, words, capsys):
    visible, hidden, out = both(nb05.check_which_step, student, capsys)
    assert visible < 3.0 and hidden <= 2.25
    assert words in out


@pytest.mark.parametrize("answer, words", [
    ("2", "returned '2'; return one of the step numbers [0, 2, 6, 7]"),
    (True, "returned True; return one of the step numbers"),
    (3, "returned 3; return one of the step numbers"),
])
def test_which_step_bad_answers_are_named(answer, words, capsys):
    score, out = run(nb05.check_which_step, lambda *args: answer, capsys)
    assert score == 0.0 and words in out


def test_which_step_unattempted(capsys):
    score, out = run(nb05.check_which_step, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


# -- issue 23: which_step's slips each lose at least a quarter and are named ------------------


def _slip_student(**how):
    def student(fx, fy, R, T, world):
        return nb05._which(fx, fy, R, T, world, **how)
    return student


@pytest.mark.parametrize(("how", "keyword"), [
    (dict(column=True), "R's third column"),
    (dict(det_first=True), "the determinant tested before the depths"),
    (dict(tol=1e-2), "an orthogonality tolerance as loose as 1e-2"),
    (dict(tol=0.0), "R R^T compared with I exactly"),
    (dict(tz=True), "the sign of T_z taken for the points' side"),
    (dict(no_f=True), "the focal lengths left out"),
])
def test_which_step_slips_are_caught_and_named(capsys, how, keyword):
    from grading import assert_caught

    assert_caught(nb05.check_which_step, _slip_student(**how), capsys, 3, keyword)


@pytest.mark.parametrize("tol", [1e-12, 1e-8, 1e-5, 1e-3])
def test_which_step_with_any_sensible_tolerance_scores_full(capsys, tol):
    visible, hidden, out = both(nb05.check_which_step, _slip_student(tol=tol), capsys)
    assert (visible, hidden) == (3.0, 3.0), out


def test_which_step_has_three_hidden_cases_of_each_behaviour():
    hidden = [c for c in nb05._step_cases() if c.hidden]
    kinds = {
        "sound": [c for c in hidden if c.expected == 0],
        "behind": [c for c in hidden if c.expected == 2 and c.args[0] > 0],
        "f < 0": [c for c in hidden if c.expected == 2 and c.args[0] < 0],
        "det": [c for c in hidden if c.expected == 6],
        "step 7": [c for c in hidden if c.expected == 7],
        "side-on": [c for c in hidden if "side-on" in c.label],
    }
    assert all(len(cases) >= 3 for cases in kinds.values()), {k: len(v) for k, v in kinds.items()}
