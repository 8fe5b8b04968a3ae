"""Tests for calibkit.chapter.svd: the SVD tools of chapter §2.2."""

import re

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit.chapter.errors import DegenerateConfigurationError
from calibkit.chapter.svd import RANK_RTOL

SETTINGS = settings(deadline=None, max_examples=100)


def entries(lo, hi):
    """Floats in [lo, hi], with magnitudes below 1e-6 snapped to 0 (no underflow in norms)."""
    return st.floats(lo, hi, allow_nan=False).map(lambda t: 0.0 if abs(t) < 1e-6 else t)


def orthogonal(n):
    """Orthogonal (n, n) matrices: the Q of the QR decomposition of a drawn matrix (Householder
    QR gives an orthogonal Q for any matrix, the zero matrix included)."""
    return arrays(float, (n, n), elements=entries(-1, 1)).map(lambda G: np.linalg.qr(G)[0])


def well_conditioned(m, n):
    """(m, n) matrices ``U diag(s) V^T`` of full rank: U, V orthogonal, singular values s in
    [0.1, 10], so the condition number is at most 100 by construction."""
    k = min(m, n)
    return st.tuples(orthogonal(m), orthogonal(n),
                     arrays(float, (k,), elements=st.floats(0.1, 10.0))).map(
        lambda t: (t[0][:, :k] * t[2]) @ t[1][:k])


def low_rank(m, n, r, seed):
    rng = np.random.default_rng(seed)
    return rng.standard_normal((m, r)) @ rng.standard_normal((r, n))


# -- condition number and rank (eq. 8, §2.2.2) ----------------------------------------------

@SETTINGS
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), st.integers(n, n + 5)))
       .flatmap(lambda nm: well_conditioned(nm[1], nm[0])))
def test_condition_number_matches_numpy(A):
    assert ck.condition_number(A) == pytest.approx(np.linalg.cond(A), rel=1e-9)


def test_condition_number_of_orthogonal_matrix_is_one():
    Q = Rotation.from_euler("xyz", [0.3, -1.2, 2.0]).as_matrix()
    assert ck.condition_number(Q) == pytest.approx(1.0, abs=1e-14)


def test_condition_number_of_singular_matrix_is_infinite():
    assert ck.condition_number(np.zeros((3, 3))) == float("inf")
    assert ck.condition_number([[1.0, 0.0], [0.0, 0.0]]) == float("inf")


def test_condition_number_diagonal():
    assert ck.condition_number(np.diag([5.0, 2.0, 0.5])) == pytest.approx(10.0)


@pytest.mark.parametrize("m, n, r", [(6, 4, 1), (6, 4, 2), (6, 4, 3), (6, 4, 4), (4, 6, 3),
                                     (8, 8, 5)])
def test_numerical_rank_of_products(m, n, r):
    A = low_rank(m, n, r, seed=m * 100 + n * 10 + r)
    assert ck.numerical_rank(A) == r
    assert ck.numerical_rank(A) == np.linalg.matrix_rank(A, rtol=RANK_RTOL)


def test_numerical_rank_of_zero_matrix():
    assert ck.numerical_rank(np.zeros((3, 4))) == 0


def test_numerical_rank_threshold_is_relative():
    A = np.diag([1.0, 1e-6, 1e-12])
    assert ck.numerical_rank(A) == 2
    assert ck.numerical_rank(A, rtol=1e-3) == 1
    assert ck.numerical_rank(A, rtol=1e-13) == 3


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_rank_and_condition_are_scale_invariant(scale):
    A = low_rank(7, 5, 3, seed=1)
    B = np.random.default_rng(2).standard_normal((5, 5))
    assert ck.numerical_rank(scale * A) == 3
    assert ck.condition_number(scale * B) == pytest.approx(ck.condition_number(B), rel=1e-12)


# -- pseudo-inverse (eq. 9-10) --------------------------------------------------------------

def assert_penrose(A, P, atol):
    """The four Penrose conditions that define the pseudo-inverse uniquely."""
    np.testing.assert_allclose(A @ P @ A, A, atol=atol)
    np.testing.assert_allclose(P @ A @ P, P, atol=atol / max(1.0, np.abs(A).max()) ** 2 * 10)
    np.testing.assert_allclose((A @ P).T, A @ P, atol=atol)
    np.testing.assert_allclose((P @ A).T, P @ A, atol=atol)


