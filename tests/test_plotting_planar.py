"""The figures of a planar calibration (calibkit.plotting, notebook 10 and --report)."""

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


def test_residual_vectors_one_arrow_per_corner(fit):
    result, images = fit
    fig, ax = plt.subplots()
    plotting.plot_residual_vectors(ax, result, images, magnify=100)
    assert sum(len(q.U) for q in ax.collections) == 4 * 54
    assert ax.get_ylim() == (480, 0) and "x 100" in ax.get_title()
    plt.close(fig)


def test_coverage_counts_every_corner(fit):
    result, images = fit
    fig, ax = plt.subplots()
    im = plotting.plot_coverage(ax, images + [None], (640, 480), cells=(4, 3))
    assert im.get_array().sum() == 4 * 54 and im.get_array().shape == (3, 4)
    plt.close(fig)


def test_projection_uncertainty_map_matches_the_function(fit):
    result, _ = fit
    fig, ax = plt.subplots()
    im = plotting.plot_projection_uncertainty(ax, result, step=160)
    expected = ck.planar.projection_uncertainty(result, [[0.0, 0.0], [320.0, 160.0]])
    data = im.get_array()
    np.testing.assert_allclose([data[0, 0], data[1, 2]], expected)
    plt.close(fig)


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
