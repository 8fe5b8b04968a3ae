"""Tests of calibkit.tooling.plotting: the shared drawing helpers of the notebooks."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import calibkit as ck  # noqa: E402
from calibkit import plotting  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def camera():
    return ck.chapter_camera()


@pytest.fixture(scope="module")
def cube():
    return ck.calibration_cube()


# -- use_style ----------------------------------------------------------------------------------


def test_use_style_sets_the_course_style_and_prints_nothing(capsys):
    with matplotlib.rc_context():
        assert plotting.use_style() is None
        assert matplotlib.rcParams["axes.grid"] is True
        assert tuple(matplotlib.rcParams["figure.figsize"]) == (7.0, 4.5)
        colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
        assert colors[:3] == [plotting.COLORS["x"], plotting.COLORS["y"], plotting.COLORS["z"]]
        plotting.use_style()  # idempotent
    out, err = capsys.readouterr()
    assert out == "" and err == ""


# -- 3D -----------------------------------------------------------------------------------------


def test_frustum_corners_project_to_the_image_corners(camera):
    corners = plotting.frustum_corners(camera, 1000.0)
    assert corners.shape == (4, 3)
    np.testing.assert_allclose(camera.depths(corners), 1000.0)
    np.testing.assert_allclose(camera.project(corners), [[0, 0], [512, 0], [512, 512], [0, 512]],
                               atol=1e-9)


def test_frustum_corners_honour_an_explicit_image_size(camera):
    corners = plotting.frustum_corners(camera, 500.0, size=(640, 480))
    np.testing.assert_allclose(camera.project(corners)[2], [640, 480], atol=1e-9)


def test_draw_cube_3d_draws_edges_squares_points_and_equal_axes(cube):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    assert plotting.draw_cube_3d(ax, cube, title="cube") is ax
    # one scatter per face, 16 points each
    offsets = [len(c.get_offsets()) for c in ax.collections if hasattr(c, "_offsets3d")]
    assert sorted(offsets)[-2:] == [16, 16]
    fig.canvas.draw()                                   # 3D polygons get their paths here
    polys = [c for c in ax.collections if type(c).__name__ == "Poly3DCollection"]
    assert sum(len(p.get_paths()) for p in polys) == len(cube.squares)
    spans = [np.diff(ax.get_xlim())[0], np.diff(ax.get_ylim())[0], np.diff(ax.get_zlim())[0]]
    np.testing.assert_allclose(spans, spans[0])
    assert ax.get_title() == "cube"
    assert "mm" in ax.get_xlabel() and "mm" in ax.get_zlabel()


def test_draw_cube_3d_with_a_camera_includes_the_camera_in_the_view(cube, camera):
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    plotting.draw_cube_3d(ax, cube, camera)
    c = camera.position
    for k, lim in enumerate((ax.get_xlim(), ax.get_ylim(), ax.get_zlim())):
        assert lim[0] <= c[k] <= lim[1]
    spans = [np.diff(ax.get_xlim())[0], np.diff(ax.get_ylim())[0], np.diff(ax.get_zlim())[0]]
    np.testing.assert_allclose(spans, spans[0])
    fig.canvas.draw()


def test_draw_cube_3d_rejects_a_2d_axes(cube):
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="3D axes"):
        plotting.draw_cube_3d(ax, cube)


# -- 2D -----------------------------------------------------------------------------------------


def test_draw_image_sets_up_the_frame_with_y_down(camera, cube):
    _, ax = plt.subplots()
    assert plotting.draw_image(ax, camera, cube, title="Figure 7") is ax
    assert ax.get_xlim() == (0.0, 512.0)
    assert ax.get_ylim() == (512.0, 0.0)            # inverted: y grows downwards
    assert ax.yaxis_inverted()
    assert "px" in ax.get_xlabel() and "px" in ax.get_ylabel()
    assert ax.get_title() == "Figure 7"


def test_draw_image_marks_the_projected_points_and_fills_the_squares(camera, cube):
    _, ax = plt.subplots()
    plotting.draw_image(ax, camera, cube)
    marked = np.vstack([np.column_stack(line.get_data()) for line in ax.get_lines()
                        if line.get_label().startswith("control points")])
    expected = camera.project(cube.points)
    assert marked.shape == expected.shape
    np.testing.assert_allclose(np.sort(marked, axis=0), np.sort(expected, axis=0))
    polys = [c for c in ax.collections if type(c).__name__ == "PolyCollection"]
    assert len(polys[0].get_paths()) == len(cube.squares)


def test_draw_image_marks_given_points_instead(camera, cube):
    _, ax = plt.subplots()
    measured = camera.project(cube.points) + 1.0
    plotting.draw_image(ax, camera, cube, points=measured)
    lines = [line for line in ax.get_lines() if line.get_label() == "measured points"]
    np.testing.assert_allclose(np.column_stack(lines[0].get_data()), measured)


@pytest.mark.parametrize("pose", [dict(pan=180.0), dict(distance=700.0)])
def test_draw_image_writes_a_message_when_the_cube_is_behind_the_camera(cube, pose):
    cam = ck.widgets.posed_camera(**pose)
    assert np.any(cam.depths(cube.corners) <= 0)
    _, ax = plt.subplots()
    plotting.draw_image(ax, cam, cube)                # must not raise
    texts = [t.get_text() for t in ax.texts]
    assert any("behind the camera" in t for t in texts)
    assert not [c for c in ax.collections if type(c).__name__ == "PolyCollection"]


def test_behind_message_counts_corners_and_points(camera, cube):
    assert plotting.behind_message(camera, cube) is None
    message = plotting.behind_message(ck.widgets.posed_camera(pan=180.0), cube)
    assert "8 of 8 cube corners and 32 of 32 control points" in message


def test_setup_image_axes_needs_a_camera_or_a_size():
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match="camera or an image size"):
        plotting.setup_image_axes(ax)
    plotting.setup_image_axes(ax, size=(640, 480))
    assert ax.get_ylim() == (480.0, 0.0)


def test_draw_segments_adds_the_segments_and_their_extensions(camera, cube):
    _, ax = plt.subplots()
    segments = ck.image_segments(camera, cube.segments[0])
    plotting.draw_segments(ax, segments, extend=1.0, label="X segments")
    solid, dashed = ax.collections
    assert len(solid.get_segments()) == len(segments)
    np.testing.assert_allclose(solid.get_segments()[0], segments[0])
    d = segments[0, 1] - segments[0, 0]
    np.testing.assert_allclose(dashed.get_segments()[0], [segments[0, 0] - d, segments[0, 1] + d])
    assert solid.get_label() == "X segments"


def test_draw_segments_rejects_3d_segments(cube):
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match=r"shape \(K, 2, 2\)"):
        plotting.draw_segments(ax, cube.segments[0])


def test_plot_singular_values_uses_a_log_axis_and_shows_zeros_at_the_floor():
    _, ax = plt.subplots()
    plotting.plot_singular_values(ax, [0.0, 10.0, 1.0], label="s", annotate=True)
    assert ax.get_yscale() == "log"
    x, y = ax.get_lines()[0].get_data()
    np.testing.assert_array_equal(x, [1, 2, 3])
    np.testing.assert_allclose(y, [10.0, 1.0, 1e-15])      # sorted; zero drawn at the floor
    assert len(ax.get_lines()) == 2                          # the open marker of the zero
    assert [t.get_text() for t in ax.texts] == ["10", "1", "≈ 0"]
    assert "sigma" in ax.get_ylabel()


@pytest.mark.parametrize(("s", "message"), [([], "at least one"), ([1.0, np.nan], "non-finite")])
def test_plot_singular_values_rejects_bad_input(s, message):
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match=message):
        plotting.plot_singular_values(ax, s)


def test_live_figure_has_fixed_margins_and_few_round_ticks():
    live = plotting.LiveFigure(figsize=(4, 3), margins=(0.2, 0.9, 0.15, 0.85))
    fig, ax = live.figure, live.axes
    assert fig.get_layout_engine() is None
    assert tuple(fig.get_size_inches()) == (4.0, 3.0)
    np.testing.assert_allclose(ax.get_position().extents, [0.2, 0.15, 0.9, 0.85])
    ax.set(xlim=(0, 512), ylim=(-0.083, 0.083))

    def shown(ticks, lo, hi):
        return [t for t in ticks if lo <= t <= hi]

    assert shown(ax.get_xticks(), 0, 512) == [0, 100, 200, 300, 400, 500]   # round steps
    assert len(shown(ax.get_yticks(), -0.083, 0.083)) <= 7
    ax.set_xscale("log")                                              # a log axis: its own
    assert type(ax.xaxis.get_major_locator()).__name__ == "LogLocator"


def _bars(live, heights, ylim=(-3, 3), title="a title", ylabel="error (px)"):
    axes = np.ravel(live.axes)
    for ax, h in zip(axes, heights, strict=True):
        ax.bar([0, 1, 2], h, color=["C0", "C1", "C2"])
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(ylim=ylim, ylabel=ylabel, title=title)
        ax.annotate(f"{h[0]:+.1f}", (0, h[0]), ha="center")
    live.figure.suptitle(f"heights {heights[0][0]:.2f}")


def _full_draw(live):
    """What a plain draw of the LiveFigure's current state looks like."""
    live.figure.canvas.draw()
    return np.asarray(live.figure.canvas.buffer_rgba()).copy()


