r"""The singular value decomposition and its three uses in calibration (chapter §2.2).

Every ``m x n`` matrix factors as :math:`A = U D V^T` with orthogonal ``U`` (m x m), ``V``
(n x n) and ``D`` diagonal holding the singular values
:math:`\sigma_1 \ge \sigma_2 \ge \dots \ge \sigma_n \ge 0`.  From them we read the condition
number (eq. 8) and the rank, build the (pseudo-)inverse (eq. 9-10), and solve the three problems
the chapter needs: least squares (eq. 13-15), homogeneous systems (§2.2.4) and the nearest
orthogonal matrix (eq. 16-17).

Tolerances here are *relative* to :math:`\sigma_1`, so a matrix and ``1e6`` times that matrix
get the same answers.

Stacks
------
:func:`solve_homogeneous`, :func:`solve_least_squares` and :func:`nearest_orthogonal` take one
matrix, as §2.2 does.  Each is a thin check around a core written for stacks of matrices with
leading batch axes, as ``numpy.linalg`` does (``A`` of shape ``(..., m, n)``):
``_solve_homogeneous``, ``_solve_least_squares`` and ``_nearest_orthogonal``, which the chapter's
methods call on one data set or many.  They follow the library's one rule for stacks (see
:mod:`calibkit`): a single matrix raises, and in a stack the items that would raise come back
as NaN.
"""

from __future__ import annotations

import numpy as np

from ._validate import nan_where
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


def _ratio(num, den):
    """``num / den``, and 0 where ``den`` is 0 (a zero matrix must not give 0/0 = nan)."""
    return np.divide(num, den, out=np.zeros(np.shape(num)), where=den > 0)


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

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> ck.condition_number(np.diag([10.0, 2.0, 0.5]))
    20.0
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

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> A = np.outer([1.0, 2.0, 3.0], [1.0, 1.0])       # two equal columns
    >>> ck.numerical_rank(A)
    1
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

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> A = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 0.0]])
    >>> print(ck.pseudo_inverse(A))
    [[1.  0.  0. ]
     [0.  0.5 0. ]]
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

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> A = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    >>> print(np.round(ck.solve_least_squares(A, [1.0, 2.0, 4.0]), 6))
    [1.333333 2.333333]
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
    return _solve_least_squares(A, b, rtol)


def _solve_least_squares(A, b, rtol=RANK_RTOL):
    """:func:`solve_least_squares` for one system or a stack, ``A (..., m, n)``, ``b (..., m)``
    (checked by the caller); the stack rule for rank-deficient items."""
    n = A.shape[-1]
    U, s, Vt = np.linalg.svd(_finite(A), full_matrices=False)
    ratio = _ratio(s[..., -1], s[..., 0])
    if ratio.ndim == 0 and ratio <= rtol:
        raise DegenerateConfigurationError(
            f"the least-squares system is rank deficient: sigma_n/sigma_1 = {ratio:.3g} "
            f"(threshold {rtol:g}); its {n} unknowns are not determined",
            "sigma_n/sigma_1", float(ratio), rtol)
    with np.errstate(divide="ignore", invalid="ignore"):
        # x = V D^-1 U^T b, for every matrix of the stack at once
        x = _matvec(Vt.mT, _matvec(U.mT, b) / s)
    if A.ndim == 2:                                    # one system has passed the rank test
        return x
    return nan_where((ratio <= rtol) | ~np.isfinite(b).all(axis=-1), x)


def _finite(A):
    """``A`` with any non-finite item of a stack replaced by zeros (it is marked failed)."""
    if A.ndim == 2 or np.isfinite(A).all():
        return A
    return np.where(np.isfinite(A).all(axis=(-2, -1))[..., None, None], A, 0.0)


