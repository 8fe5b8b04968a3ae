"""``python -m calibkit calibrate`` and ``board``: the outputs, and every bad-input path."""

import dataclasses
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

import calibkit as ck
from calibkit import photos as ph
from calibkit.__main__ import calibrate_main, main
from calibkit.beyond.datasets import load_opencv_chessboard
from calibkit.beyond.photos import parse_pattern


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
    # ... and what OpenCV's calibration sample writes besides
    assert fs.getNode("nframes").real() == 13 and fs.getNode("flags").real() == 0
    assert fs.getNode("board_width").real() == 9 and fs.getNode("board_height").real() == 6
    assert fs.getNode("square_size").real() == 30.0
    np.testing.assert_allclose(fs.getNode("per_view_reprojection_errors").mat().ravel(),
                               result.view_rms, rtol=1e-15)
    np.testing.assert_allclose(fs.getNode("extrinsic_parameters").mat(),
                               np.column_stack([result.rvecs, result.tvecs]), rtol=1e-15)
    assert fs.getNode("fixed_terms").string() == ""
    assert fs.getNode("calibkit_version").string() == ck.__version__
    assert fs.getNode("command").string() == (f"python -m calibkit calibrate {photos} --pattern "
                                              f"9x6 --square 30 --out {out_dir}")
    node = fs.getNode("photos")
    assert [node.at(i).string() for i in range(node.size())] == record["provenance"][
        "photos_used"]
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", fs.getNode("calibration_time").string())
    fs.release()
    # provenance: how the file was made
    made = record["provenance"]
    assert made["calibkit_version"] == ck.__version__
    assert made["command"].startswith("python -m calibkit calibrate ")
    assert made["date"] == fs_date(out_dir)
    assert made["photo_folder"] == str(photos.resolve())
    assert made["photos_used"] == [p.name for p in sorted(photos.iterdir())]
    assert made["photos_not_used"] == {}
    assert record["fixed_distortion"] == []
    # what it prints: +/- 3 sigma, a line per view, a progress bar on stderr
    assert "+/- 3 sigma" in out and "13 of 13 photos used" in out
    for name in ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"):
        assert f"\n{name} " in out
    assert out.count(".jpg ") == 13 and "finding [####################] 13/13" in err
    assert f"wrote {out_dir / 'calibration.json'}" in out
    # the projection uncertainty in words, at the centre and in the four corners
    line = next(x for x in out.splitlines() if x.startswith("projection uncertainty"))
    sigma = ck.planar.projection_uncertainty(result, [[320, 240], [0, 0], [639, 0], [0, 479],
                                                      [639, 479]])
    assert line == ("projection uncertainty (1 sigma, worst direction; a point at infinity tied "
                    "to the boards, as mrcal computes it): " + ", ".join(
                        f"{name} {v:.3g} px" for name, v in zip(
                            ("centre", "top-left", "top-right", "bottom-left", "bottom-right"),
                            sigma, strict=True)))
    assert sigma[0] < 0.2 < sigma[1]


def test_opencv_detector_gives_the_same_camera(photos, tmp_path, capsys):
    """--detector opencv: OpenCV's SB finder, recorded as such; the camera within 3 sigma of
    calibkit's own finder's."""
    a, b = tmp_path / "calibkit", tmp_path / "opencv"
    for out, extra in ((a, []), (b, ["--detector", "opencv"])):
        status, _, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                              str(out)] + extra, capsys)
        assert status == 0, err
    ours, theirs = (json.loads((d / "calibration.json").read_text()) for d in (a, b))
    assert ours["provenance"]["detector"] == "calibkit.find_chessboard"
    assert theirs["provenance"]["detector"].startswith("cv2.findChessboardCornersSB")
    for i, name in ((0, "fx"), (1, "fy")):
        assert abs(ours["K"][i][i] - theirs["K"][i][i]) < 3 * ours["std"][name]
    assert abs(ours["K"][0][2] - theirs["K"][0][2]) < 3 * ours["std"]["cx"]
    assert abs(ours["K"][1][2] - theirs["K"][1][2]) < 3 * ours["std"]["cy"]


