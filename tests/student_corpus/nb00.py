# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 00 (blind corpus)."""
import numpy as np

# ---------- check_project_points ----------
def pp_right_vec(world, fx, fy, ox, oy, R, T):
    P = np.asarray(world) @ np.asarray(R).T + np.asarray(T)
    return np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])

def pp_right_loop(world, fx, fy, ox, oy, R, T):
    out = []
    for Pw in world:
        r = R
        X = r[0][0]*Pw[0] + r[0][1]*Pw[1] + r[0][2]*Pw[2] + T[0]
        Y = r[1][0]*Pw[0] + r[1][1]*Pw[1] + r[1][2]*Pw[2] + T[1]
        Z = r[2][0]*Pw[0] + r[2][1]*Pw[1] + r[2][2]*Pw[2] + T[2]
        out.append([ox - fx*X/Z, oy - fy*Y/Z])
    return np.array(out)

def pp_var_homog(world, fx, fy, ox, oy, R, T):
    K = np.array([[-fx, 0, ox], [0, -fy, oy], [0, 0, 1.0]])
    M = K @ np.column_stack([R, T])
    Ph = np.column_stack([world, np.ones(len(world))])
    p = Ph @ M.T
    return p[:, :2] / p[:, 2:]

def pp_var_float32(world, fx, fy, ox, oy, R, T):
    return pp_right_vec(world, fx, fy, ox, oy, R, T).astype(np.float32)

def pp_var_list(world, fx, fy, ox, oy, R, T):
    return pp_right_vec(world, fx, fy, ox, oy, R, T).tolist()

def pp_plus_f(world, fx, fy, ox, oy, R, T):
    P = world @ R.T + T
    return np.column_stack([ox + fx * P[:, 0] / P[:, 2], oy + fy * P[:, 1] / P[:, 2]])

def pp_R_not_transposed(world, fx, fy, ox, oy, R, T):
    P = world @ R + T
    return np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])

def pp_swap_fx_fy(world, fx, fy, ox, oy, R, T):
    P = world @ R.T + T
    return np.column_stack([ox - fy * P[:, 0] / P[:, 2], oy - fx * P[:, 1] / P[:, 2]])

def pp_forgot_T(world, fx, fy, ox, oy, R, T):
    P = world @ R.T
    return np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])

def pp_no_center(world, fx, fy, ox, oy, R, T):
    P = world @ R.T + T
    return np.column_stack([-fx * P[:, 0] / P[:, 2], -fy * P[:, 1] / P[:, 2]])

def pp_sign_x_only(world, fx, fy, ox, oy, R, T):
    P = world @ R.T + T
    return np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy + fy * P[:, 1] / P[:, 2]])

def pp_swapped_columns(world, fx, fy, ox, oy, R, T):
    P = world @ R.T + T
    return np.column_stack([oy - fy * P[:, 1] / P[:, 2], ox - fx * P[:, 0] / P[:, 2]])

def pp_T_subtracted(world, fx, fy, ox, oy, R, T):
    P = (world - T) @ R.T
    return np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])

# ---------- check_effective_focal_lengths ----------
def fl_right(focal_length, sensor_size, image_size):
    sx = sensor_size[0] / image_size[0]
    sy = sensor_size[1] / image_size[1]
    return focal_length / sx, focal_length / sy

def fl_right_vec(focal_length, sensor_size, image_size):
    return focal_length * np.asarray(image_size, float) / np.asarray(sensor_size, float)

def fl_var_list(focal_length, sensor_size, image_size):
    return [float(focal_length * image_size[0] / sensor_size[0]),
            float(focal_length * image_size[1] / sensor_size[1])]

def fl_swap_image(focal_length, sensor_size, image_size):
    return focal_length * image_size[1] / sensor_size[0], focal_length * image_size[0] / sensor_size[1]

def fl_swap_output(focal_length, sensor_size, image_size):
    fx, fy = fl_right(focal_length, sensor_size, image_size)
    return fy, fx

def fl_pixel_size(focal_length, sensor_size, image_size):
    return sensor_size[0] / image_size[0], sensor_size[1] / image_size[1]

def fl_inverted(focal_length, sensor_size, image_size):
    return focal_length * sensor_size[0] / image_size[0], focal_length * sensor_size[1] / image_size[1]

def fl_same_width(focal_length, sensor_size, image_size):
    s = sensor_size[0] / image_size[0]
    return focal_length / s, focal_length / s