def _matvec(A, x):
    """``A @ x`` for stacks of matrices (..., m, n) and vectors (..., n): shape (..., m)."""
    return (A @ x[..., None])[..., 0]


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

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> A = np.array([[1.0, -1.0, 0.0], [0.0, 1.0, -1.0]])     # x1 = x2 = x3
    >>> x, sigma = ck.solve_homogeneous(A)
    >>> print(np.round(np.abs(x), 6))
    [0.57735 0.57735 0.57735]
    >>> ck.solve_homogeneous(np.zeros((3, 3)))                    # every x solves it
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the homogeneous system is rank ...
    """
    A = _as_matrix(A)
    m, n = A.shape
    if m < n - 1:
        raise ValueError(f"a homogeneous system in {n} unknowns needs at least {n - 1} "
                         f"equations; A has shape {A.shape}")
    if n < 2:
        raise ValueError(f"a homogeneous system needs at least 2 unknowns; A has shape {A.shape}")
    return _solve_homogeneous(A, rtol)


def _solve_homogeneous(A, rtol=RANK_RTOL):
    """:func:`solve_homogeneous` for one system or a stack ``(..., m, n)`` (checked by the
    caller); the stack rule for rank-deficient or non-finite items."""
    m, n = A.shape[-2:]
    if A.ndim > 2:
        batch = A.shape[:-2]
        A = _finite(A).reshape((-1, m, n))
        x, s = _solve_homogeneous_stack(A.__getitem__, np.swapaxes(A, 1, 2) @ A, m, rtol)
        return x.reshape(batch + (n,)), s.reshape(batch + (n,))
    if m > 50 * n:
        # A very tall system has the singular values and right singular vectors of the n x n
        # triangular factor of its QR decomposition, which is far cheaper than U.
        A = np.linalg.qr(A, mode="r")
    # With m >= n the thin SVD already holds all n right singular vectors; with m = n - 1 the
    # full one is needed for the last of them.
    _, s, Vt = np.linalg.svd(A, full_matrices=m < n)
    if m < n:
        s = np.concatenate([s, np.zeros(n - m)])
    error = _rank_error(s, rtol)
    if error is not None:
        raise error
    return Vt[-1].copy(), s


def _rank_error(s, rtol=RANK_RTOL):
    """The error of a homogeneous system with singular values ``s`` (n,) whose null space has
    more than one dimension, else None."""
    n = len(s)
    ratio = s[n - 2] / s[0] if s[0] > 0 else 0.0
    if ratio <= rtol:
        return DegenerateConfigurationError(
            f"the homogeneous system is rank deficient: sigma_{n - 1}/sigma_1 = {ratio:.3g} "
            f"(threshold {rtol:g}), so its solution is not unique up to scale",
            f"sigma_{n - 1}/sigma_1", ratio, rtol)
    return None


#: Inverse iteration stops when no component of the unit vector changes by more than this.
INVERSE_ITERATION_TOL = 1e-14

#: Inverse iterations before an item of a stack falls back to its own SVD.
INVERSE_ITERATION_MAX = 60


#: A stack's items with :math:`\sigma_1/\sigma_{n-1}` below this are solved from
#: :math:`A^T A` directly (its rounding error, :math:`10^{-16}` times the ratio squared, is then
#: negligible); the others from the triangular factor of a QR decomposition.
GRAM_MAX_RATIO = 1e3

#: Below this :math:`\sigma_{n-1}/\sigma_1` (as read from :math:`A^T A`) an item of a stack
#: gets the exact rank test of its own SVD.
RANK_DOUBT = 1e-6


def _solve_homogeneous_stack(systems, G, m, rtol=RANK_RTOL):
    r"""The stack case of :func:`solve_homogeneous`: the same vectors, without an SVD per item.

    The right singular vectors of A are the eigenvectors of :math:`G = A^T A = R^T R`, with R
    triangular, and its singular values the square roots of the eigenvalues.  The wanted
    vector, the eigenvector of the smallest eigenvalue, is the dominant one of
    :math:`(R^T R)^{-1}`, which *inverse iteration* finds: a few small products for the whole
    stack instead of one SVD per item.  R comes from the Cholesky factor of :math:`A^T A`
    where :math:`\sigma_1/\sigma_{n-1} \le` :data:`GRAM_MAX_RATIO` (forming :math:`A^T A`
    squares the condition number, harmless there), else from A's QR decomposition.  Items
    that do not converge, or whose rank is in doubt, get their own SVD and the rank test of
    :func:`solve_homogeneous`.

    Parameters
    ----------
    systems : callable
        ``systems(index)`` returns the systems A (k, m, n) of the items ``index`` (a boolean
        mask): only the items that need A itself are built (a caller may have G without A).
    G : (t, n, n) ndarray
        :math:`A^T A` of every item of the stack.
    m : int
        Rows of each A.

    Returns
    -------
    x : (t, n) ndarray
        NaN for a rank-deficient or non-finite item.
    s : (t, n) ndarray
    """
    n = G.shape[-1]
    finite = np.isfinite(G).all(axis=(1, 2))
    G = _finite(G)
    s = np.sqrt(np.maximum(np.linalg.eigvalsh(G)[:, ::-1], 0.0))
    x = np.full((len(G), n), np.nan)
    done = np.zeros(len(G), dtype=bool)
    if m >= n:
        with np.errstate(all="ignore"):
            gram = s[:, n - 1] > 1e-8 * s[:, 0]                  # Cholesky works (G is definite)
            gram &= s[:, n - 2] * GRAM_MAX_RATIO > s[:, 0]
            R = np.empty((len(G), n, n))
            R[gram] = np.swapaxes(np.linalg.cholesky(G[gram]), 1, 2)
            if not gram.all():
                R[~gram] = np.linalg.qr(_finite(systems(~gram)), mode="r")
            x, done = _inverse_iteration(R)
    # sigma_{n-1}/sigma_1 read from A^T A is only good to about 1e-8: items near the rank
    # threshold, like those that did not converge, get their own SVD
    redo = ~done | ~(_ratio(s[:, n - 2], s[:, 0]) > RANK_DOUBT)
    if redo.any():
        _, s_bad, Vt = np.linalg.svd(_finite(systems(redo)), full_matrices=m < n)
        x[redo] = Vt[:, -1, :]
        s[redo] = np.concatenate([s_bad, np.zeros((len(s_bad), n - s_bad.shape[1]))], axis=1)
    ratio = _ratio(s[:, n - 2], s[:, 0])
    return nan_where((ratio <= rtol) | ~finite, x), s


def _inverse_iteration(R):
    r"""Right singular vector of the smallest singular value of each upper triangular factor
    ``R`` of a stack, by inverse iteration on :math:`(R^T R)^{-1} = R^{-1} R^{-T}`, and which
    items converged (each step, a product with :math:`(R^T R)^{-4}`, shrinks the error by
    :math:`(\sigma_n/\sigma_{n-1})^8`)."""
    t, n, _ = R.shape
    singular = ~(np.abs(np.prod(R.diagonal(axis1=1, axis2=2), axis=1)) > 0)
    Rinv = _triangular_inverse(np.where(singular[:, None, None], np.eye(n), R))
    Ginv = Rinv @ np.swapaxes(Rinv, 1, 2)                              # (R^T R)^-1
    # four steps in one: (R^T R)^-4, scaled so that its powers neither overflow nor vanish
    Ginv /= np.abs(Ginv).max(axis=(1, 2), keepdims=True)
    Ginv = Ginv @ Ginv
    Ginv = Ginv @ Ginv
    x = np.full((t, n), 1.0 / np.sqrt(n))
    done = np.zeros(t, dtype=bool)
    for _ in range(INVERSE_ITERATION_MAX):
        y = _matvec(Ginv, x)
        y /= np.sqrt((y * y).sum(axis=1, keepdims=True))
        y *= np.where((y * x).sum(axis=1) < 0, -1.0, 1.0)[:, None]         # keep the sign
        done = np.abs(y - x).max(axis=1) <= INVERSE_ITERATION_TOL
        x = y
        if done.all():
            break
    return x, done & np.isfinite(x).all(axis=1) & ~singular


def _triangular_inverse(R):
    """The inverses of a stack of upper triangular matrices (t, n, n) with non-zero diagonals,
    by back substitution done for the whole stack at once (n small steps, no LAPACK call per
    item)."""
    n = R.shape[-1]
    inv = np.zeros_like(R)
    d = 1.0 / R.diagonal(axis1=1, axis2=2)
    for i in range(n - 1, -1, -1):
        # row i of R^-1: (e_i - R[i, i+1:] R^-1[i+1:, :]) / R[i, i]
        row = -(R[:, i:i + 1, i + 1:] @ inv[:, i + 1:, :])[:, 0]
        row[:, i] += 1.0
        inv[:, i, :] = row * d[:, i, None]
    return inv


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

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> R = ck.nearest_orthogonal(np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    >>> bool(np.allclose(R @ R.T, np.eye(3))), round(float(np.linalg.det(R)), 6)
    (True, 1.0)
    >>> ck.nearest_orthogonal(np.diag([1.0, 1.0, -1.0]))         # a reflection is not 'fixed'
    Traceback (most recent call last):
        ...
    ValueError: M has det -1 <= 0: the nearest orthogonal matrix is a ...
    """
    M = _as_matrix(M, "M")
    if M.shape[0] != M.shape[1]:
        raise ValueError(f"M must be square; got shape {M.shape}")
    return _nearest_orthogonal(M, proper)