def fs_date(out_dir):
    fs = cv2.FileStorage(str(out_dir / "calibration.yml"), cv2.FILE_STORAGE_READ)
    try:
        return fs.getNode("calibration_time").string()
    finally:
        fs.release()


def test_yaml_flags_are_opencvs_for_the_terms_held(photos, tmp_path, capsys):
    """--distortion k1,k2: flags CALIB_FIX_K3 + CALIB_ZERO_TANGENT_DIST, and OpenCV run with
    the flags the file names reaches the camera the file holds."""
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(tmp_path), "--distortion", "k1,k2"], capsys)
    assert status == 0, err
    text = (tmp_path / "calibration.yml").read_text()
    assert "# flags: CALIB_FIX_K3 + CALIB_ZERO_TANGENT_DIST\nflags: 136\n" in text
    fs = cv2.FileStorage(str(tmp_path / "calibration.yml"), cv2.FILE_STORAGE_READ)
    flags = int(fs.getNode("flags").real())
    K = fs.getNode("camera_matrix").mat()
    assert flags == cv2.CALIB_FIX_K3 | cv2.CALIB_ZERO_TANGENT_DIST
    assert fs.getNode("fixed_terms").string() == "p1,p2,k3"
    fs.release()
    record = json.loads((tmp_path / "calibration.json").read_text())
    assert record["fixed_distortion"] == ["p1", "p2", "k3"]
    images = [np.asarray(Image.open(p).convert("L")) for p in sorted(photos.iterdir())]
    corners = [ck.find_chessboard(im, (9, 6)).astype(np.float32) for im in images]
    board = ck.board_points((9, 6), 30).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 1000, 1e-16)
    _, K_cv, dist_cv, _, _ = cv2.calibrateCamera([board] * 13, corners, (640, 480), None, None,
                                                 flags=flags, criteria=criteria)
    np.testing.assert_allclose(K, K_cv, rtol=1e-5)
    assert np.all(dist_cv.ravel()[2:5] == 0)


def test_report_writes_the_figures(photos, tmp_path, capsys):
    report = tmp_path / "report"
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(tmp_path), "--report", str(report)], capsys)
    assert status == 0, err
    for name in REPORT:
        path = report / f"{name}.png"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000
        assert f"wrote {path}" in out
    assert sorted(p.name for p in report.iterdir()) == sorted(f"{n}.png" for n in REPORT)


REPORT = ("view_rms", "residuals", "residual_histogram", "residual_radius", "coverage",
          "board_poses", "distortion", "correlation", "projection_uncertainty", "detections")


def test_a_failed_report_writes_nothing(photos, tmp_path, capsys, monkeypatch):
    """The report is drawn before anything is written: when a figure fails, neither the
    figures nor calibration.json and .yml appear, and the status is 1."""
    from calibkit.tooling import plotting

    def broken(*args, **kwargs):
        raise ValueError("no room for the colour bar")

    monkeypatch.setattr(plotting, "plot_distortion", broken)
    out_dir, report = tmp_path / "out", tmp_path / "report"
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(out_dir), "--report", str(report)], capsys)
    assert status == 1 and out == ""
    assert err.splitlines()[-1] == "calibration failed: no room for the colour bar"
    assert not out_dir.exists() and not report.exists()


