"""Tests of calibkit.beyond.datasets: the loaders of the real data sets, and real-data checks of the
library's calibration methods.

Tests that need the data take the ``data_dir`` fixture (tests/conftest.py), which skips them
when the data directory is absent.
"""

import re

import numpy as np
import pytest

import calibkit as ck
from calibkit import datasets as ds
from calibkit.chapter.errors import DegenerateConfigurationError

MERTON_PAIRS = {1: 575, 2: 626, 3: 474}


def need(data_dir, name):
    """Skip when one data set's folder is missing from an otherwise present data directory."""
    if not (data_dir / name).is_dir():
        pytest.skip(f"real data not found at {data_dir / name}; set CALIBKIT_DATA")
    return data_dir


def project(P, world):
    """Pixels of world points (N, 3) under a 3x4 matrix, by eq. (30)."""
    x = np.column_stack([world, np.ones(len(world))]) @ P.T
    return x[:, :2] / x[:, 2:]


def rms(a, b):
    """sqrt(mean(dx^2 + dy^2)) over the rows, the library's definition of reprojection RMS."""
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


def check_finite(**arrays):
    for name, arr in arrays.items():
        assert np.all(np.isfinite(arr)), f"{name} has non-finite values"


# ------------------------------------------------------------------------------ data_directory


def test_missing_directory_raises_with_documented_message(tmp_path):
    missing = tmp_path / "no-such-data"
    with pytest.raises(FileNotFoundError) as info:
        ds.data_directory(missing)
    message = str(info.value)
    assert message.startswith(f"real data not found at {missing.resolve()} (data_dir argument); "
                              "set CALIBKIT_DATA=/path/to/data")
    assert message.endswith("or pass data_dir=")
    for name in ("vgg-merton-college-1", "heikkila-cademo", "tsai-willson-v3.0b3",
                 "bailus-tsai-cube"):
        assert name in message


def test_missing_directory_from_environment_variable(tmp_path, monkeypatch):
    missing = tmp_path / "not-here"
    monkeypatch.setenv("CALIBKIT_DATA", str(missing))
    expected = (f"real data not found at {missing.resolve()} (CALIBKIT_DATA environment "
                "variable); set CALIBKIT_DATA=/path/to/data")
    with pytest.raises(FileNotFoundError, match=re.escape(expected)):
        ds.data_directory()
    with pytest.raises(FileNotFoundError, match=re.escape(expected)):
        ds.load_heikkila()


def test_argument_beats_environment_variable(tmp_path, monkeypatch):
    monkeypatch.setenv("CALIBKIT_DATA", str(tmp_path / "not-here"))
    assert ds.data_directory(tmp_path) == tmp_path.resolve()
    assert ds.data_directory(str(tmp_path)) == tmp_path.resolve()


def test_environment_variable_is_used(tmp_path, monkeypatch):
    monkeypatch.setenv("CALIBKIT_DATA", str(tmp_path))
    assert ds.data_directory() == tmp_path.resolve()


def test_empty_environment_variable_means_default(monkeypatch):
    monkeypatch.setenv("CALIBKIT_DATA", "")
    try:
        path = ds.data_directory()
    except FileNotFoundError as exc:
        assert "(default location)" in str(exc)
    else:
        assert path.name == "data" and path.parent.name == "shared"


def test_missing_data_set_names_its_folder(tmp_path):
    expected = (f"real data not found at {(tmp_path / 'bailus-tsai-cube').resolve()} (data set "
                "'bailus-tsai-cube' is missing from the data directory); set CALIBKIT_DATA")
    with pytest.raises(FileNotFoundError, match=re.escape(expected)):
        ds.load_bailus(tmp_path)


@pytest.mark.parametrize("view", [0, 4, 1.0, "1", True])
def test_merton_rejects_bad_view(view, tmp_path):
    with pytest.raises(ValueError, match=re.escape(
            f"view must be 1, 2 or 3 (the Merton College I photos); got {view!r}")):
        ds.load_merton(view, tmp_path)


# ------------------------------------------------------------------------------ line grouping