def test_live_figure_shows_what_a_full_draw_shows():
    live = plotting.LiveFigure(1, 2, figsize=(6, 3))
    assert live.figure.get_layout_engine() is None
    for k, h in enumerate([0.5, -1.2, 2.4]):            # same frame, new content each time
        _bars(live, [[h, 1, -1], [-h, 2, 0.5]])
        expected = _full_draw(live)
        shown = live.render().copy()
        assert shown.shape == expected.shape == (300, 600, 4)
        np.testing.assert_array_equal(shown, expected, err_msg=f"draw {k}")   # pixel for pixel
        live.clear()
    assert live.frames_drawn == 1                       # the frame was drawn once


def test_live_figure_redraws_its_frame_only_when_the_frame_changes():
    import io

    from PIL import Image

    live = plotting.LiveFigure(1, 2, figsize=(6, 3))
    _bars(live, [[1, 1, 1], [1, 1, 1]])
    first = live.png()
    assert Image.open(io.BytesIO(first)).size == (600, 300)
    _bars(live, [[2, 1, 1], [1, 1, 1]])
    live.png()
    assert live.frames_drawn == 1
    settings = {}
    for change in ({"ylim": (-5, 5)}, {"ylabel": "error (mm)"}, {"title": "other"}):
        settings.update(change)
        _bars(live, [[2, 1, 1], [1, 1, 1]], **settings)
        expected = _full_draw(live)
        shown = live.render().copy()
        np.testing.assert_array_equal(shown, expected, err_msg=str(change))
        live.clear()
    assert live.frames_drawn == 3                       # new limits, new label; not a title
    _bars(live, [[2, 1, 1], [1, 1, 1]], **settings)
    live.axes[0].set_xticks([0, 1, 2], ["a", "b", "c"])  # new tick labels: a new frame
    live.png()
    assert live.frames_drawn == 4
    for ylim in [(-3, 3), (-5, 5)] * 3:                 # back and forth: kept frames
        _bars(live, [[2, 1, 1], [1, 1, 1]], ylim=ylim)
        expected = _full_draw(live)
        np.testing.assert_array_equal(live.render(), expected, err_msg=str(ylim))
        live.clear()
    assert live.frames_drawn == 6        # two new ones (the a, b, c ticks stay), then kept
    for k in range(live.KEPT_FRAMES + 2):               # no more than KEPT_FRAMES are kept
        _bars(live, [[2, 1, 1], [1, 1, 1]], ylim=(-10 - k, 10 + k))
        live.png()
    assert len(live._frames) == live.KEPT_FRAMES


