r"""The singular value decomposition and its three uses in calibration (chapter §2.2).

Every ``m x n`` matrix factors as :math:`A = U D V^T` with orthogonal ``U`` (m x m), ``V``
(n x n) and ``D`` diagonal holding the singular values
:math:`\sigma_1 \ge \sigma_2 \ge \dots \ge \sigma_n \ge 0`.  From them we read the condition
number (eq. 8) and the rank, build the (pseudo-)inverse (eq. 9-10), and solve the three problems
the chapter needs: least squares (eq. 13-15), homogeneous systems (§2.2.4) and the nearest
orthogonal matrix (eq. 16-17).

Tolerances here are *relative* to :math:`\sigma_1`, so a matrix and ``1e6`` times that matrix
get the same answers.
"""

from __future__ import annotations

import numpy as np

from .errors import DegenerateConfigurationError

#: Singular values below ``RANK_RTOL * sigma_1`` count as zero.
RANK_RTOL = 1e-10


def _as_matrix(A, name="A"):
    arr = np.asarray(A, dtype=float)
    if arr.ndim != 2 or 0 in arr.shape:
        raise ValueError(f"{name} must be a non-empty 2-D matrix; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values (NaN or inf)")
    return arr


def condition_number(A):
    r"""Condition number :math:`C = \sigma_1 / \sigma_n` (eq. 8).

    Parameters
    ----------
    A : (m, n) array_like

    Returns
    -------
    float
        ``inf`` when the smallest singular value is exactly zero.  The larger it is, the more
        an error in the data is amplified in the solution; when ``1/C`` nears the machine
        precision the matrix is numerically singular.
    """
    s = np.linalg.svd(_as_matrix(A), compute_uv=False)
    if s[-1] == 0:
        return float("inf")
    return float(s[0] / s[-1])


def numerical_rank(A, rtol=RANK_RTOL):
    r"""Number of singular values above ``rtol * sigma_1`` (§2.2.2, property 2).

    Parameters
    ----------
    A : (m, n) array_like
    rtol : float
        Relative threshold.  Exact arithmetic would count the non-zero singular values; in
        floating point, "zero" means small compared with :math:`\sigma_1`.

    Returns
    -------
    int
    """
    s = np.linalg.svd(_as_matrix(A), compute_uv=False)
    if s[0] == 0:
        return 0
    return int(np.count_nonzero(s > rtol * s[0]))


def pseudo_inverse(A, rtol=RANK_RTOL):
    r"""Pseudo-inverse :math:`A^+ = V D_0^{-1} U^T` (eq. 10).

    :math:`D_0^{-1}` inverts the singular values above ``rtol * sigma_1`` and sets the others
    to zero.  For a non-singular square matrix this is the inverse of eq. (9).

    Parameters
    ----------
    A : (m, n) array_like
    rtol : float
        Relative threshold below which a singular value is treated as zero.

    Returns
    -------
    (n, m) ndarray
    """
    A = _as_matrix(A)
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = s > rtol * s[0] if s[0] > 0 else np.zeros_like(s, dtype=bool)
    inv = np.zeros_like(s)
    inv[keep] = 1.0 / s[keep]
    return (Vt.T * inv) @ U.T


