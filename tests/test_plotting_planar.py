"""The figures of a planar calibration (calibkit.tooling.plotting, notebook 10 and --report)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

import calibkit as ck  # noqa: E402
from calibkit import plotting  # noqa: E402

BOARD = ck.board_points((9, 6), 30.0)
K = np.array([[800.0, 0, 320], [0, 790, 240], [0, 0, 1]])


@pytest.fixture(scope="module")
def fit():
    rng = np.random.default_rng(5)
    cams, images = [], []
    for r in [(0.4, 0, 0), (0, 0.4, 0), (-0.3, -0.3, 0.2), (0.3, -0.3, -0.4)]:
        R = Rotation.from_rotvec(r).as_matrix()
        cam = ck.Camera.from_opencv(K, R, R @ [-120, -75, 0] + [0, 0, 550],
                                    [-0.2, 0.05, 0, 0, 0])
        cams.append(cam)
        images.append(cam.project(BOARD) + rng.normal(0, 0.2, (54, 2)))
    return ck.calibrate_planar([BOARD] * 4, images, (640, 480)), images


def test_view_rms_bars_mark_the_worst_view(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    plotting.plot_view_rms(ax, result.view_rms, ["a", "b", "c", "d"], overall=result.rms)
    bars = ax.patches
    assert len(bars) == 4
    worst = int(np.argmax(result.view_rms))
    assert bars[worst].get_facecolor() != bars[(worst + 1) % 4].get_facecolor()
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a", "b", "c", "d"]
    plt.close(fig)


def test_view_rms_lists_the_photos_not_used_and_why(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    plotting.plot_view_rms(ax, result.view_rms, ["a", "b", "c", "d"], overall=result.rms,
                           rejected={"e.jpg": "board not found", "f.txt": "not an image"})
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a", "b", "c", "d", "e.jpg",
                                                            "f.txt"]
    assert [t.get_text() for t in ax.texts] == ["not used: board not found",
                                                "not used: not an image"]
    assert ax.get_title() == "4 photos used, 2 not used"
    plt.close(fig)


def test_residual_vectors_one_arrow_per_corner(fit):
    result, images = fit
    fig, ax = plt.subplots()
    plotting.plot_residual_vectors(ax, result, images, magnify=100)
    assert sum(len(q.U) for q in ax.collections) == 4 * 54
    assert ax.get_ylim() == (480, 0) and "x 100" in ax.get_title()
    # the scale: an arrow of a round length, labelled, 100 x as long on the drawing
    key = next(a for a in ax.artists if hasattr(a, "U"))
    lengths = np.hypot(*np.concatenate(result.residuals).T)
    assert key.U == plotting.round_up(np.percentile(lengths, 90))
    assert key.text.get_text() == f"{key.U:g} px"
    assert ax.get_xlabel() == "x (px)" and ax.get_ylabel() == "y (px)"
    plt.close(fig)


def test_residual_histogram_against_the_estimated_noise(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    plotting.plot_residual_histogram(ax, result, bins=20)
    res = np.concatenate(result.residuals)
    x_bars = ax.patches[:20]
    widths = [b.get_width() for b in x_bars]
    assert sum(b.get_height() * w for b, w in zip(x_bars, widths, strict=True)) == \
        pytest.approx(1.0)                                   # a density
    curve = ax.lines[0]
    t, y = curve.get_data()
    i = np.argmin(np.abs(t))
    assert y[i] == pytest.approx(1 / (result.sigma * np.sqrt(2 * np.pi)), rel=1e-3)
    outside = int(np.sum(np.abs(res) > 3 * result.sigma))
    assert f": {outside} beyond 3 sigma" in ax.get_title()
    plt.close(fig)


def test_residual_radius_rings(fit):
    result, images = fit
    fig, ax = plt.subplots()
    plotting.plot_residual_radius(ax, result, images, bins=4)
    dots, rings, expected = ax.lines
    points = np.concatenate(images)
    radius = np.hypot(points[:, 0] - result.K[0, 2], points[:, 1] - result.K[1, 2])
    np.testing.assert_allclose(dots.get_xdata(), radius)
    length = np.hypot(*np.concatenate(result.residuals).T)
    assert np.sqrt(np.mean(length**2)) == pytest.approx(result.rms)
    assert len(rings.get_xdata()) == 4
    assert expected.get_ydata()[0] == pytest.approx(np.sqrt(2) * result.sigma)
    plt.close(fig)


def test_coverage_counts_every_corner(fit):
    result, images = fit
    fig, ax = plt.subplots()
    im = plotting.plot_coverage(ax, images + [None], (640, 480), cells=(4, 3))
    assert im.get_array().sum() == 4 * 54 and im.get_array().shape == (3, 4)
    assert ax.get_xlabel() == "x (px)" and ax.get_ylabel() == "y (px)"
    plt.close(fig)


def test_projection_uncertainty_map_matches_the_function(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    im = plotting.plot_projection_uncertainty(ax, result, columns=4)
    data = np.ma.filled(im.get_array(), np.nan)
    assert data.shape == (4, 5)                      # 640 x 480 in cells of 160 px
    xs, ys = np.linspace(0, 639, 5), np.linspace(0, 479, 4)
    expected = ck.planar.projection_uncertainty(result, [[xs[2], ys[1]], [xs[3], ys[2]],
                                                         [xs[4], ys[3]]])
    np.testing.assert_allclose([data[1, 2], data[2, 3], data[3, 4]], expected)
    # this fit's five terms fold back in the far corner: no ray there, left blank
    assert np.all(np.isfinite(expected[:2])) and np.isnan(expected[2])
    assert "poses held" not in ax.get_title()
    held = plotting.plot_projection_uncertainty(ax, result, columns=4, fixed_poses=True)
    assert held.get_array()[1, 2] > data[1, 2]      # the poses absorb part of the centre's error
    plt.close(fig)


def test_board_poses_put_each_board_where_the_calibration_did(fit):
    result, _ = fit
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    plotting.plot_board_poses(ax, result, BOARD)
    R = Rotation.from_rotvec(result.rvecs).as_matrix()
    outlines = [line for line in ax.lines if len(line.get_data_3d()[0]) == 5][1:]
    assert len(outlines) == 4
    for line, Ri, ti in zip(outlines, R, result.tvecs, strict=True):
        x, z, minus_y = line.get_data_3d()
        first = BOARD[0] @ Ri.T + ti                   # the board's first corner, camera frame
        np.testing.assert_allclose([x[0], -minus_y[0], z[0]], first, atol=1e-9)
    assert [t.get_text() for t in ax.texts][1:] == ["0", "1", "2", "3"]
    assert "4 boards in the camera's frame" in ax.get_title()
    plt.close(fig)


def test_distortion_map_is_the_displacement_of_the_lens(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    im = plotting.plot_distortion(ax, result, columns=4)
    data = im.get_array()
    xs, ys = np.linspace(0, 639, 5), np.linspace(0, 479, 4)
    pinhole = ck.Camera.from_opencv(result.K, np.eye(3), [0, 0, 0])
    lens = ck.Camera.from_opencv(result.K, np.eye(3), [0, 0, 0], result.dist)
    K = result.K
    ray = [(xs[0] - K[0, 2]) / K[0, 0], (ys[0] - K[1, 2]) / K[1, 1], 1.0]
    moved = lens.project([ray])[0] - pinhole.project([ray])[0]
    assert data[0, 0] == pytest.approx(np.hypot(*moved))
    assert data[0, 0] > 20 and data.min() < 1          # k1 = -0.2: the corner moves, not the centre
    plt.close(fig)


def test_correlation_matrix_and_the_warning(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    im = plotting.plot_correlation(ax, result)
    corr = im.get_array()
    se = np.sqrt(np.diag(result.intrinsic_covariance))
    np.testing.assert_allclose(corr, result.intrinsic_covariance / np.outer(se, se))
    assert len(ax.texts) == 81 and ax.texts[1].get_text() == f"{corr[0, 1]:.2f}"
    assert [t.get_text() for t in ax.get_xticklabels()] == list(result.intrinsic_names)
    assert ax.get_title() == "correlation of the terms (every term determined)"
    plotting.plot_correlation(ax, result, {"k3": "..."})
    assert ax.get_title().endswith("NOT determined by the views: k3")
    plt.close(fig)


def test_report_figures_are_all_there(fit):
    result, images = fit
    photo = np.full((480, 640), 128, dtype=np.uint8)
    figures = plotting.report_figures(result, images, BOARD, names=list("abcd"),
                                      rejected={"e": "board not found"},
                                      photos=(list("abcde"), [photo] * 5, images + [None]),
                                      pattern_size=(9, 6))
    assert list(figures) == ["view_rms", "residuals", "residual_histogram", "residual_radius",
                             "coverage", "board_poses", "distortion", "correlation",
                             "projection_uncertainty", "detections"]
    assert len(figures["detections"].axes) == 8


def test_detection_and_cube_drawings(fit):
    result, images = fit
    photo = np.full((480, 640), 128, dtype=np.uint8)
    fig, axes = plt.subplots(1, 3)
    plotting.draw_detection(axes[0], photo, images[0], (9, 6), title="view 0")
    assert len(axes[0].lines) == 4 and axes[0].get_title() == "view 0"
    plotting.draw_detection(axes[1], photo, None)
    assert axes[1].texts[0].get_text() == "board not found"
    plotting.draw_cube_on_board(axes[2], photo, result.cameras[0], 60.0)
    # the base of the cube is where the board's corner squares are
    base = np.vstack(axes[2].patches[0].get_xy())[:4]
    np.testing.assert_allclose(base, result.cameras[0].project(
        [[0, 0, 0], [60, 0, 0], [60, 60, 0], [0, 60, 0]]), atol=1e-9)
    assert axes[2].get_xlim() == (-0.5, 639.5)
    plt.close(fig)


def _outside(fig):
    """The axes of ``fig`` whose drawn artists (tick labels, titles, axis labels, as
    ``get_tightbbox`` measures them) reach beyond the figure's edge (1 px tolerance)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    return [i for i, ax in enumerate(fig.axes) if ax.get_visible() and (
        lambda e: e.x0 < box.x0 - 1 or e.y0 < box.y0 - 1 or e.x1 > box.x1 + 1
        or e.y1 > box.y1 + 1)(ax.get_tightbbox(renderer))]