def test_write_outputs_is_all_or_nothing(tmp_path, monkeypatch):
    """A failure while the temporary files are written leaves no target and no temporary."""
    import calibkit.beyond.photos as photos_module

    real = photos_module._write_temporary
    calls = []

    def fail_second(path, content):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(28, "No space left on device")
        return real(path, content)

    monkeypatch.setattr(photos_module, "_write_temporary", fail_second)
    (tmp_path / "b.txt").write_text("old")
    with pytest.raises(OSError, match="No space left on device"):
        ph.write_outputs({tmp_path / "a.txt": "new a", tmp_path / "b.txt": b"new b"})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.txt"]
    assert (tmp_path / "b.txt").read_text() == "old"
    monkeypatch.setattr(photos_module, "_write_temporary", real)
    paths = ph.write_outputs({tmp_path / "new" / "a.txt": "new a", tmp_path / "b.txt": b"new b"})
    assert paths == [tmp_path / "new" / "a.txt", tmp_path / "b.txt"]
    assert (tmp_path / "b.txt").read_text() == "new b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.txt", "new"]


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
    with pytest.raises(SystemExit) as exc:
        calibrate_main([str(tmp_path / "nowhere"), "--pattern", "9x6", "--square", "30"])
    assert exc.value.code == 2
    assert capsys.readouterr().err == (
        f"python -m calibkit calibrate: error: photo folder {tmp_path / 'nowhere'} does not "
        f"exist or is not a folder: give the folder that holds the photos (see --help)\n")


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
    record = json.loads((tmp_path / "calibration.json").read_text())
    assert record["provenance"]["photos_not_used"] == {"blank.png": "board not found"}
    assert "blank.png" not in record["provenance"]["photos_used"]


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
    (["--pattern", "9by6", "--square", "30"], "argument --pattern: pattern must be COLSxROWS, the "
                                              "inner corners of the board (e.g. 9x6 for a board "
                                              "of 10 x 7 squares); got '9by6'"),
    (["--pattern", "9x1", "--square", "30"], "argument --pattern: pattern must be COLSxROWS"),
    (["--pattern", "9x6", "--square", "-3"], "argument --square: --square must be the side of a "
                                             "square in mm, a positive number such as 30 "
                                             "(measure the print); got '-3'"),
    (["--pattern", "9x6", "--square", "inf"], "got 'inf'"),
    (["--pattern", "9x6", "--square", "nan"], "got 'nan'"),
    (["--pattern", "9x6", "--square", "0"], "got '0'"),
    (["--pattern", "9x6", "--square", "30mm"], "got '30mm'"),
    (["--pattern", "9x6", "--square", "30", "--distortion", "k1,k9"],
     "argument --distortion: --distortion names the terms to estimate among k1,k2,p1,p2,k3, "
     "comma-separated, each once ('' for none); got 'k1,k9' (unknown k9)"),
    (["--pattern", "9x6", "--square", "30", "--distortion", "k1,k1"], "(a term twice)"),
    (["--square", "30"], "the following arguments are required: --pattern"),
])
def test_bad_arguments(photos, capsys, monkeypatch, args, message):
    """Every argument is checked before any photo is read: one line, exit status 2."""
    monkeypatch.setattr(ph, "read_photos", lambda *a, **k: pytest.fail("photos were read"))
    with pytest.raises(SystemExit) as exc:
        calibrate_main([str(photos)] + args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.startswith("python -m calibkit calibrate: error: ")
    assert err.endswith(" (see --help)\n") and err.count("\n") == 1


def test_output_folders_are_checked_before_the_work(photos, tmp_path, capsys, monkeypatch):
    """--out or --report that is a file, or cannot be written: exit 2 before reading a photo."""
    monkeypatch.setattr(ph, "read_photos", lambda *a, **k: pytest.fail("photos were read"))
    a_file = tmp_path / "taken.txt"
    a_file.write_text("x")
    cases = [(["--out", str(a_file)], f"--out {a_file} is a file, not a folder: give a folder "
                                      f"(it is created if missing)"),
             (["--report", str(a_file)], f"--report {a_file} is a file"),
             (["--out", str(a_file / "sub")], f"--out cannot create {a_file / 'sub'}: {a_file} "
                                              f"is a file; give a folder")]
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if not _writable(locked):       # root writes anywhere: try /sys, which nobody writes
            cases.append((["--out", str(locked)], f"--out {locked} is not writable: "))
        elif Path("/sys").is_dir() and not _writable(Path("/sys")):
            cases.append((["--out", "/sys/calibkit"], "--out /sys/calibkit cannot be created "
                                                      "(/sys is not writable): "))
        for extra, message in cases:
            with pytest.raises(SystemExit) as exc:
                calibrate_main([str(photos), "--pattern", "9x6", "--square", "30"] + extra)
            err = capsys.readouterr().err
            assert exc.value.code == 2 and message in err and err.count("\n") == 1, err
        assert len(cases) == 4
    finally:
        locked.chmod(0o700)


def _writable(folder):
    try:
        (folder / ".probe").write_text("")
        (folder / ".probe").unlink()
        return True
    except OSError:
        return False


def _with_intrinsic_covariance(result, se, corr):
    cov = result.covariance.copy()
    k = len(se)
    cov[:k, :k] = np.outer(se, se) * corr
    cov[:k, k:] = cov[k:, :k] = 0.0
    return dataclasses.replace(result, covariance=cov)


def test_undetermined_terms_are_named_with_the_fix():
    """A term whose standard error exceeds its value, or that correlates above 0.99 with
    another, is flagged; of a correlated pair the higher-order term is the one to fix."""
    board = ck.board_points((9, 6), 30)
    K = np.array([[800.0, 0, 320], [0, 790, 240], [0, 0, 1]])
    cams = [ck.Camera.from_opencv(K, r, [-120, -80, 600], [-0.2, 0.05, 0.001, 0.002, -0.01])
            for r in ([0.3, 0, 0], [0, 0.35, 0], [-0.2, -0.3, 0.1], [0.25, 0.25, -0.1])]
    rng = np.random.default_rng(0)
    result = ck.calibrate_planar([board] * 4, [c.project(board) + rng.normal(0, 0.1, (54, 2))
                                               for c in cams], (640, 480))
    values = result.intrinsic_values                # fx fy cx cy k1 k2 p1 p2 k3
    se = np.abs(values) * [1e-3, 1e-3, 1e-3, 1e-3, 0.1, 0.2, 0.5, 0.5, 2.0]
    corr = np.eye(9)
    corr[4, 5] = corr[5, 4] = -0.995                # k1 and k2 trade off
    corr[0, 1] = corr[1, 0] = 0.999                 # fx and fy: no term to fix
    flagged = ph.undetermined_terms(_with_intrinsic_covariance(result, se, corr))
    assert list(flagged) == ["fy", "k2", "k3"]
    assert flagged["k3"] == (f"k3 = {values[8]:.3g} +/- {se[8]:.2g}: its standard error is "
                             f"larger than its value")
    assert flagged["k2"] == "correlation of k1 and k2 is -0.995"
    assert flagged["fy"] == ("correlation of fx and fy is +0.999 (take photos with more tilt, "
                             "and the board in the corners)")
    fixed = _with_intrinsic_covariance(result, se, corr)
    assert ph.fix_advice(fixed, flagged) == (
        "fix k2, k3 (hold at 0): calibrate with --distortion k1,p1,p2 or, in Python, "
        "distortion=('k1', 'p1', 'p2')")
    assert ph.fix_advice(fixed, {"fy": "..."}) == ""
    clean = _with_intrinsic_covariance(result, se * [1, 1, 1, 1, 1, 1, 1, 1, 0.1], np.eye(9))
    assert ph.undetermined_terms(clean) == {}


def test_the_command_warns_about_undetermined_terms(photos, tmp_path, capsys):
    """Four of OpenCV's photos with all five terms: k3 is not determined, and the command says
    which --distortion to use."""
    for path in sorted(photos.iterdir())[4:]:
        path.unlink()
    status, out, err = run([str(photos), "--pattern", "9x6", "--square", "30", "--out",
                            str(tmp_path)], capsys)
    assert status == 0, err
    assert "warning: k3 is not determined by these views: " in out
    assert "warning: fix " in out and "calibrate with --distortion " in out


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
