"""Tests of calibkit.beyond.chessboard: the board in OpenCV's sample photographs, against OpenCV.

OpenCV (``cv2``) is a test-only dependency.  The reference corners are
``cv2.findChessboardCornersSB`` followed by ``cv2.cornerSubPix`` with ``winSize=(5, 5)`` (the
window of OpenCV's own calibration regression test).  Run with ``-s`` to see the numbers.
"""

import re
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

import calibkit as ck
from calibkit.beyond.chessboard import PAGES, board_points, pattern_figure, read_image, to_grey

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
    # the default refinement is cv2.cornerSubPix's own iteration: the same corners to a few
    # thousandths of a pixel, so the same RMS to a few ten-thousandths
    assert rms_ours <= rms_cv + 5e-4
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


# ------------------------------------------------------- harder photographs, with known truth


def render_board(pattern, H, shape=(480, 640), k=0.0, f=500.0, background=110.0,
                 supersample=8, margin=0.5):
    """A chessboard seen through the homography H (board squares -> ideal pixels) and a radial
    distortion: the ideal point p_u shows at p_d with p_u - c = (p_d - c)(1 + k |p_d - c|^2 /
    f^2), c the image centre (k > 0: barrel).  Inner corner (i, j) is at board point (i, j);
    the squares span [-1, cols] x [-1, rows], in a white margin of ``margin`` squares.  Returns the
    image (grey levels 0-255, box-filtered over supersample^2 samples per pixel) and the true
    corners, in board order (row j of cols corners).  Keep supersample even: an odd one puts a
    sample on every edge through a pixel centre, which moves that edge by a fraction of a px.
    Point samples place an edge parallel to a pixel axis only to 1/supersample px (an edge at
    x.875 lies on a sample with 4): with 4 an axis-aligned sharp board renders up to 0.23 px RMS
    off its true corners, with 8 up to 0.11, with 16 up to 0.05 (measured over 1/16 px phases),
    so 8 keeps the renderer's own error below the tests' tolerances."""
    cols, rows = pattern
    h, w = shape
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    Hinv = np.linalg.inv(H)

    def shade(x, y):
        pd = np.stack([x - c[0], y - c[1]], -1)
        pu = pd * (1 + k * (pd**2).sum(-1, keepdims=True) / f**2) + c
        q = pu @ Hinv[:, :2].T + Hinv[:, 2]
        u, v = q[..., 0] / q[..., 2], q[..., 1] / q[..., 2]
        board = (u >= -1) & (u < cols) & (v >= -1) & (v < rows)
        paper = (u >= -1 - margin) & (u < cols + margin) & (v >= -1 - margin) & \
            (v < rows + margin)
        black = (np.floor(u) + np.floor(v)) % 2 == 0
        return np.where(board, np.where(black, 20.0, 235.0), np.where(paper, 235.0, background))

    ys, xs = np.mgrid[0:h, 0:w].astype(float)
    image = shade(xs, ys)
    # supersample only where a pixel's neighbourhood is not of one shade
    mixed = ndimage.maximum_filter(image, 3) != ndimage.minimum_filter(image, 3)
    o = (np.arange(supersample) + 0.5) / supersample - 0.5
    dx, dy = (a.ravel() for a in np.meshgrid(o, o))
    acc = shade(xs[mixed][:, None] + dx, ys[mixed][:, None] + dy).mean(axis=1)
    image[mixed] = acc
    return image, board_corners(pattern, H, shape, k, f)


def board_corners(pattern, H, shape=(480, 640), k=0.0, f=500.0):
    """Where :func:`render_board` shows the inner corners (board order)."""
    cols, rows = pattern
    h, w = shape
    c = np.array([(w - 1) / 2, (h - 1) / 2])
    j, i = np.mgrid[0:rows, 0:cols]
    pu = np.column_stack([i.ravel(), j.ravel(), np.ones(i.size)]) @ H.T
    pu = pu[:, :2] / pu[:, 2:] - c
    rho_u = np.hypot(*pu.T)
    rho = rho_u.copy()
    for _ in range(50):                                   # Newton on rho (1 + k rho^2/f^2)
        rho -= (rho * (1 + k * rho**2 / f**2) - rho_u) / (1 + 3 * k * rho**2 / f**2)
    return c + pu * (rho / np.where(rho_u > 0, rho_u, 1))[:, None]


