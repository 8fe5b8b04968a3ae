"""Tests of calibkit.chessboard: the board in OpenCV's sample photographs, against OpenCV.

OpenCV (``cv2``) is a test-only dependency.  The reference corners are
``cv2.findChessboardCornersSB`` followed by ``cv2.cornerSubPix`` with ``winSize=(5, 5)`` (the
window of OpenCV's own calibration regression test).  Run with ``-s`` to see the numbers.
"""

import re
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy import ndimage

import calibkit as ck
from calibkit.chessboard import PAGES, board_points, pattern_figure, read_image, to_grey

PATTERN = (9, 6)
SQUARE = 30.0
CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.001)


def _rms(a, b):
    return float(np.sqrt(np.mean(np.sum((np.asarray(a) - np.asarray(b)) ** 2, axis=1))))


@pytest.fixture(scope="module")
def photos(data_dir):
    """The 13 + 13 OpenCV sample photographs (skips without the data directory)."""
    folder = Path(data_dir) / "opencv-chessboard-left-right"
    if not folder.is_dir():
        pytest.skip(f"real data not found at {folder} (data set 'opencv-chessboard-left-right' "
                    f"is missing from the data directory)")
    files = sorted(folder.glob("left*.jpg")) + sorted(folder.glob("right*.jpg"))
    assert len(files) == 26
    return files


def _opencv_corners(grey):
    """SB (default flags, then EXHAUSTIVE | ACCURACY) + cornerSubPix((5, 5)), and SB's own.

    Neither SB setting finds left05; there the classic detector's corners, reversed (its order is
    the reverse of SB's on every other photo), stand in.  Returns (refined, sb_raw or None).
    """
    sb = None
    for flags in (0, cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY):
        ok, c = cv2.findChessboardCornersSB(grey, PATTERN, flags=flags)
        if ok:
            sb = c.reshape(-1, 2)
            break
    if sb is None:
        ok, c = cv2.findChessboardCorners(grey, PATTERN)
        assert ok
        start = c.reshape(-1, 2)[::-1]
    else:
        start = sb
    refined = cv2.cornerSubPix(grey, start.reshape(-1, 1, 2).astype(np.float32).copy(), (5, 5),
                               (-1, -1), CRITERIA).reshape(-1, 2)
    return refined.astype(float), sb


@pytest.fixture(scope="module")
def detections(photos):
    """Per photo: file, grey image, our corners (both refinements), OpenCV's."""
    out = []
    for f in photos:
        grey = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        ours = ck.find_chessboard(read_image(f), PATTERN)
        saddle = ck.find_chessboard(read_image(f), PATTERN, refine="saddle")
        ref, sb = _opencv_corners(grey)
        out.append({"file": f.name, "grey": grey, "ours": ours, "saddle": saddle, "ref": ref,
                    "sb": sb})
    return out


# ---------------------------------------------------------------------- the sample photos


def test_finds_every_board_in_the_sample_photos(detections):
    missed = [d["file"] for d in detections if d["ours"] is None]
    assert missed == []
    assert all(d["ours"].shape == (54, 2) for d in detections)


def test_corners_agree_with_opencv_within_a_tenth_of_a_pixel(detections):
    rms = {d["file"]: _rms(d["ours"], d["ref"]) for d in detections}
    worst = max(np.hypot(*(d["ours"] - d["ref"]).T).max() for d in detections)
    print(f"\nper-view RMS vs SB + cornerSubPix(5x5): median {np.median(list(rms.values())):.3f}"
          f" px, max {max(rms.values()):.3f} px ({max(rms, key=rms.get)}); largest single "
          f"corner {worst:.3f} px")
    assert max(rms.values()) < 0.1, rms


def test_order_is_findChessboardCornersSB_order(detections):
    """Same corner at the same index as SB's own output (before any cornerSubPix), and the
    classic detector's order is the reverse."""
    compared = 0
    for d in detections:
        if d["sb"] is not None:
            assert np.hypot(*(d["ours"] - d["sb"]).T).max() < 2.0, d["file"]
            compared += 1
        ok, classic = cv2.findChessboardCorners(d["grey"], PATTERN)
        assert ok
        assert np.hypot(*(d["ours"] - classic.reshape(-1, 2)[::-1]).T).max() < 5.0, d["file"]
    assert compared >= 22                       # SB misses at most left05 even exhaustively
    corners = detections[0]["ours"]
    u, v = corners[1] - corners[0], corners[9] - corners[0]
    assert u[0] * v[1] - u[1] * v[0] > 0        # rows turn clockwise into columns on screen


def _calibrate(views):
    obj = board_points(PATTERN, SQUARE).astype(np.float32)
    rms, K, dist, _, _ = cv2.calibrateCamera([obj] * len(views),
                                             [v.astype(np.float32) for v in views], (640, 480),
                                             None, None)
    return rms, K, dist.ravel()


