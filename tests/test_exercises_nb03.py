"""Tests of the notebook 03 exercise checks: right, wrong, mixed-up and unattempted answers."""

import numpy as np
import pytest
from grading import both, not_attempted, run

import calibkit as ck
from calibkit.tooling.exercises import nb03

# -- exercise 1: |gamma| and alpha ----------------------------------------------------------------


def scale_right(v):
    g = np.linalg.norm(v[:3])
    return g, np.linalg.norm(v[4:7]) / g


def test_scale_right_answer_scores_full(capsys):
    visible, hidden, out = both(nb03.check_scale, scale_right, capsys)
    assert (visible, hidden) == (2.0, 2.0)
    assert "✗" not in out and "Score: 2 / 2" in out


def test_scale_library_answer_scores_nothing(capsys):
    visible, hidden, out = both(nb03.check_scale, ck.scale_and_aspect_ratio, capsys)
    assert (visible, hidden) == (0.0, 0.0)
    assert "calls calibkit's own scale_and_aspect_ratio" in out


@pytest.mark.parametrize("student, message", [
    (lambda v: (scale_right(v)[0], 1 / scale_right(v)[1]), "you returned 1/α"),
    (lambda v: scale_right(v)[::-1], "the pair is in the wrong order: return (|γ|, α)"),
    (lambda v: (np.linalg.norm(v[:4]), np.linalg.norm(v[4:8]) / np.linalg.norm(v[:4])),
     "v4 and v8 are translations"),
    (lambda v: (scale_right(v)[0], np.linalg.norm(v[4:8]) / np.linalg.norm(v[:3])),
     "v8 = γα T_x is a translation"),
    (lambda v: (np.linalg.norm(v[4:7]), scale_right(v)[1]), "you returned α|γ|"),
    (lambda v: (scale_right(v)[0] ** 2, scale_right(v)[1]), "a square root is missing"),
    (lambda v: (-scale_right(v)[0], scale_right(v)[1]), "it is a norm, never negative"),
    (lambda v: scale_right(v)[1], "returned a single float"),
    (lambda v: (1.0, 2.0, 3.0), "returned 3 values"),
    (lambda v: None, "returned None"),
    (lambda v: (np.nan, 1.0), "is nan"),
])
def test_scale_mistakes_are_named(student, message, capsys):
    visible, hidden, out = both(nb03.check_scale, student, capsys)
    assert visible == 0.0 and hidden == 0.0
    assert message in out


def test_scale_wrong_numbers_say_what_was_expected(capsys):
    score, out = run(nb03.check_scale, lambda v: (1.0, 1.0), capsys)
    assert score == 0.0
    assert "|γ| is 1, expected" in out and "α is 1, expected 0.8" in out