def test_live_figure_starts_every_call_from_the_empty_frame():
    live = plotting.LiveFigure(figsize=(4, 3))
    ax = live.axes
    ax.plot([0, 10], [0, 100])
    ax.set_title("t")
    live.figure.legend(["line"])
    live.png()
    assert not ax.lines and not ax.get_title() and not live.figure.legends
    assert not ax.containers
    line, = ax.plot([0, 1], [0, 1])                     # autoscaled to the new data alone
    assert ax.get_xlim()[1] < 2 and ax.get_ylim()[1] < 2
    assert line.get_color() == "C0" or line.get_color() == plt.rcParams[
        "axes.prop_cycle"].by_key()["color"][0]            # the colour cycle starts again
    assert plt.get_fignums() == []                      # pyplot never sees the figure


def test_live_figure_shows_a_png_in_ipython():
    import subprocess
    import sys

    script = ("from IPython.core.interactiveshell import InteractiveShell\n"
              "InteractiveShell.enable_gui = lambda self, gui=None: None\n"
              "shell = InteractiveShell.instance()\n"
              "shell.run_line_magic('matplotlib', 'inline')\n"
              "from calibkit import plotting\n"
              "live = plotting.LiveFigure(figsize=(4, 3))\n"
              "shown = []\n"
              "shell.display_pub.publish = lambda data, **kw: shown.append(data)\n"
              "live.axes.plot([0, 1], [0, 1])\n"
              "live.show()\n"
              "import base64, io\n"
              "from PIL import Image\n"
              "png = Image.open(io.BytesIO(base64.b64decode(shown[0]['image/png'])))\n"
              "print(sorted(shown[0]), png.format, png.size, len(shown))\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    # one PNG of exactly figsize x dpi (no tight bounding box), as a kernel would send it
    assert out.strip() == "['image/png', 'text/plain'] PNG (400, 300) 1"


def test_round_up_to_one_two_five():
    assert [plotting.round_up(v) for v in (0.05, 0.051, 0.12, 0.3, 999.9, 1000, 1001, 7)] == \
        [0.05, 0.1, 0.2, 0.5, 1000.0, 1000.0, 2000.0, 10.0]
    assert plotting.round_up(3.1e-7) == pytest.approx(5e-7)
    assert plotting.round_up(1.6, steps=(1, 1.5, 2, 3, 5, 7.5)) == 2.0
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="round_up needs a positive finite value; got"):
            plotting.round_up(bad)


