# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 09 (blind corpus)."""
import numpy as np

# ---- check_parabola_peak ----
def pp_right(f_minus, f_zero, f_plus):
    a = (f_minus + f_plus) / 2 - f_zero
    b = (f_plus - f_minus) / 2
    if a == 0:
        return 0.0
    return float(-b / (2 * a))

def pp_right_solve(f_minus, f_zero, f_plus):
    A = np.array([[1.0, -1, 1], [0, 0, 1], [1, 1, 1]])
    a, b, c = np.linalg.solve(A, [f_minus, f_zero, f_plus])
    return 0.0 if abs(a) < 1e-12 * max(1.0, abs(f_zero)) else -b / (2 * a)

def pp_var_np(f_minus, f_zero, f_plus):
    d = f_minus - 2 * f_zero + f_plus
    return np.float64(0.0) if d == 0 else np.float64(0.5 * (f_minus - f_plus) / d)

def pp_sign(f_minus, f_zero, f_plus):
    d = f_minus - 2 * f_zero + f_plus
    return 0.0 if d == 0 else 0.5 * (f_plus - f_minus) / d

def pp_no_half(f_minus, f_zero, f_plus):
    d = f_minus - 2 * f_zero + f_plus
    return 0.0 if d == 0 else (f_minus - f_plus) / d

def pp_no_line_check(f_minus, f_zero, f_plus):
    with np.errstate(all="ignore"):
        d = np.float64(f_minus - 2 * f_zero + f_plus)
        return float(0.5 * (f_minus - f_plus) / d)

def pp_equal_only(f_minus, f_zero, f_plus):
    if f_minus == f_zero == f_plus:
        return 0.0
    with np.errstate(all="ignore"):
        return float(0.5 * (f_minus - f_plus) / np.float64(f_minus - 2 * f_zero + f_plus))

def pp_denominator_sign(f_minus, f_zero, f_plus):
    d = 2 * f_zero - f_minus - f_plus
    return 0.0 if d == 0 else 0.5 * (f_minus - f_plus) / d

def pp_absolute(f_minus, f_zero, f_plus):
    return 1.0 + pp_right(f_minus, f_zero, f_plus)   # position counted from the first sample

def pp_b_wrong(f_minus, f_zero, f_plus):
    a = (f_minus + f_plus) / 2 - f_zero
    b = f_plus - f_zero                              # forward difference for the slope
    return 0.0 if a == 0 else -b / (2 * a)

def pp_clipped_int(f_minus, f_zero, f_plus):
    return round(pp_right(f_minus, f_zero, f_plus))

# ---- check_match ----
def _dist(predicted, detections):
    p = np.asarray(predicted, float); d = np.asarray(detections, float).reshape(-1, 2)
    return np.hypot(p[:, None, 0] - d[None, :, 0], p[:, None, 1] - d[None, :, 1])

def ma_right(predicted, detections, radius):
    D = _dist(predicted, detections)
    inside = D <= radius
    only = inside.sum(axis=1) == 1
    j = np.where(only, inside.argmax(axis=1), -1)
    pairs = [(i, j[i]) for i in range(len(j)) if j[i] >= 0 and np.sum(j == j[i]) == 1]
    return np.array(pairs, dtype=int).reshape(-1, 2)

def ma_right_loops(predicted, detections, radius):
    cand = {}
    for i, p in enumerate(predicted):
        near = [k for k, d in enumerate(detections) if np.hypot(*(np.asarray(d) - p)) <= radius]
        if len(near) == 1:
            cand[i] = near[0]
    used = {}
    for i, k in cand.items():
        used[k] = used.get(k, 0) + 1
    out = [[i, k] for i, k in cand.items() if used[k] == 1]
    return np.array(out, dtype=np.int64).reshape(-1, 2)

def ma_var_list(predicted, detections, radius):
    return [tuple(map(int, r)) for r in ma_right(predicted, detections, radius)] or np.zeros((0, 2), int)

def ma_strict(predicted, detections, radius):
    D = _dist(predicted, detections); inside = D < radius
    only = inside.sum(axis=1) == 1; j = np.where(only, inside.argmax(axis=1), -1)
    pairs = [(i, j[i]) for i in range(len(j)) if j[i] >= 0 and np.sum(j == j[i]) == 1]
    return np.array(pairs, dtype=int).reshape(-1, 2)