def _board_homography(pattern, centre, side, tilt_deg=0.0, turn_deg=0.0):
    """Board squares -> pixels: squares of ``side`` px around ``centre``, turned and tilted."""
    cols, rows = pattern
    t = np.radians(turn_deg)
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    A = np.eye(3)
    A[:2, :2] = side * R
    A[:2, 2] = centre - A[:2, :2] @ ((cols - 1) / 2, (rows - 1) / 2)
    P = np.eye(3)
    P[2, 0] = np.sin(np.radians(tilt_deg)) / (side * cols)      # perspective foreshortening
    C = np.eye(3)
    C[:2, 2] = -np.array(((cols - 1) / 2, (rows - 1) / 2))
    return A @ np.linalg.inv(C) @ P @ C


def _same_corners(found, truth, pattern):
    """RMS distance to the truth, after checking that found is the truth grid in one of its
    symmetric orders (rows to rows: never mislinked)."""
    cols, rows = pattern
    d = np.hypot(*(found[:, None] - truth[None]).transpose(2, 0, 1))
    perm = d.argmin(axis=1).reshape(rows, cols)
    ref = np.arange(cols * rows).reshape(rows, cols)
    assert any(np.array_equal(perm, p) for p in (ref, ref[::-1], ref[:, ::-1], ref[::-1, ::-1]))
    return _rms(found, truth[perm.ravel()])


@pytest.mark.parametrize("k, tilt, turn", [(0.0, 0.0, 5.0), (0.35, 0.0, 10.0), (0.35, 35.0, -20.0),
                                           (0.6, 20.0, 30.0)])
def test_strong_distortion_and_perspective_against_the_truth(k, tilt, turn):
    H = _board_homography(PATTERN, np.array([320.0, 240.0]), 52.0, tilt, turn)
    image, truth = render_board(PATTERN, H, k=k)
    for refine in ("gradient", "saddle"):
        found = ck.find_chessboard(image, PATTERN, refine=refine)
        assert found is not None, (k, tilt, turn, refine)
        rms = _same_corners(found, truth, PATTERN)
        print(f"\nk={k} tilt={tilt} turn={turn} {refine}: {rms:.3f} px from the truth")
        assert rms < 0.1


@st.composite
def board_views(draw):
    """A 9 x 6 board in a 640 x 480 view: any turn, tilted up to 40°, barrel distortion up to
    k = 0.5, blur up to 1.5 px and noise up to 6 grey levels.  A view whose board would reach
    past the image is shrunk (by 0.9 at a time) until the board and a square around it fit."""
    turn = draw(st.floats(-180, 180))
    tilt = draw(st.floats(-40, 40))
    k = draw(st.floats(0, 0.5))
    side = draw(st.floats(20, 45))
    centre = np.array([draw(st.floats(280, 360)), draw(st.floats(200, 280))])
    blur = draw(st.floats(0, 1.5))
    noise = draw(st.floats(0, 6))
    seed = draw(st.integers(0, 2**32 - 1))
    while True:
        H = _board_homography(PATTERN, centre, side, tilt, turn)
        truth = board_corners(PATTERN, H, k=k)
        step = np.hypot(*(truth[1] - truth[0]))
        lo, hi = truth.min(axis=0) - 1.5 * step, truth.max(axis=0) + 1.5 * step
        if lo.min() >= 0 and hi[0] <= 639 and hi[1] <= 479:
            break
        side *= 0.9
    return H, k, blur, noise, seed


@settings(max_examples=25, deadline=None)
@given(board_views())
def test_random_views_give_the_whole_board_in_opencvs_order(view):
    H, k, blur, noise, seed = view
    image, truth = render_board(PATTERN, H, k=k)
    if blur:
        image = ndimage.gaussian_filter(image, blur)
    image = image + np.random.default_rng(seed).normal(0, noise, image.shape)
    found = ck.find_chessboard(image, PATTERN)
    assert found is not None
    assert _same_corners(found, truth, PATTERN) < 0.15
    u, v = found[1] - found[0], found[9] - found[0]
    assert u[0] * v[1] - u[1] * v[0] > 0
    # the first square is white: its centre is lighter than the second square's
    smooth = ndimage.gaussian_filter(image, 1.0)
    first = 0.25 * (found[0] + found[1] + found[9] + found[10])
    second = 0.25 * (found[1] + found[2] + found[10] + found[11])
    level = ndimage.map_coordinates(smooth, [[first[1], second[1]], [first[0], second[0]]],
                                    order=1)
    assert level[0] > level[1]


