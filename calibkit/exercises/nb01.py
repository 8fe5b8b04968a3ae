r"""Exercise checks of notebook 01, the SVD and its three uses (§2.2).

``check_least_squares(solve_least_squares_student)``
    :math:`x` minimising :math:`\|Ax - b\|` (eq. 13-15).  The normal equations are fine (the
    cases are well enough conditioned); returning the residual, or numpy's whole ``lstsq``
    tuple, is not.
``check_homogeneous(solve_homogeneous_student)``
    The unit :math:`x` with :math:`Ax \approx 0` (§2.2.4).  **Any sign is accepted, any other
    scale is not**: the exercise's docstring asks for :math:`\|x\| = 1`, which is what the
    chapter's later steps (eq. 22-24) rely on, and the feedback says so.
``check_nearest_orthogonal(nearest_orthogonal_student)``
    :math:`R = U V^T` from :math:`M = U D V^T` (eq. 16-17).  Returning ``U D V^T`` (that is
    ``M`` itself), a reflection, the transpose, or an orthogonal matrix that is not the nearest
    one is each named.
"""

from __future__ import annotations

import functools

import numpy as np

from ..svd import nearest_orthogonal, solve_homogeneous, solve_least_squares
from ._core import (
    Case,
    _as_array,
    check_array,
    check_up_to_scale,
    diagnose,
    grade,
    matches,
    same_line,
)

__all__ = ["check_least_squares", "check_homogeneous", "check_nearest_orthogonal"]

SEED = 20_101


def _not_a_tuple(actual, name, what):
    if isinstance(actual, tuple):
        sizes = ", ".join(str(np.shape(a)) for a in actual)
        return (f"{name}: returned a tuple of {len(actual)} items (shapes {sizes}); "
                f"return only {what}" + (" — np.linalg.lstsq returns (x, residuals, rank, s)"
                                          if len(actual) == 4 else ""))
    return None


def _matrix(rng, m, n, cond):
    """A random m x n matrix with condition number ``cond``."""
    U, _ = np.linalg.qr(rng.standard_normal((m, n)))
    V, _ = np.linalg.qr(rng.standard_normal((n, n)))
    s = np.geomspace(1.0, 1.0 / cond, n) * 10.0
    return (U * s) @ V.T


# -- exercise 1: least squares --------------------------------------------------------------------


def _check_lstsq(actual, expected, *, A, b):
    tup = _not_a_tuple(actual, "x", "the solution x, of shape "
                       f"({A.shape[1]},)")
    if tup:
        return tup
    n = A.shape[1]
    # a residual has m entries, not n: name it before the generic shape message
    if matches(actual, A @ expected - b) or matches(actual, b - A @ expected):
        return (f"you returned the residual (shape ({A.shape[0]},)), not x: the least-squares "
                f"solution x has one entry per unknown, shape ({n},)")
    if matches(np.ravel(actual), [np.linalg.norm(A @ expected - b) ** 2]) or \
            matches(np.ravel(actual), [np.linalg.norm(A @ expected - b)]):
        return "you returned the size of the residual, not x"
    message = check_array(actual, expected, name="x", meaning="one entry per unknown",
                          rtol=1e-5, atol=1e-8)
    if message is None:
        return None
    _, shape_problem = _as_array(actual, expected, "x", None)
    if shape_problem:
        return message
    return diagnose(actual, [
        ("you solved only the first n equations exactly; least squares uses all m of them "
         "(eq. 14: A^T A x = A^T b)", lambda: np.linalg.solve(A[:n], b[:n])),
        ("you used A^T b without the inverse of A^T A (eq. 15: x = (A^T A)^+ A^T b)",
         lambda: A.T @ b),
    ], rtol=1e-5, atol=1e-8) or message


def _lstsq_cases():
    rng = np.random.default_rng(SEED)
    cases = []

    def add(label, A, b, hidden=False):
        expected = solve_least_squares(A, b)
        cases.append(Case(label, (A, b), expected=expected,
                          check=functools.partial(_check_lstsq, A=A, b=b), hidden=hidden))

    t = np.linspace(0.0, 4.0, 9)
    A = np.column_stack([np.ones_like(t), t])
    add("line fit: 9 equations, 2 unknowns", A, 1.5 - 0.8 * t + 0.1 * rng.standard_normal(9))
    A = _matrix(rng, 20, 4, 50.0)
    add("20 x 4, condition number 50", A, rng.standard_normal(20))
    A = _matrix(rng, 6, 3, 5.0)
    x = np.array([1.0, -2.0, 0.5])
    add("6 x 3 consistent system (zero residual)", A, A @ x)
    A = _matrix(rng, 3, 3, 10.0)
    add("square 3 x 3 (the exact inverse)", A, rng.standard_normal(3))
    A = _matrix(rng, 40, 5, 300.0)
    add("hidden: 40 x 5, condition number 300", A, rng.standard_normal(40), hidden=True)
    return cases


def check_least_squares(student, hidden=False):
    """Grade ``student(A, b) -> x`` against eq. (13-15).  2 points."""
    return grade("Least squares, eq. (13)-(15)", student, _lstsq_cases(), 2, hidden=hidden)


# -- exercise 2: homogeneous system -----------------------------------------------------------