def ma_nearest(predicted, detections, radius):
    D = _dist(predicted, detections)
    j = D.argmin(axis=1); ok = D[np.arange(len(D)), j] <= radius
    pairs = [(i, j[i]) for i in range(len(j)) if ok[i] and np.sum((j == j[i]) & ok) == 1]
    return np.array(pairs, dtype=int).reshape(-1, 2)

def ma_no_exclusive(predicted, detections, radius):
    D = _dist(predicted, detections); inside = D <= radius
    only = inside.sum(axis=1) == 1
    pairs = [(i, inside[i].argmax()) for i in range(len(D)) if only[i]]
    return np.array(pairs, dtype=int).reshape(-1, 2)

def ma_keep_first(predicted, detections, radius):
    D = _dist(predicted, detections); inside = D <= radius
    only = inside.sum(axis=1) == 1; taken = set(); pairs = []
    for i in range(len(D)):
        if only[i]:
            j = inside[i].argmax()
            if j not in taken:
                pairs.append((i, j)); taken.add(j)
    return np.array(pairs, dtype=int).reshape(-1, 2)

def ma_empty_flat(predicted, detections, radius):
    r = ma_right(predicted, detections, radius)
    return r if len(r) else np.array([], dtype=int)

def ma_swapped(predicted, detections, radius):
    return ma_right(predicted, detections, radius)[:, ::-1]

def ma_squared(predicted, detections, radius):
    D = _dist(predicted, detections) ** 2; inside = D <= radius   # compared d^2 with r
    only = inside.sum(axis=1) == 1; j = np.where(only, inside.argmax(axis=1), -1)
    pairs = [(i, j[i]) for i in range(len(j)) if j[i] >= 0 and np.sum(j == j[i]) == 1]
    return np.array(pairs, dtype=int).reshape(-1, 2)

def ma_float(predicted, detections, radius):
    return ma_right(predicted, detections, radius).astype(float)

def ma_exclusive_any(predicted, detections, radius):
    # leaves j out if any other control point has j within its radius (not only as its only one)
    D = _dist(predicted, detections); inside = D <= radius
    only = inside.sum(axis=1) == 1
    pairs = [(i, inside[i].argmax()) for i in range(len(D))
             if only[i] and inside[:, inside[i].argmax()].sum() == 1]
    return np.array(pairs, dtype=int).reshape(-1, 2)

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
ANSWERS = [
    A("check_parabola_peak", pp_right, R_), A("check_parabola_peak", pp_right_solve, R_), A("check_parabola_peak", pp_var_np, V_),
    A("check_parabola_peak", pp_sign, M_, "sign of the offset flipped ((f+ - f-) in the numerator)"),
    A("check_parabola_peak", pp_no_half, M_, "forgot the factor 1/2"),
    A("check_parabola_peak", pp_no_line_check, M_, "no check for samples on a line (divides by zero)"),
    A("check_parabola_peak", pp_equal_only, M_, "returned 0 only for three equal samples, not for any line"),
    A("check_parabola_peak", pp_denominator_sign, M_, "denominator 2 f0 - f- - f+ (sign)"),
    A("check_parabola_peak", pp_absolute, M_, "returned the position from the first sample (1 + delta)"),
    A("check_parabola_peak", pp_b_wrong, M_, "slope b from a one-sided difference f+ - f0"),
    A("check_parabola_peak", pp_clipped_int, M_, "rounded the offset to an integer"),
    A("check_match", ma_right, R_), A("check_match", ma_right_loops, R_), A("check_match", ma_var_list, V_),
    A("check_match", ma_strict, M_, "used distance < radius instead of <= radius"),
    A("check_match", ma_nearest, M_, "took the nearest detection within the radius even if there are several"),
    A("check_match", ma_no_exclusive, M_, "did not drop detections claimed by two control points"),
    A("check_match", ma_keep_first, M_, "kept the first control point that claims a shared detection"),
    A("check_match", ma_empty_flat, M_, "returned shape (0,) instead of (0, 2) when nothing matches"),
    A("check_match", ma_swapped, M_, "rows (detection, control point) instead of (control point, detection)"),
    A("check_match", ma_squared, M_, "compared the squared distance with the radius"),
    A("check_match", ma_float, M_, "returned a float array instead of int"),
    A("check_match", ma_exclusive_any, M_, "dropped a detection that lies within another point's radius even when it is not that point's only one"),
]