def test_power_of_ten_labels_are_plain_text():
    label = plotting.power_of_ten_formatter()
    assert [label(v) for v in (1e-3, 1.0, 10.0, 1e12)] == ["10⁻³", "10⁰", "10¹", "10¹²"]
    assert [label(v) for v in (2e3, 0.0, -10.0, float("nan"))] == ["", "", "", ""]
    fig, ax = plt.subplots()
    ax.loglog([1e-2, 1e3], [1, 1e6])
    ax.xaxis.set_major_formatter(plotting.power_of_ten_formatter())
    fig.canvas.draw()
    shown = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert "10⁰" in shown and not any("$" in t for t in shown)
    plt.close(fig)


def test_draw_vanishing_triangle_marks_the_orthocenter(camera, cube):
    segments = [ck.image_segments(camera, s) for s in cube.segments]
    vps = [ck.vanishing_point(s) for s in segments]
    _, ax = plt.subplots()
    estimate = plotting.draw_vanishing_triangle(ax, segments, vps, camera=camera,
                                                center=camera.center)
    np.testing.assert_allclose(estimate, ck.orthocenter(*vps))
    assert ax.yaxis_inverted()
    labels = [line.get_label() for line in ax.get_lines()]
    assert "altitudes" in labels and "triangle" in labels
    # with the true aspect ratio the orthocenter is the image centre (Figure 6)
    _, ax = plt.subplots()
    estimate = plotting.draw_vanishing_triangle(ax, segments, vps,
                                                aspect_ratio=camera.aspect_ratio)
    np.testing.assert_allclose(estimate, camera.center, atol=1e-6)


def test_draw_vanishing_triangle_checks_its_input(camera, cube):
    segments = [ck.image_segments(camera, s) for s in cube.segments]
    _, ax = plt.subplots()
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        plotting.draw_vanishing_triangle(ax, segments, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="three families"):
        plotting.draw_vanishing_triangle(ax, segments[:2], np.zeros((3, 2)))


