"""Tests of the exercise checks of notebook 07 (calibkit.tooling.exercises.nb07): right, wrong,
convention-confused and unattempted answers get the expected points and messages."""

import numpy as np
from grading import both, run
from scipy.spatial.transform import Rotation

from calibkit.tooling.exercises import nb07


def exp(w):
    return Rotation.from_rotvec(w).as_matrix()


# ------------------------------------------------------------------------- the residuals


def predicted(params, R0, world, sign=-1.0, left=True, degrees=False):
    p = np.asarray(params, float)
    w = np.radians(p[4:7]) if degrees else p[4:7]
    R = exp(w) @ R0 if left else R0 @ exp(w)
    P = world @ R.T + p[7:10]
    return np.column_stack([p[2] + sign * p[0] * P[:, 0] / P[:, 2],
                            p[3] + sign * p[1] * P[:, 1] / P[:, 2]])


def residuals_right(params, R0, world, image):
    return (predicted(params, R0, world) - image).ravel()


def test_residuals_right_answer(capsys):
    score, out = run(nb07.check_residuals, residuals_right, capsys)
    assert score == 2.0 and "Score: 2 / 2" in out
    score, out = run(nb07.check_residuals, residuals_right, capsys, hidden=True)
    assert score == 2.0 and "(hidden tests)" in out


def test_residuals_sign_shape_order_and_conventions(capsys):
    cases = {
        lambda p, R0, w, im: (im - predicted(p, R0, w)).ravel():
            "the residual here is predicted minus measured",
        lambda p, R0, w, im: predicted(p, R0, w) - im: "use .ravel() on the (N, 2) array",
        lambda p, R0, w, im: (predicted(p, R0, w) - im).T.ravel(): "all x first, then all y",
        lambda p, R0, w, im: (predicted(p, R0, w, sign=1.0) - im).ravel():
            "this is OpenCV's x = o_x + f_x X/Z",
        lambda p, R0, w, im: (predicted(p, R0, w, left=False) - im).ravel():
            "not R0 exp([w]x)",
    }
    for student, message in cases.items():
        score, out = run(nb07.check_residuals, student, capsys)
        assert score < 2.0, message
        assert message in out, out


def test_rotation_side_and_degrees_earn_nothing(capsys):
    """No case has w = 0, where the side of the turn and its unit do not matter."""
    for kwargs, message in (({"left": False}, "not R0 exp([w]x)"),
                            ({"degrees": True}, "w was read as degrees")):
        def student(p, R0, w, im, kwargs=kwargs):
            return (predicted(p, R0, w, **kwargs) - im).ravel()

        visible, hidden, out = both(nb07.check_residuals, student, capsys)
        assert (visible, hidden) == (0.0, 0.0) and message in out


def test_residuals_unattempted_and_broken(capsys):
    def todo(*args):
        raise NotImplementedError()

    score, out = run(nb07.check_residuals, todo, capsys)
    assert score == 0.0 and "not attempted yet" in out
    score, out = run(nb07.check_residuals, lambda *a: None, capsys)
    assert score == 0.0 and "returned None" in out
    score, out = run(nb07.check_residuals, lambda *a: 1 / 0, capsys)
    assert score == 0.0 and "ZeroDivisionError" in out


# --------------------------------------------------------------------- the Jacobian row


def row_right(camera, point):
    q = camera.R @ point
    X, Y, Z = q + camera.T
    dP = np.array([-camera.fx / Z, 0.0, camera.fx * X / Z**2])
    return np.concatenate([[-X / Z, 0.0, 1.0, 0.0], np.cross(q, dP), dP])


def test_jacobian_row_right_answer(capsys):
    score, out = run(nb07.check_jacobian_row, row_right, capsys)
    assert score == 2.0, out
    assert run(nb07.check_jacobian_row, row_right, capsys, hidden=True)[0] == 2.0


