"""Tests of the exercise checks of notebook 08 (calibkit.exercises.nb08); no data needed."""

import numpy as np
from grading import run

from calibkit.exercises import nb08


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


def unit_right(M):
    M = np.asarray(M) / np.linalg.norm(M)
    return M * np.sign(np.linalg.det(M[:, :3]))


def test_unit_matrix(capsys):
    assert run(nb08.check_unit_matrix, unit_right, capsys)[0] == 2.0
    assert run(nb08.check_unit_matrix, unit_right, capsys, hidden=True)[0] == 2.0

    def by_row(M):
        M = M / np.linalg.norm(M[2, :3])
        return M * np.sign(np.linalg.det(M[:, :3]))

    def by_m34(M):
        return M / np.linalg.norm(M) * np.sign(M[2, 3])

    score, out = run(nb08.check_unit_matrix, by_row, capsys)
    assert score == 0.0 and "the chapter's scale" in out
    score, out = run(nb08.check_unit_matrix, by_m34, capsys)
    assert 0 < score < 2.0 and "the sign follows m34 > 0" in out
    score, out = run(nb08.check_unit_matrix, lambda M: unit_right(M).T, capsys)
    assert score == 0.0 and "transpose" in out
