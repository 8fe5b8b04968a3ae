# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 04 (blind corpus)."""
import numpy as np

def _lines(segments, normalise=True):
    s = np.asarray(segments, float)
    p = np.column_stack([s[:, 0], np.ones(len(s))])
    q = np.column_stack([s[:, 1], np.ones(len(s))])
    L = np.cross(p, q)
    if normalise:
        L = L / np.linalg.norm(L[:, :2], axis=1, keepdims=True)
    return L

# ---- check_vanishing_point ----
def vp_right(segments):
    v = np.linalg.svd(_lines(segments))[2][-1]
    return v[:2] / v[2]

def vp_right_loop_lstsq(segments):
    rows, rhs = [], []
    for (p, q) in segments:
        a, b = q[1] - p[1], p[0] - q[0]          # normal of the line
        n = np.hypot(a, b)
        rows.append([a / n, b / n]); rhs.append((a * p[0] + b * p[1]) / n)
    return np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]

def vp_var_centred(segments):
    s = np.asarray(segments, float)
    pts = s.reshape(-1, 2); c = pts.mean(0); sc = np.sqrt(2) / np.mean(np.linalg.norm(pts - c, axis=1))
    v = vp_right((s - c) * sc)
    return v / sc + c

def vp_var_centred_only(segments):
    s = np.asarray(segments, float)
    c = s.reshape(-1, 2).mean(0)
    return vp_right(s - c) + c

def vp_var_list(segments):
    return vp_right(segments).tolist()

def vp_unnormalised(segments):
    v = np.linalg.svd(_lines(segments, normalise=False))[2][-1]
    return v[:2] / v[2]

def vp_full_normalised(segments):
    L = _lines(segments, False); L = L / np.linalg.norm(L, axis=1, keepdims=True)
    v = np.linalg.svd(L)[2][-1]
    return v[:2] / v[2]

def vp_homogeneous(segments):
    return np.linalg.svd(_lines(segments))[2][-1]

def vp_column(segments):
    v = np.linalg.svd(_lines(segments))[2][:, -1]
    return v[:2] / v[2]

def vp_two_lines(segments):
    L = _lines(segments)
    v = np.cross(L[0], L[1])
    return v[:2] / v[2]

def vp_mean_pairwise(segments):
    L = _lines(segments); pts = []
    for i in range(len(L)):
        for j in range(i + 1, len(L)):
            v = np.cross(L[i], L[j]); pts.append(v[:2] / v[2])
    return np.mean(pts, axis=0)

def vp_first_row(segments):
    v = np.linalg.svd(_lines(segments))[2][0]
    return v[:2] / v[2]

def vp_swapped_xy(segments):
    return vp_right(segments)[::-1]

# ---- check_orthocenter ----
def oc_right(v1, v2, v3):
    v1, v2, v3 = (np.asarray(v, float) for v in (v1, v2, v3))
    A = np.array([v2 - v3, v1 - v3])
    b = np.array([v1 @ (v2 - v3), v2 @ (v1 - v3)])
    return np.linalg.solve(A, b)

def oc_right_formula(v1, v2, v3):
    # h = v1 + v2 + v3 - 2 * circumcentre
    (ax, ay), (bx, by), (cx, cy) = v1, v2, v3
    d = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
    ux = ((ax*ax + ay*ay) * (by - cy) + (bx*bx + by*by) * (cy - ay) + (cx*cx + cy*cy) * (ay - by)) / d
    uy = ((ax*ax + ay*ay) * (cx - bx) + (bx*bx + by*by) * (ax - cx) + (cx*cx + cy*cy) * (bx - ax)) / d
    return np.array([ax + bx + cx - 2 * ux, ay + by + cy - 2 * uy])

def oc_var_lstsq3(v1, v2, v3):
    v1, v2, v3 = (np.asarray(v, float) for v in (v1, v2, v3))
    A = np.array([v2 - v3, v1 - v3, v1 - v2])
    b = np.array([v1 @ (v2 - v3), v2 @ (v1 - v3), v3 @ (v1 - v2)])
    return np.linalg.lstsq(A, b, rcond=None)[0]

def oc_centroid(v1, v2, v3):
    return (np.asarray(v1) + np.asarray(v2) + np.asarray(v3)) / 3

def oc_circumcentre(v1, v2, v3):
    return (np.asarray(v1) + v2 + v3 - oc_right_formula(v1, v2, v3)) / 2

def oc_wrong_rhs(v1, v2, v3):
    v1, v2, v3 = (np.asarray(v, float) for v in (v1, v2, v3))
    A = np.array([v2 - v3, v1 - v3])
    b = np.array([v1 @ (v2 - v3), v1 @ (v1 - v3)])   # used v1 in the second equation
    return np.linalg.solve(A, b)

