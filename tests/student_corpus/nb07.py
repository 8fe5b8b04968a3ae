# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 07 (blind corpus)."""
import numpy as np
from scipy.spatial.transform import Rotation

def _pred(params, R0, world, rot="rotvec_left", plus=False):
    p = np.asarray(params, float)
    fx, fy, ox, oy = p[:4]; w = p[4:7]; T = p[7:10]
    if rot == "rotvec_left":
        R = Rotation.from_rotvec(w).as_matrix() @ R0
    elif rot == "rotvec_right":
        R = R0 @ Rotation.from_rotvec(w).as_matrix()
    elif rot == "euler":
        R = Rotation.from_euler("xyz", w).as_matrix() @ R0
    elif rot == "degrees":
        R = Rotation.from_rotvec(w, degrees=True).as_matrix() @ R0
    elif rot == "first_order":
        W = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        R = (np.eye(3) + W) @ R0
    P = np.asarray(world, float) @ R.T + T
    sgn = 1 if plus else -1
    return np.column_stack([ox + sgn * fx * P[:, 0] / P[:, 2], oy + sgn * fy * P[:, 1] / P[:, 2]])

# ---- check_residuals ----
def rs_right(params, R0, world, image):
    return (_pred(params, R0, world) - image).ravel()

def rs_right_rodrigues(params, R0, world, image):
    p = np.asarray(params, float); w = p[4:7]; th = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    E = np.eye(3) if th == 0 else np.eye(3) + np.sin(th) / th * K + (1 - np.cos(th)) / th**2 * K @ K
    R = E @ R0
    out = []
    for Pw, (x, y) in zip(world, image):
        X, Y, Z = R @ Pw + p[7:10]
        out += [p[2] - p[0] * X / Z - x, p[3] - p[1] * Y / Z - y]
    return np.array(out)

def rs_var_expm(params, R0, world, image):
    from scipy.linalg import expm
    p = np.asarray(params, float); w = p[4:7]
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    R = expm(K) @ R0
    P = world @ R.T + p[7:10]
    pred = np.column_stack([p[2] - p[0] * P[:, 0] / P[:, 2], p[3] - p[1] * P[:, 1] / P[:, 2]])
    return (pred - image).reshape(-1)

def rs_measured_minus(params, R0, world, image):
    return (image - _pred(params, R0, world)).ravel()

def rs_right_mult(params, R0, world, image):
    return (_pred(params, R0, world, rot="rotvec_right") - image).ravel()

def rs_euler(params, R0, world, image):
    return (_pred(params, R0, world, rot="euler") - image).ravel()

def rs_degrees(params, R0, world, image):
    return (_pred(params, R0, world, rot="degrees") - image).ravel()

def rs_first_order(params, R0, world, image):
    return (_pred(params, R0, world, rot="first_order") - image).ravel()

def rs_blocks(params, R0, world, image):
    return (_pred(params, R0, world) - image).T.ravel()     # all x first, then all y

def rs_plus_f(params, R0, world, image):
    return (_pred(params, R0, world, plus=True) - image).ravel()

def rs_2d(params, R0, world, image):
    return _pred(params, R0, world) - image

def rs_ignores_R0(params, R0, world, image):
    return (_pred(params, np.eye(3), world) - image).ravel()

def rs_var_inplace(params, R0, world, image):
    """Right, but turns the caller's image into the residual in place."""
    image -= _pred(params, R0, world)
    image *= -1
    return image.ravel()

# ---- check_jacobian_row ----
def _jr(camera, point, rot="q_cross_g", fx_sign=-1, dox=1.0, z_power=2, order="w_then_T"):
    R, T = np.asarray(camera.R), np.asarray(camera.T)
    q = R @ np.asarray(point, float)
    X, Y, Z = q + T
    fx = camera.fx
    g = np.array([-fx / Z, 0.0, fx * X / Z ** z_power])
    if rot == "q_cross_g":
        dw = np.cross(q, g)
    elif rot == "g_cross_q":
        dw = np.cross(g, q)
    elif rot == "P_cross_g":
        dw = np.cross(q + T, g)
    elif rot == "Pw_cross_g":
        dw = np.cross(np.asarray(point, float), g)
    head = [fx_sign * X / Z, 0.0, dox, 0.0]
    return np.array(head + (list(dw) + list(g) if order == "w_then_T" else list(g) + list(dw)))