@pytest.mark.parametrize("side", [6.0, 9.0, 14.0])
def test_small_squares(side):
    """Squares of 6 px and more are found, the saddle fit within a few hundredths of a pixel."""
    H = _board_homography(PATTERN, np.array([320.0, 240.0]), side, 10.0, 12.0)
    image, truth = render_board(PATTERN, H)
    assert _same_corners(ck.find_chessboard(image, PATTERN), truth, PATTERN) < 0.1
    assert _same_corners(ck.find_chessboard(image, PATTERN, refine="saddle"), truth,
                         PATTERN) < 0.05


@pytest.mark.parametrize("board", [(8, 6), (9, 7)])
def test_symmetric_boards_start_at_the_top_left(board):
    """cols + rows even: a half turn maps the board onto itself, and corner 0 is the one of
    the two candidates nearer the image's top left corner (smaller x + y)."""
    H = _board_homography(board, np.array([320.0, 240.0]), 40.0, 10.0, 12.0)
    image, truth = render_board(board, H, k=0.1)
    found = ck.find_chessboard(image, board)
    assert _same_corners(found, truth, board) < 0.1
    assert found[0].sum() < found[-1].sum()
    u, v = found[1] - found[0], found[board[0]] - found[0]
    assert u[0] * v[1] - u[1] * v[0] > 0
    turned = np.ascontiguousarray(np.rot90(image, 2))      # the same rule after a half turn
    again = ck.find_chessboard(turned, board)
    assert again[0].sum() < again[-1].sum()


@pytest.mark.parametrize("background", [20.0, 110.0, 235.0])
def test_board_without_a_white_margin(background):
    H = _board_homography(PATTERN, np.array([320.0, 240.0]), 44.0, 10.0, 12.0)
    image, truth = render_board(PATTERN, H, k=0.3, background=background, margin=0.0)
    assert _same_corners(ck.find_chessboard(image, PATTERN), truth, PATTERN) < 0.1


def test_distortion_bends_the_rows_by_pixels():
    """The test above is a real test of distortion: rows bend by several px."""
    H = _board_homography(PATTERN, np.array([320.0, 240.0]), 52.0, 0.0, 0.0)
    _, straight = render_board(PATTERN, H, k=0.0, supersample=1)
    _, bent = render_board(PATTERN, H, k=0.6, supersample=1)
    assert np.hypot(*(bent - straight).T).max() > 20


def test_board_close_to_the_image_border_is_found_and_a_cut_board_is_not():
    H = _board_homography(PATTERN, np.array([320.0, 240.0]), 60.0, 0.0, 0.0)
    image, truth = render_board(PATTERN, H)
    # move the board so that its last column of corners is 7 px from the right border
    dx = int(639 - 7 - truth[:, 0].max())
    moved = np.full_like(image, 110.0)
    moved[:, dx:] = image[:, :640 - dx]
    found = ck.find_chessboard(moved, PATTERN)
    assert found is not None
    assert _same_corners(found, truth + (dx, 0), PATTERN) < 0.1
    # a few px further and the last column is cut away
    cut = moved[:, :int(truth[:, 0].max() + dx) - 2]
    assert ck.find_chessboard(cut, PATTERN) is None


def test_uneven_light_noise_and_blur_in_a_photo(photos):
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE).astype(float)
    base = ck.find_chessboard(grey, PATTERN)
    h, w = grey.shape
    rng = np.random.default_rng(3)
    ramp = np.linspace(0.12, 1.0, w)[None, :] * np.linspace(0.5, 1.0, h)[:, None]
    cases = {
        "uneven light": grey * ramp,
        "noise 8 grey levels": grey + rng.normal(0, 8, grey.shape),
        "blur sigma 2": ndimage.gaussian_filter(grey, 2.0),
        "blur sigma 3.5": ndimage.gaussian_filter(grey, 3.5),
    }
    for name, image in cases.items():
        found = ck.find_chessboard(image, PATTERN)
        assert found is not None, name
        shift = _rms(found, base)
        print(f"\n{name}: {shift:.3f} px from the corners in the original photo")
        assert shift < (0.15 if name != "blur sigma 3.5" else 0.3), name


