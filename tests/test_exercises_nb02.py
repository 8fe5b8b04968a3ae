"""Tests of calibkit.tooling.exercises.nb02: building A of eq. (4)-(6) and solving for v."""

import numpy as np
import pytest
from grading import both, run

import calibkit as ck
from calibkit.tooling.exercises import nb02


def unattempted(*args):
    raise NotImplementedError()


def build_right(world, image, center):
    x, y = (image - center).T
    X, Y, Z = world.T
    return np.column_stack([x * X, x * Y, x * Z, x, -y * X, -y * Y, -y * Z, -y])


# -- build A ------------------------------------------------------------------------------------


@pytest.mark.parametrize("student", [build_right, lambda w, i, c: build_right(w, i, c).tolist()])
@pytest.mark.parametrize("hidden", [False, True])
def test_build_A_right(capsys, student, hidden):
    score, out = run(nb02.check_direct_system, student, capsys, hidden)
    assert score == 3.0 and "✗" not in out


@pytest.mark.parametrize(("student", "message"), [
    (lambda w, i, c: build_right(w, i, np.zeros(2)),
     "you used the pixel coordinates (x_im, y_im); eq. (4) needs them relative to the image "
     "centre"),
    (lambda w, i, c: build_right(w, i, -c), "you added the image centre"),
    (lambda w, i, c: build_right(w, i[:, ::-1], c[::-1]), "x and y are swapped"),
    (lambda w, i, c: build_right(w, i, c) * [1, 1, 1, 1, -1, -1, -1, -1],
     "the last four columns need a minus sign"),
    (lambda w, i, c: -build_right(w, i, c),
     "A: every entry has the opposite sign. -A has the same solutions"),
    (lambda w, i, c: build_right(w, i, c)[:, [4, 5, 6, 7, 0, 1, 2, 3]],
     "the two halves are in the wrong order"),
    (lambda w, i, c: build_right(w, i, c)[:, [3, 0, 1, 2, 7, 4, 5, 6]],
     "the ones column is in the wrong place"),
    (lambda w, i, c: build_right(w, i, c).T, "did you forget to transpose?"),
    (lambda w, i, c: ck.projection_system(w, i),
     "that is the projection matrix method's system (eq. 33)"),
])
def test_build_A_mistakes_are_named(capsys, student, message):
    score, out = run(nb02.check_direct_system, student, capsys)
    assert score == 0.0
    assert message in out


def test_build_A_unattempted(capsys):
    score, out = run(nb02.check_direct_system, unattempted, capsys)
    assert score == 0.0 and out == "Build A of eq. (4)-(6): not attempted yet\n"


# -- solve for v --------------------------------------------------------------------------------


def solve_right(world, image, center):
    _, s, Vt = np.linalg.svd(build_right(world, image, center))
    if s[6] / s[0] < 1e-10:
        raise ValueError("not unique")
    return Vt[-1]


def solve_with_calibkit(world, image, center):
    return ck.solve_homogeneous(ck.direct_system(world, image, center))[0]


@pytest.mark.parametrize("student", [solve_right, lambda w, i, c: -solve_right(w, i, c)])
@pytest.mark.parametrize("hidden", [False, True])
def test_solve_v_right_answers_either_sign(capsys, student, hidden):
    score, out = run(nb02.check_solve_for_v, student, capsys, hidden)
    assert score == 3.0 and "✗" not in out


def test_solve_v_without_the_coplanar_check_loses_that_case(capsys):
    def no_check(world, image, center):
        return np.linalg.svd(build_right(world, image, center))[2][-1]

    score, out = run(nb02.check_solve_for_v, no_check, capsys)
    assert score == 1.8          # 2 of the 5 visible cases are (nearly) coplanar
    final, _ = run(nb02.check_solve_for_v, no_check, capsys, hidden=True)
    assert final <= 0.75 * 3
    assert ("coplanar points: A has rank 5, so v is not unique; your function should raise "
            "ValueError") in out