@SETTINGS
@given(st.integers(1, 5).flatmap(lambda n: well_conditioned(n, n)))
def test_pseudo_inverse_of_nonsingular_matrix_is_inverse(A):
    P = ck.pseudo_inverse(A)
    np.testing.assert_allclose(P @ A, np.eye(len(A)), atol=1e-8)
    np.testing.assert_allclose(P, np.linalg.inv(A), rtol=1e-8, atol=1e-8 * np.abs(P).max())


@SETTINGS
@given(st.integers(1, 4).flatmap(lambda n: st.tuples(st.just(n), st.integers(n, n + 4)))
       .flatmap(lambda nm: st.one_of(well_conditioned(nm[1], nm[0]),
                                     well_conditioned(nm[0], nm[1]))))
def test_pseudo_inverse_matches_numpy_and_penrose(A):
    P = ck.pseudo_inverse(A)
    assert P.shape == A.shape[::-1]
    np.testing.assert_allclose(P, np.linalg.pinv(A), rtol=1e-8, atol=1e-10 * np.abs(P).max())
    assert_penrose(A, P, atol=1e-8 * np.abs(A).max())


@pytest.mark.parametrize("m, n, r", [(6, 4, 2), (4, 6, 3), (5, 5, 1), (8, 3, 2)])
def test_pseudo_inverse_of_rank_deficient_matrix(m, n, r):
    A = low_rank(m, n, r, seed=r)
    P = ck.pseudo_inverse(A)
    np.testing.assert_allclose(P, np.linalg.pinv(A, rtol=RANK_RTOL), atol=1e-10)
    assert_penrose(A, P, atol=1e-10)
    assert ck.numerical_rank(P) == r


def test_pseudo_inverse_of_zero_matrix_is_zero():
    np.testing.assert_array_equal(ck.pseudo_inverse(np.zeros((2, 3))), np.zeros((3, 2)))


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_pseudo_inverse_scales_inversely(scale):
    A = low_rank(5, 4, 2, seed=3)
    np.testing.assert_allclose(ck.pseudo_inverse(scale * A), ck.pseudo_inverse(A) / scale,
                               rtol=1e-9, atol=1e-12 / scale)


# -- least squares (eq. 13-15) --------------------------------------------------------------

@SETTINGS
@given(st.integers(1, 5).flatmap(lambda n: st.tuples(st.just(n), st.integers(n, n + 6)))
       .flatmap(lambda nm: st.tuples(
           well_conditioned(nm[1], nm[0]),
           arrays(float, (nm[1],), elements=entries(-100, 100)))))
def test_solve_least_squares_matches_lstsq(Ab):
    A, b = Ab
    x = ck.solve_least_squares(A, b)
    expected = np.linalg.lstsq(A, b, rcond=None)[0]
    scale = np.linalg.norm(expected) + np.linalg.norm(b) / np.linalg.svd(A, compute_uv=False)[0]
    np.testing.assert_allclose(x, expected, atol=1e-9 * scale)
    # the residual is orthogonal to the columns of A (the normal equations, eq. 14)
    r = b - A @ x
    assert np.abs(A.T @ r).max() <= 1e-8 * np.abs(A).max() * (np.linalg.norm(b) + 1)


def test_solve_least_squares_exact_system():
    A = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 7.0]])
    x_true = np.array([-2.0, 0.5])
    np.testing.assert_allclose(ck.solve_least_squares(A, A @ x_true), x_true, rtol=1e-12)


def test_solve_least_squares_agrees_with_chapter_normal_equations():
    rng = np.random.default_rng(4)
    A, b = rng.standard_normal((10, 3)), rng.standard_normal(10)
    chapter = ck.pseudo_inverse(A.T @ A) @ A.T @ b            # eq. (15)
    np.testing.assert_allclose(ck.solve_least_squares(A, b), chapter, rtol=1e-9)


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_solve_least_squares_is_scale_invariant(scale):
    rng = np.random.default_rng(5)
    A, b = rng.standard_normal((8, 3)), rng.standard_normal(8)
    np.testing.assert_allclose(ck.solve_least_squares(scale * A, scale * b),
                               ck.solve_least_squares(A, b), rtol=1e-10)
    np.testing.assert_allclose(ck.solve_least_squares(scale * A, b),
                               ck.solve_least_squares(A, b) / scale, rtol=1e-10)


