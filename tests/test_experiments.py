"""Tests of calibkit.beyond.experiments: the noise model, the batched methods against the library's
own
functions in a loop, the Monte Carlo summaries, the sweeps and the figures."""

import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import calibkit as ck  # noqa: E402
from calibkit import experiments as ex  # noqa: E402

CAMERA = ck.chapter_camera()
CUBE = ck.calibration_cube()
WORLD = CUBE.points
IMAGE = CAMERA.project(WORLD)
FIELDS = ("fx", "fy", "ox", "oy", "R", "T")


def behind_origin_camera():
    """The chapter's camera and cube, with the world origin moved 2 m behind the camera."""
    d = CAMERA.position - 2000.0 * CAMERA.R[2]
    camera = CAMERA.replace(T=CAMERA.T + CAMERA.R @ d)
    return camera, WORLD - d


def assert_same_camera(batch, t, camera, rtol=1e-9):
    """Trial ``t`` of a batched result equals ``camera`` to ``rtol``.

    Relative to each parameter's size: ``|f_x|`` for a number, the norm of ``T`` or ``R`` for
    a vector or matrix (a small component of T is not more accurate than the vector).
    """
    for name in FIELDS:
        mine, ref = np.asarray(batch[name][t]), np.asarray(getattr(camera, name))
        scale = max(1.0, float(np.linalg.norm(ref)))
        assert np.max(np.abs(mine - ref)) <= rtol * scale, (name, t, mine, ref)


def as_params(result):
    return {name: getattr(result, name) for name in FIELDS}


def stacked(calibration):
    """A stacked Calibration's cameras as arrays, and which trials succeeded (finite)."""
    return as_params(calibration.camera), calibration.camera.ok


def projection_stack(W, I, normalize=True):
    """ck.calibrate_projection on a stack of trials."""
    return stacked(ck.calibrate_projection(W, I, normalize=normalize))


def direct_stack(W, I, center):
    """ck.calibrate_direct on a stack of trials."""
    return stacked(ck.calibrate_direct(W, I, center))


# ------------------------------------------------------------------------------ noise model


def test_add_noise_shapes_and_zero_noise():
    w, i = ex.add_noise(WORLD, IMAGE, 0.0, 0.0, 0)
    assert w.shape == (32, 3) and i.shape == (32, 2)
    assert np.array_equal(w, WORLD) and np.array_equal(i, IMAGE)
    W, I = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, 0, trials=7)
    assert W.shape == (7, 32, 3) and I.shape == (7, 32, 2)


def test_add_noise_stack_equals_one_call_per_trial():
    W, I = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, np.random.default_rng(3), trials=5)
    rng = np.random.default_rng(3)
    for t in range(5):
        w, i = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, rng)
        assert np.array_equal(w, W[t]) and np.array_equal(i, I[t])



def test_add_noise_with_an_int_seed_reuses_its_draws_exactly():
    # an int seed's standard normals are kept: the same as a fresh generator's, every time
    W, I = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, 11, trials=6)
    W2, I2 = ex.add_noise(WORLD, IMAGE, 0.2, 1.0, 11, trials=6)          # the kept draws
    Wg, Ig = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, np.random.default_rng(11), trials=6)
    np.testing.assert_array_equal(W, Wg)
    np.testing.assert_array_equal(I, Ig)
    np.testing.assert_allclose(W2 - WORLD, 2 * (W - WORLD), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(I2 - IMAGE, 2 * (I - IMAGE), rtol=1e-12, atol=1e-12)
    W[0, 0, 0] = 1e9                                     # the caller's arrays are its own
    W3, _ = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, 11, trials=6)
    np.testing.assert_array_equal(W3, Wg)
    W4, _ = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, np.int64(11), trials=6)
    np.testing.assert_array_equal(W4, Wg)


def test_add_noise_has_the_requested_standard_deviations():
    W, I = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, 1, trials=4000)
    assert np.std(W - WORLD) == pytest.approx(0.1, rel=0.02)
    assert np.std(I - IMAGE) == pytest.approx(0.5, rel=0.02)
    assert abs(np.mean(I - IMAGE)) < 0.01


