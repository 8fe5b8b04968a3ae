# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 10 (blind corpus)."""
import numpy as np

def _T(pts, target="rms"):
    pts = np.asarray(pts, float); c = pts.mean(0); d = pts - c
    if target == "rms":
        s = np.sqrt(2) / np.sqrt(np.mean(np.sum(d**2, axis=1)))
    elif target == "mean":
        s = np.sqrt(2) / np.mean(np.linalg.norm(d, axis=1))
    elif target == "rms1":
        s = 1.0 / np.sqrt(np.mean(np.sum(d**2, axis=1)))
    return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1]])

def _dlt(board, image, col=False, plus=False):
    X, Y = np.asarray(board, float).T[:2]; x, y = np.asarray(image, float).T
    o, z = np.ones_like(X), np.zeros_like(X)
    sg = 1 if plus else -1
    ax = np.column_stack([X, Y, o, z, z, z, sg * x * X, sg * x * Y, sg * x])
    ay = np.column_stack([z, z, z, X, Y, o, sg * y * X, sg * y * Y, sg * y])
    A = np.vstack([ax, ay])
    Vt = np.linalg.svd(A)[2]
    return (Vt[:, -1] if col else Vt[-1]).reshape(3, 3)

def _h(board, image, target="rms", undo="right", col=False, plus=False, normalise=True):
    board = np.asarray(board, float)[:, :2]; image = np.asarray(image, float)
    if not normalise:
        return _dlt(board, image, col, plus)
    Tb, Ti = _T(board, target), _T(image, target)
    hb = np.column_stack([board, np.ones(len(board))]) @ Tb.T
    hi = np.column_stack([image, np.ones(len(image))]) @ Ti.T
    Hn = _dlt(hb[:, :2], hi[:, :2], col, plus)
    if undo == "right":
        return np.linalg.inv(Ti) @ Hn @ Tb
    if undo == "swapped":
        return Ti @ Hn @ np.linalg.inv(Tb)
    return Hn

# ---- check_homography ----
def ho_right(board, image):
    return _h(board, image)

def ho_right_ck_T(board, image):
    import calibkit as ck     # the exercise names ck.normalizing_transform as the builder of T
    Tb, Ti = ck.normalizing_transform(board), ck.normalizing_transform(image)
    rows = []
    for (X, Y), (x, y) in zip((np.column_stack([board, np.ones(len(board))]) @ Tb.T)[:, :2],
                              (np.column_stack([image, np.ones(len(image))]) @ Ti.T)[:, :2]):
        rows.append([X, Y, 1, 0, 0, 0, -x * X, -x * Y, -x])
        rows.append([0, 0, 0, X, Y, 1, -y * X, -y * Y, -y])
    Hn = np.linalg.svd(np.array(rows))[2][-1].reshape(3, 3)
    return np.linalg.solve(Ti, Hn @ Tb)

def ho_var_mean(board, image):
    return _h(board, image, target="mean")

def ho_var_scaled(board, image):
    H = _h(board, image)
    return -H / H[2, 2] * 7.0

def ho_no_normalisation(board, image):
    return _h(board, image, normalise=False)

def ho_undo_swapped(board, image):
    return _h(board, image, undo="swapped")

def ho_no_undo(board, image):
    return _h(board, image, undo="none")

def ho_column(board, image):
    return _h(board, image, col=True)

def ho_plus(board, image):
    return _h(board, image, plus=True)

def ho_transposed(board, image):
    return _h(board, image).T

def ho_inverse(board, image):
    return np.linalg.inv(_h(board, image))     # mapped image to board

def ho_h33_lstsq(board, image):
    # inhomogeneous DLT with h33 = 1, normalised
    board = np.asarray(board, float)[:, :2]; image = np.asarray(image, float)
    Tb, Ti = _T(board), _T(image)
    b = (np.column_stack([board, np.ones(len(board))]) @ Tb.T)[:, :2]
    i = (np.column_stack([image, np.ones(len(image))]) @ Ti.T)[:, :2]
    rows, rhs = [], []
    for (X, Y), (x, y) in zip(b, i):
        rows.append([X, Y, 1, 0, 0, 0, -x * X, -x * Y]); rhs.append(x)
        rows.append([0, 0, 0, X, Y, 1, -y * X, -y * Y]); rhs.append(y)
    h = np.append(np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0], 1.0)
    return np.linalg.inv(Ti) @ h.reshape(3, 3) @ Tb