@pytest.mark.parametrize("side", ["left", "right"])
def test_calibration_from_our_corners_is_no_worse_than_from_opencvs(detections, side):
    views = [d for d in detections if d["file"].startswith(side)]
    rms_ours, K_ours, _ = _calibrate([d["ours"] for d in views])
    rms_cv, K_cv, _ = _calibrate([d["ref"] for d in views])
    rms_saddle, K_saddle, _ = _calibrate([d["saddle"] for d in views])
    print(f"\n{side}: calibrateCamera RMS from OpenCV's corners {rms_cv:.4f} px, ours "
          f"{rms_ours:.4f} px, ours with refine='saddle' {rms_saddle:.4f} px; fx {K_cv[0, 0]:.2f}"
          f" / {K_ours[0, 0]:.2f} / {K_saddle[0, 0]:.2f}")
    assert rms_ours <= rms_cv
    assert rms_saddle < rms_cv - 0.02
    # the same camera: principal point and focal lengths within a pixel
    assert np.abs(K_ours - K_cv).max() < 1.0
    assert np.abs(K_saddle - K_cv).max() < 2.0


def test_saddle_refinement_lands_near_opencv_too(detections):
    rms = [_rms(d["saddle"], d["ref"]) for d in detections]
    assert max(rms) < 0.3


def test_accepts_rgb_arrays_files_and_uint8_alike(photos):
    f = photos[0]
    grey = np.asarray(cv2.imread(str(f), cv2.IMREAD_GRAYSCALE))
    a = ck.find_chessboard(grey, PATTERN)
    b = ck.find_chessboard(np.dstack([grey] * 3), PATTERN)
    c = ck.find_chessboard(f, PATTERN)
    d = ck.find_chessboard(str(f), PATTERN)
    e = ck.find_chessboard(grey / 255.0, PATTERN)
    for other in (b, c, d, e):
        assert np.abs(other - a).max() < 1e-6


def test_transposed_pattern_size_gives_opencvs_order_for_it(photos):
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE)
    ok, sb = cv2.findChessboardCornersSB(grey, (6, 9))
    ours = ck.find_chessboard(grey, (6, 9))
    assert ok and ours is not None
    assert np.hypot(*(ours - sb.reshape(-1, 2)).T).max() < 2.0


@pytest.mark.parametrize("turn", [1, 2, 3])
@pytest.mark.parametrize("mirror", [False, True])
def test_turned_and_mirrored_photos_keep_the_order_rule(photos, turn, mirror):
    """The order follows the board (first square white, clockwise winding), not the image."""
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE)
    base = ck.find_chessboard(grey, PATTERN)
    img = np.rot90(grey, turn)
    img = np.ascontiguousarray(img[:, ::-1] if mirror else img)
    ours = ck.find_chessboard(img, PATTERN)
    assert ours is not None
    u, v = ours[1] - ours[0], ours[9] - ours[0]
    assert u[0] * v[1] - u[1] * v[0] > 0
    centre = 0.25 * (ours[0] + ours[1] + ours[9] + ours[10])
    smooth = ndimage.gaussian_filter(img.astype(float), 1.0)
    level = smooth[int(round(centre[1])), int(round(centre[0]))]
    assert level > np.median(img)                # the first square is the white one
    ok, sb = cv2.findChessboardCornersSB(img, PATTERN,
                                         flags=cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY)
    if ok:
        assert np.hypot(*(ours - sb.reshape(-1, 2)).T).max() < 2.0
    # the same physical corners as in the upright photo: map them back through the flips
    back = ours.copy()
    if mirror:
        back[:, 0] = img.shape[1] - 1 - back[:, 0]
    shape = np.rot90(grey, turn).shape
    for _ in range(turn):        # undo one np.rot90: new[i, j] = old[j, w_old - 1 - i]
        w_old = shape[0]
        back = np.column_stack([w_old - 1 - back[:, 1], back[:, 0]])
        shape = shape[::-1]
    if mirror:                   # a mirror image flips the winding: the other white corner
        nearest = np.hypot(*(back[:, None] - base[None]).transpose(2, 0, 1)).min(axis=1)
        assert nearest.max() < 0.05
    else:                        # a turn keeps it: the same corner at the same index
        assert np.hypot(*(back - base).T).max() < 0.05


# ------------------------------------------------------------------- no board, or not whole


def test_none_when_part_of_the_board_is_cut_away(photos):
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE)
    corners = ck.find_chessboard(grey, PATTERN)
    x_cut = int(np.sort(corners[:, 0])[30])              # through the middle of the board
    assert ck.find_chessboard(grey[:, :x_cut], PATTERN) is None
    y_cut = int(np.sort(corners[:, 1])[20])
    assert ck.find_chessboard(grey[y_cut:], PATTERN) is None