def test_solve_least_squares_rank_deficient_raises_with_measurement():
    A = np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]])
    with pytest.raises(DegenerateConfigurationError,
                       match=r"^the least-squares system is rank deficient: sigma_n/sigma_1 = "
                             r".* \(threshold 1e-10\); its 2 unknowns are not determined$") as exc:
        ck.solve_least_squares(A, [1.0, 2.0, 3.0])
    assert exc.value.quantity == "sigma_n/sigma_1"
    assert exc.value.value <= 1e-10
    assert exc.value.threshold == RANK_RTOL


def test_solve_least_squares_rank_deficient_scaled_up_still_raises():
    """Regression: the rank test is relative, so 1e6 * A is exactly as deficient as A."""
    A = 1e6 * np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]])
    with pytest.raises(DegenerateConfigurationError, match="rank deficient"):
        ck.solve_least_squares(A, [1.0, 2.0, 3.0])


def test_solve_least_squares_zero_matrix():
    with pytest.raises(DegenerateConfigurationError, match=r"sigma_n/sigma_1 = 0 "):
        ck.solve_least_squares(np.zeros((3, 2)), np.ones(3))


@pytest.mark.parametrize("b, message", [
    (np.ones(4), "b must have shape (3,) to match A of shape (3, 2); got shape (4,)"),
    (np.ones((3, 1)), "b must have shape (3,) to match A of shape (3, 2); got shape (3, 1)"),
    ([1.0, np.nan, 2.0], "b contains non-finite values (NaN or inf)"),
])
def test_solve_least_squares_bad_b(b, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.solve_least_squares(np.ones((3, 2)) + np.eye(3, 2), b)


def test_solve_least_squares_underdetermined():
    with pytest.raises(ValueError, match=re.escape(
            "least squares needs at least as many equations as unknowns; A has shape (2, 3)")):
        ck.solve_least_squares(np.ones((2, 3)), np.ones(2))


# -- homogeneous systems (§2.2.4, eq. 18-19) ------------------------------------------------

@st.composite
def systems_with_a_known_null_vector(draw):
    """``(A, null)``: an (m, n) matrix, m >= n - 1, whose null space is exactly ``null``.

    ``null`` is a drawn vector with one entry set to +-1 (so its norm is at least 1), made
    unit; the rows of A combine the n - 1 vectors orthogonal to it with singular values in
    [0.1, 10], so sigma_{n-1}/sigma_1 >= 0.01 by construction.
    """
    n = draw(st.integers(2, 8))
    m = draw(st.integers(n - 1, n + 30))
    null = draw(arrays(float, (n,), elements=entries(-1, 1)))
    null[draw(st.integers(0, n - 1))] = draw(st.sampled_from([-1.0, 1.0]))
    null /= np.linalg.norm(null)
    basis = np.linalg.qr(np.column_stack([null, draw(orthogonal(n))[:, :n - 1]]))[0]
    complement = basis[:, 1:]                        # (n, n - 1), orthogonal to `null`
    U = draw(orthogonal(m))[:, :n - 1]
    s = draw(arrays(float, (n - 1,), elements=st.floats(0.1, 10.0)))
    return (U * s) @ complement.T, null


@SETTINGS
@given(systems_with_a_known_null_vector())
def test_solve_homogeneous_finds_known_null_vector(args):
    A, null = args
    m, n = A.shape
    x, s = ck.solve_homogeneous(A)
    assert np.linalg.norm(x) == pytest.approx(1.0, abs=1e-12)
    assert min(np.linalg.norm(x - null), np.linalg.norm(x + null)) < 1e-9
    assert s.shape == (n,)
    assert np.all(np.diff(s) <= 1e-12 * s[0])       # decreasing
    assert s[-1] <= 1e-12 * s[0]
    np.testing.assert_allclose(s[:min(m, n)], np.linalg.svd(A, compute_uv=False)[:min(m, n)],
                               rtol=1e-9, atol=1e-12 * s[0])


def test_solve_homogeneous_noisy_system_minimises_residual():
    """With noise, the answer is the eigenvector of A^T A with the smallest eigenvalue."""
    rng = np.random.default_rng(6)
    A = rng.standard_normal((20, 5))
    x, s = ck.solve_homogeneous(A)
    w, V = np.linalg.eigh(A.T @ A)
    assert min(np.linalg.norm(x - V[:, 0]), np.linalg.norm(x + V[:, 0])) < 1e-9
    assert np.linalg.norm(A @ x) == pytest.approx(s[-1], rel=1e-9)
    assert s[-1] ** 2 == pytest.approx(w[0], rel=1e-8)


def test_solve_homogeneous_with_one_equation_fewer_than_unknowns():
    A = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    x, s = ck.solve_homogeneous(A)
    np.testing.assert_allclose(np.abs(x), [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(s, [1, 1, 0])


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_solve_homogeneous_is_scale_invariant(scale):
    rng = np.random.default_rng(7)
    A = rng.standard_normal((12, 6))
    x1, s1 = ck.solve_homogeneous(A)
    x2, s2 = ck.solve_homogeneous(scale * A)
    assert abs(x1 @ x2) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(s2, scale * s1, rtol=1e-10)


def test_solve_homogeneous_rank_deficient_raises_with_measurement():
    A = low_rank(10, 5, 3, seed=8)                  # two-dimensional null space
    with pytest.raises(DegenerateConfigurationError,
                       match=r"^the homogeneous system is rank deficient: sigma_4/sigma_1 = "
                             r".* \(threshold 1e-10\), so its solution is not unique up to "
                             r"scale$") as exc:
        ck.solve_homogeneous(A)
    assert exc.value.quantity == "sigma_4/sigma_1"
    assert exc.value.value <= 1e-10
    assert exc.value.threshold == RANK_RTOL


def test_solve_homogeneous_rank_deficient_scaled_up_still_raises():
    with pytest.raises(DegenerateConfigurationError, match="rank deficient"):
        ck.solve_homogeneous(1e6 * low_rank(10, 5, 3, seed=8))


def test_solve_homogeneous_zero_matrix():
    with pytest.raises(DegenerateConfigurationError, match=r"sigma_2/sigma_1 = 0 ") as exc:
        ck.solve_homogeneous(np.zeros((4, 3)))
    assert exc.value.value == 0.0


@pytest.mark.parametrize("A, message", [
    (np.ones((1, 4)), "a homogeneous system in 4 unknowns needs at least 3 equations; "
                      "A has shape (1, 4)"),
    (np.ones((3, 1)), "a homogeneous system needs at least 2 unknowns; A has shape (3, 1)"),
    (np.ones(4), "A must be a non-empty 2-D matrix; got shape (4,)"),
    (np.ones((0, 3)), "A must be a non-empty 2-D matrix; got shape (0, 3)"),
    (np.ones((2, 2, 2)), "A must be a non-empty 2-D matrix; got shape (2, 2, 2)"),
    ([[1.0, np.inf], [0.0, 1.0]], "A contains non-finite values (NaN or inf)"),
])
def test_solve_homogeneous_bad_input(A, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.solve_homogeneous(A)


@pytest.mark.parametrize("func", [ck.condition_number, ck.numerical_rank, ck.pseudo_inverse])
@pytest.mark.parametrize("A, message", [
    (np.ones(3), "A must be a non-empty 2-D matrix; got shape (3,)"),
    ([[np.nan, 1.0]], "A contains non-finite values (NaN or inf)"),
])
def test_matrix_functions_bad_input(func, A, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        func(A)


# -- nearest orthogonal matrix (eq. 16-17, 27-28) -------------------------------------------

def positive_determinant_matrices():
    """(3, 3) matrices ``Q1 diag(s) Q2`` with rotations Q1, Q2 and s in [0.05, 3]: det > 0 and
    the smallest singular value >= 0.05 by construction."""
    rotation = orthogonal(3).map(lambda Q: Q * np.sign(np.linalg.det(Q)))
    return st.tuples(rotation, rotation, arrays(float, (3,), elements=st.floats(0.05, 3.0))).map(
        lambda t: (t[0] * t[2]) @ t[1])


@SETTINGS
@given(positive_determinant_matrices())
def test_nearest_orthogonal_is_procrustes_solution(M):
    assert np.linalg.det(M) > 0
    R = ck.nearest_orthogonal(M)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    # orthogonal_procrustes(I, M) minimises ||I @ Q - M||_F over orthogonal Q
    Q, _ = scipy.linalg.orthogonal_procrustes(np.eye(3), M)
    np.testing.assert_allclose(R, Q, atol=1e-9 / np.linalg.svd(M, compute_uv=False)[-1])


@SETTINGS
@given(positive_determinant_matrices(), st.integers(0, 2**32 - 1))
def test_nearest_orthogonal_beats_any_other_rotation(M, seed):
    R = ck.nearest_orthogonal(M)
    others = Rotation.random(20, random_state=seed).as_matrix()
    # also small perturbations of the answer itself
    others = np.concatenate([others, (Rotation.from_rotvec(
        1e-3 * np.random.default_rng(seed).standard_normal((20, 3))) * Rotation.from_matrix(R)
    ).as_matrix()])
    best = np.linalg.norm(M - R)
    assert all(best <= np.linalg.norm(M - Q) + 1e-12 for Q in others)


def test_nearest_orthogonal_matches_align_vectors():
    """Rotation.align_vectors solves the same (Wahba) problem: max trace(R^T M)."""
    rng = np.random.default_rng(9)
    R_true = Rotation.random(random_state=10).as_matrix()
    M = R_true + 0.05 * rng.standard_normal((3, 3))
    # min ||M - R||_F = max trace(R^T M) = max sum_i e_i . R^T M e_i: align R e_i with M e_i
    expected, _ = Rotation.align_vectors(M.T, np.eye(3))
    np.testing.assert_allclose(ck.nearest_orthogonal(M), expected.as_matrix(), atol=1e-10)


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_nearest_orthogonal_is_scale_invariant(scale):
    M = Rotation.from_euler("xyz", [0.1, 0.2, 0.3]).as_matrix() + 0.01 * np.arange(9).reshape(3, 3)
    np.testing.assert_allclose(ck.nearest_orthogonal(scale * M), ck.nearest_orthogonal(M),
                               atol=1e-12)


def test_nearest_orthogonal_keeps_a_rotation():
    R = Rotation.from_euler("xyz", [1.0, -0.4, 2.5]).as_matrix()
    np.testing.assert_allclose(ck.nearest_orthogonal(R), R, atol=1e-14)


def test_nearest_orthogonal_of_scaled_noisy_rotation():
    R = Rotation.from_euler("xyz", [0.4, 0.5, -0.6]).as_matrix()
    np.testing.assert_allclose(ck.nearest_orthogonal(3.0 * R), R, atol=1e-14)


def test_nearest_orthogonal_rejects_reflection():
    M = np.diag([1.0, 1.0, -1.0]) @ Rotation.from_euler("xyz", [0.3, 0.2, 0.1]).as_matrix()
    with pytest.raises(ValueError, match=re.escape(
            "M has det -1 <= 0: the nearest orthogonal matrix is a reflection, not a rotation "
            "(a sign is wrong upstream)")):
        ck.nearest_orthogonal(M)


def test_nearest_orthogonal_reflection_when_not_proper():
    M = np.diag([2.0, 1.0, -0.5])
    np.testing.assert_allclose(ck.nearest_orthogonal(M, proper=False), np.diag([1.0, 1, -1]))


@pytest.mark.parametrize("M, message", [
    (np.ones((2, 3)), "M must be square; got shape (2, 3)"),
    (np.ones(3), "M must be a non-empty 2-D matrix; got shape (3,)"),
    (np.full((3, 3), np.nan), "M contains non-finite values (NaN or inf)"),
])
def test_nearest_orthogonal_bad_input(M, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.nearest_orthogonal(M)
