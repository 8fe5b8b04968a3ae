"""Tests of calibkit.beyond.refine: nonlinear refinement, its Jacobian, OpenCV agreement,
batching."""

import importlib
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit.chapter.errors import DegenerateConfigurationError

# The module, not the function: once calibkit/__init__.py exports ``refine`` (the function), the
# attribute ``calibkit.beyond.refine`` is the function, so ``from calibkit import refine`` would be
# too.
rf = importlib.import_module("calibkit.beyond.refine")

cv2 = pytest.importorskip("cv2")


@pytest.fixture(scope="module")
def cube():
    return ck.calibration_cube().points


@pytest.fixture(scope="module")
def truth():
    return ck.chapter_camera()


def noisy(camera, world, sigma, seed, trials=None):
    rng = np.random.default_rng(seed)
    exact = camera.project(world)
    shape = exact.shape if trials is None else (trials,) + exact.shape
    return exact + rng.normal(0.0, sigma, shape)


def params(camera):
    return np.array([camera.fx, camera.fy, camera.ox, camera.oy, *camera.T, camera.k1,
                     camera.k2])


# ----------------------------------------------------------------------------- exact data


@pytest.mark.parametrize("start", ["direct, wrong centre", "projection"])
def test_exact_data_recovers_the_truth(cube, truth, start):
    image = truth.project(cube)
    if start == "projection":
        lin = ck.calibrate_projection(cube, image)
    else:
        lin = ck.calibrate_direct(cube, image, (240.0, 270.0))
        assert lin.rms > 0.1          # the pose absorbs most of a wrong centre, not all of it
    res = rf.refine(lin, cube, image)
    assert res.method == "refined"
    assert res.rms < 1e-9
    np.testing.assert_allclose(params(res.camera), params(truth), rtol=1e-9, atol=1e-9)
    assert np.abs(res.camera.R - truth.R).max() < 1e-11
    assert res.info["start"] == lin.method
    assert res.info["start_rms"] == pytest.approx(lin.rms)
    assert res.residuals.shape == (len(cube), 2)


def test_exact_distorted_data_recovers_k1_k2(cube, truth):
    cam = truth.replace(k1=-0.8, k2=5.0)          # strong distortion in the cube's small field
    image = cam.project(cube)
    res = rf.refine(ck.calibrate_projection(cube, image), cube, image, radial=2)
    assert res.rms < 1e-8
    np.testing.assert_allclose(params(res.camera), params(cam), rtol=1e-7, atol=1e-8)
    assert res.info["parameter_names"] == rf.PARAMETER_NAMES


def test_fixed_terms_keep_the_starting_values(cube, truth):
    image = truth.replace(k1=-0.5).project(cube)
    start = truth.replace(k1=-0.5, k2=0.25, fx=truth.fx * 1.01)
    res = rf.refine(start, cube, image, radial=1)
    assert res.camera.k2 == 0.25                  # as OpenCV's CALIB_FIX_K2
    assert res.info["parameter_names"][-1] == "k1"


# ------------------------------------------------------------------------------- Jacobian


def _fd_jacobian(camera, world, radial, h=1e-6):
    """Central differences of the projection in the parameters, rotation as exp([w]) R."""
    x0 = np.array([camera.fx, camera.fy, camera.ox, camera.oy, 0, 0, 0, *camera.T, camera.k1,
                   camera.k2])

    def proj(x):
        c = ck.Camera(*x[:4], rf._exp(x[4:7]) @ camera.R, x[7:10], x[10], x[11], camera.p1,
                      camera.p2, camera.k3)
        return c.project(world).ravel()

    cols = []
    for i in range(10 + radial):
        step = h * max(1.0, abs(x0[i]))
        e = np.zeros(12)
        e[i] = step
        cols.append((proj(x0 + e) - proj(x0 - e)) / (2 * step))
    return np.column_stack(cols)


@pytest.mark.parametrize("radial", [0, 1, 2])
def test_jacobian_matches_finite_differences(cube, truth, radial):
    cam = truth.replace(k1=-0.3, k2=0.7)
    J = rf.reprojection_jacobian(cam, cube, radial)
    assert J.shape == (2 * len(cube), 10 + radial)
    Jn = _fd_jacobian(cam, cube, radial)
    scale = np.abs(Jn).max(axis=0)
    assert np.max(np.abs(J - Jn) / scale) < 1e-6