def test_none_for_a_blank_or_noise_image():
    assert ck.find_chessboard(np.zeros((480, 640), np.uint8), PATTERN) is None
    assert ck.find_chessboard(np.full((480, 640), 200.0), PATTERN) is None
    rng = np.random.default_rng(0)
    assert ck.find_chessboard(rng.uniform(0, 255, (480, 640)), PATTERN) is None


@pytest.mark.parametrize("other", [(8, 6), (10, 6), (9, 5), (9, 7), (7, 5), (10, 7)])
def test_none_for_another_pattern_size(photos, other):
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE)
    assert ck.find_chessboard(grey, other) is None


def test_none_for_other_sizes_on_every_photo(detections):
    found = [(d["file"], p) for d in detections for p in ((8, 6), (10, 6))
             if ck.find_chessboard(d["grey"], p) is not None]
    assert found == []


# ------------------------------------------------------------------------------ bad input


@pytest.mark.parametrize("image, message", [
    (np.zeros(100), r"image must be a grey-level \(h, w\) array or an RGB \(h, w, 3\) array; "
                    r"got shape \(100,\)"),
    (np.zeros((20, 20, 2)), r"got shape \(20, 20, 2\)"),
    (np.zeros((2, 20, 20, 3)), r"got shape \(2, 20, 20, 3\)"),
    (np.zeros((20, 20), bool), r"image must hold integer or floating-point grey levels .*bool"),
    (np.zeros((20, 20), complex), r"got dtype complex128"),
    (np.array([["a"] * 20] * 20), r"integer or floating-point"),
    (np.zeros((8, 20)), r"image must be at least 16 x 16 pixels; got shape \(8, 20\)"),
    (np.full((20, 20), np.nan), r"image contains non-finite values"),
])
def test_bad_image_raises_a_clear_error(image, message):
    with pytest.raises(ValueError, match=message):
        ck.find_chessboard(image, PATTERN)


@pytest.mark.parametrize("pattern", [(9,), (9, 6, 1), 9, "9x6", (9.0, 6), (9, 1), (1, 6),
                                     (True, 6), (-9, 6), None])
def test_bad_pattern_size_raises_a_clear_error(pattern):
    with pytest.raises(ValueError, match=r"pattern_size must be two integers"):
        ck.find_chessboard(np.zeros((32, 32)), pattern)


def test_bad_pattern_size_message_says_how_opencv_counts():
    with pytest.raises(ValueError, match=r"inner corners, as OpenCV's patternSize, e.g. \(9, 6\) "
                                         r"for a board of 10 x 7 squares; got \(9, 1\)"):
        ck.find_chessboard(np.zeros((32, 32)), (9, 1))


def test_bad_refine_and_sigma_raise():
    with pytest.raises(ValueError, match=r"refine must be 'gradient' .* or 'saddle' .*; "
                                         r"got 'harris'"):
        ck.find_chessboard(np.zeros((32, 32)), PATTERN, refine="harris")
    with pytest.raises(ValueError, match=r"sigma must be a positive scale in px, or None; got -1"):
        ck.find_chessboard(np.zeros((32, 32)), PATTERN, sigma=-1)


def test_unreadable_and_missing_files(tmp_path):
    bad = tmp_path / "notes.jpg"
    bad.write_text("not an image")
    with pytest.raises(ValueError, match=r"cannot read .*notes.jpg as an image"):
        ck.find_chessboard(bad, PATTERN)
    with pytest.raises(FileNotFoundError, match=r"image file not found: .*nothing.png"):
        ck.find_chessboard(tmp_path / "nothing.png", PATTERN)


def test_to_grey_uses_bt601_luma():
    rgb = np.zeros((16, 16, 3))
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 100, 50, 10
    assert np.allclose(to_grey(rgb), 0.299 * 100 + 0.587 * 50 + 0.114 * 10)
    rgba = np.concatenate([rgb, np.full((16, 16, 1), 255)], axis=2)
    assert np.allclose(to_grey(rgba), to_grey(rgb))


def test_board_points():
    pts = board_points((9, 6), 30)
    assert pts.shape == (54, 3)
    assert np.allclose(pts[1], (30, 0, 0)) and np.allclose(pts[9], (0, 30, 0))
    with pytest.raises(ValueError, match=r"square must be a positive side length"):
        board_points((9, 6), 0)


# ------------------------------------------------------------------------------ the pattern


def _media_box_mm(path):
    boxes = re.findall(rb"/MediaBox\s*\[\s*([-\d.\s]+)\]", Path(path).read_bytes())
    assert len(boxes) == 1                                    # one page
    x0, y0, x1, y1 = map(float, boxes[0].split())
    return (x1 - x0) * 25.4 / 72, (y1 - y0) * 25.4 / 72


