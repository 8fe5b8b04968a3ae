# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 03 (blind corpus)."""
import numpy as np

# ---- check_scale ----
def sc_right(v):
    v = np.asarray(v, float)
    g = np.linalg.norm(v[:3])
    return g, np.linalg.norm(v[4:7]) / g

def sc_right_sqrt(v):
    g = np.sqrt(v[0]**2 + v[1]**2 + v[2]**2)
    a = np.sqrt(v[4]**2 + v[5]**2 + v[6]**2) / g
    return float(g), float(a)

def sc_var_array(v):
    return np.array(sc_right(v), dtype=np.float32)

def sc_inverted_alpha(v):
    g, a = sc_right(v)
    return g, 1 / a

def sc_one_based(v):
    v = np.asarray(v, float)
    g = np.linalg.norm(v[1:4])
    return g, np.linalg.norm(v[5:8]) / g

def sc_includes_T(v):
    v = np.asarray(v, float)
    g = np.linalg.norm(v[:4])
    return g, np.linalg.norm(v[4:]) / g

def sc_signed_gamma(v):
    g, a = sc_right(v)
    return g * np.sign(v[0]), a

def sc_squared(v):
    v = np.asarray(v, float)
    g = np.sum(v[:3] ** 2)
    return g, np.sum(v[4:7] ** 2) / g

def sc_no_division(v):
    v = np.asarray(v, float)
    return np.linalg.norm(v[:3]), np.linalg.norm(v[4:7])

def sc_halves(v):
    v = np.asarray(v, float)
    g = np.linalg.norm(v[4:7])
    return g, np.linalg.norm(v[:3]) / g  # thought v5..v7 is R2

def sc_order_swapped(v):
    g, a = sc_right(v)
    return a, g

# ---- check_sign ----
def sg_right(world, image, center, R1, Tx):
    xp = np.asarray(image)[:, 0] - center[0]
    X = np.asarray(world) @ R1 + Tx
    opposite = np.sum(np.sign(X) != np.sign(xp))
    return 1 if opposite > len(xp) / 2 else -1

def sg_right_product(world, image, center, R1, Tx):
    xp = image[:, 0] - center[0]
    X = world @ R1 + Tx
    return -1 if np.sum(np.sign(xp * X)) > 0 else 1

def sg_var_weighted(world, image, center, R1, Tx):
    xp = image[:, 0] - center[0]
    X = world @ R1 + Tx
    return int(-np.sign(np.sum(xp * X)))

def sg_one_point(world, image, center, R1, Tx):
    xp = image[0, 0] - center[0]
    X = world[0] @ R1 + Tx
    return 1 if np.sign(X) != np.sign(xp) else -1

def sg_smallest_point(world, image, center, R1, Tx):
    # student picks the point closest to the centre "because it is the most stable"
    xp = image[:, 0] - center[0]
    i = np.argmin(np.abs(xp))
    return 1 if np.sign(world[i] @ R1 + Tx) != np.sign(xp[i]) else -1

def sg_same_sign(world, image, center, R1, Tx):
    xp = image[:, 0] - center[0]
    X = world @ R1 + Tx
    return 1 if np.sum(np.sign(X) == np.sign(xp)) > len(xp) / 2 else -1

def sg_no_center(world, image, center, R1, Tx):
    xp = image[:, 0]
    X = world @ R1 + Tx
    return 1 if np.sum(np.sign(X) != np.sign(xp)) > len(xp) / 2 else -1

def sg_y_coordinate(world, image, center, R1, Tx):
    xp = image[:, 1] - center[1]
    X = world @ R1 + Tx
    return 1 if np.sum(np.sign(X) != np.sign(xp)) > len(xp) / 2 else -1

def sg_forgot_Tx(world, image, center, R1, Tx):
    xp = image[:, 0] - center[0]
    X = world @ R1
    return 1 if np.sum(np.sign(X) != np.sign(xp)) > len(xp) / 2 else -1

def sg_returns_bool(world, image, center, R1, Tx):
    xp = image[:, 0] - center[0]
    X = world @ R1 + Tx
    return np.sum(np.sign(X) != np.sign(xp)) > len(xp) / 2

# ---- check_tz_fx ----
def tf_right(world, image, center, R, Tx):
    R = np.asarray(R); xp = image[:, 0] - center[0]
    A = np.column_stack([xp, world @ R[0] + Tx])
    b = -xp * (world @ R[2])
    Tz, fx = np.linalg.lstsq(A, b, rcond=None)[0]
    return float(Tz), float(fx)

def tf_right_svd(world, image, center, R, Tx):
    xp = image[:, 0] - center[0]
    A = np.column_stack([xp, world @ R[0] + Tx])
    b = -xp * (world @ R[2])
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    sol = Vt.T @ (U.T @ b / s)
    return sol[0], sol[1]

