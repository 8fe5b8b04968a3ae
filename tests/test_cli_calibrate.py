"""``python -m calibkit calibrate`` and ``board``: the outputs, and every bad-input path."""

import json
import shutil
import subprocess
import sys

import cv2
import numpy as np
import pytest
from PIL import Image

import calibkit as ck
from calibkit import photos as ph
from calibkit.__main__ import calibrate_main, main
from calibkit.datasets import load_opencv_chessboard
from calibkit.photos import parse_pattern


@pytest.fixture
def photos(data_dir, tmp_path):
    """A folder holding copies of OpenCV's 13 left photos."""
    folder = tmp_path / "photos"
    folder.mkdir()
    for path in load_opencv_chessboard(data_dir=data_dir).paths:
        shutil.copy(path, folder)
    return folder


def run(argv, capsys):
    status = calibrate_main(argv)
    out, err = capsys.readouterr()
    return status, out, err


def test_calibrate_writes_json_and_opencv_yaml(photos, tmp_path, capsys):
    out_dir = tmp_path / "out"
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(out_dir)], capsys)
    assert status == 0, err
    record = json.loads((out_dir / "calibration.json").read_text())
    assert set(record) >= {"image_size", "K", "dist", "rms", "std", "views"}
    assert record["image_size"] == [640, 480] and len(record["dist"]) == 5
    assert set(record["std"]) == {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"}
    assert [v["file"] for v in record["views"]] == [p.name for p in sorted(photos.iterdir())]
    assert all(v["found"] and len(v["rvec"]) == 3 and len(v["tvec"]) == 3
               for v in record["views"])
    # the same numbers as calibrate_planar on the same corners
    photos_ = [np.asarray(Image.open(p).convert("L")) for p in sorted(photos.iterdir())]
    corners = [ck.find_chessboard(im, (9, 6)) for im in photos_]
    board = ck.board_points((9, 6), 30)
    result = ck.calibrate_planar([board] * 13, corners, (640, 480))
    np.testing.assert_allclose(record["K"], result.K, rtol=1e-12)
    np.testing.assert_allclose(record["dist"], result.dist, rtol=1e-12)
    assert record["rms"] == pytest.approx(result.rms, rel=1e-12)
    assert record["std"]["fx"] == pytest.approx(result.standard_errors["fx"], rel=1e-12)
    np.testing.assert_allclose([v["rms"] for v in record["views"]], result.view_rms)
    # OpenCV reads the YAML
    fs = cv2.FileStorage(str(out_dir / "calibration.yml"), cv2.FILE_STORAGE_READ)
    np.testing.assert_allclose(fs.getNode("camera_matrix").mat(), result.K, rtol=1e-15)
    np.testing.assert_allclose(fs.getNode("distortion_coefficients").mat().ravel(), result.dist,
                               rtol=1e-15)
    assert fs.getNode("image_width").real() == 640 and fs.getNode("image_height").real() == 480
    assert fs.getNode("avg_reprojection_error").real() == pytest.approx(result.rms)
    fs.release()
    # what it prints: +/- 3 sigma, a line per view, a progress bar on stderr
    assert "+/- 3 sigma" in out and "13 of 13 photos used" in out
    for name in ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"):
        assert f"\n{name} " in out
    assert out.count(".jpg ") == 13 and "finding [####################] 13/13" in err
    assert f"wrote {out_dir / 'calibration.json'}" in out


def test_report_writes_the_figures(photos, tmp_path, capsys):
    report = tmp_path / "report"
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(tmp_path), "--report", str(report)], capsys)
    assert status == 0, err
    for name in ("view_rms", "residuals", "coverage", "projection_uncertainty", "detections"):
        path = report / f"{name}.png"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000
        assert f"wrote {path}" in out


def nothing_written(folder):
    return not (folder / "calibration.json").exists() and not (folder / "calibration.yml").exists()


def test_no_photos(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("not a photo")
    status, _, err = run([str(tmp_path), "--pattern", "9x6", "--square", "30", "--out",
                          str(tmp_path)], capsys)
    assert status == 1 and nothing_written(tmp_path)
    assert f"calibration failed: no photos in {tmp_path}: expected files ending in .jpg, " \
           f".jpeg, .png, .tif, .tiff, .bmp" in err


def test_missing_folder(tmp_path, capsys):
    status, _, err = run([str(tmp_path / "nowhere"), "--pattern", "9x6", "--square", "30"],
                         capsys)
    assert status == 1
    assert f"photo folder {tmp_path / 'nowhere'} does not exist or is not a folder" in err


def test_unreadable_file_is_named_and_skipped(photos, tmp_path, capsys):
    (photos / "broken.jpg").write_bytes(b"this is not a JPEG")
    status, _, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                          str(tmp_path)], capsys)
    assert status == 0
    assert "skipped broken.jpg: not a readable image (UnidentifiedImageError)" in err
    record = json.loads((tmp_path / "calibration.json").read_text())
    assert "broken.jpg" not in [v["file"] for v in record["views"]]


def test_photos_of_different_sizes(photos, tmp_path, capsys):
    Image.new("L", (320, 240), 128).save(photos / "small.png")
    status, _, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                          str(tmp_path)], capsys)
    assert status == 1 and nothing_written(tmp_path)
    assert ("calibration failed: the photos must all have the same size (one camera, one "
            "setting); found 2 sizes: 640x480: left01.jpg, left02.jpg, left03.jpg ...; "
            "320x240: small.png") in err