def test_left_jacobian_matches_finite_differences():
    rng = np.random.default_rng(3)
    for w in [rng.normal(size=3), 1e-7 * rng.normal(size=3), np.array([0.0, 2.5, 1.0])]:
        Jl = rf.left_jacobian(w)
        h = 1e-6
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            dR = (rf._exp(w + e) - rf._exp(w - e)) / (2 * h) @ rf._exp(w).T
            omega = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])   # dR R^T = [J_l e_j]_x
            np.testing.assert_allclose(omega, Jl[:, j], atol=1e-8)


def test_optimiser_jacobian_at_a_nonzero_rotation_vector(cube, truth):
    """The jac passed to least_squares (with J_l(w)) against differences of the residual."""
    rng = np.random.default_rng(5)
    image = noisy(truth, cube, 0.5, 5)
    R0 = truth.R
    w = rng.normal(scale=0.02, size=3)
    x = np.array([truth.fx, truth.fy, truth.ox, truth.oy, *w, *truth.T, -0.2])

    def residual(x):
        fx, fy, ox, oy, R, T, k1, k2 = rf._unpack(x, R0, (0.0, 0.0), 1)
        return (ck.Camera(fx, fy, ox, oy, R, T, k1, k2).project(cube) - image).ravel()

    fx, fy, ox, oy, R, T, k1, k2 = rf._unpack(x, R0, (0.0, 0.0), 1)
    J = rf.reprojection_jacobian(ck.Camera(fx, fy, ox, oy, R, T, k1, k2), cube, 1)
    J[:, 4:7] = J[:, 4:7] @ rf.left_jacobian(w)
    cols = []
    for i in range(11):
        step = 1e-6 * max(1.0, abs(x[i]))
        e = np.zeros(11)
        e[i] = step
        cols.append((residual(x + e) - residual(x - e)) / (2 * step))
    Jn = np.column_stack(cols)
    assert np.max(np.abs(J - Jn) / np.abs(Jn).max(axis=0)) < 1e-6


# --------------------------------------------- the model with OpenCV's tangential and k3 terms

FIVE = dict(k1=-0.3, k2=0.7, p1=0.004, p2=-0.006, k3=-1.5)


def _stack(cameras):
    """Cameras as the stacked arrays of project_with_jacobian (all five terms)."""
    out = {k: np.array([getattr(c, k) for c in cameras])
           for k in ("fx", "fy", "ox", "oy", "R", "T", "k1", "k2", "p1", "p2", "k3")}
    return out


def _model(s, world, columns, jacobian=True):
    return rf.project_with_jacobian(s["fx"], s["fy"], s["ox"], s["oy"], s["R"], s["T"],
                                    s["k1"], s["k2"], world, columns, jacobian,
                                    p1=s["p1"], p2=s["p2"], k3=s["k3"])


def test_five_term_model_projects_like_camera_and_opencv(cube, truth):
    """The chapter-frame formula (tangential terms with a plus) is OpenCV's model."""
    cams = [truth.replace(**FIVE), truth.replace(fx=1.1 * truth.fx, k1=0.2, p1=-0.01, k3=0.4)]
    pix, _, Z = _model(_stack(cams), cube, DIST, jacobian=False)
    for cam, p, z in zip(cams, pix, Z, strict=True):
        np.testing.assert_allclose(p, cam.project(cube), rtol=1e-13)
        K, R, t = cam.to_opencv()
        rvec = Rotation.from_matrix(R).as_rotvec()
        expected = cv2.projectPoints(cube, rvec, t, K, cam.dist_coeffs)[0][:, 0]
        np.testing.assert_allclose(p, expected, atol=1e-8)
        np.testing.assert_allclose(z, cam.depths(cube))


DIST = ("k1", "k2", "p1", "p2", "k3")