def test_group_line_directions_recovers_three_rotated_axes():
    rng = np.random.default_rng(7)
    frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]     # a random orthonormal frame
    truth = []
    dirs = []
    for k, count in enumerate((30, 20, 10)):
        noisy = frame[:, k] + rng.normal(scale=0.01, size=(count, 3))
        signs = rng.choice([-1.0, 1.0], size=(count, 1))
        dirs.append(noisy * signs * rng.uniform(0.5, 5.0, size=(count, 1)))
        truth += [k] * count
    oblique = (frame[:, 0] + frame[:, 1]) / np.sqrt(2)
    dirs.append(np.vstack([oblique, frame @ [1.0, 1.0, 1.0]]))
    truth += [-1, -1]
    axes, labels = ds.group_line_directions(np.vstack(dirs), tolerance_deg=5.0)
    # match recovered families to true axes
    for k in range(3):
        members = labels[np.array(truth) == k]
        assert np.all(members == members[0]), f"family {k} was split: {np.unique(members)}"
        angle = np.degrees(np.arccos(min(1.0, abs(axes[members[0]] @ frame[:, k]))))
        assert angle < 1.0, f"axis of family {k} is {angle:.2f} deg off"
    assert np.all(labels[-2:] == -1)
    assert np.allclose(np.linalg.norm(axes, axis=1), 1.0)


def test_group_line_directions_needs_three_families():
    dirs = np.array([[1.0, 0, 0], [1.0, 0.01, 0], [0, 1.0, 0]])
    with pytest.raises(DegenerateConfigurationError, match="cannot form family 3"):
        ds.group_line_directions(dirs)