def _nearest_orthogonal(M, proper=True):
    """:func:`nearest_orthogonal` for one matrix or a stack ``(..., n, n)``; the stack rule for
    improper or non-finite items."""
    if M.ndim == 2:
        det = np.linalg.det(M)
        if proper and det <= 0:
            raise ValueError(
                f"M has det {det:.3g} <= 0: the nearest orthogonal matrix is a "
                f"reflection, not a rotation (a sign is wrong upstream)")
        U, _, Vt = np.linalg.svd(M)
        return U @ Vt
    finite = np.isfinite(M).all(axis=(-2, -1))
    M = _finite(M)
    improper = (np.linalg.det(M) <= 0) if proper else False
    return nan_where(improper | ~finite, _polar_factor(M))


#: Newton's polar iteration stops when no entry changes by more than this.
POLAR_TOL = 1e-15

#: Polar iterations before an item of a stack falls back to its own SVD.
POLAR_MAX_ITER = 30


def _inverse_transpose(X):
    """:math:`X^{-T}` for a stack of matrices; NaN for singular ones.  For 3 x 3 matrices it is
    the cofactor matrix over the determinant, three cross products."""
    n = X.shape[-1]
    if n == 3:
        cof = np.stack([np.cross(X[:, 1], X[:, 2]), np.cross(X[:, 2], X[:, 0]),
                        np.cross(X[:, 0], X[:, 1])], axis=1)
        det = np.einsum("ti,ti->t", X[:, 0], cof[:, 0])
        scale = np.max(np.abs(X), axis=(1, 2)) ** 3
        det = np.where(np.abs(det) > 1e-12 * scale, det, np.nan)
        return cof / det[:, None, None]
    det = np.linalg.det(X)
    singular = ~(np.abs(det) > 1e-12 * np.max(np.abs(X), axis=(1, 2)) ** n)
    inv = np.linalg.inv(np.where(singular[:, None, None], np.eye(n), X))  # inv must not stop
    inv[singular] = np.nan
    return np.swapaxes(inv, 1, 2)


def _polar_factor(M):
    r"""The stack case of :func:`nearest_orthogonal`: :math:`U V^T` without an SVD per item.

    :math:`U V^T` is the orthogonal factor of the polar decomposition :math:`M = Q H`, which
    Newton's iteration :math:`X \leftarrow (X + X^{-T})/2` reaches in a few steps from a
    nearly orthogonal matrix (an estimate of R is one).  Items that do not converge get their
    own SVD.
    """
    shape = M.shape
    X = M.reshape((-1,) + shape[-2:]).copy()
    done = np.zeros(len(X), dtype=bool)
    with np.errstate(all="ignore"):
        for _ in range(POLAR_MAX_ITER):
            Y = 0.5 * (X + _inverse_transpose(X))
            done = np.max(np.abs(Y - X), axis=(1, 2)) <= POLAR_TOL
            X = Y
            if done.all():
                break
    done &= np.isfinite(X).all(axis=(1, 2))
    if not done.all():
        U, _, Vt = np.linalg.svd(_finite(M.reshape(X.shape)[~done]))
        X[~done] = U @ Vt
    return X.reshape(shape)