def jr_right(camera, point):
    return _jr(camera, point)

def jr_right_numeric(camera, point):
    # central differences on eq. (1), a valid way to get the row
    p0 = np.array([camera.fx, camera.fy, camera.ox, camera.oy, 0, 0, 0, *camera.T], float)
    def xim(p):
        R = Rotation.from_rotvec(p[4:7]).as_matrix() @ camera.R
        X, Y, Z = R @ point + p[7:10]
        return p[2] - p[0] * X / Z
    row = np.empty(10)
    for j in range(10):
        h = 1e-6 * max(1.0, abs(p0[j])); e = np.zeros(10); e[j] = h
        row[j] = (xim(p0 + e) - xim(p0 - e)) / (2 * h)
    return row

def jr_var_skew(camera, point):
    R, T = np.asarray(camera.R), np.asarray(camera.T)
    q = R @ point; X, Y, Z = q + T
    g = np.array([-camera.fx / Z, 0.0, camera.fx * X / Z**2])
    Q = np.array([[0, -q[2], q[1]], [q[2], 0, -q[0]], [-q[1], q[0], 0]])
    return np.concatenate([[-X / Z, 0, 1, 0], g @ (-Q), g]).tolist()

def jr_g_cross_q(camera, point):
    return _jr(camera, point, rot="g_cross_q")

def jr_P_cross(camera, point):
    return _jr(camera, point, rot="P_cross_g")

def jr_world_cross(camera, point):
    return _jr(camera, point, rot="Pw_cross_g")

def jr_plus_fx(camera, point):
    return _jr(camera, point, fx_sign=+1)

def jr_dox_zero(camera, point):
    return _jr(camera, point, dox=0.0)

def jr_z_power1(camera, point):
    return _jr(camera, point, z_power=1)

def jr_T_before_w(camera, point):
    return _jr(camera, point, order="T_then_w")

def jr_opencv_sign(camera, point):
    r = _jr(camera, point)
    r[[0]] *= -1; r[4:] *= -1
    return r