def tf_var_array(world, image, center, R, Tx):
    return np.array(tf_right(world, image, center, R, Tx))

def tf_swapped_order(world, image, center, R, Tx):
    Tz, fx = tf_right(world, image, center, R, Tx)
    return fx, Tz

def tf_plus_sign(world, image, center, R, Tx):
    xp = image[:, 0] - center[0]
    A = np.column_stack([xp, world @ R[0] + Tx])
    b = xp * (world @ R[2])
    return tuple(np.linalg.lstsq(A, b, rcond=None)[0])

def tf_two_points(world, image, center, R, Tx):
    xp = image[:2, 0] - center[0]
    A = np.column_stack([xp, world[:2] @ R[0] + Tx])
    b = -xp * (world[:2] @ R[2])
    return tuple(np.linalg.solve(A, b))

def tf_no_center(world, image, center, R, Tx):
    xp = image[:, 0]
    A = np.column_stack([xp, world @ R[0] + Tx])
    b = -xp * (world @ R[2])
    return tuple(np.linalg.lstsq(A, b, rcond=None)[0])

def tf_column_R(world, image, center, R, Tx):
    R = np.asarray(R); xp = image[:, 0] - center[0]
    A = np.column_stack([xp, world @ R[:, 0] + Tx])
    b = -xp * (world @ R[:, 2])
    return tuple(np.linalg.lstsq(A, b, rcond=None)[0])

def tf_forgot_Tx(world, image, center, R, Tx):
    xp = image[:, 0] - center[0]
    A = np.column_stack([xp, world @ R[0]])
    b = -xp * (world @ R[2])
    return tuple(np.linalg.lstsq(A, b, rcond=None)[0])

def tf_abs_fx(world, image, center, R, Tx):
    xp = image[:, 0] - center[0]
    A = np.column_stack([xp, world @ R[0] + Tx])
    b = xp * (world @ R[2])      # OpenCV sign, then "fix" the sign of f
    Tz, fx = np.linalg.lstsq(A, b, rcond=None)[0]
    return Tz, abs(fx)

# ---- check_calibrate_direct ----
def _direct(world, image, center, sign_rule="vote", orth=True, alpha_inv=False, fy_mult=False,
            flip_R2=True, sign_xy=False, third="cross", tz_sign=1):
    world = np.asarray(world, float); image = np.asarray(image, float)
    x = image[:, 0] - center[0]; y = image[:, 1] - center[1]
    X, Y, Z = world.T
    A = np.column_stack([x*X, x*Y, x*Z, x, -y*X, -y*Y, -y*Z, -y])
    v = np.linalg.svd(A)[2][-1]
    g = np.linalg.norm(v[:3]); a = np.linalg.norm(v[4:7]) / g
    if alpha_inv:
        a = 1 / a
    R2 = v[:3] / g; Ty = v[3] / g
    R1 = v[4:7] / (g * a); Tx = v[7] / (g * a)
    Xc = world @ R1 + Tx
    if sign_rule == "vote":
        votes = np.sum(np.sign(Xc) != np.sign(x))
        if sign_xy:
            votes += np.sum(np.sign(world @ R2 + Ty) != np.sign(y))
            s = 1 if votes > len(x) else -1
        else:
            s = 1 if votes > len(x) / 2 else -1
    elif sign_rule == "one":
        s = 1 if np.sign(Xc[0]) != np.sign(x[0]) else -1
    else:
        s = 1
    R1, Tx = s * R1, s * Tx
    if flip_R2:
        R2, Ty = s * R2, s * Ty
    R3 = np.cross(R1, R2) if third == "cross" else np.cross(R2, R1)
    Rh = np.vstack([R1, R2, R3])
    if orth:
        U, _, Vt = np.linalg.svd(Rh); Rh = U @ Vt
    R1, R3 = Rh[0], Rh[2]
    M = np.column_stack([x, world @ R1 + Tx])
    b = -x * (world @ R3)
    Tz, fx = np.linalg.lstsq(M, b, rcond=None)[0]
    if sign_rule == "tz":
        if Tz < 0:   # "T_z must be positive": flip everything
            Rh = Rh * np.array([[-1], [-1], [1]]); Tx, Ty = -Tx, -Ty
            M = np.column_stack([x, world @ Rh[0] + Tx]); b = -x * (world @ Rh[2])
            Tz, fx = np.linalg.lstsq(M, b, rcond=None)[0]
    fy = fx * a if fy_mult else fx / a
    return fx, fy, Rh, np.array([Tx, Ty, Tz])

def cd_right(world, image, center):
    return _direct(world, image, center)

def cd_right_xy_vote(world, image, center):
    return _direct(world, image, center, sign_xy=True)