def test_board_not_found_is_named_and_the_others_used(photos, tmp_path, capsys):
    Image.new("L", (640, 480), 200).save(photos / "blank.png")
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(tmp_path)], capsys)
    assert status == 0
    assert "board not found in blank.png: photo not used" in err
    assert "13 of 14 photos used" in out
    views = json.loads((tmp_path / "calibration.json").read_text())["views"]
    blank = next(v for v in views if v["file"] == "blank.png")
    assert blank == {"file": "blank.png", "found": False, "rms": None, "rvec": None,
                     "tvec": None}


def test_fewer_than_three_usable_views(photos, tmp_path, capsys):
    for path in sorted(photos.iterdir())[2:]:
        path.unlink()
    Image.new("L", (640, 480), 200).save(photos / "blank.png")
    status, _, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                          str(tmp_path)], capsys)
    assert status == 1 and nothing_written(tmp_path)
    assert ("calibration failed: the board was found in only 2 photo(s) (left01.jpg, "
            "left02.jpg); Zhang's method needs at least 3 views in different orientations "
            "(not found in: blank.png)") in err


def test_parallel_views(photos, tmp_path, capsys):
    """Three copies of one photo: every view the same plane, so V has rank 2."""
    for path in sorted(photos.iterdir())[1:]:
        path.unlink()
    for name in ("copy1.jpg", "copy2.jpg"):
        shutil.copy(photos / "left01.jpg", photos / name)
    status, _, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                          str(tmp_path)], capsys)
    assert status == 1 and nothing_written(tmp_path)
    assert "calibration failed: the views are too close to parallel to determine the " \
           "intrinsics: sigma5/sigma1 of V = " in err
    assert "Tilt the board by 20-45 degrees" in err


@pytest.mark.parametrize("pattern", ["10x7", "8x6"])
def test_pattern_that_matches_no_photo(photos, tmp_path, capsys, pattern):
    """A pattern larger or smaller than the board: never a part of it, never a wrong grid."""
    status, _, err = run([str(photos), "--pattern", pattern, "--square", "30", "--out",
                          str(tmp_path)], capsys)
    assert status == 1 and nothing_written(tmp_path)
    assert (f"calibration failed: the {pattern} board was found in none of the 13 photos. Check "
            "--pattern: it counts the INNER corners, columns x rows (a board of 10 x 7 squares "
            "is 9x6), and the whole board must be in the picture") in err
    assert err.count("board not found in") == 13


@pytest.mark.parametrize("args, message", [
    (["--pattern", "9by6", "--square", "30"], "pattern must be COLSxROWS, the inner corners of "
                                              "the board (e.g. 9x6 for a board of 10 x 7 "
                                              "squares); got '9by6'"),
    (["--pattern", "9x1", "--square", "30"], "pattern must be COLSxROWS"),
    (["--pattern", "9x6", "--square", "-3"], "--square must be a positive length in mm; got "
                                             "-3.0"),
])
def test_bad_arguments(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        calibrate_main([str(tmp_path)] + args)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_parse_pattern():
    assert parse_pattern("9x6") == (9, 6) and parse_pattern("7X5") == (7, 5)


def test_main_dispatches_and_keeps_the_project(capsys):
    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    assert "PHOTOS_DIR" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "python -m calibkit calibrate PHOTOS_DIR" in capsys.readouterr().out


def test_module_runs_calibrate_end_to_end(photos, tmp_path):
    """The real command in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-m", "calibkit", "calibrate", str(photos),
                          "--pattern", "9x6", "--square", "30", "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    record = json.loads((tmp_path / "calibration.json").read_text())
    assert all(v["found"] for v in record["views"]) and record["rms"] < 0.3


def test_board_writes_a_pdf(tmp_path, capsys):
    out = tmp_path / "board.pdf"
    assert main(["board", "--pattern", "9x6", "--square", "20", "--out", str(out)]) == 0
    assert out.read_bytes()[:5] == b"%PDF-"
    assert f"wrote {out}" in capsys.readouterr().out


def test_board_too_large_for_the_page_says_so(tmp_path, capsys):
    out = tmp_path / "board.pdf"
    assert main(["board", "--pattern", "9x6", "--square", "80", "--out", str(out)]) == 1
    assert "board failed: " in capsys.readouterr().err and not out.exists()


def test_board_bad_pattern(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["board", "--pattern", "nine", "--square", "20", "--out", str(tmp_path / "b.pdf")])
    assert exc.value.code == 2 and "pattern must be COLSxROWS" in capsys.readouterr().err


def test_photos_from_an_upload_widget_value(photos):
    """ipywidgets 8's FileUpload.value: a tuple of dicts with name and content (memoryview)."""
    value = tuple({"name": p.name, "content": memoryview(p.read_bytes()), "size": 0}
                  for p in sorted(photos.iterdir())[:3])
    value += ({"name": "notes.txt", "content": memoryview(b"hello")},)
    got = ph.photos_from_upload(value)
    assert got.names == ["left01.jpg", "left02.jpg", "left03.jpg"]
    assert got.skipped == {"notes.txt": "not a readable image (UnidentifiedImageError)"}
    assert got.image_size == (640, 480)
    np.testing.assert_array_equal(got.images[0], np.asarray(Image.open(photos / "left01.jpg")))
    with pytest.raises(ValueError, match="^no photos uploaded yet: choose some with the upload "
                                         "button$"):
        ph.photos_from_upload(())