def test_scale_not_attempted(capsys):
    score, out = run(nb03.check_scale, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


def test_scale_cases_include_negative_and_noisy_v():
    cases = nb03._scale_cases()
    assert any(c.hidden for c in cases) and any(not c.hidden for c in cases)
    assert any(c.args[0][np.argmax(np.abs(c.args[0]))] < 0 for c in cases)
    alphas = [c.expected[1] for c in cases]
    assert all(abs(a - 1.0) > 0.05 for a in alphas)     # so that 1/α is never α


# -- exercise 2: the sign -------------------------------------------------------------------------


def sign_right(world, image, center, R1, Tx):
    votes = -np.sign((image[:, 0] - center[0]) * (world @ R1 + Tx))
    return 1 if votes.sum() > 0 else -1


def sign_first_point(world, image, center, R1, Tx):
    X = world[0] @ R1 + Tx
    return 1 if X * (image[0, 0] - center[0]) < 0 else -1


def test_sign_right_answer_scores_full(capsys):
    visible, hidden, out = both(nb03.check_sign, sign_right, capsys)
    assert (visible, hidden) == (2.0, 2.0) and "✗" not in out


def test_sign_numpy_integer_and_float_are_fine(capsys):
    assert run(nb03.check_sign, lambda *a: np.int64(sign_right(*a)), capsys)[0] == 2.0
    assert run(nb03.check_sign, lambda *a: float(sign_right(*a)), capsys)[0] == 2.0


def test_sign_flipped_rule_is_named(capsys):
    visible, hidden, out = both(nb03.check_sign, lambda *a: -sign_right(*a), capsys)
    assert visible == 0.0 and hidden == 0.0
    assert "the opposite rule (asking for the same sign of X and x') gives your s" in out


def test_a_vote_of_the_first_point_alone_fails_the_visible_noisy_case(capsys):
    visible, out_v = run(nb03.check_sign, sign_first_point, capsys)
    assert visible == pytest.approx(1.6)      # the noisy case is visible
    assert "the first point's vote alone: it lies only 0.30 px from the centre column" in out_v
    assert "take the majority" in out_v
    final, out_h = run(nb03.check_sign, sign_first_point, capsys, hidden=True)
    assert final <= 1.5


def test_a_vote_with_pixel_coordinates_is_named(capsys):
    def raw(world, image, center, R1, Tx):
        return 1 if -np.sum(np.sign(image[:, 0] * (world @ R1 + Tx))) > 0 else -1

    visible, out = run(nb03.check_sign, raw, capsys)
    assert visible < 2.0
    assert "a vote with the pixel coordinate x_im in place of x' = x_im - o_x" in out


def test_always_plus_one_fails_the_negative_cases(capsys):
    score, out = run(nb03.check_sign, lambda *a: 1, capsys)
    assert score == pytest.approx(1.2)
    assert "s is +1, expected -1" in out


@pytest.mark.parametrize("student, message", [
    (lambda *a: True, "returned a bool"),
    (lambda *a: 0, "s is 0"),
    (lambda *a: 0.97, "did you return the vote's margin"),
    (lambda *a: "plus", "expected a number"),
])
def test_sign_bad_values_are_named(student, message, capsys):
    score, out = run(nb03.check_sign, student, capsys)
    assert score == 0.0 and message in out


def test_sign_not_attempted(capsys):
    score, out = run(nb03.check_sign, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


def test_the_noisy_sign_cases_make_the_first_point_vote_wrongly():
    noisy = [c for c in nb03._sign_cases() if "noise" in c.label]
    assert len(noisy) == 6 and {c.expected for c in noisy} == {1, -1}
    assert any(not c.hidden for c in noisy)
    for case in noisy:
        world, image, center, R1, Tx = case.args
        assert sign_first_point(*case.args) == -case.expected
        assert sign_right(*case.args) == case.expected
        # and the library's vote over x and y agrees
        cam_rows = ck.calibrate_direct(world, image, center).camera.R
        assert np.sign(R1 @ cam_rows[0]) == case.expected


# -- exercise 3: Tz and fx ------------------------------------------------------------------------


def tz_fx_right(world, image, center, R, Tx):
    x = image[:, 0] - center[0]
    M = np.column_stack([x, world @ R[0] + Tx])
    Tz, fx = np.linalg.lstsq(M, -x * (world @ R[2]), rcond=None)[0]
    return Tz, fx


def tz_fx_normal_equations(world, image, center, R, Tx):
    # eq. (29) as the chapter writes it: (A^T A)^-1 A^T b
    x = image[:, 0] - center[0]
    M = np.column_stack([x, world @ R[0] + Tx])
    return tuple(np.linalg.inv(M.T @ M) @ M.T @ (-x * (world @ R[2])))


def test_tz_fx_right_answers_score_full(capsys):
    for student in (tz_fx_right, tz_fx_normal_equations, lambda *a: np.array(tz_fx_right(*a))):
        visible, hidden, out = both(nb03.check_tz_fx, student, capsys)
        assert (visible, hidden) == (2.0, 2.0), out


@pytest.mark.parametrize("student, message", [
    (lambda *a: tz_fx_right(*a)[::-1], "the pair is in the wrong order: return (Tz, fx)"),
    (lambda *a: (tz_fx_right(*a)[0], -tz_fx_right(*a)[1]), "OpenCV's x' = +f_x X/Z"),
    (lambda *a: tuple(-np.array(tz_fx_right(*a))), "the right-hand side is b_i = -x'_i"),
    (lambda w, i, c, R, Tx: tz_fx_right(w, i, np.zeros(2), R, Tx), "you used the pixel coordinate"),
    (lambda *a: (1.0,), "returned 1 values"),
])
def test_tz_fx_mistakes_are_named(student, message, capsys):
    visible, hidden, out = both(nb03.check_tz_fx, student, capsys)
    assert visible == 0.0 and hidden == 0.0
    assert message in out


def test_tz_fx_from_two_points_fails_the_noisy_cases(capsys):
    def two_points(world, image, center, R, Tx):
        return tz_fx_right(world[:2], image[:2], center, R, Tx)

    visible, hidden, out = both(nb03.check_tz_fx, two_points, capsys)
    assert visible == pytest.approx(1.33) and hidden == 1.2
    assert "the least-squares solution over all N points" in out


def test_tz_fx_not_attempted(capsys):
    score, out = run(nb03.check_tz_fx, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


# -- exercise 4: the whole direct method ------------------------------------------------------


def direct_own(world, image, center, *, orth=True, est_r_in_28=False, vote="all",
               fy_times_alpha=False, pixel=False, tz_rule=False):
    """The direct method written out, with switches for the typical mistakes."""
    world, image = np.asarray(world, float), np.asarray(image, float)
    x, y = (image - (np.zeros(2) if pixel else center)).T
    Ph = np.column_stack([world, np.ones(len(world))])
    v = np.linalg.svd(np.hstack([x[:, None] * Ph, -y[:, None] * Ph]))[2][-1]
    g = np.linalg.norm(v[:3])
    a = np.linalg.norm(v[4:7]) / g
    R1, R2, Tx, Ty = v[4:7] / (g * a), v[:3] / g, v[7] / (g * a), v[3] / g
    if vote == "all":
        s = 1 if np.sum(-np.sign(x * (world @ R1 + Tx))) > 0 else -1
    elif vote == "none":     # takes the SVD's sign as it comes
        s = 1
    else:
        s = -int(np.sign(x[0] * (world[0] @ R1 + Tx)))
    R1, R2, Tx, Ty = s * R1, s * R2, s * Tx, s * Ty
    estimate = np.vstack([R1, R2, np.cross(R1, R2)])
    U, _, Vt = np.linalg.svd(estimate)
    R = U @ Vt if orth else estimate
    used = estimate if est_r_in_28 else R
    M = np.column_stack([x, world @ used[0] + Tx])
    Tz, fx = np.linalg.lstsq(M, -x * (world @ used[2]), rcond=None)[0]
    if tz_rule and Tz < 0:
        Tz = -Tz
    return fx, (fx * a if fy_times_alpha else fx / a), R, np.array([Tx, Ty, Tz])


@pytest.mark.parametrize("hidden", [False, True])
@pytest.mark.parametrize("student", [
    direct_own,
    lambda w, i, c: [float(t) if np.ndim(t) == 0 else np.asarray(t).tolist()
                     for t in direct_own(w, i, c)],
    lambda w, i, c: direct_own(w, i, c, vote="all")])
def test_the_direct_method_written_out_gets_full_marks(capsys, student, hidden):
    score, out = run(nb03.check_calibrate_direct, student, capsys, hidden)
    assert score == 4.0 and "✗" not in out


@pytest.mark.parametrize(("switch", "message"), [
    ({"orth": False}, "R is the estimate (R_1, R_2, R_1 x R_2) as it came out"),
    ({"est_r_in_28": True}, "f_x and T_z come from eq. (28) with the estimated rows"),
    ({"vote": "first"}, "is negative: the sign s is wrong"),
    ({"vote": "none"}, "is negative: the sign s is wrong"),
    ({"fy_times_alpha": True}, "f_y = f_x α is upside down"),
    ({"pixel": True}, "you used the pixel coordinates x_im, y_im"),
    ({"tz_rule": True}, "T_z < 0 is right; T_z cannot tell the two signs of s apart"),
])
def test_direct_method_mistakes_are_named_and_lose_a_quarter_at_least(capsys, switch, message):
    def student(w, i, c):
        return direct_own(w, i, c, **switch)

    visible, out = run(nb03.check_calibrate_direct, student, capsys)
    assert visible < 4.0 and message in out
    final, _ = run(nb03.check_calibrate_direct, student, capsys, hidden=True)
    assert final <= 3.0


def test_direct_cases_include_the_world_origin_behind_the_camera():
    behind = [c for c in nb03._direct_cases() if "behind" in c.label]
    assert any(not c.hidden for c in behind)
    for case in behind:
        assert case.expected[3][2] < 0                       # T_z < 0
    assert all(not np.isclose(c.expected[0] / c.expected[1], 1.0) for c in nb03._direct_cases())


@pytest.mark.parametrize(("student", "message"), [
    (lambda w, i, c: None, "returned None"),
    (lambda w, i, c: {"fx": 1.0}, "returned a dict"),
    (lambda w, i, c: (1.0, 2.0, np.eye(3)), "returned 3 values"),
    (lambda w, i, c: (1.0, 2.0, np.eye(2), np.zeros(3)), "R must have shape (3, 3)"),
])
def test_direct_method_in_the_wrong_form(capsys, student, message):
    score, out = run(nb03.check_calibrate_direct, student, capsys)
    assert score == 0.0 and message in out


def test_direct_method_not_attempted(capsys):
    score, out = run(nb03.check_calibrate_direct, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


def _parts(k):
    return k.fx, k.fy, k.R, k.T


@pytest.mark.parametrize("check, library, name", [
    (nb03.check_sign, lambda w, i, c, r, t: ck.sign_of_scale(w, i, c, r, np.zeros(3), t, 0.0)[0],
     "sign_of_scale"),
    (nb03.check_tz_fx, ck.solve_tz_fx, "solve_tz_fx"),
    (nb03.check_calibrate_direct, lambda w, i, c: _parts(ck.calibrate_direct(w, i, c).camera),
     "calibrate_direct"),
])
def test_calling_the_library_earns_nothing(check, library, name, capsys):
    visible, hidden, out = both(check, library, capsys)
    assert (visible, hidden) == (0.0, 0.0)
    assert f"calls calibkit's own {name}" in out


# -- issue 23: each slip of the vote has cases of its own, and is named only where it applies --


def sign_without_tx(world, image, center, R1, Tx):
    return sign_right(world, image, center, R1, 0.0)


def sign_pixel_x(world, image, center, R1, Tx):
    return sign_right(world, image, np.zeros(2), R1, Tx)


def sign_y_for_x(world, image, center, R1, Tx):
    return sign_right(world, image[:, ::-1], center[::-1], R1, Tx)


@pytest.mark.parametrize(("student", "keyword", "not_named"), [
    (sign_without_tx, "leaves T_x out", ("x_im in place", "y' = y_im")),
    (sign_pixel_x, "x_im in place", ("y' = y_im", "leaves T_x out")),
    (sign_y_for_x, "y' = y_im", ("x_im in place", "leaves T_x out")),
])
def test_each_vote_slip_is_caught_and_named_alone(capsys, student, keyword, not_named):
    from grading import assert_caught

    out = assert_caught(nb03.check_sign, student, capsys, 2, keyword)
    first = next(line for line in out.splitlines() if "✗" in line)
    assert not any(other in first for other in not_named), first


def test_the_sideways_camera_of_the_issue_is_a_visible_case():
    case = next(c for c in nb03._sign_cases() if "T + (-900, 0, 0)" in c.label)
    assert not case.hidden
    assert sign_without_tx(*case.args) != case.expected == sign_right(*case.args)