@pytest.mark.parametrize("columns", [DIST, ("p2", "k3", "k1"), ("p1",), ()])
def test_five_term_jacobian_matches_finite_differences(cube, truth, columns):
    cams = [truth.replace(**FIVE), truth.replace(ox=300.0, k2=-0.2, p2=0.01, k3=0.8)]
    s = _stack(cams)
    _, J, _ = _model(s, cube, columns)
    assert J.shape == (2, len(cube), 2, 10 + len(columns))
    names = ("fx", "fy", "ox", "oy", "w1", "w2", "w3", "Tx", "Ty", "Tz") + columns
    for k, name in enumerate(names):
        # the pixels are linear in the intrinsics and in each distortion term (central
        # differences are exact there, so a large step beats rounding); not in the pose
        h = {"w": 1e-6, "T": 1e-4}.get(name[0], 1e-2)
        plus, minus = ({key: v.copy() for key, v in s.items()} for _ in range(2))
        if name[0] == "w":
            e = np.zeros(3)
            e[int(name[1]) - 1] = h
            plus["R"] = rf._exp(e) @ s["R"]
            minus["R"] = rf._exp(-e) @ s["R"]
        elif name[0] == "T":
            plus["T"][:, "xyz".index(name[1])] += h
            minus["T"][:, "xyz".index(name[1])] -= h
        else:
            plus[name] = s[name] + h
            minus[name] = s[name] - h
        fd = (_model(plus, cube, (), False)[0] - _model(minus, cube, (), False)[0]) / (2 * h)
        np.testing.assert_allclose(J[..., k], fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max(),
                                   err_msg=name)


def test_radial_columns_are_unchanged_by_the_new_terms(cube, truth):
    """radial=n is the names k1[, k2]; zero p1, p2, k3 give the very same numbers as None."""
    s = _stack([truth.replace(k1=-0.3, k2=0.7)] * 2)
    for radial, columns in ((0, ()), (1, ("k1",)), (2, ("k1", "k2"))):
        a = rf.project_with_jacobian(s["fx"], s["fy"], s["ox"], s["oy"], s["R"], s["T"],
                                     s["k1"], s["k2"], cube, radial)
        b = _model(s, cube, columns)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("columns", [3, True, 2.0, ("k4",), ("k1", "k1"), "k1,k2", None])
def test_bad_distortion_columns_are_named(cube, truth, columns):
    s = _stack([truth])
    with pytest.raises(ValueError) as info:
        _model(s, cube, columns)
    if isinstance(columns, int):
        assert str(info.value).startswith("radial must be 0, 1 or 2")
    else:
        assert str(info.value) == (
            f"the distortion columns must be 0, 1 or 2 (the first radial terms) or distinct "
            f"names among ('k1', 'k2', 'p1', 'p2', 'k3'); got {columns!r}")


# ------------------------------------------------------------------ agreement with OpenCV


def opencv_refine(start, world, image, size, radial):
    """cv2.calibrateCamera from the same linear estimate, the same model, tight criteria."""
    K, R, t = start.camera.to_opencv()
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_USE_EXTRINSIC_GUESS
             | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3
             | {0: cv2.CALIB_FIX_K1 | cv2.CALIB_FIX_K2, 1: cv2.CALIB_FIX_K2, 2: 0}[radial])
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 10000, 1e-16)
    rms, K2, dist, rvecs, tvecs = cv2.calibrateCamera(
        [world.astype(np.float64)], [image.astype(np.float64)], size, K.copy(), np.zeros(5),
        [cv2.Rodrigues(R)[0]], [t.reshape(3, 1).copy()], flags=flags, criteria=criteria)
    return rms, ck.Camera.from_opencv(K2, rvecs[0], tvecs[0], dist.ravel()[:4]), rvecs[0]


def _real(data_dir, name):
    from calibkit import datasets as ds

    if not (data_dir / name).is_dir():
        pytest.skip(f"real data not found at {data_dir / name}; set CALIBKIT_DATA")
    if name == ds.HEIKKILA:
        h = ds.load_heikkila(data_dir)
        return h.world, h.image, h.image_size
    w = ds.load_willson(data_dir)
    return w.world, w.image, (int(w.truth.Nfx), 576)