def _check_homogeneous(actual, expected, *, A):
    tup = _not_a_tuple(actual, "x", f"the unit vector x, of shape ({A.shape[1]},)")
    if tup:
        return tup
    message = check_up_to_scale(actual, expected, name="x", tol=1e-6)
    if message is None:                       # the right line: is it the unit vector on it?
        return check_up_to_scale(actual, expected, name="x", tol=1e-6, unit=True)
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "x", None)
    if shape_problem:
        return message
    Vt = np.linalg.svd(A)[2]
    return diagnose(actual, [
        ("x is the right singular vector of the *largest* singular value (the first row of "
         "V^T); the solution belongs to the smallest one, the last row of V^T", Vt[0]),
        ("x is the last *column* of V^T (numpy returns V^T, whose rows are the singular "
         "vectors): take the last row, Vt[-1]", Vt[:, -1]),
        ("x belongs to the second-smallest singular value; take the smallest (Vt[-1])",
         Vt[-2]),
    ], match=same_line) or message


def _homogeneous_cases():
    rng = np.random.default_rng(SEED + 1)
    cases = []

    def add(label, A, hidden=False):
        expected, _ = solve_homogeneous(A)
        cases.append(Case(label, (A,), expected=expected,
                          check=functools.partial(_check_homogeneous, A=A), hidden=hidden))

    # exact rank n-1: rows orthogonal to a known vector
    x = np.array([1.0, -2.0, 2.0]) / 3.0
    B = rng.standard_normal((5, 3))
    add("5 x 3 of rank 2 (exact null vector)", B - np.outer(B @ x, x))
    B = rng.standard_normal((12, 6)) * [1, 10, 100, 1, 10, 100]
    add("12 x 6 with noise (full rank: the smallest singular value)", B)
    x = rng.standard_normal(4)
    x /= np.linalg.norm(x)
    B = rng.standard_normal((3, 4))
    add("3 x 4: fewer equations than unknowns (m = n - 1)", B - np.outer(B @ x, x))
    B = rng.standard_normal((30, 8))
    x = rng.standard_normal(8)
    B = B - np.outer(B @ x, x) / (x @ x) + 1e-4 * rng.standard_normal((30, 8))
    add("hidden: 30 x 8, nearly rank 7", B, hidden=True)
    return cases


def check_homogeneous(student, hidden=False):
    """Grade ``student(A) -> x`` (unit, any sign) against §2.2.4.  2 points."""
    return grade("Homogeneous system, §2.2.4", student, _homogeneous_cases(), 2, hidden=hidden)


# -- exercise 3: nearest orthogonal matrix ----------------------------------------------------


def _check_orthogonal(actual, expected, *, M):
    tup = _not_a_tuple(actual, "R", f"the matrix R, of shape {M.shape}")
    if tup:
        return tup
    message = check_array(actual, expected, name="R", meaning="an orthogonal matrix",
                          rtol=1e-6, atol=1e-8)
    if message is None:
        return None
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "R", None)
    if shape_problem:
        return message
    R = np.asarray(actual, float)
    if matches(R, M):
        return ("you returned U D V^T, which is M itself: replace D by the identity, "
                "R = U I V^T (eq. 17)")
    if matches(R, expected.T):
        return "R is transposed: you returned V U^T; eq. (17) is R = U V^T"
    err = float(np.abs(R.T @ R - np.eye(len(R))).max())
    if err > 1e-6:
        return (f"R is not orthogonal: max |R^T R - I| = {err:.3g}; eq. (17) replaces D by I "
                f"in M = U D V^T")
    if np.linalg.det(R) < 0:
        return ("R is orthogonal but a reflection (det R = -1): M here has det M > 0, and its "
                "nearest orthogonal matrix U V^T is a rotation; check the signs (did you "
                "change U or V, or negate the result?)")
    dist, best = np.linalg.norm(M - R), np.linalg.norm(M - expected)
    return (f"R is a rotation, but not the nearest one to M: |M - R|_F = {dist:.3f}, "
            f"while U V^T is at {best:.3f} (eq. 16-17)")


def _orthogonal_cases():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(SEED + 2)
    cases = []

    def add(label, M, hidden=False):
        cases.append(Case(label, (M,), expected=nearest_orthogonal(M),
                          check=functools.partial(_check_orthogonal, M=M), hidden=hidden))

    R = Rotation.random(random_state=rng).as_matrix()
    add("a rotation plus noise of 0.01", R + 0.01 * rng.standard_normal((3, 3)))
    R = Rotation.random(random_state=rng).as_matrix()
    add("a rotation plus noise of 0.2", R + 0.2 * rng.standard_normal((3, 3)))
    add("a rotation (already orthogonal)", Rotation.random(random_state=rng).as_matrix())
    M = rng.standard_normal((3, 3))
    if np.linalg.det(M) < 0:
        M[0] *= -1
    add("a general matrix with det > 0", M)
    R = Rotation.random(random_state=rng).as_matrix()
    add("hidden: a rotation scaled by 3 plus noise", 3 * R + 0.1 * rng.standard_normal((3, 3)),
        hidden=True)
    return cases


def check_nearest_orthogonal(student, hidden=False):
    """Grade ``student(M) -> R`` against eq. (16)-(17).  2 points."""
    return grade("Nearest orthogonal matrix, eq. (16)-(17)", student, _orthogonal_cases(), 2,
                 hidden=hidden)
