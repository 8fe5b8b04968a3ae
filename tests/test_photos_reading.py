"""Reading photos as phones and webcams write them: EXIF orientation, HEIC, mixed orientations,
and the detector choice of find_boards (calibkit.beyond.photos, calibkit.beyond.chessboard)."""

import sys

import cv2
import numpy as np
import pytest
from hard_boards import render_photo
from PIL import Image, ImageOps

import calibkit as ck
from calibkit.beyond import photos as ph
from calibkit.beyond.chessboard import ORIENTATIONS, load_photo, orient_pixels, read_image

PATTERN = (9, 6)


def _save(path, pixels, orientation=1):
    exif = Image.Exif()
    if orientation != 1:
        exif[274] = orientation
    Image.fromarray(pixels).save(path, exif=exif.tobytes(), quality=95)


def _stored():
    """A non-symmetric 40 x 30 image: each turn and mirror gives another array."""
    return (np.arange(30 * 40).reshape(30, 40) % 251).astype(np.uint8)


@pytest.mark.parametrize("orientation", range(1, 9))
def test_orient_pixels_is_pillows_exif_transpose(tmp_path, orientation):
    path = tmp_path / "p.png"
    _save(path, _stored(), orientation)
    with Image.open(path) as im:
        expected = np.asarray(ImageOps.exif_transpose(im))
    pixels, tag = load_photo(path)
    assert tag == orientation and np.array_equal(pixels, _stored())
    assert np.array_equal(orient_pixels(pixels, tag), expected)
    assert np.array_equal(read_image(path), expected.astype(float))
    assert np.array_equal(read_image(path, orient=False), _stored().astype(float))


def test_orient_pixels_bad_tag():
    with pytest.raises(ValueError, match=r"EXIF orientation 1-8; got 9"):
        orient_pixels(_stored(), 9)


def test_read_image_matches_cv2_imread_on_a_turned_jpeg(tmp_path):
    image, _ = render_photo(PATTERN, square_px=30, shape=(240, 320), seed=1)
    _save(tmp_path / "turned.jpg", image, 6)
    ours = read_image(tmp_path / "turned.jpg")
    theirs = cv2.imread(str(tmp_path / "turned.jpg"), cv2.IMREAD_GRAYSCALE)
    assert ours.shape == theirs.shape == (320, 240)
    assert np.abs(ours - theirs).max() <= 1


def _views(n=5):
    """Five seeded views of a 9 x 6 board (640 x 480), stored as a camera stores them."""
    views = []
    for seed in range(n):
        tilt = (15 * np.sin(seed * 1.3), 20 * np.cos(seed * 1.7))
        image, _ = render_photo(PATTERN, square_px=34, k1=-0.2, tilt=tilt, turn=8 * seed - 15,
                                seed=seed, clutter=False)
        views.append(image)
    return views


def test_a_portrait_set_is_turned_and_reported_and_calibrates_as_the_turned_pixels(tmp_path):
    """All photos taken in portrait (EXIF orientation 6): read as viewers show them, listed
    as rotated, and calibrated to the same K as the same photos saved already turned."""
    tagged, turned = tmp_path / "tagged", tmp_path / "turned"
    tagged.mkdir()
    turned.mkdir()
    for i, v in enumerate(_views()):
        _save(tagged / f"v{i}.png", v, 6)
        _save(turned / f"v{i}.png", np.ascontiguousarray(np.rot90(v, -1)))
    a, b = ph.read_photos(tagged), ph.read_photos(turned)
    assert a.image_size == b.image_size == (480, 640)
    assert a.rotated == {f"v{i}.png": "turned 90 degrees clockwise (EXIF orientation 6)"
                         for i in range(5)}
    assert b.rotated == {} and a.notes == b.notes == []
    results = []
    for photos in (a, b):
        corners = ph.find_boards(photos.images, PATTERN)
        assert all(c is not None for c in corners)
        results.append(ph.calibrate_photos(photos.names, corners, PATTERN, 1.0,
                                           photos.image_size, distortion=("k1", "k2")))
    assert np.allclose(results[0].K, results[1].K)


def test_mixed_exif_orientations_of_one_sensor_stay_in_the_stored_grid(tmp_path):
    for i, v in enumerate(_views(4)):
        _save(tmp_path / f"v{i}.png", v, (1, 6, 8, 1)[i])
    photos = ph.read_photos(tmp_path)
    assert photos.image_size == (640, 480) and photos.rotated == {}
    assert len(photos.notes) == 1 and "2 of the 4 photos carry an EXIF orientation" in \
        photos.notes[0] and "as the camera stored them (640 x 480 px)" in photos.notes[0]
    assert all(np.array_equal(p, v) for p, v in zip(photos.images, _views(4), strict=True))