@pytest.mark.parametrize("radial", [0, 1, 2])
@pytest.mark.parametrize("start_method", ["projection", "direct"])
@pytest.mark.parametrize("dataset", ["heikkila-cademo", "tsai-willson-v3.0b3"])
def test_same_minimum_as_opencv(data_dir, dataset, start_method, radial):
    world, image, size = _real(data_dir, dataset)
    start = ck.calibrate_projection(world, image)
    if start_method == "direct":       # the direct method needs a centre: the projection's
        start = ck.calibrate_direct(world, image, start.camera.center)
    ours = rf.refine(start, world, image, radial)
    rms, theirs, rvec = opencv_refine(start, world, image, size, radial)
    assert abs(ours.rms - rms) <= 1e-6 * rms
    mine = np.array([ours.camera.fx, ours.camera.fy, ours.camera.ox, ours.camera.oy,
                     *ours.camera.T, ours.camera.k1, ours.camera.k2])[:7 + radial]
    other = np.array([theirs.fx, theirs.fy, theirs.ox, theirs.oy, *theirs.T, theirs.k1,
                      theirs.k2])[:7 + radial]
    np.testing.assert_allclose(mine, other, rtol=1e-4)
    my_rvec = cv2.Rodrigues(ours.camera.to_opencv()[1])[0]
    np.testing.assert_allclose(my_rvec, rvec, rtol=1e-4)
    assert np.degrees(np.arccos(np.clip((np.trace(ours.camera.R @ theirs.R.T) - 1) / 2,
                                        -1, 1))) < 1e-4


# ------------------------------------------------------------------------------- batching


@pytest.mark.parametrize("radial", [0, 1])
def test_batch_equals_per_trial_refine(cube, truth, radial):
    # k1 needs a wider view of the cube than the chapter camera's 4.4 m to be well determined
    cam = ck.chapter_camera(distance=2500).replace(k1=-0.4) if radial else truth
    images = noisy(cam, cube, 0.2 if radial else 0.5, 11, trials=6)
    out = rf.refine_batch(None, cube, images, radial=radial)
    assert out["converged"].all()
    for t in range(len(images)):
        one = rf.refine(ck.calibrate_projection(cube, images[t]), cube, images[t], radial)
        c = one.camera
        for key in ("fx", "fy", "ox", "oy", "k1"):
            assert abs(out[key][t] - getattr(c, key)) <= 1e-8 * max(abs(getattr(c, key)), 1.0)
        assert np.abs(out["R"][t] - c.R).max() <= 1e-8
        assert np.abs(out["T"][t] - c.T).max() <= 1e-8 * np.linalg.norm(c.T)
        assert out["rms"][t] == pytest.approx(one.rms, rel=1e-10)


def test_batch_accepts_cameras_dicts_and_per_trial_worlds(cube, truth):
    images = noisy(truth, cube, 0.3, 12, trials=4)
    starts = [ck.calibrate_projection(cube, im) for im in images]
    a = rf.refine_batch(starts, cube, images)
    b = rf.refine_batch(truth, np.broadcast_to(cube, (4,) + cube.shape), images)
    c = rf.refine_batch({k: a[k] for k in ("fx", "fy", "ox", "oy", "R", "T")}, cube, images)
    for key in ("fx", "oy", "T", "R", "rms"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(a[key], c[key], rtol=1e-9, atol=1e-9)
    assert set(a) >= {"fx", "fy", "ox", "oy", "R", "T", "k1", "k2", "rms", "converged"}


@pytest.mark.parametrize("normalize", [True, False])
def test_batched_projection_start_equals_calibrate_projection(cube, truth, normalize):
    images = noisy(truth, cube, 0.5, 13, trials=5)
    s = rf.batched_projection_start(cube, images, normalize=normalize)
    for t in range(5):
        c = ck.calibrate_projection(cube, images[t], normalize=normalize).camera
        np.testing.assert_allclose([s["fx"][t], s["fy"][t], s["ox"][t], s["oy"][t]],
                                   [c.fx, c.fy, c.ox, c.oy], rtol=1e-9)
        np.testing.assert_allclose(s["R"][t], c.R, atol=1e-9)
        np.testing.assert_allclose(s["T"][t], c.T, rtol=1e-9, atol=1e-7)


@settings(max_examples=15, deadline=None)
@given(tilt=st.floats(10, 60), azimuth=st.floats(20, 70), distance=st.floats(2500, 8000))
def test_refine_recovers_random_poses_from_a_wrong_centre(tilt, azimuth, distance):
    cube = ck.calibration_cube().points
    cam = ck.chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth)
    image = cam.project(cube)
    start = ck.calibrate_direct(cube, image, cam.center + [12.0, -9.0])
    res = rf.refine(start, cube, image)
    assert res.rms < 1e-6
    assert abs(res.camera.ox - cam.ox) < 1e-5 and abs(res.camera.fx - cam.fx) < 1e-5 * cam.fx


# ------------------------------------------------------------------------------ bad input