@pytest.mark.parametrize("size", [(640, 480), (480, 640), (360, 640)])
def test_report_layout_keeps_every_label_in_the_figure(size):
    """The report's figures have fixed layouts (no layout engine): every tick label, title and
    colour bar label stays inside its figure, for long photo names, five undetermined terms
    and landscape, portrait and 9:16 frames, and the colour bars sit beside their axes, not
    over them."""
    Kp = np.array([[800.0, 0, size[0] / 2], [0, 800, size[1] / 2], [0, 0, 1]])
    rng = np.random.default_rng(2)
    images = []
    for r in [(0.3, 0, 0), (0, 0.3, 0), (-0.2, -0.3, 0.1), (0.25, -0.2, -0.3)]:
        R = Rotation.from_rotvec(r).as_matrix()
        cam = ck.Camera.from_opencv(Kp, R, R @ [-120, -75, 0] + [0, 0, 600],
                                    [-0.1, 0.02, 0, 0, 0])
        images.append(cam.project(BOARD) + rng.normal(0, 0.2, (54, 2)))
    result = ck.calibrate_planar([BOARD] * 4, images, size)
    names = [f"IMG_2026122{i}_141500_portrait_mode.jpg" for i in range(4)]
    photo = np.full(size[::-1], 128, dtype=np.uint8)
    figures = plotting.report_figures(
        result, images, BOARD, names=names, rejected={"a_photo_with_a_long_name.heic":
                                                      "board not found"},
        undetermined=dict.fromkeys(["k1", "k2", "k3", "p1", "p2"], "..."),
        photos=(names + ["x.jpg"], [photo] * 5, images + [None]), pattern_size=(9, 6))
    for stem, fig in figures.items():
        assert fig.get_layout_engine() is None, stem
        assert _outside(fig) == [], stem
        boxes = [ax.get_position() for ax in fig.axes if ax.get_visible()]
        for i, a in enumerate(boxes):             # no two axes (plot, colour bar) overlap
            for b in boxes[i + 1:]:
                assert not a.overlaps(b), stem
    # the sheet's names are shortened to their cell, so they do not run into each other
    sheet = figures["detections"]
    renderer = sheet.canvas.get_renderer()
    for ax in sheet.axes[:5]:
        assert ax.title.get_window_extent(renderer).width <= ax.get_window_extent().width
    assert sheet.axes[0].get_title().startswith("IMG_") and "\u2026" in sheet.axes[0].get_title()
    assert sheet.axes[4].get_title() == "x.jpg"
    # an image axes fills its box exactly: the frame's aspect, at its size
    ax = figures["coverage"].axes[0]
    w, h = ax.get_window_extent().size
    assert w / h == pytest.approx(size[0] / size[1], rel=0.01)