def test_plot_corner_errors_draws_the_widget_figure(camera, cube):
    from calibkit.beyond.render import render_target

    run = ck.corner_error_experiment(render_target(camera, cube), camera, cube.points, 1.0, 2.0,
                                     seed=3)
    fig = plotting.plot_corner_errors(run)
    left, right = fig.axes
    assert left.get_title() == "Corner errors, magnified 300 times"
    assert right.get_title().startswith(f"RMS {run.rms:.3f} px (red circle); fx ")
    assert fig.get_layout_engine() is None      # fixed margins, for a fast redraw
    lim = right.get_xlim()[1]
    plt.close(fig)
    live = plotting.LiveFigure(1, 2, figsize=(10, 4.4))
    assert plotting.plot_corner_errors(run, live=live) is live.figure
    right = live.axes[1]
    assert right.get_xlim()[1] == plotting.round_up(lim) >= lim     # a round range
    assert right.get_title().startswith(f"RMS {run.rms:.3f} px")
    expected = _full_draw(live)
    np.testing.assert_array_equal(live.render(), expected)


# -- the figures the chapter lacks: Figure 2 and Figure 5 (issue 24) ----------------------------


def test_draw_image_frames_shows_both_frames_the_centre_and_the_pixel(camera):
    fig, ax = plt.subplots()
    assert plotting.draw_image_frames(ax, camera, pixel_scale=(8.8 / 512, 6.6 / 512)) is ax
    fig.canvas.draw()
    texts = " ".join(t.get_text() for t in ax.texts)
    for key in ("$x_{im}$", "$y_{im}$", "$x$ (mm)", "$y$ (mm)", "$o_x = 256$", "$o_y = 256$",
                "$s_x$ = 17.2 µm", "$s_y$ = 12.9 µm", "(0, 0)"):
        assert key in texts, key
    arrows = [a for a in ax.texts if getattr(a, "arrow_patch", None) is not None]
    tips = {(round(a.xy[0]), round(a.xy[1])) for a in arrows}
    assert (256 - round(512 * 0.22), 256) in tips          # image-plane x points left
    assert (256, 256 - round(512 * 0.22)) in tips          # and y up
    assert ax.yaxis_inverted()                              # rows grow downwards


def test_draw_image_frames_defaults_to_the_chapter_camera():
    fig, ax = plt.subplots()
    plotting.draw_image_frames(ax)
    assert "$o_x = 256$ px" in [t.get_text() for t in ax.texts]


def test_orthocenter_proof_geometry_meets_the_proofs_claims():
    g = plotting.orthocenter_proof_geometry(focal=2.0)
    O, o, V, h = g["O"], g["o"], g["V"], g["h"]
    assert np.allclose(V[:, 2], 2.0) and np.allclose(o, [0, 0, 2.0])
    rays = V - O
    for i in range(3):                       # OV_i are mutually perpendicular
        j, k = (i + 1) % 3, (i + 2) % 3
        assert abs(rays[i] @ rays[j]) < 1e-9
        side = V[k] - V[j]
        assert abs((V[i] - h[i]) @ side) < 1e-9                 # h_i: foot of the altitude
        assert abs(np.cross(h[i] - V[i], o - V[i])[2]) < 1e-9   # o lies on the altitude


def test_orthocenter_proof_geometry_rejects_a_direction_in_the_image_plane():
    with pytest.raises(ValueError, match="parallel to the image plane"):
        plotting.orthocenter_proof_geometry(np.eye(3))


def test_draw_orthocenter_proof_draws_the_labelled_points_and_one_altitude_plane():
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    assert plotting.draw_orthocenter_proof(ax, altitude=1) is ax
    fig.canvas.draw()
    labels = {t.get_text().strip() for t in ax.texts}
    assert {"$O$", "$o$", "$V_1$", "$V_2$", "$V_3$", "$h_1$", "$h_2$", "$h_3$"} <= labels
    assert len(ax.collections) >= 2                      # the image plane and the altitude plane
    assert "$V_2$" in ax.get_title()


def test_draw_orthocenter_proof_needs_a_3d_axes():
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="3D axes"):
        plotting.draw_orthocenter_proof(ax)
