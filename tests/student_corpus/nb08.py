# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 08 (blind corpus)."""
import numpy as np

# ---- check_tsai_to_opencv ----
def ts_right(kappa1, f):
    return -kappa1 * f**2, 3 * kappa1**2 * f**4

def ts_right_series(kappa1, f):
    # invert r_u = r_d (1 + kappa1 r_d^2) by fixed-point iteration on the coefficients of the series
    a = kappa1 * f**2               # in normalised units: r_u = r_d (1 + a r_d^2)
    # r_d = r_u (1 + c1 r_u^2 + c2 r_u^4): substitute and match orders
    # r_u = r_d (1 + a r_d^2) with r_d = r_u (1 + c1 r_u^2 + c2 r_u^4); collect powers of r_u:
    # r^2: c1 + a = 0;  r^4: c2 + 3 a c1 = 0   (a r_d^3 = a r_u^3 (1 + 3 c1 r_u^2 + ...))
    c1 = -a
    c2 = -3 * a * c1
    return float(c1), float(c2)

def ts_var_array(kappa1, f):
    return np.array([-kappa1 * f * f, 3.0 * (kappa1 * f * f) ** 2])

def ts_not_inverted(kappa1, f):
    return kappa1 * f**2, 0.0

def ts_no_k2(kappa1, f):
    return -kappa1 * f**2, 0.0

def ts_k2_no_3(kappa1, f):
    return -kappa1 * f**2, kappa1**2 * f**4

def ts_k2_sign(kappa1, f):
    return -kappa1 * f**2, -3 * kappa1**2 * f**4

def ts_f_not_squared(kappa1, f):
    return -kappa1 * f, 3 * kappa1**2 * f**2

def ts_divided(kappa1, f):
    return -kappa1 / f**2, 3 * kappa1**2 / f**4

def ts_k2_f2(kappa1, f):
    return -kappa1 * f**2, 3 * kappa1**2 * f**2

def ts_k2_2(kappa1, f):
    return -kappa1 * f**2, 2 * kappa1**2 * f**4

# ---- check_projection_distance ----
def _std(A, rule="det", norm="fro"):
    A = np.asarray(A, float)
    if norm == "fro":
        A = A / np.linalg.norm(A)
    elif norm == "q3":
        A = A / np.linalg.norm(A[2, :3])
    elif norm == "max":
        A = A / np.abs(A).max()
    if rule == "det":
        A = A * np.sign(np.linalg.det(A[:, :3]))
    elif rule == "tz":
        A = A * np.sign(A[2, 3])
    elif rule == "m11":
        A = A * np.sign(A[0, 0])
    return A

def pd_right(M, P):
    return float(np.linalg.norm(_std(M) - _std(P)))

def pd_right_sqrt(M, P):
    def std(A):
        A = np.array(A, dtype=float)
        A /= np.sqrt((A ** 2).sum())
        if np.linalg.det(A[:, :3]) < 0:
            A = -A
        return A
    return np.sqrt(((std(M) - std(P)) ** 2).sum())

def pd_var_float32(M, P):
    return np.float32(pd_right(M, P))

def pd_tz_rule(M, P):
    return np.linalg.norm(_std(M, rule="tz") - _std(P, rule="tz"))

def pd_no_sign(M, P):
    return np.linalg.norm(_std(M, rule="none") - _std(P, rule="none"))

def pd_q3_norm(M, P):
    return np.linalg.norm(_std(M, norm="q3") - _std(P, norm="q3"))

def pd_max_norm(M, P):
    return np.linalg.norm(_std(M, norm="max") - _std(P, norm="max"))

def pd_min_sign(M, P):
    a, b = _std(M, rule="none"), _std(P, rule="none")
    return min(np.linalg.norm(a - b), np.linalg.norm(a + b))

def pd_m11_sign(M, P):
    return np.linalg.norm(_std(M, rule="m11") - _std(P, rule="m11"))

def pd_spectral(M, P):
    return np.linalg.norm(_std(M) - _std(P), 2)

def pd_only_M(M, P):
    return np.linalg.norm(_std(M) - np.asarray(P))

def pd_relative(M, P):
    a, b = _std(M), _std(P)
    return np.abs(a - b).max()    # max abs entry instead of Frobenius

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_tsai_to_opencv", ts_right, R_), A("check_tsai_to_opencv", ts_right_series, R_),
    A("check_tsai_to_opencv", ts_var_array, V_),
    A("check_tsai_to_opencv", ts_not_inverted, M_, "did not invert Tsai's relation: k1 = +kappa1 f^2 (and no k2)"),
    A("check_tsai_to_opencv", ts_no_k2, M_, "stopped at first order: k2 = 0"),
    A("check_tsai_to_opencv", ts_k2_no_3, M_, "k2 = kappa1^2 f^4, forgot the factor 3 of the series inversion"),
    A("check_tsai_to_opencv", ts_k2_sign, M_, "k2 with the wrong sign"),
    A("check_tsai_to_opencv", ts_f_not_squared, M_, "converted radii with f instead of f^2 (r_mm = f r, so r^2 scales with f^2)"),
    A("check_tsai_to_opencv", ts_divided, M_, "divided by f^2 instead of multiplying"),
    A("check_tsai_to_opencv", ts_k2_f2, M_, "k2 scaled with f^2 instead of f^4"),
    A("check_tsai_to_opencv", ts_k2_2, M_, "series inversion slip: factor 2 instead of 3 in k2"),
    A("check_projection_distance", pd_right, R_), A("check_projection_distance", pd_right_sqrt, R_),
    A("check_projection_distance", pd_var_float32, V_),
    A("check_projection_distance", pd_tz_rule, M_, "fixed the sign by m34 = T_z > 0 instead of the determinant"),
    A("check_projection_distance", pd_no_sign, M_, "did not fix the sign at all"),
    A("check_projection_distance", pd_q3_norm, M_, "normalised by |q3| instead of the Frobenius norm"),
    A("check_projection_distance", pd_max_norm, M_, "normalised by the largest entry"),
    A("check_projection_distance", pd_min_sign, M_, "took the smaller of |a - b| and |a + b| instead of the determinant's sign"),
    A("check_projection_distance", pd_m11_sign, M_, "made m11 positive instead of the determinant"),
    A("check_projection_distance", pd_spectral, M_, "used the spectral norm (np.linalg.norm(., 2)) instead of Frobenius"),
    A("check_projection_distance", pd_only_M, M_, "standardised M but not P"),
    A("check_projection_distance", pd_relative, M_, "returned the largest entry of the difference instead of its Frobenius norm"),
]