@pytest.mark.parametrize("kwargs, message", [
    ({"world_noise": -0.1}, "world_noise must be a finite number >= 0; got -0.1"),
    ({"pixel_noise": float("nan")}, "pixel_noise must be a finite number >= 0; got nan"),
    ({"trials": 0}, "trials must be a positive integer; got 0"),
    ({"trials": 2.5}, "trials must be a positive integer; got 2.5"),
])
def test_add_noise_rejects_bad_levels(kwargs, message):
    args = {"world_noise": 0.1, "pixel_noise": 0.5, "rng": 0} | kwargs
    with pytest.raises(ValueError, match="^" + message.replace("(", r"\(") + "$"):
        ex.add_noise(WORLD, IMAGE, **args)


def test_add_noise_rejects_mismatched_points():
    with pytest.raises(ValueError, match="same number of points"):
        ex.add_noise(WORLD, IMAGE[:5], 0.1, 0.5, 0)


def test_add_segment_noise_stack_equals_one_call_per_trial():
    segs = [ck.image_segments(CAMERA, s) for s in CUBE.segments]
    S = ex.add_segment_noise(segs, 0.5, 4, trials=3)
    rng = np.random.default_rng(4)
    for t in range(3):
        one = ex.add_segment_noise(segs, 0.5, rng)
        for k in range(3):
            assert np.array_equal(one[k], S[k][t])
    with pytest.raises(ValueError, match=r"segments\[0\] must have shape \(K, 2, 2\)"):
        ex.add_segment_noise([np.zeros((3, 2, 3))], 0.5, 0)


# ----------------------------------------------------- batched methods = the library in a loop


def noisy(trials, seed, pixel_noise=0.5, world_noise=0.1, world=WORLD, camera=CAMERA):
    return ex.add_noise(world, camera.project(world), world_noise, pixel_noise,
                        np.random.default_rng(seed), trials=trials)


# 3 px (and 40 px) of noise give M tens of pixels of skew, and calibrate_projection says so
# (SkewWarning); these tests compare cameras, not warnings.
@pytest.mark.filterwarnings("ignore::calibkit.SkewWarning")
@pytest.mark.parametrize("pixel_noise", [0.0, 0.5, 3.0])
@pytest.mark.parametrize("normalize", [True, False])
def test_projection_batch_equals_calibrate_projection_in_a_loop(pixel_noise, normalize):
    W, I = noisy(150, 11, pixel_noise, 0.1 if pixel_noise else 0.0)
    params, ok = projection_stack(W, I, normalize)
    assert ok.all()
    for t in range(len(W)):
        cal = ck.calibrate_projection(W[t], I[t], normalize=normalize)
        assert_same_camera(params, t, cal.camera)


def test_projection_batch_keeps_the_determinant_sign_with_the_origin_behind_the_camera():
    camera, world = behind_origin_camera()
    assert camera.T[2] < 0
    W, I = noisy(100, 12, world=world, camera=camera)
    params, ok = projection_stack(W, I)
    assert ok.all()
    assert np.all(params["T"][:, 2] < 0) and np.all(np.linalg.det(params["R"]) > 0)
    for t in range(len(W)):
        assert_same_camera(params, t, ck.calibrate_projection(W[t], I[t]).camera)


@pytest.mark.parametrize("pixel_noise", [0.0, 0.5, 3.0])
def test_direct_batch_equals_calibrate_direct_in_a_loop(pixel_noise):
    W, I = noisy(150, 13, pixel_noise, 0.1 if pixel_noise else 0.0)
    center = CAMERA.center + [3.0, -2.0]          # a slightly wrong centre works the same way
    params, ok = direct_stack(W, I, center)
    assert ok.all()
    for t in range(len(W)):
        assert_same_camera(params, t, ck.calibrate_direct(W[t], I[t], center).camera)