def test_detection_sheet_draws_thumbnails_at_the_photos_coordinates(fit):
    _, images = fit
    photo = np.tile(np.arange(640, dtype=np.uint8) % 2 * 255, (480, 1))   # 1 px stripes
    fig = plotting.plot_detection_sheet(["a", "b"], [photo, photo], [images[0], None], (9, 6),
                                        size=2.0)
    ax = fig.axes[0]
    thumb = ax.images[0]
    assert max(thumb.get_array().shape) <= 200                  # reduced to the cell's pixels
    assert thumb.get_extent() == [-0.5, 639.5, 479.5, -0.5]     # drawn over the whole photo
    assert np.allclose(thumb.get_array(), 127, atol=1)          # averaged, not subsampled
    np.testing.assert_array_equal(ax.lines[1].get_xydata(), images[0])   # corners exact
    assert [a.get_title() for a in fig.axes] == ["a", "b"]


def test_figure_png_is_the_figure_in_rgb(fit):
    import io

    from PIL import Image

    result, _ = fit
    fig = plotting.report_figures(result, [*fit[1]], BOARD)["view_rms"]
    image = Image.open(io.BytesIO(plotting.figure_png(fig)))
    assert image.format == "PNG" and image.mode == "RGB"
    assert image.size == tuple(int(round(v)) for v in fig.bbox.size)