@pytest.mark.parametrize(("student", "message"), [
    (lambda w, i, c: 7 * solve_right(w, i, c), "v: right direction, but |v| = 7"),
    (lambda w, i, c: np.linalg.svd(build_right(w, i, c))[2][0],
     "v belongs to the *largest* singular value"),
    (lambda w, i, c: np.linalg.svd(build_right(w, i, c))[2][:, -1],
     "v is the last *column* of V^T"),
    (lambda w, i, c: solve_right(w, i, np.zeros(2)),
     "without subtracting the image centre"),
    (lambda w, i, c: (solve_right(w, i, c), None), "returned a tuple of 2 items"),
])
def test_solve_v_mistakes_are_named(capsys, student, message):
    score, out = run(nb02.check_solve_for_v, student, capsys)
    assert score < 3.0
    assert message in out


def test_solve_v_raising_on_good_data_is_reported(capsys):
    def always_raises(world, image, center):
        raise ValueError("I give up")

    score, out = run(nb02.check_solve_for_v, always_raises, capsys)
    assert score == 1.2                                  # only the two coplanar cases are right
    assert "your function raised ValueError: I give up" in out


def test_solve_v_other_exceptions_and_unattempted(capsys):
    score, out = run(nb02.check_solve_for_v, lambda w, i, c: 1 / 0, capsys)
    assert score == 0.0 and "ZeroDivisionError" in out
    score, out = run(nb02.check_solve_for_v, unattempted, capsys)
    assert score == 0.0 and out.endswith("not attempted yet\n")
    assert nb02.check_solve_for_v(None) == 0.0


@pytest.mark.parametrize("check, library, name", [
    (nb02.check_direct_system, ck.direct_system, "direct_system"),
    (nb02.check_solve_for_v, lambda w, i, c: ck.solve_homogeneous(ck.direct_system(w, i, c))[0],
     "solve_homogeneous"),
])
def test_calling_the_library_earns_nothing(check, library, name, capsys):
    visible, hidden, out = both(check, library, capsys)
    assert (visible, hidden) == (0.0, 0.0)
    assert f"calls calibkit's own {name}" in out


# -- issue 23: a rank test must be relative --------------------------------------------------


def solve_absolute_threshold(world, image, center):
    A = nb02.direct_system(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if s[-2] < 1e-10:
        raise ValueError("rank deficient")
    return Vt[-1]


def test_an_absolute_rank_threshold_is_caught_on_a_face_flat_to_1e_7_mm(capsys):
    from grading import assert_caught

    assert_caught(nb02.check_solve_for_v, solve_absolute_threshold, capsys, 3,
                  "Compare σ7 with σ1 (a relative threshold)")


def test_near_and_exactly_coplanar_cases_are_three_each_among_the_hidden():
    import calibkit.tooling.exercises.nb02 as module

    hidden = [c for c in module._v_cases() if c.hidden]
    raising = [c for c in hidden if isinstance(c.expected, module._Raised)]
    near = [c for c in raising if "flat to" in c.label]
    assert len(near) >= 3 and len(raising) - len(near) >= 2 and len(hidden) - len(raising) >= 3


def test_a_reduced_svd_loses_the_null_vector_of_seven_points(capsys):
    from grading import assert_caught

    def reduced(world, image, center):
        A = nb02.direct_system(world, image, center)
        _, s, Vt = np.linalg.svd(A, full_matrices=False)
        if s[6] / s[0] < 1e-10:
            raise ValueError("not unique")
        return Vt[-1]

    assert_caught(nb02.check_solve_for_v, reduced, capsys, 3, "a reduced SVD (full_matrices=False)")


def test_testing_sigma_8_is_told_that_it_vanishes_on_exact_data(capsys):
    from grading import assert_caught

    def sigma8(world, image, center):
        s, Vt = np.linalg.svd(nb02.direct_system(world, image, center))[1:]
        if s[-1] / s[0] < 1e-10:
            raise ValueError("not unique")
        return Vt[-1]

    assert_caught(nb02.check_solve_for_v, sigma8, capsys, 3, "σ8 = 0 is expected")


@pytest.mark.parametrize("hidden", [False, True])
def test_a_in_float32_gets_full_marks(capsys, hidden):
    score, out = run(nb02.check_direct_system,
                     lambda w, i, c: build_right(w, i, c).astype(np.float32), capsys, hidden)
    assert score == 3.0, out