@pytest.mark.parametrize(("dirs", "message"), [
    (np.ones((4, 2)), "directions must have shape (M, 3); got shape (4, 2)"),
    (np.array([[1.0, 0, 0], [0, 0, 0]]), "directions has 1 zero-length vector(s)"),
    (np.array([[np.nan, 0, 0]]), "directions contains non-finite values"),
])
def test_group_line_directions_rejects_bad_input(dirs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        ds.group_line_directions(dirs)


def test_group_line_directions_rejects_bad_tolerance():
    with pytest.raises(ValueError, match=re.escape("tolerance_deg must be in (0, 45) degrees")):
        ds.group_line_directions(np.eye(3), tolerance_deg=50)


# ------------------------------------------------------------------------------ Merton College


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_shapes_and_values(data_dir, view):
    m = ds.load_merton(view, need(data_dir, "vgg-merton-college-1"))
    n = MERTON_PAIRS[view]
    assert m.view == view
    assert m.world.shape == (n, 3) and m.image.shape == (n, 2)
    assert m.point_ids.shape == m.corner_ids.shape == (n,)
    assert m.P.shape == (3, 4)
    assert m.points3d.shape == (717, 3)
    assert m.image_size == (1024, 768)
    assert m.image_path.name == f"{view:03d}.jpg" and m.image_path.is_file()
    assert m.lines3d.shape == (295, 2, 3)
    assert m.lines2d.ndim == 3 and m.lines2d.shape[1:] == (2, 2)
    assert m.matched_lines3d.shape == (295, 2, 3) and m.matched_lines2d.shape == (295, 2, 2)
    check_finite(world=m.world, image=m.image, P=m.P, lines3d=m.lines3d, lines2d=m.lines2d)
    assert np.array_equal(m.world, m.points3d[m.point_ids])
    assert np.array_equal(m.image, m.corners[m.corner_ids])
    assert len(np.unique(m.corner_ids)) == n, "a corner is matched to two 3D points"
    w, h = m.image_size
    assert np.all((m.image >= 0) & (m.image < [w, h]))
    assert np.all((m.lines2d >= 0) & (m.lines2d < [w, h]))
    # drawn with this extent, photo column j (row i) is centred on x = j - 1 (y = i - 1): the
    # published corner (x, y) lands on photo pixel (x + 1, y + 1), see test_features.py
    left, right, bottom, top = m.image_extent
    assert (right - left, bottom - top) == (w, h)
    assert (left + 0.5 + 1, top + 0.5 + 1) == (0.0, 0.0)


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_published_P_reproduces_the_corners(data_dir, view):
    m = ds.load_merton(view, need(data_dir, "vgg-merton-college-1"))
    err = rms(project(m.P, m.world), m.image)
    worst = np.max(np.linalg.norm(project(m.P, m.world) - m.image, axis=1))
    print(f"\nMerton view {view}: published P reprojection RMS = {err:.4f} px, max {worst:.3f} px")
    assert err < 0.5, f"view {view}: published P reprojects with RMS {err:.4f} px (max {worst:.3f})"
    assert worst < 1.0, f"view {view}: worst corner {worst:.3f} px (RMS {err:.4f})"
    depth = np.column_stack([m.world, np.ones(len(m.world))]) @ m.P[2]
    assert np.linalg.det(m.P[:, :3]) > 0 and np.all(depth > 0)


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_published_P_reproduces_the_line_segments(data_dir, view):
    m = ds.load_merton(view, need(data_dir, "vgg-merton-college-1"))
    seg3, seg2 = m.matched_lines3d, m.matched_lines2d
    a, b = (np.column_stack([seg3[:, i], np.ones(len(seg3))]) @ m.P.T for i in (0, 1))
    line = np.cross(a, b)
    line /= np.linalg.norm(line[:, :2], axis=1, keepdims=True)
    dist = np.abs(np.einsum("nij,nj->ni", np.concatenate([seg2, np.ones((len(seg2), 2, 1))], 2),
                            line))
    err = float(np.sqrt(np.mean(dist**2)))
    assert err < 1.0, f"view {view}: 2D segment ends lie {err:.3f} px RMS from the projected lines"


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_line_families(data_dir, view):
    fam = ds.merton_line_families(view, need(data_dir, "vgg-merton-college-1"))
    tol = fam.tolerance_deg
    assert tol == ds.MERTON_LINE_TOLERANCE_DEG == 5.0
    assert len(fam) == 3
    v1, v2, v3 = fam
    for k, seg in enumerate((v1, v2, v3)):
        assert seg.ndim == 3 and seg.shape[1:] == (2, 2) and len(seg) >= 20, (k, seg.shape)
        check_finite(segments=seg)
    assert [len(s) for s in fam] == [104, 75, 95]
    assert len(fam.unassigned) == 21
    angles = fam.angles_deg()
    assert np.all(np.abs(angles - 90.0) < tol), \
        f"family directions are {np.round(angles, 3)} deg apart; tolerance {tol} deg"
    # every member is within the tolerance of its family's direction
    m = ds.load_merton(view, data_dir)
    for k in range(3):
        d = m.lines3d[fam.line3d_ids[k]]
        u = d[:, 1] - d[:, 0]
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        off = np.degrees(np.arccos(np.clip(np.abs(u @ fam.directions[k]), 0, 1)))
        assert off.max() < tol, f"family {k}: a member is {off.max():.2f} deg off its axis"


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_line_families_point_to_published_vanishing_points(data_dir, view):
    """Each family's image segments aim at the vanishing point P (d, 0) of its direction d."""
    data_dir = need(data_dir, "vgg-merton-college-1")
    fam, m = ds.merton_line_families(view, data_dir), ds.load_merton(view, data_dir)
    for k, seg in enumerate(fam):
        vp = m.P[:, :3] @ fam.directions[k]
        mid = (seg[:, 0] + seg[:, 1]) / 2
        along = seg[:, 1] - seg[:, 0]
        towards = vp[:2] - mid * vp[2]
        cross = along[:, 0] * towards[:, 1] - along[:, 1] * towards[:, 0]
        sin = np.abs(cross) / (np.linalg.norm(along, axis=1) * np.linalg.norm(towards, axis=1))
        median = np.degrees(np.arcsin(np.median(sin)))
        assert median < 1.5, f"view {view}, family {k}: median {median:.2f} deg off the VP"


# ------------------------------------------------------------------------------ Heikkilä


def test_heikkila_shapes_and_values(data_dir):
    h = ds.load_heikkila(need(data_dir, "heikkila-cademo"))
    assert h.world.shape == (491, 3) and h.image.shape == (491, 2) and h.normals.shape == (491, 3)
    assert h.world.dtype == np.float64 and h.world.dtype.isnative
    check_finite(world=h.world, image=h.image, normals=h.normals)
    assert h.image_size == (768, 576)
    assert h.sensor_size_mm == (6.2031, 4.6515) and h.focal_length_mm == 8.5
    assert np.allclose(h.nominal_center, [383.5, 287.5])
    assert np.allclose(h.nominal_focal_px, [1052.38, 1052.56], atol=0.01)
    assert np.all((h.image > 0) & (h.image < h.image_size))
    # two perpendicular planes, X = 0 and Z = 0, matching the stored normals
    on_x = h.normals[:, 0] == -1
    assert on_x.sum() == 245 and (~on_x).sum() == 246
    assert np.abs(h.world[on_x, 0]).max() < 0.1 and np.abs(h.world[~on_x, 2]).max() < 0.1
    assert h.world.min() >= 0 and h.world.max() <= 240.01


# ------------------------------------------------------------------------------ Willson


@pytest.mark.parametrize(("coplanar", "n"), [(False, 300), (True, 100)])
def test_willson_shapes_and_truth(data_dir, coplanar, n):
    w = ds.load_willson(need(data_dir, "tsai-willson-v3.0b3"), coplanar=coplanar)
    assert w.coplanar is coplanar
    assert w.world.shape == (n, 3) and w.image.shape == (n, 2)
    check_finite(world=w.world, image=w.image)
    assert w.camera_type == "Photometrics Star I"
    t = w.truth
    assert (t.Ncx, t.Nfx, t.dx, t.dy, t.dpx, t.dpy) == (576, 576, 0.023, 0.023, 0.023, 0.023)
    assert (t.kappa1, t.sx, t.Cx, t.Cy) == (-6e-4, 1.0, 262.0, 212.0)
    if coplanar:
        assert t.f == 270.0 and np.array_equal(t.T, [150, -75, 6600])
        assert np.array_equal(t.angles_deg, [20, 5, 88])
        assert np.all(w.world[:, 2] == 0)
    else:
        assert t.f == 70.0 and np.array_equal(t.T, [-100, -85, 2000])
        assert np.array_equal(t.angles_deg, [30, 1, 2])
        assert set(np.unique(w.world[:, 2])) == {0.0, 20.0, 40.0}
    # R = Rz Ry Rx agrees with the matrix the log prints
    generation = next(v for k, v in w.log_sections.items() if "generation" in k)
    assert np.abs(t.R - generation["R"]).max() < 1e-6
    assert np.isclose(np.linalg.det(t.R), 1.0)


@pytest.mark.parametrize("coplanar", [False, True])
def test_willson_truth_and_fit_reproduce_the_logged_errors(data_dir, coplanar):
    """Tsai's forward model with the logged parameters gives the log's own mean pixel errors."""
    w = ds.load_willson(need(data_dir, "tsai-willson-v3.0b3"), coplanar=coplanar)
    for name, cam, logged in (("truth", w.truth, w.truth_error_mean_px),
                              ("fitted", w.fitted, w.fitted_error_mean_px)):
        mean = np.linalg.norm(cam.project(w.world) - w.image, axis=1).mean()
        assert abs(mean - logged) < 1e-5, f"{name}: mean error {mean:.6f} px, log {logged} px"
    # without distortion, the truth misses by far more than the noise
    plain = rms(w.truth.project(w.world, distort=False), w.image)
    assert plain > 5 * w.truth_error_mean_px
    assert np.allclose(project(w.truth.projection_matrix(), w.world),
                       w.truth.project(w.world, distort=False))


# ------------------------------------------------------------------------------ Bailey


def test_bailus_shapes_and_values(data_dir):
    b = ds.load_bailus(need(data_dir, "bailus-tsai-cube"))
    assert b.world.shape == (26, 3)
    assert b.image_left.shape == (26, 2) and b.image_right.shape == (26, 2)
    check_finite(world=b.world, left=b.image_left, right=b.image_right)
    assert b.image_size == (3000, 3000) and b.pixel_size_mm == (1.096e-3, 1.096e-3)
    assert b.image_names == ("3D_L0933_square.JPG", "3D_R0548_square.JPG")
    assert b.label == "7MP, 233mm"
    assert (b.world[:, 2] == 0).sum() == 13 and (b.world[:, 0] == 0).sum() == 13
    assert np.all((b.image_left > 0) & (b.image_left < 3000))
    assert b.reference["focal_length_mm"] == (1.89, 1.93)


def test_bailus_world_frame_is_left_handed(data_dir):
    """As stored, the points are in front of the camera only for det M[:, :3] < 0: the world
    axes are a mirror image of a right-handed frame (see BailusCube's notes)."""
    b = ds.load_bailus(need(data_dir, "bailus-tsai-cube"))
    A = np.zeros((52, 12))
    Ph = np.column_stack([b.world, np.ones(26)])
    A[0::2, 0:4], A[1::2, 4:8] = Ph, Ph
    A[0::2, 8:] = -b.image_left[:, :1] * Ph
    A[1::2, 8:] = -b.image_left[:, 1:] * Ph
    M = np.linalg.svd(A)[2][-1].reshape(3, 4)
    M *= np.sign(np.mean(Ph @ M[2]))
    assert np.all(Ph @ M[2] > 0) and np.linalg.det(M[:, :3]) < 0
    mirrored = b.right_handed_world()
    Ph = np.column_stack([mirrored, np.ones(26)])
    A[0::2, 0:4], A[1::2, 4:8] = Ph, Ph
    A[0::2, 8:] = -b.image_left[:, :1] * Ph
    A[1::2, 8:] = -b.image_left[:, 1:] * Ph
    M = np.linalg.svd(A)[2][-1].reshape(3, 4)
    M *= np.sign(np.mean(Ph @ M[2]))
    assert np.all(Ph @ M[2] > 0) and np.linalg.det(M[:, :3]) > 0


# ------------------------------------------------------------------------------ the library
# on real data

needs_projection = pytest.mark.skipif(
    not hasattr(ck, "calibrate_projection"),
    reason="calibkit.calibrate_projection is not available yet")
needs_direct = pytest.mark.skipif(
    not hasattr(ck, "calibrate_direct"), reason="calibkit.calibrate_direct is not available yet")


@needs_projection
@pytest.mark.parametrize("view", [1, 2, 3])
def test_projection_method_on_merton_matches_published_P(data_dir, view):
    m = ds.load_merton(view, need(data_dir, "vgg-merton-college-1"))
    cal = ck.calibrate_projection(m.world, m.image)
    published = rms(project(m.P, m.world), m.image)
    ours = cal.rms
    assert np.isclose(ours, rms(cal.camera.project(m.world), m.image))
    M = cal.camera.projection_matrix()
    A, B = M / np.linalg.norm(M), m.P / np.linalg.norm(m.P)
    B *= np.sign(np.sum(A * B))
    dM = float(np.linalg.norm(A - B))
    diff = rms(project(M, m.world), project(m.P, m.world))
    numbers = (f"view {view}: RMS ours {ours:.4f} px, published {published:.4f} px "
               f"(ratio {ours / published:.4f}); ||M - P|| = {dM:.2e} (unit norm); "
               f"reprojection difference {diff:.4f} px RMS")
    print("\n" + numbers)
    assert ours <= 1.05 * published, numbers
    assert dM < 1e-3, numbers
    assert diff < 0.05, numbers


@needs_projection
@needs_direct
def test_projection_and_direct_methods_on_heikkila(data_dir):
    h = ds.load_heikkila(need(data_dir, "heikkila-cademo"))
    proj = ck.calibrate_projection(h.world, h.image)
    direct = ck.calibrate_direct(h.world, h.image, h.nominal_center)
    c = proj.camera
    numbers = (f"Heikkila: projection RMS {proj.rms:.3f} px (fx {c.fx:.1f}, fy {c.fy:.1f}, "
               f"centre ({c.ox:.1f}, {c.oy:.1f})); direct RMS {direct.rms:.3f} px with centre "
               f"({h.nominal_center[0]:.1f}, {h.nominal_center[1]:.1f}) (fx "
               f"{direct.camera.fx:.1f}, fy {direct.camera.fy:.1f})")
    print("\n" + numbers)
    # measured: 0.96 px and 1.49 px (lens distortion is not modelled); loose bounds
    assert proj.rms < 1.5, numbers
    assert direct.rms < 2.5, numbers
    assert proj.rms <= direct.rms, numbers
    # the focal lengths are within 15 % of the nominal 8.5 mm lens
    for fit in (proj.camera, direct.camera):
        assert np.allclose([fit.fx, fit.fy], h.nominal_focal_px, rtol=0.15), numbers


# -- the planar data sets (notebook 10) ----------------------------------------------------


def test_load_opencv_chessboard(data_dir):
    left = ds.load_opencv_chessboard("left", data_dir)
    assert [p.name for p in left.paths][:2] == ["left01.jpg", "left02.jpg"]
    assert len(left.paths) == 13 and "left10.jpg" not in [p.name for p in left.paths]
    assert left.read(0).shape == (480, 640) and left.read(0).dtype == np.uint8
    assert left.object_points().shape == (54, 3)
    np.testing.assert_array_equal(left.object_points()[[1, 9]], [[30, 0, 0], [0, 30, 0]])
    assert left.reference["rms"] == pytest.approx(0.196334638034)
    assert ds.load_opencv_chessboard("right", data_dir).reference is None
    with pytest.raises(ValueError, match="^side must be 'left' or 'right'; got 'up'$"):
        ds.load_opencv_chessboard("up", data_dir)


def test_load_zhang(data_dir):
    z = ds.load_zhang(data_dir)
    assert z.model.shape == (256, 3) and z.image.shape == (5, 256, 2)
    assert np.all(z.model[:, 2] == 0)
    # the first square's corners, as Model.txt and data1.txt list them
    np.testing.assert_allclose(z.model[:4, :2], [[0, -0.5], [0.5, -0.5], [0.5, 0], [0, 0]])
    np.testing.assert_allclose(z.image[0, 0], [63.43921044061905, 405.57679766845445])
    assert z.published["alpha"] == 832.5 and z.published["R"].shape == (5, 3, 3)
    for R in z.published["R"]:
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-5)
