"""The main job, ``python -m calibkit``: the chapter's project end to end (§5.2)."""

import subprocess
import sys

import numpy as np
import pytest

import calibkit as ck
from calibkit.__main__ import main, run_project

PARAMETERS = ["fx", "fy", "ox", "oy", "alpha = fx/fy", "rot. angle a", "rot. angle b",
              "rot. angle c", "Tx", "Ty", "Tz", "reprojection RMS"]


def test_exact_run_recovers_the_chapter_camera():
    run = run_project()
    truth = run["camera"]
    for cal in (run["direct"].calibration, run["projection"]):
        err = ck.parameter_errors(cal, truth)
        assert max(abs(v) for v in err.values()) < 1e-6, err
    np.testing.assert_allclose(run["direct"].center, truth.center, atol=1e-6)


def test_noisy_run_is_seeded_and_close():
    a, b = run_project(0.1, 0.5, seed=3), run_project(0.1, 0.5, seed=3)
    assert a["projection"].camera == b["projection"].camera
    assert a["projection"].camera != run_project(0.1, 0.5, seed=4)["projection"].camera
    for cal in (a["direct"].calibration, a["projection"]):
        assert 0.2 < cal.rms < 2.0
        assert abs(cal.camera.fx / a["camera"].fx - 1) < 0.2


def test_main_prints_one_table_with_every_parameter(capsys):
    assert main(["--seed", "1", "--pixel-noise", "0.5", "--world-noise", "0.1"]) == 0
    out = capsys.readouterr().out
    for row in PARAMETERS:
        assert f"\n{row}" in out, row
    header = next(line for line in out.splitlines() if line.startswith("parameter"))
    for col in ("truth", "direct", "projection", "direct+noise", "proj.+noise"):
        assert col in header


def test_main_rejects_negative_noise(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--pixel-noise", "-1"])
    assert exc.value.code == 2
    assert "noise levels must be >= 0" in capsys.readouterr().err


def test_main_writes_figures(tmp_path):
    out = subprocess.run([sys.executable, "-m", "calibkit", "--figures", str(tmp_path)],
                         capture_output=True, text=True, check=True).stdout
    for name in ("cube.png", "image.png", "vanishing_points.png"):
        path = tmp_path / name
        assert path.stat().st_size > 10_000, name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"wrote {path}" in out