def test_a_large_photo_is_searched_reduced_and_refined_at_full_size(photos):
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE)
    big = cv2.resize(grey, (2240, 1680), interpolation=cv2.INTER_CUBIC)     # 3.5 x
    found = ck.find_chessboard(big, PATTERN)
    assert found is not None
    base = ck.find_chessboard(grey, PATTERN)
    # pixel centres: x_big = 3.5 (x + 0.5) - 0.5
    assert _rms(found, 3.5 * (base + 0.5) - 0.5) < 0.5


@pytest.mark.parametrize("board", [(10, 7), (10, 6), (9, 7), (8, 6), (9, 5), (8, 5)])
def test_none_on_a_board_with_other_counts(board):
    """A 9 x 6 grid is never cut out of a larger board, nor made up on a smaller one."""
    H = _board_homography(board, np.array([320.0, 240.0]), 44.0, 15.0, 8.0)
    image, _ = render_board(board, H, k=0.2)
    assert ck.find_chessboard(image, board) is not None          # the board itself is found
    assert ck.find_chessboard(image, PATTERN) is None


def test_none_when_the_outer_row_of_corners_is_just_outside(photos):
    """Cut a photo just beyond the last row of inner corners: the outer squares' edges with the
    paper look like corners to a careless detector, but the grid must not take them."""
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE)
    corners = ck.find_chessboard(grey, PATTERN).reshape(6, 9, 2)
    top = corners[:, :, 1].mean(axis=1).argmin()               # the row nearest the top
    y = int(np.floor(corners[top, :, 1].max())) + 4            # just below that row
    assert ck.find_chessboard(grey[y:], PATTERN) is None
    assert ck.find_chessboard(grey[y:], (9, 5)) is not None     # the 5 rows that are left


def test_none_when_a_corner_is_covered(photos):
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE).copy()
    corners = ck.find_chessboard(grey, PATTERN)
    x, y = np.round(corners[31]).astype(int)
    grey[y - 8:y + 9, x - 8:x + 9] = 128                       # a grey sticker on one corner
    assert ck.find_chessboard(grey, PATTERN) is None


@pytest.mark.parametrize("offset", [380, 420, 460])
def test_a_shadow_across_the_board(photos, offset):
    """A shadow (70 % darker, a penumbra of about 15 px) across the board, in three places.
    (findChessboardCornersSB finds none of these three; a hard shadow edge through the
    corners themselves defeats this detector too: it then returns None.)"""
    grey = cv2.imread(str(photos[0]), cv2.IMREAD_GRAYSCALE).astype(float)
    base = ck.find_chessboard(grey, PATTERN)
    yy, xx = np.mgrid[0:480, 0:640]
    light = 0.3 + 0.7 / (1 + np.exp(-(xx + 0.4 * yy - offset) / 15.0))
    found = ck.find_chessboard(grey * light, PATTERN)
    assert found is not None
    # the light's own gradient moves the edges' meeting point a little
    assert _rms(found, base) < 0.15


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


def test_read_image_colour_and_16_bit_files(tmp_path):
    from PIL import Image

    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    Image.fromarray(rgb).save(tmp_path / "c.png")
    assert np.allclose(read_image(tmp_path / "c.png"), to_grey(rgb), atol=0.5)
    deep = rng.integers(0, 65536, (20, 30), dtype=np.uint16)
    Image.fromarray(deep).save(tmp_path / "d.png")
    assert np.array_equal(read_image(tmp_path / "d.png"), deep.astype(float))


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


def _pdf_filled_quads(path):
    """The filled four-corner paths of the PDF's page (matplotlib writes each square as
    ``x y m``, three ``x y l``, ``h``, ``f``), in points."""
    import zlib

    data = Path(path).read_bytes()
    quads = []
    for stream in re.findall(rb"stream\r?\n(.*?)\r?\nendstream", data, re.S):
        try:
            text = zlib.decompress(stream).decode("latin-1")
        except zlib.error:
            continue
        number = r"(-?[\d.]+)"
        path_re = (rf"{number} {number} m\n" + rf"{number} {number} l\n" * 3 + r"h\n\nf")
        for m in re.finditer(path_re, text):
            quads.append(np.array(m.groups(), float).reshape(4, 2))
    return quads


