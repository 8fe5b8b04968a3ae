r"""Exercise checks of notebook 01, the SVD and its three uses (§2.2).

``check_least_squares(solve_least_squares_student)``
    :math:`x` minimising :math:`\|Ax - b\|` (eq. 13-15).  One visible case has
    :math:`C(A) = 10^7`, where the normal equations (:math:`C^2 = 10^{14}`) lose most digits, as
    the notebook warns; the SVD of :math:`A`, QR or ``np.linalg.lstsq`` pass.  Returning the
    residual, or numpy's whole ``lstsq`` tuple, is named.
``check_plane(fit_plane_student)``
    The unit :math:`x = (a, b, c, d)` minimising :math:`\|Ax\|`, rows :math:`(X_i, Y_i, Z_i, 1)`
    (§2.2.4).  **Any sign is accepted, any other scale is not**: the exercise asks for
    :math:`\|x\| = 1`, which the chapter's later steps (eq. 22-24) rely on.
``check_rotation_from_rows(rotation_from_rows_student)``
    The rotation nearest to the rows :math:`r_1, r_2, r_1 \times r_2` (§2.4.4, eq. 16-17).  The
    stacked rows unchanged, columns for rows, :math:`r_2 \times r_1` (a reflection),
    Gram-Schmidt and other rotations are each named.
"""

from __future__ import annotations

import functools

import numpy as np

from ...chapter.direct import third_row
from ...chapter.svd import (
    nearest_orthogonal,
    pseudo_inverse,
    solve_homogeneous,
    solve_least_squares,
)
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

__all__ = ["check_least_squares", "check_plane", "check_rotation_from_rows"]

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


def _check_lstsq(actual, expected, *, A, b, ill=False):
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
    if getattr(np.asarray(actual), "dtype", None) == np.float32:
        off = np.linalg.norm(np.asarray(actual, float) - expected) / np.linalg.norm(expected)
        return (f"x is in float32 and off by {100 * off:.2g} % of its length: float32 keeps 7 "
                f"digits, and the condition number of A ({np.linalg.cond(A):.0e}) multiplies "
                f"that rounding; compute in float64")
    if ill:
        off = np.linalg.norm(np.asarray(actual, float) - expected) / np.linalg.norm(expected)
        normal = np.linalg.solve(A.T @ A, A.T @ b)
        off_normal = np.linalg.norm(normal - expected) / np.linalg.norm(expected)
        if off < 0.5 and off_normal / 30 <= off <= 30 * off_normal:
            return (f"x is off by {100 * off:.2g} % of its length: this A has condition number "
                    f"{np.linalg.cond(A):.0e}, and the normal equations A^T A x = A^T b square "
                    f"it and lose most digits; solve with the SVD of A itself (or "
                    f"np.linalg.lstsq), as section 4 says")
    return diagnose(actual, [
        ("you solved only the first n equations exactly; least squares uses all m of them "
         "(eq. 14: A^T A x = A^T b)", lambda: np.linalg.solve(A[:n], b[:n])),
        ("you used A^T b without the inverse of A^T A (eq. 15: x = (A^T A)^+ A^T b)",
         lambda: A.T @ b),
        ("you used V^T where V belongs: numpy returns Vt = V^T, and x = V D^-1 U^T b = "
         "Vt.T @ (U.T @ b / s)", lambda: _svd_parts(A, b, lambda U, s, Vt, b: Vt @ (U.T @ b / s))),
        ("you multiplied by the singular values: x = V D^-1 U^T b divides by them",
         lambda: _svd_parts(A, b, lambda U, s, Vt, b: Vt.T @ (U.T @ b * s))),
        ("you used U where U^T belongs: x = V D^-1 U^T b",
         lambda: _svd_parts(A, b, lambda U, s, Vt, b: Vt.T @ ((U @ b[:U.shape[1]]) / s))),
    ], rtol=1e-5, atol=1e-8) or message


def _svd_parts(A, b, formula):
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return formula(U, s, Vt, b)