# ---- check_intrinsic_system ----
def _v(H, i, j, sym=True):
    h = np.asarray(H, float)
    hi, hj = h[:, i], h[:, j]
    if sym:
        return np.array([hi[0]*hj[0], hi[0]*hj[1] + hi[1]*hj[0], hi[1]*hj[1],
                         hi[2]*hj[0] + hi[0]*hj[2], hi[2]*hj[1] + hi[1]*hj[2], hi[2]*hj[2]])
    return np.array([hi[0]*hj[0], hi[0]*hj[1], hi[1]*hj[1], hi[0]*hj[2], hi[1]*hj[2], hi[2]*hj[2]])

def is_right(homographies):
    rows = []
    for H in homographies:
        rows += [_v(H, 0, 1), _v(H, 0, 0) - _v(H, 1, 1)]
    return np.array(rows)

def is_right_quadratic(homographies):
    # read the coefficients off h_i^T B h_j with B built from unit vectors of b
    def B_of(e):
        b11, b12, b22, b13, b23, b33 = e
        return np.array([[b11, b12, b13], [b12, b22, b23], [b13, b23, b33]])
    E = [B_of(e) for e in np.eye(6)]
    rows = []
    for H in np.asarray(homographies, float):
        h1, h2 = H[:, 0], H[:, 1]
        rows.append([h1 @ Bk @ h2 for Bk in E])
        rows.append([h1 @ Bk @ h1 - h2 @ Bk @ h2 for Bk in E])
    return np.array(rows)

def is_var_other_sign(homographies):
    rows = []
    for H in homographies:
        rows += [-_v(H, 0, 1), _v(H, 1, 1) - _v(H, 0, 0)]
    return np.array(rows)

def is_rows_of_H(homographies):
    return is_right([np.asarray(H).T for H in homographies])

def is_not_doubled(homographies):
    rows = []
    for H in homographies:
        rows += [_v(H, 0, 1, sym=False), _v(H, 0, 0, sym=False) - _v(H, 1, 1, sym=False)]
    return np.array(rows)

def is_plus(homographies):
    rows = []
    for H in homographies:
        rows += [_v(H, 0, 1), _v(H, 0, 0) + _v(H, 1, 1)]
    return np.array(rows)

def is_blocks(homographies):
    return np.vstack([[_v(H, 0, 1) for H in homographies], [_v(H, 0, 0) - _v(H, 1, 1) for H in homographies]])

def is_b_order(homographies):
    return is_right(homographies)[:, [0, 1, 3, 2, 4, 5]]   # b = (B11, B12, B13, B22, B23, B33)

def is_columns_12(homographies):
    rows = []
    for H in homographies:
        rows += [_v(H, 1, 2), _v(H, 1, 1) - _v(H, 2, 2)]   # 1-based column indices used in Python
    return np.array(rows)

def is_normalised_H(homographies):
    # scaled each H to unit norm first: same system up to a row scale
    rows = []
    for H in homographies:
        H = np.asarray(H, float) / np.linalg.norm(H)
        rows += [_v(H, 0, 1), _v(H, 0, 0) - _v(H, 1, 1)]
    return np.array(rows)

# ---- check_intrinsics_from_b ----
def _zhang(b, typo=False, v0_sign=1, gamma_sign=-1):
    B11, B12, B22, B13, B23, B33 = np.asarray(b, float)
    v0 = v0_sign * (B12 * B13 - B11 * B23) / (B11 * B22 - B12**2)
    lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / (B11 * B22 - B12**2))
    gamma = gamma_sign * B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / (alpha if typo else beta) - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0, beta, v0], [0, 0, 1]])

def ib_right(b):
    return _zhang(b)

def ib_right_cholesky(b):
    B11, B12, B22, B13, B23, B33 = np.asarray(b, float)
    B = np.array([[B11, B12, B13], [B12, B22, B23], [B13, B23, B33]])
    if B11 < 0:
        B = -B
    L = np.linalg.cholesky(B)           # B = L L^T = K^-T K^-1, so K^-1 = L^T
    K = np.linalg.inv(L.T)
    return K / K[2, 2]

def ib_var_list(b):
    return _zhang(b).tolist()

def ib_typo(b):
    return _zhang(b, typo=True)

def ib_cholesky_no_sign(b):
    B11, B12, B22, B13, B23, B33 = np.asarray(b, float)
    B = np.array([[B11, B12, B13], [B12, B22, B23], [B13, B23, B33]])
    L = np.linalg.cholesky(B)
    K = np.linalg.inv(L.T)
    return K / K[2, 2]