# ---- check_reading ----
def re_right(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    g = np.array([1 / Tz, -fx / Tz**2])
    C = S[np.ix_([0, 9], [0, 9])]
    return float(np.sqrt(g @ C @ g)), float(C[0, 1] / np.sqrt(C[0, 0] * C[1, 1]))

def re_right_full_grad(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    g = np.zeros(len(S)); g[0] = 1 / Tz; g[9] = -fx / Tz**2
    sd = np.sqrt(np.diag(S))
    return np.sqrt(g @ S @ g), S[0, 9] / (sd[0] * sd[9])

def re_var_array(matrix, fx, Tz):
    return np.array(re_right(matrix, fx, Tz))

def re_last_index(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    g = np.array([1 / Tz, -fx / Tz**2]); C = S[np.ix_([0, -1], [0, -1])]
    return np.sqrt(g @ C @ g), C[0, 1] / np.sqrt(C[0, 0] * C[1, 1])

def re_no_cov(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    var = S[0, 0] / Tz**2 + fx**2 * S[9, 9] / Tz**4
    return np.sqrt(var), S[0, 9] / np.sqrt(S[0, 0] * S[9, 9])

def re_variance(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    g = np.array([1 / Tz, -fx / Tz**2]); C = S[np.ix_([0, 9], [0, 9])]
    return g @ C @ g, C[0, 1] / np.sqrt(C[0, 0] * C[1, 1])

def re_grad_sign(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    g = np.array([1 / Tz, fx / Tz**2]); C = S[np.ix_([0, 9], [0, 9])]
    return np.sqrt(g @ C @ g), C[0, 1] / np.sqrt(C[0, 0] * C[1, 1])

def re_corr_no_sqrt(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    se, _ = re_right(S, fx, Tz)
    return se, S[0, 9] / (S[0, 0] * S[9, 9])

def re_relative(matrix, fx, Tz):
    se, c = re_right(matrix, fx, Tz)
    return se / (fx / Tz), c

def re_one_based(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    i, j = 0, 8   # counted Tz as the 9th entry
    g = np.array([1 / Tz, -fx / Tz**2]); C = S[np.ix_([i, j], [i, j])]
    return np.sqrt(g @ C @ g), C[0, 1] / np.sqrt(C[0, 0] * C[1, 1])

def re_grad_wrong(matrix, fx, Tz):
    S = np.asarray(matrix, float)
    g = np.array([1 / Tz, -1 / Tz**2]); C = S[np.ix_([0, 9], [0, 9])]   # forgot the fx in d/dTz
    return np.sqrt(g @ C @ g), C[0, 1] / np.sqrt(C[0, 0] * C[1, 1])

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_residuals", rs_right, R_), A("check_residuals", rs_right_rodrigues, R_), A("check_residuals", rs_var_expm, V_),
    A("check_residuals", rs_var_inplace, V_),
    A("check_residuals", rs_measured_minus, M_, "returned measured minus predicted (calibkit's convention), not predicted minus measured"),
    A("check_residuals", rs_right_mult, M_, "R = R0 exp([w]x) (turn on the wrong side)"),
    A("check_residuals", rs_euler, M_, "read w as Euler angles instead of a rotation vector"),
    A("check_residuals", rs_degrees, M_, "treated w as degrees"),
    A("check_residuals", rs_first_order, M_, "used the first-order I + [w]x instead of the exponential"),
    A("check_residuals", rs_blocks, M_, "stacked all x residuals first, then all y (not interleaved)"),
    A("check_residuals", rs_plus_f, M_, "projected with +f (OpenCV's sign)"),
    A("check_residuals", rs_2d, M_, "returned an (N, 2) array instead of the flat (2N,) vector"),
    A("check_residuals", rs_ignores_R0, M_, "forgot R0: used R = exp([w]x) alone"),
    A("check_jacobian_row", jr_right, R_), A("check_jacobian_row", jr_right_numeric, R_), A("check_jacobian_row", jr_var_skew, V_),
    A("check_jacobian_row", jr_g_cross_q, M_, "rotation part as g x q instead of q x g (sign flipped)"),
    A("check_jacobian_row", jr_P_cross, M_, "used P = R P_w + T instead of q = R P_w in the cross product"),
    A("check_jacobian_row", jr_world_cross, M_, "used the world point P_w instead of q = R P_w"),
    A("check_jacobian_row", jr_plus_fx, M_, "d x/d f_x = +X/Z (lost the minus sign)"),
    A("check_jacobian_row", jr_dox_zero, M_, "d x/d o_x = 0 instead of 1"),
    A("check_jacobian_row", jr_z_power1, M_, "d x/d Z = f_x X / Z instead of f_x X / Z^2"),
    A("check_jacobian_row", jr_T_before_w, M_, "put the T derivatives before the w derivatives"),
    A("check_jacobian_row", jr_opencv_sign, M_, "derived with OpenCV's +f (all pose and f derivatives have the opposite sign)"),
    A("check_reading", re_right, R_), A("check_reading", re_right_full_grad, R_), A("check_reading", re_var_array, V_),
    A("check_reading", re_last_index, M_, "took T_z as the last entry (matrix[-1]); wrong when k1, k2 follow"),
    A("check_reading", re_no_cov, M_, "forgot the covariance term of f_x and T_z in the variance"),
    A("check_reading", re_variance, M_, "returned the variance, not the standard error"),
    A("check_reading", re_grad_sign, M_, "d(fx/Tz)/dTz = +fx/Tz^2 (sign)"),
    A("check_reading", re_corr_no_sqrt, M_, "correlation without the square root: S09/(S00 S99)"),
    A("check_reading", re_relative, M_, "returned the relative standard error"),
    A("check_reading", re_one_based, M_, "counted T_z as index 8 (off by one)"),
    A("check_reading", re_grad_wrong, M_, "forgot the factor f_x in the derivative by T_z"),
]
