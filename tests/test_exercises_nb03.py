"""Tests of the notebook 03 exercise checks: right, wrong, mixed-up and unattempted answers."""

import numpy as np
import pytest
from grading import both, not_attempted, run

import calibkit as ck
from calibkit.exercises import nb03

# -- exercise 1: |gamma| and alpha ----------------------------------------------------------------


def scale_right(v):
    g = np.linalg.norm(v[:3])
    return g, np.linalg.norm(v[4:7]) / g


def test_scale_right_answer_scores_full(capsys):
    visible, hidden, out = both(nb03.check_scale, scale_right, capsys)
    assert (visible, hidden) == (2.0, 2.0)
    assert "✗" not in out and "Score: 2 / 2" in out


def test_scale_library_answer_scores_full(capsys):
    assert both(nb03.check_scale, ck.scale_and_aspect_ratio, capsys)[:2] == (2.0, 2.0)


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
    assert "the sign is flipped" in out and "opposite signs" in out


def test_a_vote_of_the_first_point_alone_fails_only_the_noisy_hidden_cases(capsys):
    visible, out_v = run(nb03.check_sign, sign_first_point, capsys)
    assert visible == 2.0                      # exact data: one point is enough
    hidden, out_h = run(nb03.check_sign, sign_first_point, capsys, hidden=True)
    assert hidden == 1.2                       # 3 of 5 cases right
    assert out_h.count("That is what the first point says on its own") == 2
    assert "take the majority" in out_h


def test_always_plus_one_fails_the_negative_cases(capsys):
    score, out = run(nb03.check_sign, lambda *a: 1, capsys)
    assert score == pytest.approx(0.67)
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
    hidden = [c for c in nb03._sign_cases() if c.hidden]
    assert len(hidden) == 2 and {c.expected for c in hidden} == {1, -1}
    for case in hidden:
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
    for student in (tz_fx_right, tz_fx_normal_equations, ck.solve_tz_fx,
                    lambda *a: np.array(tz_fx_right(*a))):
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


def test_tz_fx_from_two_points_fails_only_the_noisy_case(capsys):
    def two_points(world, image, center, R, Tx):
        return tz_fx_right(world[:2], image[:2], center, R, Tx)

    visible, hidden, out = both(nb03.check_tz_fx, two_points, capsys)
    assert visible == 2.0 and hidden == 1.5
    assert "the least-squares solution over all N points" in out


def test_tz_fx_not_attempted(capsys):
    score, out = run(nb03.check_tz_fx, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out