def test_portrait_and_landscape_pixels_are_refused_with_the_fix(tmp_path):
    v = _views(2)
    _save(tmp_path / "a.png", v[0])
    _save(tmp_path / "b.png", np.ascontiguousarray(np.rot90(v[1])))
    with pytest.raises(ValueError, match=r"two orientations, portrait and landscape \(640x480: "
                                         r"a.png; 480x640: b.png\).*its own folder"):
        ph.read_photos(tmp_path)


def test_other_sizes_are_still_refused(tmp_path):
    _save(tmp_path / "a.png", np.zeros((30, 40), np.uint8))
    _save(tmp_path / "b.png", np.zeros((31, 41), np.uint8))
    with pytest.raises(ValueError, match=r"must all have the same size .* found 2 sizes"):
        ph.read_photos(tmp_path)


def test_heic_without_pillow_heif_names_the_package(tmp_path, monkeypatch):
    (tmp_path / "IMG_0001.HEIC").write_bytes(b"\0\0\0\x18ftypheic")
    _save(tmp_path / "b.png", np.zeros((30, 40), np.uint8))
    monkeypatch.setitem(sys.modules, "pillow_heif", None)       # as if not installed
    with pytest.raises(ValueError, match=r"IMG_0001.HEIC is a HEIC photo: reading it needs the "
                                         r"package pillow-heif \(python -m pip install "
                                         r"pillow-heif\)"):
        read_image(tmp_path / "IMG_0001.HEIC")
    photos = ph.read_photos(tmp_path)
    assert photos.names == ["b.png"]
    assert "needs the package pillow-heif" in photos.skipped["IMG_0001.HEIC"]


def test_heic_is_read_where_pillow_heif_is_installed(tmp_path):
    pillow_heif = pytest.importorskip("pillow_heif", reason="pillow-heif is not installed")
    pillow_heif.register_heif_opener()
    image, _ = render_photo(PATTERN, square_px=30, shape=(240, 320), seed=2, clutter=False)
    Image.fromarray(image).convert("RGB").save(tmp_path / "board.heic", quality=95)
    grey = read_image(tmp_path / "board.heic")
    assert grey.shape == (240, 320) and np.abs(grey - image).mean() < 3
    assert ck.find_chessboard(tmp_path / "board.heic", PATTERN) is not None


def test_every_orientation_has_words():
    assert sorted(ORIENTATIONS) == list(range(2, 9))


def test_find_boards_detector_choice(data_dir):
    from pathlib import Path

    files = sorted((Path(data_dir) / "opencv-chessboard-left-right").glob("left0[1-3].jpg"))
    if not files:
        pytest.skip("real data not found (opencv-chessboard-left-right)")
    images = [read_image(f) for f in files]
    ours = ph.find_boards(images, PATTERN)
    theirs = ph.find_boards(images, PATTERN, detector="opencv")
    for a, b in zip(ours, theirs, strict=True):
        assert np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))) < 0.05
    assert ph.find_boards(images[:1], PATTERN, detector=lambda im, p: None) == [None]


def test_opencv_detector_puts_a_symmetric_board_top_left_first():
    image, truth = render_photo((9, 7), square_px=30, turn=180, tilt=(0, 0), seed=3,
                                clutter=False)
    a = ph.find_chessboard_opencv(image, (9, 7))
    b = ck.find_chessboard(image, (9, 7))
    assert a is not None and b is not None
    assert a[0].sum() < a[-1].sum() and np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))) < 0.05


def test_find_boards_bad_detector():
    with pytest.raises(ValueError, match=r"detector must be one of 'calibkit', 'opencv' or a "
                                         r"callable"):
        ph.find_boards([np.zeros((20, 20))], PATTERN, detector="matlab")


def test_opencv_detector_without_opencv_names_the_package(monkeypatch):
    monkeypatch.setitem(sys.modules, "cv2", None)
    with pytest.raises(ValueError, match=r"needs OpenCV: python -m pip install "
                                         r"opencv-python-headless"):
        ph.find_chessboard_opencv(np.zeros((20, 20)), PATTERN)


def test_a_folder_of_heic_only_without_pillow_heif_says_what_to_install(tmp_path, monkeypatch):
    (tmp_path / "IMG_0001.heic").write_bytes(b"\0\0\0\x18ftypheic")
    monkeypatch.setitem(sys.modules, "pillow_heif", None)
    with pytest.raises(ValueError, match=r"none of the 1 files .* could be read as an image: "
                                         r"IMG_0001.heic \(.*needs the package pillow-heif"):
        ph.read_photos(tmp_path)


def test_the_command_lists_the_photos_it_turned(tmp_path, capsys):
    from calibkit.__main__ import calibrate_main

    tagged = tmp_path / "tagged"
    tagged.mkdir()
    for i, v in enumerate(_views()):
        _save(tagged / f"v{i}.png", v, 6)
    status = calibrate_main([str(tagged), "--pattern", "9x6", "--square", "25",
                             "--distortion", "k1,k2", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 0, err
    for i in range(5):
        assert f"rotated v{i}.png: turned 90 degrees clockwise (EXIF orientation 6)" in err