def test_direct_batch_takes_one_centre_per_trial():
    W, I = noisy(20, 14)
    centers = CAMERA.center + np.random.default_rng(0).normal(0, 5, (20, 2))
    params, ok = direct_stack(W, I, centers)
    assert ok.all()
    for t in range(20):
        assert_same_camera(params, t, ck.calibrate_direct(W[t], I[t], centers[t]).camera)


@pytest.mark.parametrize("pixel_noise", [0.5, 2.0])
def test_refined_centre_batch_equals_refine_center_and_aspect_ratio_in_a_loop(pixel_noise):
    trials = 80
    W, I = noisy(trials, 15, pixel_noise)
    segs = [ck.image_segments(CAMERA, s) for s in CUBE.segments]
    S = ex.add_segment_noise(segs, pixel_noise, 16, trials=trials)
    vps = [ck.vanishing_point(f) for f in S]
    stack = ck.refine_center_and_aspect_ratio(W, I, vps)
    (params, ok), iterations = stacked(stack.calibration), stack.iterations
    raised = np.zeros(trials, dtype=bool)
    for t in range(trials):
        vp = [ck.vanishing_point(f[t]) for f in S]
        for k in range(3):
            assert np.allclose(vps[k][t], vp[k], rtol=1e-12, atol=1e-9)
        try:
            ref = ck.refine_center_and_aspect_ratio(W[t], I[t], vp)
        except ck.CalibrationError:
            # a round of the iteration gave no physical camera (often the first one, whose
            # centre comes from the assumed aspect ratio 1)
            raised[t] = True
            continue
        assert iterations[t] == ref.iterations
        assert_same_camera(params, t, ref.calibration.camera)
    assert np.array_equal(~ok, raised)
    if pixel_noise == 2.0:
        assert raised.any()


def test_monte_carlo_data_are_those_of_add_noise_with_the_seed():
    result = ex.monte_carlo(CAMERA, WORLD, "projection", trials=40, seed=21)
    W, I = ex.add_noise(WORLD, IMAGE, 0.1, 0.5, np.random.default_rng(21), trials=40)
    for t in range(40):
        assert_same_camera(as_params(result), t, ck.calibrate_projection(W[t], I[t]).camera)
    refined = ex.monte_carlo(CAMERA, CUBE, "direct", trials=20, seed=21, center="refine")
    S = ex.add_segment_noise([ck.image_segments(CAMERA, s) for s in CUBE.segments], 0.5,
                             np.random.default_rng([21, 1]), trials=20)
    for t in range(20):
        vp = [ck.vanishing_point(f[t]) for f in S]
        ref = ck.refine_center_and_aspect_ratio(W[t], I[t], vp).calibration.camera
        assert_same_camera(as_params(refined), t, ref)


@pytest.mark.filterwarnings("ignore::calibkit.SkewWarning")
def test_failed_trials_are_those_where_the_library_raises():
    # Eight points and a huge image error: some trials give no physical camera.
    target = ck.calibration_cube(squares=3)
    world, image = target.points, CAMERA.project(target.points)
    W, I = ex.add_noise(world, image, 0.0, 40.0, np.random.default_rng(5), trials=200)
    for method, batch in (("projection", lambda w, i: projection_stack(w, i)),
                          ("direct", lambda w, i: direct_stack(w, i, CAMERA.center))):
        params, ok = batch(W, I)
        raised = []
        for t in range(len(W)):
            try:
                if method == "projection":
                    cam = ck.calibrate_projection(W[t], I[t]).camera
                else:
                    cam = ck.calibrate_direct(W[t], I[t], CAMERA.center).camera
            except ValueError:
                raised.append(True)
                continue
            raised.append(False)
            assert_same_camera(params, t, cam, rtol=1e-7)
        raised = np.array(raised)
        assert raised.any() and (~raised).any(), method
        assert np.array_equal(~ok, raised), method
        assert np.all(np.isnan(params["fx"][~ok]))


# ------------------------------------------------------------------------------ the study