def solve_least_squares(A, b, rtol=RANK_RTOL):
    r"""Least-squares solution of :math:`A x = b` (eq. 13-15).

    The chapter forms the normal equations :math:`A^T A x = A^T b` (eq. 14) and solves them with
    the pseudo-inverse, :math:`x = (A^T A)^+ A^T b` (eq. 15).  That is the same vector as
    :math:`x = A^+ b`, which we compute from the SVD of ``A`` itself: forming :math:`A^T A`
    squares the condition number and loses half the digits.

    Parameters
    ----------
    A : (m, n) array_like
        Coefficient matrix, ``m >= n``.
    b : (m,) array_like
        Data vector.
    rtol : float
        Relative rank threshold.

    Returns
    -------
    x : (n,) ndarray

    Raises
    ------
    DegenerateConfigurationError
        If ``A`` does not have full column rank: then infinitely many ``x`` fit equally well and
        any single answer would be arbitrary.
    """
    A = _as_matrix(A)
    b = np.asarray(b, dtype=float)
    m, n = A.shape
    if b.shape != (m,):
        raise ValueError(f"b must have shape ({m},) to match A of shape {A.shape}; "
                         f"got shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise ValueError("b contains non-finite values (NaN or inf)")
    if m < n:
        raise ValueError(f"least squares needs at least as many equations as unknowns; "
                         f"A has shape {A.shape}")
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    ratio = s[-1] / s[0] if s[0] > 0 else 0.0
    if ratio <= rtol:
        raise DegenerateConfigurationError(
            f"the least-squares system is rank deficient: sigma_n/sigma_1 = {ratio:.3g} "
            f"(threshold {rtol:g}); its {n} unknowns are not determined",
            "sigma_n/sigma_1", ratio, rtol)
    return Vt.T @ ((U.T @ b) / s)


def solve_homogeneous(A, rtol=RANK_RTOL):
    r"""Non-trivial solution of :math:`A x = 0` with :math:`\|x\| = 1` (§2.2.4, eq. 18-19).

    The solution is the right singular vector of the smallest singular value (the last row of
    :math:`V^T`, the eigenvector of :math:`A^T A` for its smallest eigenvalue).  With exact data
    that singular value is zero; with noise it is small but positive and the same vector is the
    least-squares answer under :math:`\|x\| = 1`.

    Parameters
    ----------
    A : (m, n) array_like
        ``m >= n - 1`` equations.
    rtol : float
        Relative threshold for the rank check.

    Returns
    -------
    x : (n,) ndarray
        Unit vector; its sign is arbitrary (``-x`` solves the system as well).
    singular_values : (n,) ndarray
        All singular values of ``A`` in decreasing order (zeros appended when ``m < n``).

    Raises
    ------
    DegenerateConfigurationError
        If :math:`\sigma_{n-1}/\sigma_1 \le` ``rtol``: the null space has more than one
        dimension, so the solution is not unique up to scale.
    """
    A = _as_matrix(A)
    m, n = A.shape
    if m < n - 1:
        raise ValueError(f"a homogeneous system in {n} unknowns needs at least {n - 1} "
                         f"equations; A has shape {A.shape}")
    if n < 2:
        raise ValueError(f"a homogeneous system needs at least 2 unknowns; A has shape {A.shape}")
    if m > 50 * n:
        # A very tall system has the singular values and right singular vectors of the n x n
        # triangular factor of its QR decomposition, which is far cheaper than U.
        A = np.linalg.qr(A, mode="r")
    # With m >= n the thin SVD already holds all n right singular vectors; with m = n - 1 the
    # full one is needed for the last of them.
    _, s, Vt = np.linalg.svd(A, full_matrices=m < n)
    s = np.concatenate([s, np.zeros(n - s.size)])
    ratio = s[n - 2] / s[0] if s[0] > 0 else 0.0
    if ratio <= rtol:
        raise DegenerateConfigurationError(
            f"the homogeneous system is rank deficient: sigma_{n - 1}/sigma_1 = {ratio:.3g} "
            f"(threshold {rtol:g}), so its solution is not unique up to scale",
            f"sigma_{n - 1}/sigma_1", ratio, rtol)
    return Vt[-1].copy(), s


def nearest_orthogonal(M, proper=True):
    r"""Orthogonal matrix closest to ``M`` in the Frobenius norm (eq. 16-17, 27-28).

    With :math:`M = U D V^T`, replace ``D`` by the identity: :math:`R = U V^T`.

    Parameters
    ----------
    M : (n, n) array_like
        An estimate of an orthogonal matrix.
    proper : bool
        If True (the default) the result must be a rotation (:math:`\det R = +1`).  An estimate
        with :math:`\det M \le 0` is closest to a reflection; it is rejected, not "fixed",
        because it means a sign went wrong earlier.

    Returns
    -------
    (n, n) ndarray

    Raises
    ------
    ValueError
        If ``M`` is not square, or ``proper`` and :math:`\det M \le 0`.
    """
    M = _as_matrix(M, "M")
    if M.shape[0] != M.shape[1]:
        raise ValueError(f"M must be square; got shape {M.shape}")
    U, _, Vt = np.linalg.svd(M)
    R = U @ Vt
    if proper and np.linalg.det(M) <= 0:
        raise ValueError(
            f"M has det {np.linalg.det(M):.3g} <= 0: the nearest orthogonal matrix is a "
            f"reflection, not a rotation (a sign is wrong upstream)")
    return R
