"""Tests of calibkit.tooling.exercises.nb01: least squares, homogeneous systems, nearest
orthogonal."""

import numpy as np
import pytest
from grading import both, run

import calibkit as ck
from calibkit.tooling.exercises import nb01


def unattempted(*args):
    raise NotImplementedError()


# -- least squares ------------------------------------------------------------------------------


def lstsq_svd(A, b):
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt.T @ ((U.T @ b) / s)


def lstsq_normal_equations(A, b):
    return np.linalg.solve(A.T @ A, A.T @ b)


@pytest.mark.parametrize("student", [lstsq_svd, lambda A, b: np.linalg.pinv(A) @ b,
                                     lambda A, b: np.linalg.lstsq(A, b, rcond=None)[0]])
@pytest.mark.parametrize("hidden", [False, True])
def test_least_squares_right_answers(capsys, student, hidden):
    score, out = run(nb01.check_least_squares, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def test_the_normal_equations_lose_the_ill_conditioned_cases_and_are_told_why(capsys):
    score, out = run(nb01.check_least_squares, lstsq_normal_equations, capsys)
    assert score == 1.5
    assert "condition number 1e7 (mind the normal equations): x is off by" in out
    assert "the normal equations A^T A x = A^T b square it" in out
    score, _ = run(nb01.check_least_squares, lstsq_normal_equations, capsys, hidden=True)
    assert score <= 1.5


def test_every_least_squares_case_is_inconsistent():
    for case in nb01._lstsq_cases():
        A, b = case.args
        assert np.linalg.norm(A @ np.linalg.lstsq(A, b, rcond=None)[0] - b) > 1e-6


@pytest.mark.parametrize(("student", "message"), [
    (lambda A, b: A @ lstsq_svd(A, b) - b, "you returned the residual (shape (9,)), not x"),
    (lambda A, b: b - A @ lstsq_svd(A, b), "you returned the residual"),
    (lambda A, b: np.linalg.lstsq(A, b, rcond=None),
     "returned a tuple of 4 items (shapes (2,), (1,), (), (2,)); return only the solution x, of "
     "shape (2,) — np.linalg.lstsq returns (x, residuals, rank, s)"),
    (lambda A, b: np.linalg.solve(A[:A.shape[1]], b[:A.shape[1]]),
     "you solved only the first n equations exactly"),
    (lambda A, b: A.T @ b, "you used A^T b without the inverse of A^T A"),
])
def test_least_squares_mistakes_are_named(capsys, student, message):
    score, out = run(nb01.check_least_squares, student, capsys)
    assert score < 2.0
    assert message in out


def test_least_squares_unattempted(capsys):
    score, out = run(nb01.check_least_squares, unattempted, capsys)
    assert score == 0.0 and out.endswith("not attempted yet\n")


# -- a plane through points (homogeneous system) ------------------------------------------------


def _rows(P):
    return np.column_stack([P, np.ones(len(P))])


def plane_right(P):
    return np.linalg.svd(_rows(P))[2][-1]


@pytest.mark.parametrize("student", [plane_right, lambda P: -plane_right(P),
                                     lambda P: plane_right(P).astype(np.float32).tolist()])
@pytest.mark.parametrize("hidden", [False, True])
def test_plane_either_sign_and_any_type_is_accepted(capsys, student, hidden):
    score, out = run(nb01.check_plane, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def test_plane_non_unit_vector_is_rejected_and_the_docstring_named(capsys):
    score, out = run(nb01.check_plane, lambda P: 3 * plane_right(P), capsys)
    assert score == 0.0
    assert ("x: right direction, but |x| = 3; the docstring asks for a unit vector (either sign "
            "is fine, another scale is not): divide by its norm") in out


def _centroid_fit(P):
    c = P.mean(axis=0)
    n = np.linalg.svd(P - c)[2][-1]
    x = np.append(n, -n @ c)
    return x / np.linalg.norm(x)


@pytest.mark.parametrize(("student", "message"), [
    (lambda P: np.linalg.svd(_rows(P))[2][0], "the right singular vector of the *largest*"),
    (lambda P: np.linalg.svd(_rows(P))[2][:, -1], "x is the last *column* of V^T"),
    (lambda P: np.linalg.svd(_rows(P))[2][-2], "x belongs to the second-smallest"),
    (lambda P: np.linalg.svd(P)[2][-1], "a plane through the origin?"),
    (lambda P: plane_right(P) / np.linalg.norm(plane_right(P)[:3]),
     "you scaled (a, b, c) to unit length"),
    (_centroid_fit, "you fitted the plane through the centroid"),
    (lambda P: (plane_right(P), 1.0), "returned a tuple of 2 items"),
    (lambda P: np.zeros(4), "the zero vector is the trivial solution"),
])
def test_plane_mistakes_are_named(capsys, student, message):
    score, out = run(nb01.check_plane, student, capsys)
    assert score < 2.0
    assert message in out


def test_plane_unattempted(capsys):
    score, out = run(nb01.check_plane, unattempted, capsys)
    assert score == 0.0 and out == "A plane through points, §2.2.4: not attempted yet\n"


def test_plane_cases_are_noisy_except_one():
    exact = [case for case in nb01._plane_cases()
             if np.linalg.svd(_rows(case.args[0]), compute_uv=False)[-1] < 1e-9]
    assert len(exact) == 1 and not exact[0].hidden


# -- a rotation from two estimated rows ---------------------------------------------------------


def rows_right(r1, r2):
    U, _, Vt = np.linalg.svd(np.vstack([r1, r2, np.cross(r1, r2)]))
    return U @ Vt


def rows_unit_cross(r1, r2):
    c = np.cross(r1, r2)
    U, _, Vt = np.linalg.svd(np.vstack([r1, r2, c / np.linalg.norm(c)]))
    return U @ Vt


@pytest.mark.parametrize("student", [rows_right, rows_unit_cross])
@pytest.mark.parametrize("hidden", [False, True])
def test_rotation_from_rows_right(capsys, student, hidden):
    score, out = run(nb01.check_rotation_from_rows, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def _gram_schmidt(r1, r2):
    b = r2 - (r2 @ r1) * r1
    b = b / np.linalg.norm(b)
    return np.vstack([r1, b, np.cross(r1, b)])


def _columns(r1, r2):
    U, _, Vt = np.linalg.svd(np.column_stack([r1, r2, np.cross(r1, r2)]))
    return U @ Vt


@pytest.mark.parametrize(("student", "message"), [
    (lambda r1, r2: np.vstack([r1, r2, np.cross(r1, r2)]), "the stacked rows as they are"),
    (_columns, "R is transposed: r1 and r2 are the *rows*"),
    (lambda r1, r2: rows_right(r1, r2).T, "R is transposed"),
    (lambda r1, r2: -rows_right(r1, r2), "R is a reflection (det R = -1)"),
    (_gram_schmidt, "R keeps R_1 exactly and bends only R_2 (Gram-Schmidt)"),
    (lambda r1, r2: np.vstack([r1, r2, np.cross(r1, r2)]) * 0.5, "R is not orthogonal"),
])
def test_rotation_from_rows_mistakes_are_named_in_every_visible_case(capsys, student, message):
    score, out = run(nb01.check_rotation_from_rows, student, capsys)
    assert score == 0.0
    assert out.count(message) == 3


def test_rotation_from_rows_unattempted(capsys):
    score, out = run(nb01.check_rotation_from_rows, unattempted, capsys)
    assert score == 0.0 and out.endswith("not attempted yet\n")


def test_row_cases_are_unit_and_never_perpendicular():
    for case in nb01._rows_cases():
        r1, r2 = case.args
        assert np.isclose(np.linalg.norm(r1), 1.0) and np.isclose(np.linalg.norm(r2), 1.0)
        assert abs(r1 @ r2) > 1e-3


def test_another_rotation_as_near_as_the_right_one_does_not_print_one_number_twice():
    # rows of the identity: U V^T = I, and a turn by 1e-4 rad about Z is 0.000 from it too
    from scipy.spatial.transform import Rotation

    r1, r2 = np.eye(3)[0], np.eye(3)[1]
    turned = Rotation.from_rotvec([0.0, 0.0, 1e-4]).as_matrix()
    message = nb01._check_rows(turned, np.eye(3), r1=r1, r2=r2)
    assert message == "R is a rotation, but not U V^T of eq. (17)"


@pytest.mark.parametrize("check, library, name", [
    (nb01.check_least_squares, ck.solve_least_squares, "solve_least_squares"),
    (nb01.check_plane, lambda P: ck.solve_homogeneous(_rows(P))[0], "solve_homogeneous"),
    (nb01.check_rotation_from_rows,
     lambda a, b: ck.nearest_orthogonal(np.vstack([a, b, np.cross(a, b)])), "nearest_orthogonal"),
])
def test_calling_the_library_earns_nothing(check, library, name, capsys):
    visible, hidden, out = both(check, library, capsys)
    assert (visible, hidden) == (0.0, 0.0)
    assert f"calls calibkit's own {name}" in out
