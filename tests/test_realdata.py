"""Refinement and uncertainty on the real data sets (Merton College I, Heikkilä, Willson).

Every test takes the ``data_dir`` fixture (tests/conftest.py): without the data directory they
skip with the reason "real data not found at <path>; set CALIBKIT_DATA=...".
"""

import importlib

import numpy as np
import pytest

import calibkit as ck
from calibkit import datasets as ds
from calibkit import uncertainty as un
from calibkit.chapter.camera import D

rf = importlib.import_module("calibkit.beyond.refine")


def need(data_dir, name):
    if not (data_dir / name).is_dir():
        pytest.skip(f"real data not found at {data_dir / name}; set CALIBKIT_DATA")
    return data_dir


def unit(M):
    """M scaled to unit Frobenius norm with det M[:, :3] > 0 (the chapter's sign)."""
    M = M / np.linalg.norm(M)
    return M * np.sign(np.linalg.det(M[:, :3]))


def rms_of(P, world, image):
    x = np.column_stack([world, np.ones(len(world))]) @ P.T
    return float(np.sqrt(np.mean(np.sum((x[:, :2] / x[:, 2:] - image) ** 2, axis=1))))


# ------------------------------------------------------------------------- Merton College


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_methods_agree_with_the_published_matrices(data_dir, view):
    m = ds.load_merton(view, need(data_dir, ds.MERTON))
    projection = ck.calibrate_projection(m.world, m.image)
    direct = ck.calibrate_direct(m.world, m.image, projection.camera.center)
    refined = rf.refine(projection, m.world, m.image)
    published = rms_of(m.P, m.world, m.image)
    for result in (projection, direct, refined):
        # measured: 2.5e-6 .. 6.4e-5 (relative Frobenius distance of the unit-norm matrices)
        assert np.linalg.norm(unit(result.camera.projection_matrix()) - unit(m.P)) < 1e-4
    # the refined pinhole is the least-squares fit of this view: no worse than the published
    assert refined.rms <= published + 1e-6
    assert projection.rms < published * 1.01
    assert refined.rms < 0.19


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_direct_method_needs_the_right_centre(data_dir, view):
    m = ds.load_merton(view, need(data_dir, ds.MERTON))
    frame_centre = (np.array(m.image_size) - 1) / 2
    with_frame = ck.calibrate_direct(m.world, m.image, frame_centre)
    with_projection = ck.calibrate_direct(m.world, m.image,
                                          ck.calibrate_projection(m.world, m.image).camera.center)
    assert with_frame.rms > 5.0 > 0.2 > with_projection.rms
    # refinement repairs the wrong centre
    assert rf.refine(with_frame, m.world, m.image).rms < 0.19


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_orthocenter_of_the_real_vanishing_points(data_dir, view):
    need(data_dir, ds.MERTON)
    m = ds.load_merton(view, data_dir)
    families = ds.merton_line_families(view, data_dir)
    vps = [ck.vanishing_point(s) for s in families]
    projection = ck.calibrate_projection(m.world, m.image).camera
    centre = ck.image_center_from_vanishing_points(*vps, aspect_ratio=projection.aspect_ratio)
    distance = np.linalg.norm(centre - projection.center)
    # measured 36, 27 and 77 px: the vertical vanishing point is ~14 000 px away, so the
    # triangle is thin and the orthocenter is poorly determined along x
    assert 10 < distance < 100
    assert abs(centre[1] - projection.oy) < 15


# ------------------------------------------------------------------------------- Heikkilä


def test_heikkila_distortion_explains_the_residuals(data_dir):
    h = ds.load_heikkila(need(data_dir, ds.HEIKKILA))
    projection = ck.calibrate_projection(h.world, h.image)
    rms = [rf.refine(projection, h.world, h.image, radial).rms for radial in (0, 1, 2)]
    np.testing.assert_allclose(rms, [0.9562, 0.1324, 0.0732], atol=1e-4)
    refined = rf.refine(projection, h.world, h.image, 2)
    fx_nominal = h.nominal_focal_px[0]
    assert abs(refined.camera.fx / fx_nominal - 1) < 0.02      # 1037.4 px vs 1052.1 nominal
    assert refined.camera.k1 < 0                                # barrel distortion
    table = un.uncertainty_table(refined, h.world, h.image)
    assert "k2" in table and "+/- 3 sigma" in table


# -------------------------------------------------------------------------------- Willson


def tsai_truth_in_chapter_frame(w):
    """Willson's truth as a calibkit Camera: R = D R_tsai, T = D T_tsai, OpenCV-style k1, k2.

    Tsai undistorts in sensor millimetres, X_u = X_d (1 + kappa1 r_d^2); OpenCV distorts
    normalised coordinates, x_d = x_u (1 + k1 r_u^2 + k2 r_u^4).  Inverting Tsai's series and
    writing r_mm = f r_n gives k1 = -kappa1 f^2 and k2 = 3 kappa1^2 f^4 to second order.
    """
    t = w.truth
    return ck.Camera(t.sx * t.f / t.dpx, t.f / t.dpy, t.Cx, t.Cy, D @ t.R, D @ t.T,
                     -t.kappa1 * t.f**2, 3 * t.kappa1**2 * t.f**4)


def test_willson_truth_is_recovered_within_its_standard_errors(data_dir):
    w = ds.load_willson(need(data_dir, ds.WILLSON))
    truth = tsai_truth_in_chapter_frame(w)
    refined = rf.refine(ck.calibrate_projection(w.world, w.image), w.world, w.image, 2)
    cov = un.covariance(refined, w.world, w.image)
    z = un.parameter_deviations([refined], truth, radial=2)[0] / cov.standard_errors
    named = dict(zip(cov.names, z, strict=True))
    # measured: all |z| < 0.8 except the roll w3 = 2.46; Willson's own Tsai-model fit has the
    # same roll offset (Rz = 2.0054 deg against the true 2.0), so it is in the data
    assert max(abs(v) for n, v in named.items() if n != "w3") < 1.0, named
    assert abs(named["w3"]) < 3.0
    assert refined.camera.k1 == pytest.approx(-w.truth.kappa1 * w.truth.f**2, rel=0.01)
    f_mm = refined.camera.fy * w.truth.dpy
    assert f_mm == pytest.approx(70.0, abs=0.2)                  # 69.875 mm
    assert refined.rms < 0.0905                                  # the truth's own RMS: 0.0904


def test_willson_pinhole_fit_cannot_reach_the_noise(data_dir):
    w = ds.load_willson(need(data_dir, ds.WILLSON))
    start = ck.calibrate_projection(w.world, w.image)
    pinhole = rf.refine(start, w.world, w.image, 0)
    with_k1 = rf.refine(start, w.world, w.image, 1)
    assert pinhole.rms > 3 * with_k1.rms
    # the pinhole fit moves the centre by tens of pixels to absorb the distortion
    assert np.hypot(pinhole.camera.ox - 262.0, pinhole.camera.oy - 212.0) > 30
    assert np.hypot(with_k1.camera.ox - 262.0, with_k1.camera.oy - 212.0) < 1.0