def test_bad_start_type(cube, truth):
    with pytest.raises(TypeError, match="calibration must be a calibkit Calibration .* got "
                                        "ndarray"):
        rf.refine(np.eye(3), cube, truth.project(cube))


TANGENTIAL_K3 = dict(p1=0.004, p2=-0.006, k3=-1.5)


def test_a_starts_tangential_and_k3_terms_are_modelled_and_kept(cube, truth):
    """p1, p2, k3 are in the model (held at the start's values, never dropped)."""
    cam = truth.replace(k1=-0.3, k2=0.7, **TANGENTIAL_K3)
    image = cam.project(cube)
    start = ck.calibrate_projection(cube, image).camera.replace(**TANGENTIAL_K3)
    res = rf.refine(start, cube, image, radial=2)
    assert res.rms < 1e-8
    np.testing.assert_allclose(params(res.camera), params(cam), rtol=1e-7, atol=1e-8)
    assert (res.camera.p1, res.camera.p2, res.camera.k3) == (0.004, -0.006, -1.5)
    out = rf.refine_batch(start, cube, image[None], 2)
    assert (out["p1"][0], out["p2"][0], out["k3"][0]) == (0.004, -0.006, -1.5)
    # the same start without them cannot fit these data
    assert rf.refine(start.replace(p1=0, p2=0, k3=0), cube, image, radial=2).rms > 0.01


@pytest.mark.parametrize("radial", [0, 2])
def test_jacobian_with_tangential_and_k3_terms_matches_finite_differences(cube, truth, radial):
    cam = truth.replace(k1=-0.3, k2=0.7, **TANGENTIAL_K3)
    J = rf.reprojection_jacobian(cam, cube, radial)
    Jn = _fd_jacobian(cam, cube, radial)
    assert np.max(np.abs(J - Jn) / np.abs(Jn).max(axis=0)) < 1e-6


@pytest.mark.parametrize("radial", [0, 1, 2])
def test_fixed_tangential_and_k3_terms_reach_opencvs_minimum(cube, truth, radial):
    """cv2.calibrateCamera with CALIB_FIX_TANGENT_DIST | CALIB_FIX_K3 from the same start."""
    cam = truth.replace(k1=-0.3, k2=0.7, **TANGENTIAL_K3)
    image = noisy(cam, cube, 0.3, 11)
    start = ck.calibrate_projection(cube, image).camera.replace(**TANGENTIAL_K3)
    ours = rf.refine(start, cube, image, radial)
    K, R, t = start.to_opencv()
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_USE_EXTRINSIC_GUESS
             | cv2.CALIB_FIX_TANGENT_DIST | cv2.CALIB_FIX_K3
             | {0: cv2.CALIB_FIX_K1 | cv2.CALIB_FIX_K2, 1: cv2.CALIB_FIX_K2, 2: 0}[radial])
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 10000, 1e-16)
    rms, K2, dist, rvecs, tvecs = cv2.calibrateCamera(
        [cube.astype(np.float64)], [image.astype(np.float64)], (512, 512), K.copy(),
        start.dist_coeffs.copy(), [cv2.Rodrigues(R)[0]], [t.reshape(3, 1).copy()],
        flags=flags, criteria=criteria)
    theirs = ck.Camera.from_opencv(K2, rvecs[0], tvecs[0], dist.ravel()[:5])
    assert abs(ours.rms - rms) <= 1e-9 * rms
    cost, cost_cv = (np.sum((c.project(cube) - image) ** 2) for c in (ours.camera, theirs))
    assert cost <= cost_cv * (1 + 1e-12)
    np.testing.assert_allclose(params(ours.camera), params(theirs), rtol=1e-4, atol=1e-9)
    np.testing.assert_array_equal(theirs.dist_coeffs[2:], ours.camera.dist_coeffs[2:])


@pytest.mark.parametrize("radial", [3, -1, 1.5, True, "1"])
def test_bad_radial(cube, truth, radial):
    with pytest.raises(ValueError, match=re.escape(f"radial must be 0, 1 or 2 (the number of "
                                                   f"radial distortion terms k1, k2 to "
                                                   f"estimate); got {radial!r}")):
        rf.refine(truth, cube, truth.project(cube), radial=radial)


