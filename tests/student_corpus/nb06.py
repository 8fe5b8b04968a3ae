# ruff: noqa  (the corpus author's file, kept as written)
"""Student answers for notebook 06 (blind corpus). ck.calibrate_projection and
ck.parameter_errors are the helpers the exercise text says to use."""
import numpy as np
import calibkit as ck

def _errors(camera, worlds, images, parameter, calibrate=None, sign=1):
    calibrate = calibrate or ck.calibrate_projection
    e = []
    for w, im in zip(worlds, images):
        e.append(sign * ck.parameter_errors(calibrate(w, im), camera)[parameter])
    return np.array(e, float)

def es_right(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    bias = e.mean()
    return float(bias), float(np.sqrt(np.mean((e - bias) ** 2))), float(np.sqrt(np.mean(e ** 2)))

def es_right_np(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    b, s = np.mean(e), np.std(e)
    return b, s, np.hypot(b, s)          # RMSE^2 = bias^2 + spread^2

def es_var_list(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    return [e.mean(), e.std(), np.sqrt((e ** 2).mean())]

def es_ddof1(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    return e.mean(), e.std(ddof=1), np.sqrt(np.mean(e ** 2))

def es_truth_minus(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter, sign=-1)
    return e.mean(), e.std(), np.sqrt(np.mean(e ** 2))

def es_mse(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    return e.mean(), e.std(), np.mean(e ** 2)

def es_abs_bias(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    return np.mean(np.abs(e)), e.std(), np.sqrt(np.mean(e ** 2))

def es_direct(camera, worlds, images, parameter):
    cal = lambda w, im: ck.calibrate_direct(w, im, camera.center)
    e = _errors(camera, worlds, images, parameter, calibrate=cal)
    return e.mean(), e.std(), np.sqrt(np.mean(e ** 2))

def es_raw_system(camera, worlds, images, parameter):
    cal = lambda w, im: ck.calibrate_projection(w, im, normalize=False)
    e = _errors(camera, worlds, images, parameter, calibrate=cal)
    return e.mean(), e.std(), np.sqrt(np.mean(e ** 2))

def es_wrong_order(camera, worlds, images, parameter):
    b, s, r = es_right(camera, worlds, images, parameter)
    return b, r, s

def es_rmse_sum(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    return e.mean(), e.std(), e.mean() + e.std()

def es_relative(camera, worlds, images, parameter):
    e = _errors(camera, worlds, images, parameter)
    truth = getattr(camera, parameter) if hasattr(camera, parameter) else 1.0
    try:
        truth = float(truth)
    except TypeError:
        truth = 1.0
    e = e / truth
    return e.mean(), e.std(), np.sqrt(np.mean(e ** 2))

def es_world_true(camera, worlds, images, parameter):
    # calibrated with the first (noisy) world for every image copy: "the cube is the same"
    e = []
    for im in images:
        e.append(ck.parameter_errors(ck.calibrate_projection(worlds[0], im), camera)[parameter])
    e = np.array(e)
    return e.mean(), e.std(), np.sqrt(np.mean(e ** 2))

R_, V_, M_ = "right", "variant", "mistake"
def A(ex, f, kind, mistake=""):
    return dict(exercise=ex, name=f.__name__, kind=kind, mistake=mistake, func=f)
E = "check_rms_error"
ANSWERS = [
    A(E, es_right, R_), A(E, es_right_np, R_), A(E, es_var_list, V_),
    A(E, es_ddof1, M_, "used 1/(K-1) (ddof=1) in the spread instead of 1/K"),
    A(E, es_truth_minus, M_, "error as truth minus estimate (bias has the wrong sign)"),
    A(E, es_mse, M_, "returned the mean squared error, forgot the square root"),
    A(E, es_abs_bias, M_, "bias as the mean of |e| instead of the mean of e"),
    A(E, es_direct, M_, "calibrated with the direct method instead of the projection matrix method"),
    A(E, es_raw_system, M_, "used calibrate_projection(normalize=False), the raw system"),
    A(E, es_wrong_order, M_, "returned (bias, rmse, spread) in the wrong order"),
    A(E, es_rmse_sum, M_, "RMSE as bias + spread instead of sqrt(bias^2 + spread^2)"),
    A(E, es_relative, M_, "returned relative errors (divided by the true value)"),
    A(E, es_world_true, M_, "used the first world copy for every trial"),
]
