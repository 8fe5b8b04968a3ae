"""Tests of calibkit.exercises.nb01: least squares, homogeneous systems, nearest orthogonal."""

import numpy as np
import pytest
from grading import run

from calibkit.exercises import nb01


def unattempted(*args):
    raise NotImplementedError()


# -- least squares ------------------------------------------------------------------------------


def lstsq_svd(A, b):
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt.T @ ((U.T @ b) / s)


def lstsq_normal_equations(A, b):
    return np.linalg.solve(A.T @ A, A.T @ b)


@pytest.mark.parametrize("student", [lstsq_svd, lstsq_normal_equations,
                                     lambda A, b: np.linalg.pinv(A) @ b])
@pytest.mark.parametrize("hidden", [False, True])
def test_least_squares_right_answers_including_the_normal_equations(capsys, student, hidden):
    score, out = run(nb01.check_least_squares, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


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


# -- homogeneous --------------------------------------------------------------------------------


def homogeneous_right(A):
    return np.linalg.svd(A)[2][-1]


@pytest.mark.parametrize("student", [homogeneous_right, lambda A: -homogeneous_right(A)])
@pytest.mark.parametrize("hidden", [False, True])
def test_homogeneous_either_sign_is_accepted(capsys, student, hidden):
    score, out = run(nb01.check_homogeneous, student, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def test_homogeneous_non_unit_vector_is_rejected_and_the_docstring_named(capsys):
    score, out = run(nb01.check_homogeneous, lambda A: 3 * homogeneous_right(A), capsys)
    assert score == 0.0
    assert ("x: right direction, but |x| = 3; the docstring asks for a unit vector (either sign "
            "is fine, another scale is not): divide by its norm") in out


@pytest.mark.parametrize(("student", "message"), [
    (lambda A: np.linalg.svd(A)[2][0], "the right singular vector of the *largest* singular"),
    (lambda A: -2 * np.linalg.svd(A)[2][0], "the right singular vector of the *largest*"),
    (lambda A: np.linalg.svd(A)[2][:, -1], "x is the last *column* of V^T"),
    (lambda A: np.linalg.svd(A)[2][-2], "x belongs to the second-smallest singular value"),
    (lambda A: (homogeneous_right(A), np.linalg.svd(A)[1]), "returned a tuple of 2 items"),
    (lambda A: np.zeros(A.shape[1]), "the zero vector is the trivial solution"),
    (lambda A: np.linalg.svd(A)[0][:, -1], "x: expected shape"),
])
def test_homogeneous_mistakes_are_named(capsys, student, message):
    score, out = run(nb01.check_homogeneous, student, capsys)
    assert score < 2.0
    assert message in out


def test_homogeneous_unattempted(capsys):
    score, out = run(nb01.check_homogeneous, unattempted, capsys)
    assert score == 0.0 and out.endswith("not attempted yet\n")


# -- nearest orthogonal -------------------------------------------------------------------------


def orthogonal_right(M):
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt


@pytest.mark.parametrize("hidden", [False, True])
def test_nearest_orthogonal_right(capsys, hidden):
    score, out = run(nb01.check_nearest_orthogonal, orthogonal_right, capsys, hidden)
    assert score == 2.0 and "✗" not in out


def _udvt(M):
    U, s, Vt = np.linalg.svd(M)
    return U @ np.diag(s) @ Vt


def _polar_qr(M):
    Q, _ = np.linalg.qr(M)
    return Q * np.sign(np.linalg.det(Q))


@pytest.mark.parametrize(("student", "message"), [
    (_udvt, "you returned U D V^T, which is M itself: replace D by the identity"),
    (lambda M: -orthogonal_right(M), "R is orthogonal but a reflection (det R = -1)"),
    (lambda M: orthogonal_right(M).T, "R is transposed: you returned V U^T"),
    (_polar_qr, "R is a rotation, but not the nearest one to M"),
    (lambda M: np.linalg.svd(M)[0] @ np.linalg.svd(M)[2].T, "R is"),
    (lambda M: M / np.linalg.norm(M, axis=0), "R is not orthogonal"),
])
def test_nearest_orthogonal_mistakes_are_named(capsys, student, message):
    score, out = run(nb01.check_nearest_orthogonal, student, capsys)
    assert score < 2.0
    assert message in out


def test_nearest_orthogonal_unattempted(capsys):
    score, out = run(nb01.check_nearest_orthogonal, unattempted, capsys)
    assert score == 0.0 and out.endswith("not attempted yet\n")


def test_all_orthogonal_cases_have_positive_determinant():
    for case in nb01._orthogonal_cases():
        assert np.linalg.det(case.args[0]) > 0
