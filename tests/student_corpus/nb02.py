# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 02 (blind corpus)."""
import numpy as np

def _A(world, image, center):
    world = np.asarray(world, float); image = np.asarray(image, float)
    x = image[:, 0] - center[0]; y = image[:, 1] - center[1]
    X, Y, Z = world.T
    return np.column_stack([x*X, x*Y, x*Z, x, -y*X, -y*Y, -y*Z, -y])

# ---- check_direct_system ----
def ds_right(world, image, center):
    return _A(world, image, center)

def ds_right_loop(world, image, center):
    rows = []
    for (X, Y, Z), (xi, yi) in zip(world, image):
        x, y = xi - center[0], yi - center[1]
        rows.append([x*X, x*Y, x*Z, x, -y*X, -y*Y, -y*Z, -y])
    return np.array(rows)

def ds_var_broadcast(world, image, center):
    c = np.asarray(image) - np.asarray(center)
    Wh = np.column_stack([world, np.ones(len(world))])
    return np.hstack([c[:, :1] * Wh, -c[:, 1:] * Wh])

def ds_var_float32(world, image, center):
    return _A(world, image, center).astype(np.float32)

def ds_not_centered(world, image, center):
    return _A(world, image, (0.0, 0.0))

def ds_no_minus(world, image, center):
    A = _A(world, image, center); A[:, 4:] *= -1
    return A

def ds_swapped_xy(world, image, center):
    image = np.asarray(image)[:, ::-1]
    return _A(world, image, center[::-1])

def ds_halves_swapped(world, image, center):
    A = _A(world, image, center)
    return np.hstack([A[:, 4:], A[:, :4]])

def ds_negated(world, image, center):
    return -_A(world, image, center)

def ds_one_first(world, image, center):
    A = _A(world, image, center)
    return A[:, [3, 0, 1, 2, 7, 4, 5, 6]]

def ds_center_added(world, image, center):
    image = np.asarray(image, float)
    return _A(world, image + 2 * np.asarray(center), center)   # x = x_im + o_x

def ds_center_swapped(world, image, center):
    return _A(world, image, (center[1], center[0]))

def ds_var_inplace(world, image, center):
    """Right, but centres the caller's image array in place."""
    image -= np.asarray(center)
    X, Y, Z = np.asarray(world, float).T
    x, y = image[:, 0], image[:, 1]
    return np.column_stack([x*X, x*Y, x*Z, x, -y*X, -y*Y, -y*Z, -y])

# ---- check_solve_for_v ----
def sv_right(world, image, center):
    A = _A(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if s[6] / s[0] < 1e-10:
        raise ValueError("sigma_7 is negligible: the solution of A v = 0 is not unique (coplanar points?)")
    return Vt[-1]

def sv_right_eig(world, image, center):
    A = _A(world, image, center)
    s = np.linalg.svd(A, compute_uv=False)
    if len(s) < 7 or s[6] < 1e-10 * s[0]:
        raise ValueError("not unique")
    w, V = np.linalg.eigh(A.T @ A)
    return V[:, 0]

def sv_var_neg_list(world, image, center):
    return (-np.asarray(sv_right(world, image, center))).tolist()

def sv_no_raise(world, image, center):
    return np.linalg.svd(_A(world, image, center))[2][-1]

def sv_abs_threshold(world, image, center):
    A = _A(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if s[6] < 1e-10:
        raise ValueError("not unique")
    return Vt[-1]

def sv_checks_sigma8(world, image, center):
    A = _A(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if s[7] / s[0] < 1e-10:
        raise ValueError("not unique")
    return Vt[-1]

def sv_column(world, image, center):
    A = _A(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if s[6] / s[0] < 1e-10:
        raise ValueError("not unique")
    return Vt[:, -1]

def sv_reduced(world, image, center):
    A = _A(world, image, center)
    _, s, Vt = np.linalg.svd(A, full_matrices=False)
    if len(s) >= 7 and s[6] / s[0] < 1e-10:
        raise ValueError("not unique")
    return Vt[-1]

def sv_scaled_v4(world, image, center):
    v = sv_right(world, image, center)
    return v / v[3]

def sv_not_centered(world, image, center):
    A = _A(world, image, (0, 0))
    _, s, Vt = np.linalg.svd(A)
    if s[6] / s[0] < 1e-10:
        raise ValueError("not unique")
    return Vt[-1]

def sv_returns_none(world, image, center):
    A = _A(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if s[6] / s[0] < 1e-10:
        print("not unique")
        return None
    return Vt[-1]

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_direct_system", ds_right, R_), A("check_direct_system", ds_right_loop, R_),
    A("check_direct_system", ds_var_broadcast, V_), A("check_direct_system", ds_var_float32, V_),
    A("check_direct_system", ds_var_inplace, V_),
    A("check_direct_system", ds_not_centered, M_, "used the pixel coordinates x_im, y_im instead of the centred x_im - o_x"),
    A("check_direct_system", ds_no_minus, M_, "dropped the minus sign of the y terms"),
    A("check_direct_system", ds_swapped_xy, M_, "swapped x and y (used y for the first half)"),
    A("check_direct_system", ds_halves_swapped, M_, "put the -y terms first and the x terms second"),
    A("check_direct_system", ds_negated, M_, "returned -A (signs of both halves flipped)"),
    A("check_direct_system", ds_one_first, M_, "ordered each half 1, X, Y, Z instead of X, Y, Z, 1"),
    A("check_direct_system", ds_center_added, M_, "added the centre instead of subtracting it"),
    A("check_direct_system", ds_center_swapped, M_, "subtracted o_y from x and o_x from y"),
    A("check_solve_for_v", sv_right, R_), A("check_solve_for_v", sv_right_eig, R_),
    A("check_solve_for_v", sv_var_neg_list, V_),
    A("check_solve_for_v", sv_no_raise, M_, "never raises ValueError for coplanar points"),
    A("check_solve_for_v", sv_abs_threshold, M_, "absolute threshold sigma_7 < 1e-10 instead of relative sigma_7/sigma_1"),
    A("check_solve_for_v", sv_checks_sigma8, M_, "tested sigma_8 instead of sigma_7 for uniqueness"),
    A("check_solve_for_v", sv_column, M_, "took the last column of Vt instead of its last row"),
    A("check_solve_for_v", sv_reduced, M_, "used full_matrices=False (fine for N >= 8 but loses the null vector for fewer points)"),
    A("check_solve_for_v", sv_scaled_v4, M_, "scaled v so that v4 = 1 instead of unit length"),
    A("check_solve_for_v", sv_not_centered, M_, "forgot to centre the image coordinates"),
    A("check_solve_for_v", sv_returns_none, M_, "printed a warning and returned None instead of raising ValueError"),
]