def test_bad_shapes_and_values(cube, truth):
    image = truth.project(cube)
    with pytest.raises(ValueError, match=re.escape("world must have shape (N, 3) world points "
                                                   "(X, Y, Z); got shape (32, 2)")):
        rf.refine(truth, cube[:, :2], image)
    with pytest.raises(ValueError, match=re.escape("image must have shape (N, 2) image points "
                                                   "(x, y); got shape (2, 32)")):
        rf.refine(truth, cube, image.T)
    with pytest.raises(ValueError, match="same number of points; got 32 world and 31 image"):
        rf.refine(truth, cube, image[:31])
    bad = image.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=re.escape("image contains non-finite values (NaN or "
                                                   "inf) in 1 row(s)")):
        rf.refine(truth, cube, bad)
    with pytest.raises(ValueError, match="the refinement needs at least 6 point pairs; got 5"):
        rf.refine(truth, cube[[0, 1, 2, 20, 25]], image[[0, 1, 2, 20, 25]])


def test_coplanar_points_raise(cube, truth):
    face = cube[:16]
    with pytest.raises(DegenerateConfigurationError, match="the world points are coplanar"):
        rf.refine(truth, face, truth.project(face))


def test_points_behind_the_start_raise(cube, truth):
    flipped = ck.Camera(truth.fx, truth.fy, truth.ox, truth.oy,
                        np.diag([1.0, -1.0, -1.0]) @ truth.R, -truth.T)
    with pytest.raises(ValueError, match="32 of 32 control points are behind the starting "
                                         "camera"):
        rf.refine(flipped, cube, truth.project(cube))


def test_batch_bad_input(cube, truth):
    images = noisy(truth, cube, 0.1, 1, trials=3)
    with pytest.raises(ValueError, match=re.escape("images must have shape (trials, N, 2): one "
                                                   "(N, 2) set of image points (x, y) per trial; "
                                                   "got shape (32, 2)")):
        rf.refine_batch(truth, cube, images[0])
    with pytest.raises(ValueError, match=re.escape("world must have shape (N, 3) (shared by "
                                                   "every trial) or (trials, N, 3) = (3, 32, 3) "
                                                   "to match images; got shape (31, 3)")):
        rf.refine_batch(truth, cube[:31], images)
    with pytest.raises(ValueError, match="cameras_or_params holds 2 cameras; images has 3"):
        rf.refine_batch([truth, truth], cube, images)
    with pytest.raises(ValueError, match=re.escape("cameras_or_params is a dict but lacks "
                                                   "['R', 'T']")):
        rf.refine_batch({"fx": [1, 2, 3], "fy": [1, 2, 3], "ox": [0] * 3, "oy": [0] * 3}, cube,
                        images)
    with pytest.raises(ValueError, match=re.escape("cameras_or_params['fx'] must have shape "
                                                   "(3,) (one per trial); got shape (2,)")):
        rf.refine_batch({"fx": [1, 2], "fy": [1, 2, 3], "ox": [0] * 3, "oy": [0] * 3,
                         "R": [np.eye(3)] * 3, "T": [[0, 0, 1]] * 3}, cube, images)
    with pytest.raises(ValueError, match=r"cameras_or_params\['R'\]\[1\] is not a proper "
                                         r"rotation matrix"):
        rf.refine_batch({"fx": [1.0] * 3, "fy": [1.0] * 3, "ox": [0] * 3, "oy": [0] * 3,
                         "R": [truth.R, -truth.R, truth.R], "T": [truth.T] * 3}, cube, images)
    with pytest.raises(ValueError, match="radial must be 0, 1 or 2"):
        rf.refine_batch(truth, cube, images, radial=4)
    nan = images.copy()
    nan[1, 0, 0] = np.inf
    with pytest.raises(ValueError, match=re.escape("images contains non-finite values (NaN or "
                                                   "inf) in 1 trial(s)")):
        rf.refine_batch(truth, cube, nan)
    with pytest.raises(TypeError, match="cameras_or_params must be a Camera, a sequence"):
        rf.refine_batch([truth, "x", truth], cube, images)


def test_singular_values_are_unit_free(cube, truth):
    image = noisy(truth, cube, 0.5, 2)
    res = rf.refine(ck.calibrate_projection(cube, image), cube, image)
    in_metres = rf.refine(ck.calibrate_projection(cube / 1000, image), cube / 1000, image)
    np.testing.assert_allclose(res.singular_values, in_metres.singular_values, rtol=1e-6)
    assert res.condition_number == pytest.approx(res.singular_values[0]
                                                 / res.singular_values[-1])