def oc_perpendicular_to_own(v1, v2, v3):
    v1, v2, v3 = (np.asarray(v, float) for v in (v1, v2, v3))
    A = np.array([v1 - v2, v2 - v3])   # altitude through v1 taken perpendicular to v1 - v2
    b = np.array([v1 @ (v1 - v2), v2 @ (v2 - v3)])
    return np.linalg.solve(A, b)

def oc_transposed(v1, v2, v3):
    v1, v2, v3 = (np.asarray(v, float) for v in (v1, v2, v3))
    A = np.array([v2 - v3, v1 - v3]).T
    b = np.array([v1 @ (v2 - v3), v2 @ (v1 - v3)])
    return np.linalg.solve(A, b)

def oc_sign_rhs(v1, v2, v3):
    v1, v2, v3 = (np.asarray(v, float) for v in (v1, v2, v3))
    A = np.array([v2 - v3, v1 - v3])
    b = -np.array([v1 @ (v2 - v3), v2 @ (v1 - v3)])
    return np.linalg.solve(A, b)

# ---- check_center ----
def _oc(v1, v2, v3):
    return oc_right(v1, v2, v3)

def ce_right(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, aspect_ratio])
    h = _oc(np.asarray(v1) * s, np.asarray(v2) * s, np.asarray(v3) * s)
    return h / s

def ce_right_ck(v1, v2, v3, aspect_ratio):
    import calibkit as ck   # the exercise allows ck.orthocenter for the middle step
    v = np.array([v1, v2, v3], float); v[:, 1] *= aspect_ratio
    h = ck.orthocenter(*v)
    return np.array([h[0], h[1] / aspect_ratio])

def ce_var_tuple(v1, v2, v3, aspect_ratio):
    h = ce_right(v1, v2, v3, aspect_ratio)
    return float(h[0]), float(h[1])

def ce_divide_first(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, 1.0 / aspect_ratio])
    return _oc(np.asarray(v1) * s, np.asarray(v2) * s, np.asarray(v3) * s) / s

def ce_no_scale_back(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, aspect_ratio])
    return _oc(np.asarray(v1) * s, np.asarray(v2) * s, np.asarray(v3) * s)

def ce_scale_x(v1, v2, v3, aspect_ratio):
    s = np.array([aspect_ratio, 1.0])
    return _oc(np.asarray(v1) * s, np.asarray(v2) * s, np.asarray(v3) * s) / s

def ce_ignore_alpha(v1, v2, v3, aspect_ratio):
    return _oc(v1, v2, v3)

def ce_scale_back_twice(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, aspect_ratio])
    return _oc(np.asarray(v1) * s, np.asarray(v2) * s, np.asarray(v3) * s) / s ** 2

def ce_scale_both(v1, v2, v3, aspect_ratio):
    return _oc(np.asarray(v1) * aspect_ratio, np.asarray(v2) * aspect_ratio, np.asarray(v3) * aspect_ratio) / aspect_ratio

def ce_var_inplace(v1, v2, v3, aspect_ratio):
    """Right, but scales the caller's vanishing points in place."""
    for v in (v1, v2, v3):
        v[1] *= aspect_ratio
    h = _oc(v1, v2, v3)
    return np.array([h[0], h[1] / aspect_ratio])

# ---- check_refinement ----
def _refine(world, image, vps, a, center_fn=ce_right, max_iter=200, tol_c=1e-6, tol_a=1e-10,
            alpha_from=None, fixed=None, return_first=False, update_first=False):
    import calibkit as ck
    c_old = None
    for it in range(max_iter if fixed is None else fixed):
        c = np.asarray(center_fn(*vps, a), float)
        fit = ck.calibrate_direct(world, image, c)
        a_new = fit.camera.aspect_ratio if alpha_from is None else alpha_from(fit)
        if return_first:
            return c, a_new
        done = c_old is not None and np.linalg.norm(c - c_old) < tol_c and abs(a_new - a) < tol_a
        c_old, a = c, a_new
        if done:
            break
    return c, a

def rf_right(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio)

def rf_right_while(world, image, vanishing_points, aspect_ratio):
    import calibkit as ck
    a = aspect_ratio
    c = np.asarray(ck.image_center_from_vanishing_points(*vanishing_points, aspect_ratio=a))
    while True:
        a_new = ck.calibrate_direct(world, image, c).camera.aspect_ratio
        c_new = np.asarray(ck.image_center_from_vanishing_points(*vanishing_points, aspect_ratio=a_new))
        if np.linalg.norm(c_new - c) < 1e-6 and abs(a_new - a) < 1e-10:
            return c_new, a_new
        c, a = c_new, a_new