@pytest.mark.parametrize("pattern, square", [((9, 6), 30.0), ((9, 6), 20.0), ((5, 8), 24.5)])
def test_pattern_pdf_squares_are_exactly_the_size_asked(tmp_path, pattern, square):
    """Read the squares from the PDF itself: (cols + 1) (rows + 1) / 2 black squares of
    ``square`` mm (to 0.001 mm), on a chessboard lattice."""
    path = ck.chessboard_pattern(tmp_path / "board.pdf", pattern, square)
    w_mm, h_mm = _media_box_mm(path)
    quads = [q * 25.4 / 72 for q in _pdf_filled_quads(path)]
    squares = [q for q in quads if np.ptp(q[:, 0]) < w_mm - 1]        # not the white page
    cols, rows = pattern
    assert len(squares) == -(-(cols + 1) * (rows + 1) // 2)
    sides = np.array([(np.ptp(q[:, 0]), np.ptp(q[:, 1])) for q in squares])
    assert np.allclose(sides, square, atol=1e-3)
    lower_left = np.array([q.min(axis=0) for q in squares])
    lattice = (lower_left - lower_left.min(axis=0)) / square
    assert np.allclose(lattice, np.round(lattice), atol=1e-4)
    i, j = np.round(lattice).astype(int).T
    assert np.ptp(i) == cols and np.ptp(j) == rows
    assert len(set((i + j) % 2)) == 1                                 # one colour: a chessboard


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


@pytest.mark.parametrize("rc", [{"figure.constrained_layout.use": True},
                                {"figure.autolayout": True}, {"savefig.bbox": "tight"}])
def test_pattern_scale_survives_matplotlib_settings(tmp_path, rc):
    """A style that lays figures out or crops them (as the course style may) must not move
    or scale the board."""
    import matplotlib

    with matplotlib.rc_context(rc):
        fig, layout = pattern_figure((9, 6), 20.0)
        pos = fig.axes[0].get_position()
        path = ck.chessboard_pattern(tmp_path / "board.pdf", (9, 6), 20.0)
    assert (pos.x0, pos.y0, pos.x1, pos.y1) == (0, 0, 1, 1)
    assert np.allclose(_media_box_mm(path), (297.0, 210.0), atol=0.01)
    sides = [np.ptp(q, axis=0) * 25.4 / 72 for q in _pdf_filled_quads(path)]
    assert np.allclose([s for s in sides if s[0] < 200], 20.0, atol=1e-3)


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


# --------------------------------------- hard photographs, rendered with their true corners

from hard_boards import CASES, render_photo, same_grid  # noqa: E402

SB_FLAGS = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY


def _order_rule_holds(corners, image, pattern):
    """find_chessboard's documented order: square (0, 0)-(1, 1) lighter, rows turning clockwise
    into the columns, and on a half-turn-symmetric board the first corner the top left one."""
    cols, _ = pattern
    u, v = corners[1] - corners[0], corners[cols] - corners[0]
    grey = ndimage.gaussian_filter(np.asarray(image, float), 1.0)

    def level(k):                                # the square right of and below corner k
        x, y = (corners[k] + corners[k + 1] + corners[k + cols] + corners[k + cols + 1]) / 4
        return grey[int(round(y)), int(round(x))]
    ok = u[0] * v[1] - u[1] * v[0] > 0 and level(0) > level(1)
    if sum(pattern) % 2 == 0:
        ok &= corners[0].sum() <= corners[-1].sum()
    return ok


@pytest.mark.parametrize("name", list(CASES))
def test_hard_photographs_are_found_in_order_at_the_true_corners(name):
    """Each hard case (tests/hard_boards.py), seeded: the whole board, never mislinked, in the
    documented order, near the true corners; and found wherever OpenCV's SB finds it."""
    kwargs = CASES[name]
    pattern = kwargs.get("pattern", (13, 12))
    image, truth = render_photo(seed=0, **kwargs)
    found = ck.find_chessboard(image, pattern)
    if image.size <= 2_000_000:                  # SB on 24 MP takes a minute: not in the tests
        ok, _ = cv2.findChessboardCornersSB(image, pattern, flags=SB_FLAGS)
        assert found is not None or not ok, "SB finds it, find_chessboard does not"
    assert found is not None
    rms = same_grid(found, truth, pattern)
    assert _order_rule_holds(found, image, pattern)
    scale = kwargs.get("upscale", 1)
    print(f"\n{name}: {rms:.3f} px RMS from the truth")
    assert rms < 0.15 * scale


def test_the_issue_set_in_twenty_seeded_views():
    """The issue's failing set, re-made: 13 x 12 corners of ~25 px squares printed to the edge,
    k1 = -0.25, a cluttered desk, in 20 poses (tilts and turns drawn from a seeded generator):
    every board found, at the truth, where SB finds them."""
    rng = np.random.default_rng(22)
    found = sb = 0
    for seed in range(20):
        tilt = tuple(rng.uniform(-25, 25, 2))
        kwargs = dict(tilt=tilt, turn=rng.uniform(-30, 30), square_px=rng.uniform(22, 27),
                      centre=tuple(rng.uniform(0.45, 0.55, 2)), light=rng.uniform(0, 0.5))
        image, truth = render_photo(seed=seed, **kwargs)
        corners = ck.find_chessboard(image, (13, 12))
        if corners is not None:
            found += 1
            assert same_grid(corners, truth, (13, 12)) < 0.15
        sb += cv2.findChessboardCornersSB(image, (13, 12), flags=SB_FLAGS)[0]
    print(f"\nthe issue's set, re-made: find_chessboard {found} of 20, SB {sb} of 20")
    assert found == 20 and found >= sb


@pytest.mark.parametrize("other", [(12, 12), (13, 11), (14, 12)])
def test_hard_photograph_of_another_size_gives_none(other):
    image, _ = render_photo(seed=0)
    assert ck.find_chessboard(image, other) is None


# ------------------------------------------------------- the other real photo sets, vs SB

#: set -> (pattern, glob, boards SB finds there with SB_FLAGS, as the set's SOURCE.txt says)
REAL_SETS = {
    "udacity-camera_cal": ((9, 6), "*.jpg", 18),
    "gesma-webcam": ((9, 6), "*.png", 14),
    "iphone6-video-frames": ((9, 7), "*.png", 14),
    "oppo-k10-phone": ((7, 9), "*.jpg", 14),
}


@pytest.mark.parametrize("name", list(REAL_SETS))
def test_real_sets_every_board_sb_finds_at_its_corners(data_dir, name):
    """On each real set: at least SB's count; on the sets up to 1280 px, every board SB finds
    (checked photo by photo), in SB's order (up to the half turn of a symmetric board), within
    0.05 px RMS of SB + cornerSubPix.  On the 12 MP phone, SB is not rerun (about 2 s a photo
    on an idle core, much more on a shared one): the count is checked against its SOURCE.txt."""
    pattern, glob, sb_count = REAL_SETS[name]
    folder = Path(data_dir) / name
    if not folder.is_dir():
        pytest.skip(f"real data not found at {folder} (data set {name!r} is missing from the "
                    f"data directory)")
    files = sorted(folder.glob(glob))
    found, rms = 0, []
    for f in files:
        grey = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE | cv2.IMREAD_IGNORE_ORIENTATION)
        ours = ck.find_chessboard(grey, pattern)
        found += ours is not None
        if max(grey.shape) > 1280:
            continue
        ok, sb = cv2.findChessboardCornersSB(grey, pattern, flags=SB_FLAGS)
        if not ok:
            continue
        assert ours is not None, f"{f.name}: SB finds the board, find_chessboard does not"
        ref = cv2.cornerSubPix(grey, sb, (5, 5), (-1, -1), CRITERIA).reshape(-1, 2)
        same = [ref] + ([ref[::-1]] if sum(pattern) % 2 == 0 else [])
        rms.append(min(_rms(ours, r) for r in same))
        assert rms[-1] < 0.05, f"{f.name}: {rms[-1]:.3f} px RMS from SB + cornerSubPix"
    print(f"\n{name}: find_chessboard {found} of {len(files)} (SB {sb_count}); RMS vs SB + "
          f"cornerSubPix median {np.median(rms) if rms else float('nan'):.3f} px")
    assert found >= sb_count