def test_monte_carlo_result_shapes_and_summaries():
    r = ex.monte_carlo(CAMERA, WORLD, "projection", trials=300, seed=1)
    assert r.trials == 300 and r.n_points == 32 and r.n_failed == 0
    assert r.fx.shape == (300,) and r.R.shape == (300, 3, 3) and r.T.shape == (300, 3)
    errors = r.errors()
    assert set(errors) == set(ex.PARAMETERS)
    for k in ex.PARAMETERS:
        assert r.rmse[k] ** 2 == pytest.approx(r.bias[k] ** 2 + r.spread[k] ** 2, rel=1e-9)
    # the same definitions as ck.parameter_errors, trial by trial
    for t in (0, 17, 299):
        cam = ck.Camera(r.fx[t], r.fy[t], r.ox[t], r.oy[t], r.R[t], r.T[t])
        ref = ck.parameter_errors(cam, CAMERA)
        for k in ex.PARAMETERS:
            assert errors[k][t] == pytest.approx(ref[k], rel=1e-9, abs=1e-9), k
    text = r.summary()
    assert text.splitlines()[0] == ("projection: 300 trials, 32 points, 0.1 mm 3D noise, "
                                    "0.5 px image noise")
    assert "RMSE" in text and "-0.000" not in text


def test_monte_carlo_on_exact_data_recovers_the_camera():
    for method, center in (("projection", None), ("direct", None), ("direct", "refine")):
        r = ex.monte_carlo(CAMERA, CUBE, method, 0.0, 0.0, trials=5, seed=0, center=center)
        assert r.n_failed == 0
        assert max(abs(v) for k, v in r.rmse.items() if k != "R") < 1e-6, method
        assert r.rmse["R"] < 1e-5


def test_monte_carlo_is_reproducible_and_methods_share_the_noise():
    a = ex.monte_carlo(CAMERA, WORLD, "direct", trials=50, seed=9)
    b = ex.monte_carlo(CAMERA, WORLD, "direct", trials=50, seed=9)
    assert np.array_equal(a.fx, b.fx) and np.array_equal(a.R, b.R)
    c = ex.monte_carlo(CAMERA, WORLD, "direct", trials=50, seed=10)
    assert not np.array_equal(a.fx, c.fx)
    assert a.center is not None and np.array_equal(a.center, CAMERA.center)
    assert np.all(a.errors()["ox"] == 0.0)


def test_the_true_centre_helps_the_direct_method_and_projection_estimates_it():
    studies = ex.cube_study(trials=400, seed=2)
    assert set(studies) == {"direct (true centre)", "direct (refined centre)", "projection"}
    assert studies["direct (true centre)"].rmse["ox"] == 0.0
    assert studies["direct (refined centre)"].rmse["ox"] > 1.0
    assert studies["projection"].rmse["ox"] > 1.0
    assert studies["direct (true centre)"].rmse["R"] < studies["projection"].rmse["R"]


@pytest.mark.parametrize("kwargs, message", [
    ({"method": "dlt"}, r"method must be one of \('direct', 'projection', 'refined'\); got 'dlt'"),
    ({"method": "projection", "center": (256, 256)}, "center applies to the direct method only"),
    ({"center": "orthocenter"}, "center must be None, an \\(ox, oy\\) pair or 'refine'"),
    ({"center": "refine"}, "center='refine' needs line segments"),
    ({"center": (1.0, 2.0, 3.0)}, r"center must be a finite \(ox, oy\) pair"),
    ({"trials": -3}, "trials must be a positive integer"),
])
def test_monte_carlo_rejects_bad_arguments(kwargs, message):
    args = {"method": "direct", "trials": 10} | kwargs
    with pytest.raises(ValueError, match=message):
        ex.monte_carlo(CAMERA, WORLD, **args)


def test_monte_carlo_rejects_too_few_and_coplanar_points():
    with pytest.raises(ValueError, match="the direct method needs at least 7 points; got 6"):
        ex.monte_carlo(CAMERA, WORLD[:6], "direct", trials=3)
    with pytest.raises(ck.DegenerateConfigurationError, match="coplanar"):
        ex.monte_carlo(CAMERA, WORLD[:16], "projection", trials=3)
    with pytest.raises(ValueError, match="camera must be a calibkit.Camera"):
        ex.monte_carlo("camera", WORLD, trials=3)


