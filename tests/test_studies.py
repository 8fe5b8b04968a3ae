"""Tests of calibkit.beyond.studies: the studies behind the figures and widgets of notebooks
03-04."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import calibkit as ck  # noqa: E402
from calibkit import studies  # noqa: E402


@pytest.fixture(scope="module")
def chapter():
    camera = ck.chapter_camera()
    cube = ck.calibration_cube()
    return camera, cube, cube.points, camera.project(cube.points)


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


# -- §5.2 c.ii: a wrong centre --------------------------------------------------------------------


def test_true_centre_gives_no_error(chapter):
    camera, _, world, image = chapter
    e = studies.center_shift_errors(world, image, camera, (0.0, 0.0))
    assert e["failed"] is None
    numeric = {k: v for k, v in e.items() if k != "failed"}
    assert max(abs(v) for v in numeric.values()) < 1e-6


def test_a_sideways_centre_shift_moves_the_camera_sideways(chapter):
    # A centre dx px too far right is explained by a camera shifted by about Tz dx / fx in X.
    camera, _, world, image = chapter
    e = studies.center_shift_errors(world, image, camera, (5.0, 0.0))
    assert e["Tx"] == pytest.approx(camera.T[2] * 5.0 / camera.fx, rel=0.02)
    assert abs(e["Ty"]) < 1e-6
    assert e["ox"] == pytest.approx(5.0)
    assert 0.2 < e["R"] < 0.5          # degrees
    assert e["rms"] < 0.1               # px: the image hardly notices


def test_the_aspect_ratio_barely_reacts_to_a_wrong_centre(chapter):
    camera, _, world, image = chapter
    for shift in [(20.0, 0.0), (0.0, 20.0), (-20.0, 20.0)]:
        e = studies.center_shift_errors(world, image, camera, shift)
        assert abs(e["aspect_ratio"]) < 1e-3
        assert e["R"] > 0.5


def test_a_failed_calibration_is_reported_not_raised(chapter):
    camera, cube, world, image = chapter
    on_one_face = cube.face == "x"      # coplanar: the direct method refuses
    e = studies.center_shift_errors(world[on_one_face], image[on_one_face], camera, (1.0, 0.0))
    assert "coplanar" in e["failed"]
    assert np.isnan(e["fx"]) and np.isnan(e["rms"])


def test_center_shift_errors_rejects_a_bad_shift(chapter):
    camera, _, world, image = chapter
    with pytest.raises(ValueError, match="shift must be a finite"):
        studies.center_shift_errors(world, image, camera, (1.0, 2.0, 3.0))
    with pytest.raises(ValueError, match="shift must be a finite"):
        studies.center_shift_errors(world, image, camera, (np.nan, 0.0))


def test_center_shift_errors_does_not_modify_its_inputs(chapter):
    camera, _, world, image = chapter
    w, i = world.copy(), image.copy()
    studies.center_shift_errors(w, i, camera, (3.0, -4.0))
    assert np.array_equal(w, world) and np.array_equal(i, image)


def test_center_shift_sweep(chapter):
    camera, _, world, image = chapter
    shifts = np.linspace(-10, 10, 5)
    sweep = studies.center_shift_sweep(world, image, camera, shifts, axis="y")
    assert sweep["axis"] == "y"
    assert np.array_equal(sweep["shift"], shifts)
    assert sweep["oy"] == pytest.approx(shifts)
    assert sweep["rms"][2] < 1e-9 and sweep["rms"][0] > 0.01
    assert np.all(np.abs(sweep["ox"]) < 1e-9)
    with pytest.raises(ValueError, match="axis must be"):
        studies.center_shift_sweep(world, image, camera, shifts, axis="z")


def test_center_shift_limits_bound_the_square(chapter):
    camera, _, world, image = chapter
    limits = studies.center_shift_limits(world, image, camera, 10)
    assert set(limits) == {"px", "deg", "mm", "rms"}
    e = studies.center_shift_errors(world, image, camera, (10.0, -10.0))
    assert abs(e["Tx"]) < limits["mm"] and abs(e["fx"]) < limits["px"]
    assert abs(e["R"]) < limits["deg"] and e["rms"] < limits["rms"]


# -- §2.5: vanishing points and the orthocenter ---------------------------------------------------


def test_camera_vanishing_points_follow_the_formula(chapter):
    camera, cube, _, _ = chapter
    vps = studies.camera_vanishing_points(camera, cube)
    for k in range(3):
        d = camera.R[:, k]              # the world axis in camera coordinates
        v = camera.center - np.array([camera.fx * d[0] / d[2], camera.fy * d[1] / d[2]])
        assert vps[k] == pytest.approx(v, rel=1e-9)


def test_camera_vanishing_points_raise_for_a_level_camera():
    with pytest.raises(ck.DegenerateConfigurationError, match="parallel"):
        studies.camera_vanishing_points(ck.chapter_camera(tilt=0.0))


@pytest.mark.parametrize("V", [
    [[0.0, 0.0], [10.0, 0.0], [3.0, 1.0]],         # obtuse: the orthocenter is outside
    [[1.0, 2.0], [9.0, 1.0], [4.0, 7.0]],          # acute
    [[-646.0, -460.6], [1537.0, -460.6], [256.0, 2405.8]],
])
def test_altitudes(V):
    alt = studies.altitudes(*V)
    V = np.asarray(V)
    h = alt["orthocenter"]
    for i in range(3):
        side = V[(i + 2) % 3] - V[(i + 1) % 3]
        foot = alt["feet"][i]
        # the foot lies on the opposite side's line, and vertex -> foot -> h are perpendicular
        along = foot - V[(i + 1) % 3]
        cross = along[0] * side[1] - along[1] * side[0]
        assert cross == pytest.approx(0.0, abs=1e-9 * side @ side)
        assert (foot - V[i]) @ side == pytest.approx(0.0, abs=1e-9 * side @ side)
        assert (h - V[i]) @ side == pytest.approx(0.0, abs=1e-9 * side @ side)


def test_altitudes_of_collinear_points_raise():
    with pytest.raises(ck.DegenerateConfigurationError, match="collinear"):
        studies.altitudes([0, 0], [1, 1], [2, 2])


def test_image_view_limits():
    xlim, ylim = studies.image_view_limits([[-600.0, -400.0], [1500.0, 2400.0]], (512, 512))
    assert xlim[0] < -600 and xlim[1] > 1500
    assert ylim[0] > 2400 and ylim[1] < -400          # y runs downwards, as in an image
    # a point beyond max_extent is left out; the frame always stays
    xlim, ylim = studies.image_view_limits([[256.0, 1e6]], (512, 512), max_extent=5000)
    assert ylim[0] < 1000 and xlim[0] < 0 < 512 < xlim[1]
    xlim, ylim = studies.image_view_limits([[0.0, 0.0], [2000.0, 100.0]], (512, 512),
                                           square=True)
    assert xlim[1] - xlim[0] == pytest.approx(ylim[0] - ylim[1])


def test_centers_for_aspect_ratios(chapter):
    camera, cube, _, _ = chapter
    vps = studies.camera_vanishing_points(camera, cube)
    centers = studies.centers_for_aspect_ratios(vps, [0.75, 1.0])
    assert centers.shape == (2, 2)
    assert centers[0] == pytest.approx(camera.center, abs=1e-9)
    assert centers[1] == pytest.approx([256.0, -57.519], abs=1e-3)    # Figure 6's wrong centre
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        studies.centers_for_aspect_ratios(vps[:2], [1.0])


# -- §2.6.2: the refinement -----------------------------------------------------------------------


def test_refinement_history_and_table(chapter):
    camera, cube, world, image = chapter
    vps = studies.camera_vanishing_points(camera, cube)
    refined = ck.refine_center_and_aspect_ratio(world, image, vps, aspect_ratio=1.0)
    hist = studies.refinement_history(refined, camera)
    n = len(refined.history)
    assert list(hist["iteration"]) == list(range(n))
    assert hist["aspect_ratio"][0] == 1.0
    assert hist["center_error"][0] == pytest.approx(313.519, abs=1e-3)
    assert hist["center_error"][-1] < 1e-6 and hist["aspect_error"][-1] < 1e-9
    assert np.all(np.diff(hist["aspect_error"][:4]) < 0)        # it shrinks every round
    table = studies.refinement_table(hist)
    lines = table.splitlines()
    assert len(lines) == n + 1 and lines[0].split()[0] == "iteration"
    assert "< 1e-09" in lines[-1]
    assert len(studies.refinement_table(hist, rows=2).splitlines()) == 3


# -- §5.2 c.iii: the tilt -------------------------------------------------------------------------


def test_tilted_view_at_the_chapter_pose():
    view = studies.tilted_view(30.0, noise_px=0.0)
    assert view["message"] is None and view["exact_message"] is None
    assert view["center_error"] < 1e-6
    assert view["vanishing_points"] == pytest.approx(view["exact_vanishing_points"])
    noisy = studies.tilted_view(30.0, noise_px=0.5, seed=1)
    assert 0 < noisy["center_error"] < 200


def test_tilted_view_is_pure_for_a_seed():
    a = studies.tilted_view(12.0, noise_px=0.5, seed=3)
    b = studies.tilted_view(12.0, noise_px=0.5, seed=3)
    c = studies.tilted_view(12.0, noise_px=0.5, seed=4)
    assert a["center_error"] == b["center_error"] != c["center_error"]


def test_a_level_camera_has_no_exact_vanishing_point_but_a_noisy_one():
    exact = studies.tilted_view(0.0, noise_px=0.0)
    assert exact["exact_vanishing_points"] is None and exact["center"] is None
    assert "parallel" in exact["exact_message"] and "parallel" in exact["message"]
    assert np.isnan(exact["center_error"])
    noisy = studies.tilted_view(0.0, noise_px=0.5, seed=1)
    assert noisy["exact_message"] is not None and noisy["center"] is not None


def test_tilt_sweep_grows_towards_both_ends():
    sweep = studies.tilt_sweep([0.0, 12.0, 85.0], noise_px=0.5, trials=40, seed=2)
    assert sweep["median"].shape == (3,) and sweep["trials"] == 40
    assert sweep["median"][0] > 3 * sweep["median"][1]
    assert sweep["median"][2] > 3 * sweep["median"][1]
    assert np.all(sweep["q25"] <= sweep["median"]) and np.all(sweep["median"] <= sweep["q75"])
    assert np.all(sweep["failures"] == 0)
    again = studies.tilt_sweep([0.0, 12.0, 85.0], noise_px=0.5, trials=40, seed=2)
    assert np.array_equal(sweep["median"], again["median"])


def test_tilt_sweep_without_noise_counts_the_failures():
    sweep = studies.tilt_sweep([0.0, 20.0], noise_px=0.0, trials=3, seed=0)
    assert list(sweep["failures"]) == [3, 0]
    assert np.isnan(sweep["median"][0]) and sweep["median"][1] < 1e-6


# -- plots ----------------------------------------------------------------------------------------


def test_plot_center_shift_figures(chapter):
    camera, _, world, image = chapter
    sweeps = [studies.center_shift_sweep(world, image, camera, [-5, 0, 5], axis=a)
              for a in "xy"]
    fig, axes = plt.subplots(2, 2)
    out = studies.plot_center_shift_sweep(axes, sweeps)
    assert len(out) == 4 and all(ax.get_title() and ax.get_xlabel() for ax in out)
    fig, axes = plt.subplots(1, 3)
    errors = studies.center_shift_errors(world, image, camera, (10.0, 0.0))
    limits = studies.center_shift_limits(world, image, camera, 10)
    studies.plot_center_shift_bars(axes, errors, (10.0, 0.0), limits)
    assert axes[2].get_ylim() == pytest.approx((-limits["mm"], limits["mm"]))
    assert "RMS" in fig.get_suptitle()


def test_plot_orthocenter_triangle_returns_the_centre(chapter):
    camera, cube, _, _ = chapter
    vps = studies.camera_vanishing_points(camera, cube)
    fig, ax = plt.subplots()
    found = studies.plot_orthocenter_triangle(ax, vps, center=camera.center,
                                              aspect_ratio=camera.aspect_ratio, title="t")
    assert found["center_estimate"] == pytest.approx(camera.center, abs=1e-9)
    assert found["orthocenter"] == pytest.approx(camera.center * [1, camera.aspect_ratio])
    assert "scaled by" in ax.get_ylabel()
    fig, ax = plt.subplots()
    studies.plot_orthocenter_triangle(ax, vps, aspect_ratio=1.0, plain=True)
    assert ax.get_ylabel() == "y_im (px)"


def test_plot_vanishing_lines_shows_frame_and_points(chapter):
    camera, cube, _, _ = chapter
    segments = [ck.image_segments(camera, s) for s in cube.segments]
    vps = studies.camera_vanishing_points(camera, cube)
    fig, ax = plt.subplots()
    studies.plot_vanishing_lines(ax, segments, vps, title="Figure 3")
    x0, x1 = ax.get_xlim()
    y_bottom, y_top = ax.get_ylim()
    assert x0 < vps[:, 0].min() and x1 > vps[:, 0].max()
    assert y_top < vps[:, 1].min() and y_bottom > vps[:, 1].max()


@pytest.mark.parametrize("tilt", [0.0, 2.0, 30.0])
def test_plot_tilted_view_and_sweep(tilt):
    sweep = studies.tilt_sweep([0.0, 30.0], trials=5)
    fig, axes = plt.subplots(1, 2)
    view = studies.tilted_view(tilt, noise_px=0.5, seed=1)
    studies.plot_tilted_view(axes[0], view)
    studies.plot_tilt_sweep(axes[1], sweep, current=view)
    assert f"tilt {tilt:.1f}" in axes[0].get_title()
    if tilt == 2.0:   # v3 is ~36 000 px away: off the plot, marked by an arrow with its place
        texts = [t.get_text() for t in axes[0].texts]
        assert any("off the plot" in t and "v₃" in t for t in texts)
    fig, ax = plt.subplots()
    studies.plot_tilted_view(ax, studies.tilted_view(0.0, noise_px=0.0))
    assert "no triangle" in ax.get_title()



def test_plot_tilted_view_round_limits_contain_the_exact_ones():
    from calibkit.tooling.plotting import round_up

    changes, last = 0, None
    for tilt in np.arange(20.0, 40.01, 0.5):
        view = studies.tilted_view(tilt, noise_px=0.5, seed=1)
        fig, (a, b) = plt.subplots(1, 2)
        studies.plot_tilted_view(a, view)
        studies.plot_tilted_view(b, view, round_limits=True)
        (x0, x1), (y1, y0) = a.get_xlim(), a.get_ylim()
        (u0, u1), (v1, v0) = b.get_xlim(), b.get_ylim()
        assert u0 <= x0 and u1 >= x1 and v0 <= y0 and v1 >= y1      # contains the exact view
        side = u1 - u0
        assert v1 - v0 == pytest.approx(side)                         # still square
        assert side < 1.85 * max(x1 - x0, y1 - y0)       # steps of 1.67 at most, + a tenth
        steps = (1, 1.5, 2, 3, 5, 7.5)
        assert round_up(side, steps) == pytest.approx(side) or \
            round_up(side / 1.1, steps) == pytest.approx(side / 1.1)   # round, or + a tenth
        changes += (u0, u1, v0, v1) != last
        last = (u0, u1, v0, v1)
        plt.close(fig)
    assert changes <= 10                              # 41 moves of half a degree


def test_plot_refinement_history_and_aspect_sweep(chapter):
    camera, cube, world, image = chapter
    vps = studies.camera_vanishing_points(camera, cube)
    refined = ck.refine_center_and_aspect_ratio(world, image, vps)
    fig, axes = plt.subplots(1, 2)
    studies.plot_refinement_history(axes, {"exact": studies.refinement_history(refined, camera)})
    assert axes[0].get_yscale() == "log"
    fig, ax = plt.subplots()
    a = np.linspace(0.6, 1.0, 5)
    studies.plot_aspect_ratio_sweep(ax, a, studies.centers_for_aspect_ratios(vps, a),
                                    camera.center, camera.aspect_ratio)
    assert ax.get_xlabel().startswith("assumed aspect ratio")