def cd_var_list(world, image, center):
    fx, fy, R, T = _direct(world, image, center)
    return float(fx), float(fy), R.tolist(), list(T)

def cd_sign_tz(world, image, center):
    return _direct(world, image, center, sign_rule="tz")

def cd_one_point(world, image, center):
    return _direct(world, image, center, sign_rule="one")

def cd_alpha_inverted(world, image, center):
    return _direct(world, image, center, alpha_inv=True)

def cd_fy_times_alpha(world, image, center):
    return _direct(world, image, center, fy_mult=True)

def cd_no_orthogonalise(world, image, center):
    return _direct(world, image, center, orth=False)

def cd_forgot_flip_R2(world, image, center):
    return _direct(world, image, center, flip_R2=False)

def cd_no_sign(world, image, center):
    return _direct(world, image, center, sign_rule="none")

def cd_cross_order(world, image, center):
    return _direct(world, image, center, third="cross21")

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_scale", sc_right, R_), A("check_scale", sc_right_sqrt, R_), A("check_scale", sc_var_array, V_),
    A("check_scale", sc_inverted_alpha, M_, "returned 1/alpha = f_y/f_x"),
    A("check_scale", sc_one_based, M_, "off by one: used v[1:4] and v[5:8] (chapter's 1-based indices)"),
    A("check_scale", sc_includes_T, M_, "included the translation entries v4 and v8 in the norms"),
    A("check_scale", sc_signed_gamma, M_, "returned a signed gamma instead of |gamma|"),
    A("check_scale", sc_squared, M_, "used squared norms (forgot the square root)"),
    A("check_scale", sc_no_division, M_, "returned |gamma| alpha (did not divide by |gamma|)"),
    A("check_scale", sc_halves, M_, "took the two halves the wrong way round (v5..v7 as R2)"),
    A("check_scale", sc_order_swapped, M_, "returned (alpha, |gamma|) instead of (|gamma|, alpha)"),
    A("check_sign", sg_right, R_), A("check_sign", sg_right_product, R_), A("check_sign", sg_var_weighted, V_),
    A("check_sign", sg_one_point, M_, "decided the sign from one point (the first) instead of a vote"),
    A("check_sign", sg_smallest_point, M_, "decided from the point nearest the centre column"),
    A("check_sign", sg_same_sign, M_, "required the same sign of X and x' (inverted test)"),
    A("check_sign", sg_no_center, M_, "used x_im instead of x' = x_im - o_x"),
    A("check_sign", sg_y_coordinate, M_, "compared X with y' instead of x'"),
    A("check_sign", sg_forgot_Tx, M_, "forgot T_x in X = R1.P_w + T_x"),
    A("check_sign", sg_returns_bool, M_, "returned True/False instead of +1/-1"),
    A("check_tz_fx", tf_right, R_), A("check_tz_fx", tf_right_svd, R_), A("check_tz_fx", tf_var_array, V_),
    A("check_tz_fx", tf_swapped_order, M_, "returned (f_x, T_z) in the wrong order"),
    A("check_tz_fx", tf_plus_sign, M_, "right-hand side +x'(R3.P) instead of -x'(R3.P) (OpenCV's sign)"),
    A("check_tz_fx", tf_two_points, M_, "solved with two points only"),
    A("check_tz_fx", tf_no_center, M_, "used x_im instead of x' = x_im - o_x"),
    A("check_tz_fx", tf_column_R, M_, "used columns of R instead of rows"),
    A("check_tz_fx", tf_forgot_Tx, M_, "forgot T_x in (R1.P + T_x)"),
    A("check_tz_fx", tf_abs_fx, M_, "used the +x' sign and took |f_x| to make it positive"),
    A("check_calibrate_direct", cd_right, R_), A("check_calibrate_direct", cd_right_xy_vote, R_),
    A("check_calibrate_direct", cd_var_list, V_),
    A("check_calibrate_direct", cd_sign_tz, M_, "decided s by requiring T_z > 0"),
    A("check_calibrate_direct", cd_one_point, M_, "decided s from one point only"),
    A("check_calibrate_direct", cd_alpha_inverted, M_, "alpha the wrong way up (f_y/f_x)"),
    A("check_calibrate_direct", cd_fy_times_alpha, M_, "f_y = f_x * alpha instead of f_x / alpha"),
    A("check_calibrate_direct", cd_no_orthogonalise, M_, "skipped the orthogonalisation U V^T of R"),
    A("check_calibrate_direct", cd_forgot_flip_R2, M_, "applied s to R1, T_x but forgot R2, T_y"),
    A("check_calibrate_direct", cd_no_sign, M_, "never determined s (always s = +1)"),
    A("check_calibrate_direct", cd_cross_order, M_, "R3 = R2 x R1 (reflection)"),
]