def test_chunks_give_the_same_result(monkeypatch):
    whole = ex.monte_carlo(CAMERA, CUBE, "direct", trials=30, seed=4, center="refine")
    monkeypatch.setattr(ex, "CHUNK", 7)
    parts = ex.monte_carlo(CAMERA, CUBE, "direct", trials=30, seed=4, center="refine")
    assert np.allclose(whole.fx, parts.fx, rtol=1e-12)
    assert np.allclose(whole.R, parts.R, rtol=1e-12, atol=1e-14)


# ----------------------------------------------------------------------------- the sweeps


def test_error_grows_with_the_image_noise():
    sw = ex.error_vs_noise(CAMERA, WORLD, [0.25, 1.0, 4.0], "pixel", "projection", trials=400)
    assert sw.x_label == "image noise (px)"
    fx = sw.rmse["fx"]
    assert fx[0] < fx[1] < fx[2]
    # linear in the noise while it is small: four times the noise, about four times the error
    assert fx[1] / fx[0] == pytest.approx(4.0, rel=0.25)


def test_error_grows_with_the_3d_noise():
    sw = ex.error_vs_noise(CAMERA, WORLD, [0.0, 2.0, 8.0], "world", "direct", pixel_noise=0.0,
                           trials=300)
    assert sw.x_label == "3D noise (mm)"
    assert sw.rmse["fx"][0] < 1e-6 < sw.rmse["fx"][1] < sw.rmse["fx"][2]


def test_error_shrinks_with_more_control_points():
    sw = ex.error_vs_points(CAMERA, (3, 5, 9), "projection", trials=400)
    assert list(sw.x) == [8, 32, 128]
    assert sw.rmse["fx"][0] > sw.rmse["fx"][1] > sw.rmse["fx"][2]
    assert sw.failed.shape == (3,)


def test_tolerance_grid_shape_and_monotone_in_the_pixel_noise():
    grid = ex.tolerance_grid(CAMERA, WORLD, [0.0, 1.0], [0.1, 1.0, 2.0], trials=200)
    assert grid.shape == (2, 3)
    assert np.all(np.diff(grid, axis=1) > 0)
    with pytest.raises(ValueError, match="parameter must be one of"):
        ex.tolerance_grid(CAMERA, WORLD, [0.0], [0.1], parameter="f")


def test_condition_vs_units():
    curve = ex.condition_vs_units(WORLD, IMAGE, [1e-3, 1.0, 1e3])
    ref = ck.projection_condition_numbers(WORLD, IMAGE)
    assert curve["raw"][1] == pytest.approx(ref["raw"], rel=1e-9)
    assert np.allclose(curve["normalized"], ref["normalized"], rtol=1e-6)
    assert curve["raw"][2] > curve["raw"][1] > curve["raw"][0] > 100 * curve["normalized"][0]
    with pytest.raises(ValueError, match="scales must be positive and finite"):
        ex.condition_vs_units(WORLD, IMAGE, [0.0])


# ------------------------------------------------------------------------------ the figures



def test_plot_study_figure_names_each_method_with_its_numbers():
    from calibkit.tooling.plotting import LiveFigure

    studies = ex.cube_study(trials=200, seed=0, methods=("direct (true centre)", "projection"))
    fig = ex.plot_study_figure(studies, ("fx", "ox"), width=8.0, title="a study")
    lines = [t for t in fig.texts if t is not fig._suptitle]
    texts = [t.get_text() for t in lines]
    assert fig._suptitle.get_text() == "a study" and not fig.legends
    assert texts[0].startswith("\u25a0 direct (true centre) (fx bias ")
    assert "ox fixed" in texts[0]                          # the direct method is given it
    sd = ex._short(studies["projection"].spread["fx"])
    assert texts[1].startswith("\u25a0 projection (fx bias ") and f"sd {sd}" in texts[1]
    assert [t.get_color() for t in lines] == [ex.method_color(n, i)
                                              for i, n in enumerate(studies)]
    # into a LiveFigure: round ranges, so that the frame stays over slider moves
    live = LiveFigure(figsize=(8.0, 4.4))
    ex.plot_study_figure(studies, ("fx",), width=8.0, live=live)
    lo, hi = live.axes.get_xlim()
    assert lo == -hi and ck.plotting.round_up(hi) == hi
    top = live.axes.get_ylim()[1]
    assert ck.plotting.round_up(top) == top
    live.png()
    with pytest.raises(ValueError, match=re.escape("live must have 2 axes and size (8.0, 4.4) "
                                                   "inches; it has 1 and (8.0, 4.4)")):
        ex.plot_study_figure(studies, ("fx", "ox"), width=8.0, live=live)