def ib_cholesky_L(b):
    B11, B12, B22, B13, B23, B33 = np.asarray(b, float)
    B = np.array([[B11, B12, B13], [B12, B22, B23], [B13, B23, B33]]) * np.sign(B11)
    L = np.linalg.cholesky(B)
    K = np.linalg.inv(L)                 # forgot the transpose
    return K / K[2, 2]

def ib_inverse(b):
    return np.linalg.inv(_zhang(b))

def ib_transposed(b):
    return _zhang(b).T

def ib_gamma_sign(b):
    return _zhang(b, gamma_sign=+1)

def ib_v0_sign(b):
    return _zhang(b, v0_sign=-1)

def ib_not_normalised(b):
    # Cholesky, sign handled, but forgot to divide by K33
    B11, B12, B22, B13, B23, B33 = np.asarray(b, float) * np.sign(b[0])
    B = np.array([[B11, B12, B13], [B12, B22, B23], [B13, B23, B33]])
    return np.linalg.inv(np.linalg.cholesky(B).T)

def ib_var_inplace(b):
    """Right (Cholesky), but flips the sign of the caller's b in place."""
    if b[0] < 0:
        b *= -1
    B11, B12, B22, B13, B23, B33 = b
    B = np.array([[B11, B12, B13], [B12, B22, B23], [B13, B23, B33]])
    K = np.linalg.inv(np.linalg.cholesky(B).T)
    return K / K[2, 2]

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_homography", ho_right, R_), A("check_homography", ho_right_ck_T, R_),
    A("check_homography", ho_var_mean, V_), A("check_homography", ho_var_scaled, V_),
    A("check_homography", ho_no_normalisation, M_, "plain DLT without Hartley's normalisation"),
    A("check_homography", ho_undo_swapped, M_, "undid the normalisation the wrong way: T_img H~ T_board^-1"),
    A("check_homography", ho_no_undo, M_, "forgot to undo the normalisation"),
    A("check_homography", ho_column, M_, "took the last column of Vt instead of the last row"),
    A("check_homography", ho_plus, M_, "+x X ... instead of -x X in the last three columns"),
    A("check_homography", ho_transposed, M_, "reshaped h column by column (returned H^T)"),
    A("check_homography", ho_inverse, M_, "returned the inverse homography (image to board)"),
    A("check_homography", ho_h33_lstsq, M_, "fixed h33 = 1 and solved by least squares instead of the SVD"),
    A("check_intrinsic_system", is_right, R_), A("check_intrinsic_system", is_right_quadratic, R_),
    A("check_intrinsic_system", is_var_other_sign, V_), A("check_intrinsic_system", is_normalised_H, V_),
    A("check_intrinsic_system", is_rows_of_H, M_, "used the rows of H instead of its columns"),
    A("check_intrinsic_system", is_not_doubled, M_, "mixed entries counted once (no symmetric term)"),
    A("check_intrinsic_system", is_plus, M_, "second row v11 + v22 instead of v11 - v22"),
    A("check_intrinsic_system", is_blocks, V_),  # all v12 rows first: the docstring only asks for two rows per view
    A("check_intrinsic_system", is_b_order, M_, "ordered b as (B11, B12, B13, B22, B23, B33)"),
    A("check_intrinsic_system", is_columns_12, M_, "off by one: used columns 2 and 3 of H"),
    A("check_intrinsics_from_b", ib_right, R_), A("check_intrinsics_from_b", ib_right_cholesky, R_),
    A("check_intrinsics_from_b", ib_var_list, V_),
    A("check_intrinsics_from_b", ib_var_inplace, V_),
    A("check_intrinsics_from_b", ib_typo, M_, "copied Zhang's misprint u0 = gamma v0 / alpha (beta is right)"),
    A("check_intrinsics_from_b", ib_cholesky_no_sign, M_, "Cholesky without making b positive definite first"),
    A("check_intrinsics_from_b", ib_cholesky_L, M_, "K = inv(L) instead of inv(L^T)"),
    A("check_intrinsics_from_b", ib_inverse, M_, "returned K^-1"),
    A("check_intrinsics_from_b", ib_transposed, M_, "returned K^T"),
    A("check_intrinsics_from_b", ib_gamma_sign, M_, "gamma = +B12 alpha^2 beta / lambda (sign)"),
    A("check_intrinsics_from_b", ib_v0_sign, M_, "v0 with the wrong sign"),
    A("check_intrinsics_from_b", ib_not_normalised, M_, "forgot to scale K so that K33 = 1"),
]