@pytest.mark.parametrize("kwargs, page", [
    ({}, (420.0, 297.0)),                                      # 30 mm squares need A3
    ({"square": 20.0}, (297.0, 210.0)),                        # A4 landscape
    ({"square": 20.0, "page": "Letter"}, (279.4, 215.9)),
    ({"pattern": (4, 6), "square": 25.0, "page": "A4"}, (210.0, 297.0)),   # portrait
])
def test_pattern_pdf_has_the_page_size(tmp_path, kwargs, page):
    path = ck.chessboard_pattern(tmp_path / "board.pdf", **kwargs)
    assert path.exists() and path.read_bytes().startswith(b"%PDF")
    assert np.allclose(_media_box_mm(path), page, atol=0.01)


@pytest.mark.parametrize("pattern, square", [((9, 6), 20.0), ((7, 4), 25.0), ((6, 9), 18.0)])
def test_pattern_raster_has_squares_of_the_requested_size(pattern, square):
    """Render the PDF's figure with Agg at 150 dpi; our own detector finds the board, and the
    corner spacing is square * dpi / 25.4 px."""
    dpi = 150
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig, layout = pattern_figure(pattern, square)
    fig.set_dpi(dpi)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    raster = np.asarray(canvas.buffer_rgba())[..., :3]
    w_mm, h_mm = layout["size_mm"]
    # Agg truncates the size in pixels
    assert raster.shape[:2] == (int(h_mm / 25.4 * dpi), int(w_mm / 25.4 * dpi))
    corners = ck.find_chessboard(raster, pattern)
    assert corners is not None
    cols, rows = pattern
    grid = corners.reshape(rows, cols, 2)
    step = square * dpi / 25.4
    along = np.hypot(*np.diff(grid, axis=1).reshape(-1, 2).T)
    across = np.hypot(*np.diff(grid, axis=0).reshape(-1, 2).T)
    # Agg snaps each square's edges to whole pixels: single steps are within a pixel, the
    # board's extent within a pixel over all of it
    assert np.abs(along - step).max() <= 1.01 and np.abs(across - step).max() <= 1.01
    extent = np.hypot(*(grid[:, -1] - grid[:, 0]).T), np.hypot(*(grid[-1] - grid[0]).T)
    assert np.allclose(extent[0], (cols - 1) * step, atol=1.01)
    assert np.allclose(extent[1], (rows - 1) * step, atol=1.01)
    # the squares sit where the layout says (y up in mm, y down in pixels)
    x0, y0, x1, y1 = layout["board_mm"]
    # (pixel i covers [i, i + 1) * 25.4 / dpi mm; snapping moves edges by up to a pixel)
    first_mm = (np.array([corners[:, 0].min(), corners[:, 1].min()]) + 0.5) * 25.4 / dpi
    assert np.allclose(first_mm, (x0 + square, h_mm - y1 + square), atol=25.4 / dpi * 1.01)


def test_pattern_ruler_is_100_mm():
    fig, layout = pattern_figure((9, 6), 20.0)
    x0, _, x1 = layout["ruler_mm"]
    assert x1 - x0 == pytest.approx(100.0)
    ax = fig.axes[0]
    assert ax.get_xlim() == (0.0, layout["size_mm"][0])
    pos = ax.get_position()
    assert (pos.x0, pos.y0, pos.x1, pos.y1) == (0, 0, 1, 1)
    texts = " ".join(t.get_text() for t in ax.texts)
    assert "9 x 6 inner corners (10 x 7 squares)" in texts and "square 20 mm" in texts


def test_pattern_bad_input(tmp_path):
    with pytest.raises(ValueError, match=r"do not fit on A4 with 15 mm margins; use square <= "
                                         r"22 mm, or a larger page"):
        ck.chessboard_pattern(tmp_path / "b.pdf", (9, 6), 30.0, page="A4")
    with pytest.raises(ValueError, match=r"page must be 'auto', 'A4', 'Letter', 'A3'; "
                                         r"got 'B5'"):
        ck.chessboard_pattern(tmp_path / "b.pdf", page="B5")
    with pytest.raises(ValueError, match=r"square must be a positive side length in mm"):
        ck.chessboard_pattern(tmp_path / "b.pdf", square=-3)
    with pytest.raises(ValueError, match=r"pattern_size must be two integers"):
        ck.chessboard_pattern(tmp_path / "b.pdf", pattern=(9, 0))
    with pytest.raises(ValueError, match=r"path must name a .pdf file; got '.*b.png'"):
        ck.chessboard_pattern(tmp_path / "b.png")
    assert set(PAGES) == {"A4", "Letter", "A3"}