def fl_int_division(focal_length, sensor_size, image_size):
    # integer pixels per mm first
    return focal_length * (image_size[0] // sensor_size[0]), focal_length * (image_size[1] // sensor_size[1])

# ---------- check_rotation_from_angles ----------
def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
def _ry(b):
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
def _rz(g):
    c, s = np.cos(g), np.sin(g)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

def ra_right(alpha, beta, gamma):
    def rx(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    def ry(b):
        c, s = np.cos(b), np.sin(b)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    def rz(g):
        c, s = np.cos(g), np.sin(g)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return rz(gamma) @ ry(beta) @ rx(alpha)

def ra_right_scipy(alpha, beta, gamma):
    from scipy.spatial.transform import Rotation
    return Rotation.from_euler("xyz", [alpha, beta, gamma]).as_matrix()

def ra_right_closed(alpha, beta, gamma):
    ca, sa, cb, sb, cg, sg = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta), np.cos(gamma), np.sin(gamma)
    return np.array([
        [cg*cb, cg*sb*sa - sg*ca, cg*sb*ca + sg*sa],
        [sg*cb, sg*sb*sa + cg*ca, sg*sb*ca - cg*sa],
        [-sb, cb*sa, cb*ca]])

def ra_var_list(alpha, beta, gamma):
    return ra_right(alpha, beta, gamma).tolist()

def ra_wrong_order(alpha, beta, gamma):
    return _rx(alpha) @ _ry(beta) @ _rz(gamma)

def ra_transposed(alpha, beta, gamma):
    return (_rz(gamma) @ _ry(beta) @ _rx(alpha)).T

def ra_degrees(alpha, beta, gamma):
    a, b, g = np.radians([alpha, beta, gamma])
    return _rz(g) @ _ry(b) @ _rx(a)

def ra_ry_sign(alpha, beta, gamma):
    c, s = np.cos(beta), np.sin(beta)
    ry = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    return _rz(gamma) @ ry @ _rx(alpha)

def ra_scipy_intrinsic(alpha, beta, gamma):
    from scipy.spatial.transform import Rotation
    return Rotation.from_euler("XYZ", [alpha, beta, gamma]).as_matrix()

def ra_swap_alpha_gamma(alpha, beta, gamma):
    return _rz(alpha) @ _ry(beta) @ _rx(gamma)

# ---------- check_angles_from_rotation ----------
def ar_right(R):
    R = np.asarray(R)
    beta = np.arcsin(np.clip(-R[2, 0], -1, 1))
    if abs(np.cos(beta)) > 1e-9 and abs(R[2, 0]) < 1 - 1e-12:
        alpha = np.arctan2(R[2, 1], R[2, 2])
        gamma = np.arctan2(R[1, 0], R[0, 0])
    else:
        gamma = 0.0
        if R[2, 0] < 0:   # beta = +90
            alpha = np.arctan2(R[0, 1], R[1, 1])
        else:             # beta = -90
            alpha = np.arctan2(-R[0, 1], R[1, 1])
    return alpha, beta, gamma

def ar_right_atan2beta(R):
    R = np.asarray(R, float)
    cb = np.hypot(R[0, 0], R[1, 0])
    beta = np.arctan2(-R[2, 0], cb)
    if cb > 1e-10:
        return np.arctan2(R[2, 1], R[2, 2]), beta, np.arctan2(R[1, 0], R[0, 0])
    # gimbal lock: R = Rz(g) Ry(+-90) Rx(a), gamma = 0
    # beta=+90: R[0,1] = sin a, R[0,2] = cos a ; beta=-90: R[0,1]=-sin a, R[0,2]=-cos a
    sb = np.sign(-R[2, 0])
    return np.arctan2(sb * R[0, 1], sb * R[0, 2]), beta, 0.0

def ar_var_scipy(R):
    from scipy.spatial.transform import Rotation
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, b, g = Rotation.from_matrix(np.asarray(R)).as_euler("xyz")
    return np.array([a, b, g])

def ar_var_other_branch(R):
    """The second solution (alpha + pi, pi - beta, gamma + pi), wrapped to (-pi, pi]."""
    a, b, g = ar_right(R)
    if abs(abs(b) - np.pi / 2) < 1e-9:
        return a, b, g
    wrap = lambda t: (t + np.pi) % (2 * np.pi) - np.pi
    return wrap(a + np.pi), wrap(np.pi - b), wrap(g + np.pi)

def ar_var_alpha_zero(R):
    """At gimbal lock, alpha = 0 and the combination put into gamma."""
    R = np.asarray(R, float)
    if abs(abs(R[2, 0]) - 1) > 1e-12:
        return ar_right(R)
    if R[2, 0] < 0:        # beta = +90: R = Rz(g) Ry(90) Rx(a) depends on a - g
        a, b, g = ar_right(R)
        return 0.0, b, -a
    a, b, g = ar_right(R)  # beta = -90: depends on a + g
    return 0.0, b, a

def ar_no_gimbal(R):
    R = np.asarray(R)
    beta = np.arcsin(-R[2, 0])
    return np.arctan2(R[2, 1], R[2, 2]), beta, np.arctan2(R[1, 0], R[0, 0])

def ar_gimbal_only_plus(R):
    R = np.asarray(R)
    beta = np.arcsin(np.clip(-R[2, 0], -1, 1))
    if abs(np.cos(beta)) > 1e-9:
        return np.arctan2(R[2, 1], R[2, 2]), beta, np.arctan2(R[1, 0], R[0, 0])
    return np.arctan2(R[0, 1], R[1, 1]), beta, 0.0   # same formula for both locks

def ar_atan2_swapped(R):
    R = np.asarray(R)
    beta = np.arcsin(np.clip(-R[2, 0], -1, 1))
    if abs(np.cos(beta)) > 1e-9:
        return np.arctan2(R[2, 2], R[2, 1]), beta, np.arctan2(R[0, 0], R[1, 0])
    return ar_right(R)

def ar_beta_sign(R):
    R = np.asarray(R)
    beta = np.arcsin(np.clip(R[2, 0], -1, 1))
    if abs(np.cos(beta)) > 1e-9:
        return np.arctan2(R[2, 1], R[2, 2]), beta, np.arctan2(R[1, 0], R[0, 0])
    return ar_right(R)

def ar_degrees(R):
    return tuple(np.degrees(ar_right(R)))

def ar_arctan_not_2(R):
    R = np.asarray(R)
    beta = np.arcsin(np.clip(-R[2, 0], -1, 1))
    if abs(np.cos(beta)) > 1e-9:
        return np.arctan(R[2, 1] / R[2, 2]), beta, np.arctan(R[1, 0] / R[0, 0])
    return ar_right(R)

def ar_transposed_input(R):
    return ar_right(np.asarray(R).T)

# ---------- check_cube_points ----------
def cp_right(size, squares, margin):
    sq = (size - 2 * margin) / squares
    c = margin + sq * np.arange(1, squares)
    a, b = np.meshgrid(c, c)
    a, b = a.ravel(), b.ravel()
    z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

def cp_right_loop(size, squares, margin):
    sq = (size - 2.0 * margin) / squares
    pts = []
    for i in range(1, squares):
        for j in range(1, squares):
            pts.append([0.0, margin + i * sq, margin + j * sq])
            pts.append([margin + i * sq, 0.0, margin + j * sq])
    return np.array(pts)

def cp_var_list(size, squares, margin):
    return cp_right(size, squares, margin).tolist()

def cp_all_corners(size, squares, margin):
    sq = (size - 2 * margin) / squares
    c = margin + sq * np.arange(0, squares + 1)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

def cp_square_no_margin(size, squares, margin):
    sq = size / squares
    c = margin + sq * np.arange(1, squares)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

def cp_one_margin(size, squares, margin):
    sq = (size - margin) / squares
    c = margin + sq * np.arange(1, squares)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

def cp_no_margin_offset(size, squares, margin):
    sq = (size - 2 * margin) / squares
    c = sq * np.arange(1, squares)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

def cp_one_face(size, squares, margin):
    sq = (size - 2 * margin) / squares
    c = margin + sq * np.arange(1, squares)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.column_stack([z, a, b])

def cp_wrong_face(size, squares, margin):
    sq = (size - 2 * margin) / squares
    c = margin + sq * np.arange(1, squares)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, b, z])])  # Z_w = 0 instead of Y_w = 0