def rf_var_tuple(world, image, vanishing_points, aspect_ratio):
    c, a = _refine(world, image, vanishing_points, aspect_ratio)
    return tuple(c), float(a)

def rf_one_round(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio, return_first=True)

def rf_fy_over_fx(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio,
                   alpha_from=lambda f: f.camera.fy / f.camera.fx)

def rf_fixed_3(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio, fixed=3)

def rf_loose_tol(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio, tol_c=1.0, tol_a=1e-2)

def rf_no_aspect_center(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio, center_fn=ce_ignore_alpha)

def rf_returns_start_alpha(world, image, vanishing_points, aspect_ratio):
    c, a = _refine(world, image, vanishing_points, aspect_ratio)
    return c, aspect_ratio

def rf_center_divide(world, image, vanishing_points, aspect_ratio):
    return _refine(world, image, vanishing_points, aspect_ratio, center_fn=ce_divide_first)

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_vanishing_point", vp_right, R_), A("check_vanishing_point", vp_right_loop_lstsq, R_),
    A("check_vanishing_point", vp_var_centred, V_), A("check_vanishing_point", vp_var_list, V_),
    A("check_vanishing_point", vp_var_centred_only, V_),
    A("check_vanishing_point", vp_unnormalised, M_, "did not scale the lines so (l1, l2) has unit length"),
    A("check_vanishing_point", vp_full_normalised, M_, "normalised the whole 3-vector l instead of (l1, l2)"),
    A("check_vanishing_point", vp_homogeneous, M_, "returned the homogeneous 3-vector, not divided by its third entry"),
    A("check_vanishing_point", vp_column, M_, "took the last column of Vt instead of the last row"),
    A("check_vanishing_point", vp_two_lines, M_, "intersected only the first two lines"),
    A("check_vanishing_point", vp_mean_pairwise, M_, "averaged the pairwise intersections instead of least squares"),
    A("check_vanishing_point", vp_first_row, M_, "took the first row of Vt (largest singular value)"),
    A("check_vanishing_point", vp_swapped_xy, M_, "returned (y, x)"),
    A("check_orthocenter", oc_right, R_), A("check_orthocenter", oc_right_formula, R_),
    A("check_orthocenter", oc_var_lstsq3, V_),
    A("check_orthocenter", oc_centroid, M_, "returned the centroid instead of the orthocenter"),
    A("check_orthocenter", oc_circumcentre, M_, "returned the circumcentre"),
    A("check_orthocenter", oc_wrong_rhs, M_, "wrong right-hand side: used v1 in the second altitude's equation"),
    A("check_orthocenter", oc_perpendicular_to_own, M_, "made the altitude perpendicular to an adjacent side instead of the opposite one"),
    A("check_orthocenter", oc_transposed, M_, "transposed the 2x2 matrix (directions as columns)"),
    A("check_orthocenter", oc_sign_rhs, M_, "sign error on the right-hand side"),
    A("check_center", ce_right, R_), A("check_center", ce_right_ck, R_), A("check_center", ce_var_tuple, V_),
    A("check_center", ce_var_inplace, V_),
    A("check_center", ce_divide_first, M_, "divided y by alpha first and multiplied back (the wrong way round)"),
    A("check_center", ce_no_scale_back, M_, "forgot to divide the orthocenter's y by alpha"),
    A("check_center", ce_scale_x, M_, "scaled x by alpha instead of y"),
    A("check_center", ce_ignore_alpha, M_, "ignored the aspect ratio"),
    A("check_center", ce_scale_back_twice, M_, "divided y by alpha^2 when scaling back"),
    A("check_center", ce_scale_both, M_, "scaled both coordinates by alpha"),
    A("check_refinement", rf_right, R_), A("check_refinement", rf_right_while, R_), A("check_refinement", rf_var_tuple, V_),
    A("check_refinement", rf_one_round, M_, "did one round only, no loop"),
    A("check_refinement", rf_fy_over_fx, M_, "took alpha = f_y/f_x from the direct method"),
    A("check_refinement", rf_fixed_3, M_, "ran a fixed 3 rounds instead of to convergence"),
    A("check_refinement", rf_loose_tol, M_, "stopped with loose tolerances (1 px, 1e-2)"),
    A("check_refinement", rf_no_aspect_center, M_, "took the plain orthocenter without the aspect ratio"),
    A("check_refinement", rf_returns_start_alpha, M_, "returned the starting alpha instead of the last one"),
    A("check_refinement", rf_center_divide, M_, "centre step divides y by alpha first (wrong direction)"),
]