def test_round_range_histograms_cover_the_errors_with_round_limits():
    fig, axes = plt.subplots(1, 2)
    studies = ex.cube_study(trials=300, seed=1, methods=("projection",))
    ex.plot_error_histograms(axes, studies, ("fx", "Tz"), round_range=True)
    for ax, key in zip(axes, ("fx", "Tz"), strict=True):
        e = studies["projection"].errors()[key]
        lo, hi = ax.get_xlim()
        assert lo == -hi and ck.plotting.round_up(hi) == hi
        inside = np.mean((e >= lo) & (e <= hi))
        assert inside >= 0.99                                 # the central 99 % at least
        assert hi < 2.5 * np.percentile(np.abs(e), 99.5) * 1.0001
        patch = ax.patches[0]
        assert patch.get_facecolor()[3] == pytest.approx(0.3) and patch.get_edgecolor()[3] == 1


def test_plots_draw_labelled_axes():
    fig, axes = plt.subplots(2, 3)
    studies = ex.cube_study(trials=100, seed=0)
    ex.plot_error_histograms(axes, studies)
    for ax in axes.ravel():
        assert ax.get_xlabel().startswith(("error of", "rotation error"))
        assert ax.get_ylabel() == "trials"
    fig2, ax = plt.subplots()
    ex.plot_condition_vs_units(ax, ex.condition_vs_units(WORLD, IMAGE, np.logspace(-6, 3, 10)),
                               current=1.0)
    assert "condition number" in ax.get_ylabel() and ax.get_title()
    fig3, ax = plt.subplots()
    sw = ex.error_vs_noise(CAMERA, WORLD, [0.5, 1.0], trials=50)
    ex.plot_sweep(ax, {"projection": sw}, "fx")
    assert ax.get_xlabel() == "image noise (px)" and "RMSE" in ax.get_ylabel()
    fig4, ax = plt.subplots()
    grid = ex.tolerance_grid(CAMERA, WORLD, [0.0, 1.0], [0.1, 1.0], trials=50)
    ex.plot_tolerance_grid(ax, grid, [0.0, 1.0], [0.1, 1.0])
    assert ax.get_xlabel() == "image localisation error (px)"
    plt.close("all")


def test_monte_carlo_refined_equals_refine_per_trial():
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    result = ck.experiments.monte_carlo(cam, cube, method="refined", trials=4, seed=7)
    W, I = ck.experiments.add_noise(cube.points, cam.project(cube.points), 0.1, 0.5,
                                    np.random.default_rng(7), trials=4)
    assert not result.failed.any()
    for t in range(4):
        one = ck.refine(ck.calibrate_projection(W[t], I[t]), W[t], I[t]).camera
        np.testing.assert_allclose([result.fx[t], result.fy[t], result.ox[t], result.oy[t]],
                                   [one.fx, one.fy, one.ox, one.oy], rtol=1e-8)
        np.testing.assert_allclose(result.R[t], one.R, atol=1e-8)
        np.testing.assert_allclose(result.T[t], one.T, rtol=1e-8)
    assert result.method == "refined"


def test_monte_carlo_radial_needs_refined():
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    with pytest.raises(ValueError, match=re.escape(
            "radial applies to method='refined' only; got radial=1 with method='projection'")):
        ck.experiments.monte_carlo(cam, cube, method="projection", radial=1, trials=2)