def cp_off_by_one(size, squares, margin):
    sq = (size - 2 * margin) / squares
    c = margin + sq * np.arange(1, squares + 1)   # includes the outer edge
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

def cp_squares_as_corners(size, squares, margin):
    # treats `squares` as the number of inner corners per side
    sq = (size - 2 * margin) / (squares + 1)
    c = margin + sq * np.arange(1, squares + 1)
    a, b = np.meshgrid(c, c); a, b = a.ravel(), b.ravel(); z = np.zeros_like(a)
    return np.vstack([np.column_stack([z, a, b]), np.column_stack([a, z, b])])

R_, V_, M_ = "right", "variant", "mistake"
ANSWERS = [
    dict(exercise="check_project_points", name="pp_right_vec", kind=R_, func=pp_right_vec),
    dict(exercise="check_project_points", name="pp_right_loop", kind=R_, func=pp_right_loop),
    dict(exercise="check_project_points", name="pp_var_homog", kind=V_, func=pp_var_homog),
    dict(exercise="check_project_points", name="pp_var_float32", kind=V_, func=pp_var_float32),
    dict(exercise="check_project_points", name="pp_var_list", kind=V_, func=pp_var_list),
    dict(exercise="check_project_points", name="pp_plus_f", kind=M_, mistake="used +f (OpenCV's sign) instead of the chapter's -f", func=pp_plus_f),
    dict(exercise="check_project_points", name="pp_R_not_transposed", kind=M_, mistake="multiplied world @ R instead of world @ R.T (used R transposed)", func=pp_R_not_transposed),
    dict(exercise="check_project_points", name="pp_swap_fx_fy", kind=M_, mistake="used f_y for x and f_x for y", func=pp_swap_fx_fy),
    dict(exercise="check_project_points", name="pp_forgot_T", kind=M_, mistake="forgot the translation T", func=pp_forgot_T),
    dict(exercise="check_project_points", name="pp_no_center", kind=M_, mistake="forgot to add the image centre (o_x, o_y)", func=pp_no_center),
    dict(exercise="check_project_points", name="pp_sign_x_only", kind=M_, mistake="put the minus sign on x only, +f_y on y", func=pp_sign_x_only),
    dict(exercise="check_project_points", name="pp_swapped_columns", kind=M_, mistake="returned (y, x) instead of (x, y)", func=pp_swapped_columns),
    dict(exercise="check_project_points", name="pp_T_subtracted", kind=M_, mistake="used P = R (P_w - T) instead of R P_w + T", func=pp_T_subtracted),

    dict(exercise="check_effective_focal_lengths", name="fl_right", kind=R_, func=fl_right),
    dict(exercise="check_effective_focal_lengths", name="fl_right_vec", kind=R_, func=fl_right_vec),
    dict(exercise="check_effective_focal_lengths", name="fl_var_list", kind=V_, func=fl_var_list),
    dict(exercise="check_effective_focal_lengths", name="fl_swap_image", kind=M_, mistake="divided the sensor width by the number of rows (image size swapped)", func=fl_swap_image),
    dict(exercise="check_effective_focal_lengths", name="fl_swap_output", kind=M_, mistake="returned (f_y, f_x) instead of (f_x, f_y)", func=fl_swap_output),
    dict(exercise="check_effective_focal_lengths", name="fl_pixel_size", kind=M_, mistake="returned the pixel size s_x, s_y instead of f/s", func=fl_pixel_size),
    dict(exercise="check_effective_focal_lengths", name="fl_inverted", kind=M_, mistake="multiplied f by the pixel size instead of dividing", func=fl_inverted),
    dict(exercise="check_effective_focal_lengths", name="fl_same_width", kind=M_, mistake="assumed square pixels (used s_x for both axes)", func=fl_same_width),
    dict(exercise="check_effective_focal_lengths", name="fl_int_division", kind=M_, mistake="used integer division for pixels per mm", func=fl_int_division),

    dict(exercise="check_rotation_from_angles", name="ra_right", kind=R_, func=ra_right),
    dict(exercise="check_rotation_from_angles", name="ra_right_closed", kind=R_, func=ra_right_closed),
    dict(exercise="check_rotation_from_angles", name="ra_right_scipy", kind=V_, func=ra_right_scipy),
    dict(exercise="check_rotation_from_angles", name="ra_var_list", kind=V_, func=ra_var_list),
    dict(exercise="check_rotation_from_angles", name="ra_wrong_order", kind=M_, mistake="multiplied in the wrong order Rx Ry Rz", func=ra_wrong_order),
    dict(exercise="check_rotation_from_angles", name="ra_transposed", kind=M_, mistake="returned the transpose of R", func=ra_transposed),
    dict(exercise="check_rotation_from_angles", name="ra_degrees", kind=M_, mistake="converted the angles from degrees although they are radians", func=ra_degrees),
    dict(exercise="check_rotation_from_angles", name="ra_ry_sign", kind=M_, mistake="wrong sign of sin in R_y (the sines swapped)", func=ra_ry_sign),
    dict(exercise="check_rotation_from_angles", name="ra_scipy_intrinsic", kind=M_, mistake="used scipy's intrinsic 'XYZ' instead of extrinsic 'xyz'", func=ra_scipy_intrinsic),
    dict(exercise="check_rotation_from_angles", name="ra_swap_alpha_gamma", kind=M_, mistake="swapped alpha and gamma (alpha about Z)", func=ra_swap_alpha_gamma),

    dict(exercise="check_angles_from_rotation", name="ar_right", kind=R_, func=ar_right),
    dict(exercise="check_angles_from_rotation", name="ar_right_atan2beta", kind=R_, func=ar_right_atan2beta),
    dict(exercise="check_angles_from_rotation", name="ar_var_scipy", kind=V_, func=ar_var_scipy),
    dict(exercise="check_angles_from_rotation", name="ar_var_other_branch", kind=V_, func=ar_var_other_branch),
    dict(exercise="check_angles_from_rotation", name="ar_var_alpha_zero", kind=V_, func=ar_var_alpha_zero),
    dict(exercise="check_angles_from_rotation", name="ar_no_gimbal", kind=M_, mistake="no gimbal-lock case: divides by cos(beta) = 0", func=ar_no_gimbal),
    dict(exercise="check_angles_from_rotation", name="ar_gimbal_only_plus", kind=M_, mistake="handled the lock at beta = +90 but used the same formula at beta = -90", func=ar_gimbal_only_plus),
    dict(exercise="check_angles_from_rotation", name="ar_atan2_swapped", kind=M_, mistake="wrong argument order in arctan2 (x, y)", func=ar_atan2_swapped),
    dict(exercise="check_angles_from_rotation", name="ar_beta_sign", kind=M_, mistake="beta = arcsin(r31) instead of arcsin(-r31)", func=ar_beta_sign),
    dict(exercise="check_angles_from_rotation", name="ar_degrees", kind=M_, mistake="returned degrees instead of radians", func=ar_degrees),
    dict(exercise="check_angles_from_rotation", name="ar_arctan_not_2", kind=M_, mistake="used arctan(y/x) instead of arctan2 (loses the quadrant)", func=ar_arctan_not_2),
    dict(exercise="check_angles_from_rotation", name="ar_transposed_input", kind=M_, mistake="read the entries of R transposed (rows for columns)", func=ar_transposed_input),

    dict(exercise="check_cube_points", name="cp_right", kind=R_, func=cp_right),
    dict(exercise="check_cube_points", name="cp_right_loop", kind=R_, func=cp_right_loop),
    dict(exercise="check_cube_points", name="cp_var_list", kind=V_, func=cp_var_list),
    dict(exercise="check_cube_points", name="cp_all_corners", kind=M_, mistake="included the board's outer corners, not only the inner ones", func=cp_all_corners),
    dict(exercise="check_cube_points", name="cp_square_no_margin", kind=M_, mistake="square size = size/squares, forgot to subtract the margins", func=cp_square_no_margin),
    dict(exercise="check_cube_points", name="cp_one_margin", kind=M_, mistake="subtracted the margin only once from the size", func=cp_one_margin),
    dict(exercise="check_cube_points", name="cp_no_margin_offset", kind=M_, mistake="forgot to start the board margin mm in from the edge", func=cp_no_margin_offset),
    dict(exercise="check_cube_points", name="cp_one_face", kind=M_, mistake="returned only the X_w = 0 board", func=cp_one_face),
    dict(exercise="check_cube_points", name="cp_wrong_face", kind=M_, mistake="put the second board on Z_w = 0 instead of Y_w = 0", func=cp_wrong_face),
    dict(exercise="check_cube_points", name="cp_off_by_one", kind=M_, mistake="off by one: range(1, squares+1) includes the far edge", func=cp_off_by_one),
    dict(exercise="check_cube_points", name="cp_squares_as_corners", kind=M_, mistake="read `squares` as the number of inner corners per side", func=cp_squares_as_corners),
]
