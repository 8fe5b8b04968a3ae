"""Tests of the exercise checks of notebook 08 (calibkit.tooling.exercises.nb08); no data needed."""

import numpy as np
from grading import both, run

from calibkit.tooling.exercises import nb08


def k_right(kappa1, f):
    return -kappa1 * f**2, 3 * kappa1**2 * f**4


def test_tsai_to_opencv(capsys):
    assert run(nb08.check_tsai_to_opencv, k_right, capsys)[0] == 2.0
    assert run(nb08.check_tsai_to_opencv, k_right, capsys, hidden=True)[0] == 2.0
    for student, message in [
        (lambda k, f: k_right(k, f)[::-1], "wrong order"),
        (lambda k, f: (k * f**2, 3 * k**2 * f**4), "k1 has the wrong sign"),
        (lambda k, f: (k, 3 * k**2 * f**4), "k1 is still in 1/mm^2"),
        (lambda k, f: (-k * f**2, k**2 * f**4), "k2 lacks the factor 3"),
        (lambda k, f: (-k * f**2, 0.0), "k2 is zero"),
        (lambda k, f: -k * f**2, "return the pair (k1, k2)"),
    ]:
        score, out = run(nb08.check_tsai_to_opencv, student, capsys)
        assert score == 0.0 and message in out, out

    def todo(kappa1, f):
        raise NotImplementedError()

    score, out = run(nb08.check_tsai_to_opencv, todo, capsys)
    assert score == 0.0 and "not attempted yet" in out


def standard(A, scale="frobenius", sign="det"):
    A = np.asarray(A, dtype=float)
    A = A / (np.linalg.norm(A) if scale == "frobenius" else np.linalg.norm(A[2, :3]))
    if sign == "det":
        return A * np.sign(np.linalg.det(A[:, :3]))
    return A * np.sign(A[2, 3]) if sign == "m34" else A


def distance(scale="frobenius", sign="det"):
    def student(M, P):
        return np.linalg.norm(standard(M, scale, sign) - standard(P, scale, sign))
    return student


def test_projection_distance_right_answers(capsys):
    def float32_result(M, P):
        return np.float32(distance()(M, P))

    def by_flattening(M, P):
        a, b = (np.ravel(standard(A)).tolist() for A in (M, P))
        return sum((x - y) ** 2 for x, y in zip(a, b, strict=True)) ** 0.5

    for student in (distance(), float32_result, by_flattening):
        visible, hidden, out = both(nb08.check_projection_distance, student, capsys)
        assert (visible, hidden) == (2.0, 2.0) and "✗" not in out


def test_projection_distance_mistakes(capsys):
    for student, message in [
        (distance(scale="row"), "the chapter's scale"),
        (distance(sign="m34"), "the sign follows m34 > 0"),
        (distance(sign=None), "the sign is not fixed"),
        (lambda M, P: distance()(M, P) ** 2, "that is the squared norm"),
        (lambda M, P: np.linalg.norm(M - P), "the matrices were compared as they are"),
        (lambda M, P: standard(M) - standard(P), "the difference itself"),
    ]:
        visible, hidden, out = both(nb08.check_projection_distance, student, capsys)
        assert visible < 2.0 and hidden <= 1.5 and message in out, out


def test_calling_the_helper_earns_nothing(capsys):
    score, out = run(nb08.check_projection_distance, nb08.projection_distance, capsys)
    assert score == 0.0 and "calls calibkit's own projection_distance" in out
    score, out = run(nb08.check_tsai_to_opencv, nb08.tsai_to_opencv, capsys)
    assert score == 0.0 and "calls calibkit's own tsai_to_opencv" in out