def test_jacobian_row_mistakes(capsys):
    def opencv(camera, point):
        r = row_right(camera, point)
        r[[0, 4, 5, 6, 7, 8, 9]] *= -1
        return r

    def rotation_sign(camera, point):
        r = row_right(camera, point)
        r[4:7] *= -1
        return r

    def with_T(camera, point):
        r = row_right(camera, point)
        r[4:7] = np.cross(camera.R @ point + camera.T, r[7:10])
        return r

    def y_row(camera, point):
        q = camera.R @ point
        X, Y, Z = q + camera.T
        dP = np.array([0.0, -camera.fy / Z, camera.fy * Y / Z**2])
        return np.concatenate([[0.0, -Y / Z, 0.0, 1.0], np.cross(q, dP), dP])

    def wrong_fx(camera, point):
        r = row_right(camera, point)
        r[0] = 0.0
        return r

    for student, message in [(opencv, "that is OpenCV's x = o_x + f_x X/Z"),
                             (rotation_sign, "the rotation entries have the wrong sign"),
                             (with_T, "T does not turn"),
                             (y_row, "this is the row of y_im"),
                             (wrong_fx, "wrong entries: fx")]:
        score, out = run(nb07.check_jacobian_row, student, capsys)
        assert score == 0.0, (message, out)
        assert message in out, out
    score, out = run(nb07.check_jacobian_row, lambda c, p: row_right(c, p)[:7], capsys)
    assert score == 0.0 and "expected shape (10,)" in out


# ----------------------------------------------- reading a covariance: f_x / T_z


def ratio_right(matrix, fx, Tz):
    C = np.asarray(matrix)
    g = np.array([1 / Tz, -fx / Tz**2])
    return float(np.sqrt(g @ C[np.ix_([0, 9], [0, 9])] @ g)), C[0, 9] / np.sqrt(C[0, 0] * C[9, 9])


def ratio_full_gradient(matrix, fx, Tz):
    """Another correct route: the full gradient, a float32 copy of the matrix, a list."""
    C = np.asarray(matrix, dtype=np.float32).astype(float)
    g = np.zeros(len(C))
    g[0], g[9] = 1 / Tz, -fx / Tz**2
    sd = np.sqrt(np.diag(matrix))
    return [np.sqrt(g @ np.asarray(matrix) @ g), (np.asarray(matrix) / np.outer(sd, sd))[0, 9]]


def test_reading_right_answers(capsys):
    for student in (ratio_right, ratio_full_gradient, nb07.ratio_error):
        visible, hidden, out = both(nb07.check_reading, student, capsys)
        assert (visible, hidden) == (2.0, 2.0) and "✗" not in out


def test_reading_mistakes(capsys):
    def with_C(f):
        return lambda C, fx, Tz: f(np.asarray(C), fx, Tz)

    mistakes = {
        with_C(lambda C, fx, Tz: (np.sqrt(C[0, 0] / Tz**2 + C[9, 9] * fx**2 / Tz**4),
                                  ratio_right(C, fx, Tz)[1])): "you left out the covariance term",
        with_C(lambda C, fx, Tz: (np.sqrt(C[0, 0] / Tz**2 + C[9, 9] * fx**2 / Tz**4
                                          + 2 * C[0, 9] * fx / Tz**3),
                                  ratio_right(C, fx, Tz)[1])): "the covariance term has the wrong",
        with_C(lambda C, fx, Tz: (ratio_right(C, fx, Tz)[0] ** 2,
                                  ratio_right(C, fx, Tz)[1])): "that is the variance of the ratio",
        with_C(lambda C, fx, Tz: (ratio_right(C, fx, Tz)[0] * Tz / fx,
                                  ratio_right(C, fx, Tz)[1])): "relative standard error",
        with_C(lambda C, fx, Tz: (ratio_right(C, fx, Tz)[0],
                                  C[0, 9] / (C[0, 0] * C[9, 9]))): "you divided by the variances",
        with_C(lambda C, fx, Tz: (ratio_right(C, fx, Tz)[0], C[0, 9])): "that is the covariance",
        with_C(lambda C, fx, Tz: (ratio_right(C, fx, Tz)[0],
                                  C[0, -1] / np.sqrt(C[0, 0] * C[-1, -1]))):
            "the correlation with the last parameter",
    }
    for student, message in mistakes.items():
        visible, hidden, out = both(nb07.check_reading, student, capsys)
        assert visible < 2.0 and hidden <= 1.5, message
        assert message in out, out
    score, out = run(nb07.check_reading, lambda *a: {"se": 1}, capsys)
    assert score == 0.0 and "returned a dict" in out
    score, out = run(nb07.check_reading, lambda *a: 0.5, capsys)
    assert score == 0.0 and "returned a float" in out
