# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 01 (blind corpus)."""
import numpy as np

# ---- check_least_squares ----
def ls_right_svd(A, b):
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt.T @ ((U.T @ b) / s)

def ls_right_qr(A, b):
    Q, R = np.linalg.qr(A)
    import scipy.linalg
    return scipy.linalg.solve_triangular(R, Q.T @ b)

def ls_var_lstsq(A, b):
    return np.linalg.lstsq(A, b, rcond=None)[0]

def ls_var_pinv(A, b):
    return np.linalg.pinv(A) @ b

def ls_normal_eq(A, b):
    return np.linalg.solve(A.T @ A, A.T @ b)

def ls_normal_pinv(A, b):
    return np.linalg.pinv(A.T @ A) @ A.T @ b  # eq. 15 literally

def ls_lstsq_tuple(A, b):
    return np.linalg.lstsq(A, b, rcond=None)

def ls_residual(A, b):
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    return A @ x - b

def ls_no_transpose_U(A, b):
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt @ ((U.T @ b) / s)   # Vt instead of V

def ls_times_s(A, b):
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt.T @ ((U.T @ b) * s)  # multiplied by sigma instead of dividing

def ls_float32(A, b):
    U, s, Vt = np.linalg.svd(np.asarray(A, np.float32), full_matrices=False)
    return Vt.T @ ((U.T @ np.asarray(b, np.float32)) / s)

# ---- check_plane ----
def pl_right(points):
    A = np.column_stack([points, np.ones(len(points))])
    return np.linalg.svd(A)[2][-1]

def pl_right_eig(points):
    A = np.column_stack([points, np.ones(len(points))])
    w, V = np.linalg.eigh(A.T @ A)
    return V[:, 0]

def pl_var_neg(points):
    A = np.column_stack([points, np.ones(len(points))])
    _, _, Vt = np.linalg.svd(A, full_matrices=False)
    return -Vt[3]

def pl_var_list(points):
    return pl_right(points).tolist()

def pl_column(points):
    A = np.column_stack([points, np.ones(len(points))])
    return np.linalg.svd(A)[2][:, -1]

def pl_first_row(points):
    A = np.column_stack([points, np.ones(len(points))])
    return np.linalg.svd(A)[2][0]

def pl_unit_normal(points):
    x = pl_right(points)
    return x / np.linalg.norm(x[:3])

def pl_d_one(points):
    x = pl_right(points)
    return x / x[3]

def pl_centroid_normal(points):
    # fits the normal through centred points: returns only (a,b,c) plus d, not the min of |Ax| for the given A
    c = points.mean(axis=0)
    n = np.linalg.svd(points - c)[2][-1]
    return np.append(n, -n @ c)

def pl_no_ones(points):
    v = np.linalg.svd(np.asarray(points))[2][-1]
    return np.append(v, 0.0)

def pl_U_instead(points):
    A = np.column_stack([points, np.ones(len(points))])
    U = np.linalg.svd(A.T)[0]
    return U[:, 0]

# ---- check_rotation_from_rows ----
def rr_right(r1, r2):
    M = np.vstack([r1, r2, np.cross(r1, r2)])
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt

def rr_right_polar(r1, r2):
    from scipy.linalg import polar
    M = np.array([r1, r2, np.cross(r1, r2)])
    return polar(M)[0]

def rr_var_list(r1, r2):
    return rr_right(r1, r2).tolist()

def rr_VUt(r1, r2):
    M = np.vstack([r1, r2, np.cross(r1, r2)])
    U, _, Vt = np.linalg.svd(M)
    return Vt.T @ U.T

def rr_columns(r1, r2):
    M = np.column_stack([r1, r2, np.cross(r1, r2)])
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt

def rr_cross_order(r1, r2):
    M = np.vstack([r1, r2, np.cross(r2, r1)])
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt

def rr_gram_schmidt(r1, r2):
    a = r1 / np.linalg.norm(r1)
    b = r2 - (r2 @ a) * a
    b /= np.linalg.norm(b)
    return np.vstack([a, b, np.cross(a, b)])

def rr_no_svd(r1, r2):
    return np.vstack([r1, r2, np.cross(r1, r2)])

def rr_UDVt(r1, r2):
    M = np.vstack([r1, r2, np.cross(r1, r2)])
    U, s, Vt = np.linalg.svd(M)
    return U @ np.diag(s) @ Vt

def rr_U_only(r1, r2):
    M = np.vstack([r1, r2, np.cross(r1, r2)])
    return np.linalg.svd(M)[0]

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_least_squares", ls_right_svd, R_), A("check_least_squares", ls_right_qr, R_),
    A("check_least_squares", ls_var_lstsq, V_), A("check_least_squares", ls_var_pinv, V_),
    A("check_least_squares", ls_normal_eq, M_, "solved the normal equations A^T A x = A^T b (squares the condition number)"),
    A("check_least_squares", ls_normal_pinv, M_, "used eq. 15 literally, pinv(A^T A) A^T b, on an ill-conditioned A"),
    A("check_least_squares", ls_lstsq_tuple, M_, "returned numpy's whole lstsq tuple"),
    A("check_least_squares", ls_residual, M_, "returned the residual A x - b instead of x"),
    A("check_least_squares", ls_no_transpose_U, M_, "used Vt instead of V = Vt.T in the pseudo-inverse"),
    A("check_least_squares", ls_times_s, M_, "multiplied by the singular values instead of dividing"),
    A("check_least_squares", ls_float32, M_, "computed in float32 (loses digits)"),
    A("check_plane", pl_right, R_), A("check_plane", pl_right_eig, R_),
    A("check_plane", pl_var_neg, V_), A("check_plane", pl_var_list, V_),
    A("check_plane", pl_column, M_, "took the last column of Vt instead of its last row"),
    A("check_plane", pl_first_row, M_, "took the first row of Vt (largest singular value)"),
    A("check_plane", pl_unit_normal, M_, "scaled to a unit normal (a, b, c) instead of a unit 4-vector"),
    A("check_plane", pl_d_one, M_, "normalised to d = 1 instead of |x| = 1"),
    A("check_plane", pl_centroid_normal, M_, "fitted the plane through the centred points (total least squares) and rescaled, not the unit vector minimising |Ax|"),
    A("check_plane", pl_no_ones, M_, "forgot the column of ones (plane through the origin)"),
    A("check_plane", pl_U_instead, M_, "used svd of A^T and took the first column of U (largest singular value)"),
    A("check_rotation_from_rows", rr_right, R_), A("check_rotation_from_rows", rr_right_polar, R_),
    A("check_rotation_from_rows", rr_var_list, V_),
    A("check_rotation_from_rows", rr_VUt, M_, "returned V U^T (the transpose) instead of U V^T"),
    A("check_rotation_from_rows", rr_columns, M_, "stacked the rows as columns"),
    A("check_rotation_from_rows", rr_cross_order, M_, "third row r2 x r1 instead of r1 x r2 (a reflection)"),
    A("check_rotation_from_rows", rr_gram_schmidt, M_, "used Gram-Schmidt instead of the SVD (not the nearest rotation)"),
    A("check_rotation_from_rows", rr_no_svd, M_, "forgot the SVD step: returned the stacked rows as they are"),
    A("check_rotation_from_rows", rr_UDVt, M_, "kept D: returned U D V^T"),
    A("check_rotation_from_rows", rr_U_only, M_, "returned U alone"),
]