def _lstsq_cases():
    rng = np.random.default_rng(SEED)
    cases = []

    def add(label, A, b, hidden=False, ill=False):
        expected = solve_least_squares(A, b)
        cases.append(Case(label, (A, b), expected=expected,
                          check=functools.partial(_check_lstsq, A=A, b=b, ill=ill),
                          hidden=hidden))

    # every system is inconsistent (a nonzero residual), so that solving n of the m equations
    # exactly, or returning A^T b, fails each case
    t = np.linspace(0.0, 4.0, 9)
    A = np.column_stack([np.ones_like(t), t])
    add("line fit: 9 equations, 2 unknowns", A, 1.5 - 0.8 * t + 0.1 * rng.standard_normal(9))
    A = _matrix(rng, 20, 4, 50.0)
    add("20 x 4, condition number 50", A, rng.standard_normal(20))
    A = _matrix(rng, 6, 3, 5.0)
    add("6 x 3, three more equations than unknowns", A, rng.standard_normal(6))
    A = _matrix(rng, 30, 4, 1e7)
    add("30 x 4, condition number 1e7 (mind the normal equations)", A,
        A @ [1.0, -2.0, 0.5, 3.0] + 1e-3 * rng.standard_normal(30), ill=True)
    A = _matrix(rng, 40, 5, 300.0)
    add("hidden: 40 x 5, condition number 300", A, rng.standard_normal(40), hidden=True)
    A = _matrix(rng, 25, 3, 3e7)
    add("hidden: 25 x 3, condition number 3e7", A,
        A @ [2.0, 1.0, -1.0] + 1e-3 * rng.standard_normal(25), hidden=True, ill=True)
    return cases


def check_least_squares(student, hidden=False):
    """Grade ``student(A, b) -> x`` against eq. (13-15).  2 points."""
    return grade("Least squares, eq. (13)-(15)", student, _lstsq_cases(), 2, hidden=hidden,
                 reference=(solve_least_squares, pseudo_inverse))


# -- exercise 2: a homogeneous system, a plane through points --------------------------------


def _plane_rows(points):
    points = np.asarray(points, float)
    return np.column_stack([points, np.ones(len(points))])


def _check_plane(actual, expected, *, points):
    tup = _not_a_tuple(actual, "x", "the unit vector x = (a, b, c, d), of shape (4,)")
    if tup:
        return tup
    try:
        size = np.size(actual)
    except Exception:
        size = None
    if size == 3:
        return ("x has 3 entries: a plane through the origin? The plane is aX + bY + cZ + d = 0: "
                "give each row a 1 for d, (X_i, Y_i, Z_i, 1), and return (a, b, c, d)")
    message = check_up_to_scale(actual, expected, name="x", tol=1e-6)
    if message is None:                       # the right line: is it the unit vector on it?
        message = check_up_to_scale(actual, expected, name="x", tol=1e-6, unit=True)
        if message and np.isclose(np.linalg.norm(np.ravel(actual)[:3]), 1.0):
            return ("x: right plane, but you scaled (a, b, c) to unit length; the exercise asks "
                    "for |x| = 1 over all four entries, as §2.2.4 does")
        return message
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "x", None)
    if shape_problem:
        return message
    A = _plane_rows(points)
    Vt = np.linalg.svd(A)[2]
    centred = np.asarray(points, float) - np.mean(points, axis=0)
    normal = np.linalg.svd(centred)[2][-1]
    return diagnose(actual, [
        ("x is the right singular vector of the *largest* singular value (the first row of "
         "V^T); the solution belongs to the smallest one, the last row of V^T", Vt[0]),
        ("x is the last *column* of V^T (numpy returns V^T, whose rows are the singular "
         "vectors): take the last row", Vt[:, -1]),
        ("x belongs to the second-smallest singular value; take the smallest", Vt[-2]),
        ("you fitted the plane through the centroid (the geometric fit): a fine method, but "
         "this exercise asks for the homogeneous solution of §2.2.4, min |A x| over unit x "
         "with rows (X_i, Y_i, Z_i, 1)", np.append(normal, -normal @ np.mean(points, axis=0))),
    ], match=same_line) or message


def _plane_cases():
    rng = np.random.default_rng(SEED + 1)
    cases = []

    def add(label, normal, offset, count, noise, spread=500.0, hidden=False):
        normal = np.asarray(normal, float)
        # points of the plane normal . P = offset, spread over it, plus noise
        basis = np.linalg.svd(normal[None])[2][1:]
        points = (offset * normal / (normal @ normal) + rng.uniform(-spread, spread, (count, 2))
                  @ basis + noise * rng.standard_normal((count, 3)))
        A = _plane_rows(points)
        expected, _ = solve_homogeneous(A)
        cases.append(Case(label, (points,), expected=expected,
                          check=functools.partial(_check_plane, points=points), hidden=hidden))

    add("6 exact points of 3X - Y + 2Z = 900", [3.0, -1.0, 2.0], 900.0, 6, 0.0)
    add("25 points of X + 4Y - Z = -200, with 2 mm noise", [1.0, 4.0, -1.0], -200.0, 25, 2.0)
    add("40 points of Z = 1500 (a floor), with 1 mm noise", [0.0, 0.0, 1.0], 1500.0, 40, 1.0)
    add("hidden: 12 points of -2X + Y + Z = 4000, with 5 mm noise", [-2.0, 1.0, 1.0], 4000.0,
        12, 5.0, hidden=True)
    add("hidden: 100 points of X - Y = 0, with 0.5 mm noise", [1.0, -1.0, 0.0], 0.0, 100, 0.5,
        hidden=True)
    return cases


def check_plane(student, hidden=False):
    """Grade ``student(points) -> (a, b, c, d)`` (unit, any sign): §2.2.4 on a plane.  2 points.
    """
    return grade("A plane through points, §2.2.4", student, _plane_cases(), 2, hidden=hidden,
                 reference=solve_homogeneous)


# -- exercise 3: the rotation from two estimated rows (§2.4.4, eq. 16-17) --------------------


def _stacked(r1, r2, unit_cross=False):
    r3 = np.cross(r1, r2)
    if unit_cross:
        r3 = r3 / np.linalg.norm(r3)
    return np.vstack([r1, r2, r3])


def _check_rows(actual, expected, *, r1, r2):
    tup = _not_a_tuple(actual, "R", "the matrix R, of shape (3, 3)")
    if tup:
        return tup
    message = check_array(actual, expected, name="R", meaning="a rotation, rows R_1, R_2, R_3",
                          rtol=1e-6, atol=1e-8)
    if message is None:
        return None
    _, shape_problem = _as_array(actual, np.asarray(expected, float), "R", None)
    if shape_problem:
        return message
    R = np.asarray(actual, float)
    if matches(R, nearest_orthogonal(_stacked(r1, r2, unit_cross=True)), 1e-6, 1e-8):
        return None                    # a unit third row before eq. (17): just as good
    M = _stacked(r1, r2)
    if matches(R, M) or matches(R, _stacked(r1, r2, unit_cross=True)):
        return ("you returned the stacked rows as they are: they are not orthogonal; apply "
                "eq. (16)-(17), R = U V^T")
    if matches(R, expected.T):
        return ("R is transposed: r1 and r2 are the *rows* R_1, R_2 of the rotation (stack "
                "them with np.vstack, not as columns)")
    if np.linalg.det(R) < 0:
        return ("R is a reflection (det R = -1): the third row is R_3 = R_1 x R_2, in that "
                "order; R_2 x R_1 = -R_3 mirrors the frame")
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > 1e-6:
        return (f"R is not orthogonal: max |R^T R - I| = {err:.3g}; eq. (17) replaces D by I "
                f"in U D V^T")
    if np.allclose(R[0], r1 / np.linalg.norm(r1), atol=1e-8):
        return ("R keeps R_1 exactly and bends only R_2 (Gram-Schmidt): a rotation, but not "
                "the nearest one; eq. (16)-(17) spreads the correction over all rows")
    dist, best = np.linalg.norm(M - R), np.linalg.norm(M - expected)
    if f"{dist:.3f}" == f"{best:.3f}":
        return "R is a rotation, but not U V^T of eq. (17)"
    return (f"R is a rotation, but not the nearest one to the stacked rows: |M - R|_F = "
            f"{dist:.3f}, while U V^T is at {best:.3f} (eq. 16-17)")


def _rows_cases():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(SEED + 2)
    cases = []

    def add(label, noise, hidden=False):
        R = Rotation.random(random_state=rng).as_matrix()
        r1, r2 = (row + noise * rng.standard_normal(3) for row in R[:2])
        r1, r2 = r1 / np.linalg.norm(r1), r2 / np.linalg.norm(r2)   # unit, not orthogonal
        expected = nearest_orthogonal(_stacked(r1, r2))
        cases.append(Case(label, (r1, r2), expected=expected,
                          check=functools.partial(_check_rows, r1=r1, r2=r2), hidden=hidden))

    add("two rows with noise 0.01", 0.01)
    add("two rows with noise 0.1", 0.1)
    add("two rows with noise 0.3 (far from orthogonal)", 0.3)
    add("hidden: two rows with noise 0.05", 0.05, hidden=True)
    add("hidden: two rows with noise 0.2", 0.2, hidden=True)
    return cases


def check_rotation_from_rows(student, hidden=False):
    """Grade ``student(r1, r2) -> R``, the rotation nearest to rows r1, r2, r1 x r2.  2 points."""
    return grade("The rotation from two estimated rows, eq. (16)-(17)", student, _rows_cases(),
                 2, hidden=hidden, reference=(nearest_orthogonal, third_row))
