"""Tests for calibkit.chapter.projection: the projection matrix method (§3, Question 2)."""

import re

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import (
    CUBE,
    assert_recovers,
    cube_views,
    parameter_deviations,
    views_with_origin_behind,
)

import calibkit as ck
from calibkit.chapter.camera import D
from calibkit.chapter.errors import CalibrationError, DegenerateConfigurationError
from calibkit.chapter.projection import SINGULAR_RTOL

SETTINGS = settings(deadline=None, max_examples=200)
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def chapter():
    cam = ck.chapter_camera()
    return cam, CUBE.points, cam.project(CUBE.points)


def unit_M(cam):
    """The true M of eq. (31); its third row's left part is R_3, a unit vector."""
    return cam.projection_matrix()


# -- exact data: every parameter comes back --------------------------------------------------

@pytest.mark.parametrize("normalize", [True, False])
def test_chapter_camera_recovered(chapter, normalize):
    cam, world, image = chapter
    result = ck.calibrate_projection(world, image, normalize=normalize)
    assert_recovers(result, cam)
    assert result.method == "projection"
    assert result.rms < 1e-7
    assert result.info["normalized"] is normalize
    np.testing.assert_allclose(result.info["M"], unit_M(cam), rtol=1e-9,
                               atol=1e-9 * np.abs(unit_M(cam)).max())


@pytest.mark.parametrize("normalize", [True, False])
def test_chapter_camera_singular_values(chapter, normalize):
    cam, world, image = chapter
    result = ck.calibrate_projection(world, image, normalize=normalize)
    s = result.singular_values
    assert s.shape == (12,)
    assert s[-1] < 1e-9 * s[-2]                   # 11 independent unknowns (§3.1)
    assert result.condition_number == pytest.approx(s[0] / s[-2])
    expected = ck.projection_condition_numbers(world, image)
    assert result.condition_number == pytest.approx(
        expected["normalized" if normalize else "raw"], rel=1e-9)


@SETTINGS
@given(cube_views())
def test_random_cameras_recovered(view):
    cam, world = view
    result = ck.calibrate_projection(world, cam.project(world))
    assert_recovers(result, cam)
    assert result.condition_number < 100            # Hartley's normalisation at work


@SETTINGS
@given(cube_views())
def test_random_cameras_recovered_without_normalisation(view):
    """The raw system of eq. (33), in mm and pixels, has a condition number of 3e5-2e7 for
    these views; its exact-data error follows it (measured over 3000 views: error /
    (eps * condition) has median 1 and maximum ~300).  The 1e-9 of the normalised system is out
    of its reach for about half of the views, so the bound here is the conditioning one."""
    cam, world = view
    image = cam.project(world)
    raw = ck.projection_condition_numbers(world, image)["raw"]
    dev = parameter_deviations(ck.calibrate_projection(world, image, normalize=False).camera, cam)
    assert max(dev.values()) <= 1e3 * EPS * raw, dev


@SETTINGS
@given(views_with_origin_behind())
def test_world_origin_behind_camera_recovered(view):
    cam, world = view
    assert cam.T[2] < 0 and np.all(cam.depths(world) > 0)
    assert_recovers(ck.calibrate_projection(world, cam.project(world)), cam)


@SETTINGS
@given(cube_views(near_gimbal_lock=True))
def test_gimbal_lock_rotations_recovered(view):
    cam, world = view
    assert_recovers(ck.calibrate_projection(world, cam.project(world)), cam)


def test_six_points_suffice(chapter):
    cam, world, image = chapter
    idx = [0, 6, 9, 17, 22, 28]
    assert_recovers(ck.calibrate_projection(world[idx], image[idx]), cam)


def test_world_frame_change_is_equivariant(chapter):
    cam, world, image = chapter
    o = np.array([3e4, -2e4, 1e4])
    assert_recovers(ck.calibrate_projection(world + o, image),
                    cam.replace(T=cam.T - cam.R @ o))


@pytest.mark.parametrize("scale", [1e-3, 1e3])
def test_normalised_estimate_is_unit_invariant(chapter, scale):
    """Metres or micrometres instead of millimetres: the same camera, with T scaled."""
    cam, world, image = chapter
    scaled = cam.replace(T=cam.T * scale)
    assert_recovers(ck.calibrate_projection(world * scale, image), scaled)


def test_both_methods_agree_on_exact_data(chapter):
    """§4, common property (2): results are the same if everything is accurate."""
    cam, world, image = chapter
    a = ck.calibrate_projection(world, image).camera
    b = ck.calibrate_direct(world, image, a.center).camera
    assert_recovers(b, a)


def test_noisy_data_give_a_close_physical_camera(chapter):
    cam, world, image = chapter
    rng = np.random.default_rng(1)
    result = ck.calibrate_projection(world, image + rng.normal(0, 0.2, image.shape))
    est = result.camera
    assert np.linalg.det(est.R) == pytest.approx(1.0)
    # the centre is the least stable parameter of the projection method
    assert abs(est.fx / cam.fx - 1) < 0.03 and np.linalg.norm(est.center - cam.center) < 30
    assert 0.05 < result.rms < 1.0
    assert np.all(est.depths(world) > 0)


# -- the linear system and M (eq. 30-33) -----------------------------------------------------

def test_projection_system_rows_are_eq_33(chapter):
    cam, world, image = chapter
    A = ck.projection_system(world, image)
    assert A.shape == (64, 12)
    (X, Y, Z), (x, y) = world[4], image[4]
    np.testing.assert_allclose(A[8], [X, Y, Z, 1, 0, 0, 0, 0, -x * X, -x * Y, -x * Z, -x])
    np.testing.assert_allclose(A[9], [0, 0, 0, 0, X, Y, Z, 1, -y * X, -y * Y, -y * Z, -y])
    m = unit_M(cam).ravel()
    np.testing.assert_allclose(A @ m, 0, atol=1e-9 * np.abs(A).max() * np.abs(m).max())
    assert ck.numerical_rank(A) == 11


@pytest.mark.parametrize("normalize", [True, False])
def test_estimate_projection_matrix_scale_and_sign(chapter, normalize):
    cam, world, image = chapter
    M = ck.estimate_projection_matrix(world, image, normalize=normalize)
    assert np.linalg.norm(M[2, :3]) == pytest.approx(1.0, abs=1e-14)
    assert np.linalg.det(M[:, :3]) > 0
    np.testing.assert_allclose(M, unit_M(cam), rtol=1e-9, atol=1e-9 * np.abs(M).max())


def test_normalizing_transform():
    rng = np.random.default_rng(2)
    for d in (2, 3):
        pts = rng.normal(500, 80, (40, d))
        H = ck.normalizing_transform(pts)
        assert H.shape == (d + 1, d + 1)
        q = pts @ H[:d, :d].T + H[:d, d]
        np.testing.assert_allclose(q.mean(axis=0), 0, atol=1e-12)
        assert np.sqrt(np.mean(np.sum(q**2, axis=1))) == pytest.approx(np.sqrt(d))
        np.testing.assert_array_equal(H[d], np.eye(d + 1)[d])


def test_normalizing_transform_of_coincident_points():
    with pytest.raises(DegenerateConfigurationError, match="^all points coincide$") as exc:
        ck.normalizing_transform(np.ones((5, 2)))
    assert (exc.value.quantity, exc.value.value, exc.value.threshold) == ("RMS distance", 0, 0)


def test_normalisation_improves_conditioning(chapter):
    cam, world, image = chapter
    cond = ck.projection_condition_numbers(world, image)
    assert set(cond) == {"raw", "normalized"}
    assert cond["normalized"] < 100 < 1e5 < cond["raw"]


# -- decomposing M (§3.2) --------------------------------------------------------------------

@SETTINGS
@given(cube_views(), st.sampled_from([1.0, -1.0, 1e-6, -1e-6, 1e6, -1e6, 3.7, -0.02]))
def test_decompose_any_multiple_of_M(view, s):
    cam = view[0]
    assert_recovers(ck.decompose_projection_matrix(s * cam.projection_matrix()), cam,
                    rtol=1e-11)


@SETTINGS
@given(views_with_origin_behind(), st.sampled_from([1.0, -1.0, 1e-6, -1e6]))
def test_decompose_with_origin_behind(view, s):
    cam = view[0]
    assert cam.T[2] < 0
    assert_recovers(ck.decompose_projection_matrix(s * cam.projection_matrix()), cam,
                    rtol=1e-11)


@SETTINGS
@given(cube_views())
def test_decompose_matches_cv2_decomposeProjectionMatrix(view):
    """OpenCV's P = K [R_cv | t_cv] is M itself (K D = K_ch, see camera.py); its RQ
    decomposition gives the same intrinsics, R_cv = D R and the centre of projection."""
    cam = view[0]
    M = cam.projection_matrix()
    K_cv, R_cv, C_h = cv2.decomposeProjectionMatrix(M)[:3]
    K_cv = K_cv / K_cv[2, 2]
    ours = ck.decompose_projection_matrix(M)
    np.testing.assert_allclose(np.diag(K_cv)[:2], [ours.fx, ours.fy], rtol=1e-9)
    np.testing.assert_allclose(K_cv[:2, 2], [ours.ox, ours.oy], rtol=1e-9)
    assert abs(K_cv[0, 1]) < 1e-9 * ours.fx                       # no skew
    np.testing.assert_allclose(R_cv, D @ ours.R, atol=1e-9)
    C = C_h[:3, 0] / C_h[3, 0]
    np.testing.assert_allclose(C, ours.position, atol=1e-9 * np.linalg.norm(cam.position))


def test_cv2_decomposition_of_minus_M_is_not_a_camera(chapter):
    """Why the sign matters: OpenCV does not fix it, so -M gives K with negative focal
    lengths; calibkit returns the same (physical) camera for M and -M."""
    cam = chapter[0]
    K_cv = cv2.decomposeProjectionMatrix(-cam.projection_matrix())[0]
    K_cv = K_cv / K_cv[2, 2]
    assert K_cv[0, 0] < 0 and K_cv[1, 1] < 0
    assert_recovers(ck.decompose_projection_matrix(-cam.projection_matrix()), cam)


def chapter_sign_rule_decomposition(M_hat):
    """§3.2 steps 1-7 with the chapter's step 2: the sign of s makes m34 = T_z > 0."""
    q1, q2, q3 = M_hat[0, :3], M_hat[1, :3], M_hat[2, :3]
    s = np.linalg.norm(q3) * np.sign(M_hat[2, 3])               # steps 1-2
    Tz = M_hat[2, 3] / s
    R3 = q3 / s                                                  # step 3
    ox, oy = q1 @ q3 / s**2, q2 @ q3 / s**2                      # step 4
    fx = np.sqrt(q1 @ q1 / s**2 - ox**2)                        # step 5
    fy = np.sqrt(q2 @ q2 / s**2 - oy**2)
    R1, R2 = (ox * R3 - q1 / s) / fx, (oy * R3 - q2 / s) / fy    # step 6
    Tx = (ox * Tz - M_hat[0, 3] / s) / fx
    Ty = (oy * Tz - M_hat[1, 3] / s) / fy
    return fx, fy, ox, oy, np.vstack([R1, R2, R3]), np.array([Tx, Ty, Tz])


@pytest.mark.parametrize("scale", [1.0, -1.0, 0.01])
def test_chapter_tz_rule_holds_with_origin_in_front(chapter, scale):
    cam = chapter[0]
    assert cam.T[2] > 0
    fx, fy, ox, oy, R, T = chapter_sign_rule_decomposition(scale * cam.projection_matrix())
    np.testing.assert_allclose([fx, fy, ox, oy], [cam.fx, cam.fy, cam.ox, cam.oy], rtol=1e-12)
    np.testing.assert_allclose(R, cam.R, atol=1e-12)
    np.testing.assert_allclose(T, cam.T, rtol=1e-12)


@pytest.mark.parametrize("scale", [1.0, -1.0, 0.01])
def test_chapter_tz_rule_fails_with_origin_behind_but_determinant_rule_does_not(scale):
    """The world origin 2 m behind the camera, the cube 5 m in front: T_z < 0.  The chapter's
    m34 = T_z > 0 picks -M, whose decomposition is a reflection (R -> -R, det -1) that puts
    every control point behind the camera.  det M[:, :3] = fx fy > 0 picks the right sign."""
    R = ck.rotation_from_angles(0.4, -0.3, 2.0)
    T = np.array([150.0, -80.0, -2000.0])
    cam = ck.Camera(1100.0, 1000.0, 640.0, 480.0, R, T)
    world = CUBE.points - 500.0 + R.T @ (np.array([100.0, 50.0, 5000.0]) - T)
    assert np.all(cam.depths(world) > 0)
    M_hat = scale * cam.projection_matrix()

    fx, fy, ox, oy, R_ch, T_ch = chapter_sign_rule_decomposition(M_hat)
    assert T_ch[2] > 0                                          # as the rule demands ...
    np.testing.assert_allclose([fx, fy, ox, oy], [cam.fx, cam.fy, cam.ox, cam.oy], rtol=1e-9)
    np.testing.assert_allclose(R_ch, -cam.R, atol=1e-9)        # ... but R is reflected
    assert np.linalg.det(R_ch) == pytest.approx(-1.0)
    assert np.all(world @ R_ch[2] + T_ch[2] < 0)              # and every point is behind
    with pytest.raises(ValueError, match="a reflection"):
        ck.Camera(fx, fy, ox, oy, R_ch, T_ch)

    assert np.linalg.det(M_hat[:, :3]) * scale > 0              # the determinant rule
    assert_recovers(ck.decompose_projection_matrix(M_hat), cam)
    assert_recovers(ck.calibrate_projection(world, cam.project(world)), cam)


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("world, image, message", [
    (np.zeros((32, 2)), np.zeros((32, 2)),
     "world must have shape (N, 3) world points (X, Y, Z); got shape (32, 2)"),
    (CUBE.points, np.zeros((32, 1)),
     "image must have shape (N, 2) image points (x, y); got shape (32, 1)"),
    (CUBE.points, np.zeros((30, 2)),
     "world and image must hold the same number of points; got 32 world and 30 image points"),
    (CUBE.points[:5], np.zeros((5, 2)),
     "the projection matrix method needs at least 6 point pairs; got 5"),
    (np.full((32, 3), np.nan), np.zeros((32, 2)),
     "world contains non-finite values (NaN or inf) in 32 row(s)"),
    (CUBE.points, np.where(np.arange(64).reshape(32, 2) == 3, np.inf, 0.0),
     "image contains non-finite values (NaN or inf) in 1 row(s)"),
])
@pytest.mark.parametrize("func", [ck.calibrate_projection, ck.estimate_projection_matrix,
                                  ck.projection_condition_numbers])
def test_bad_input(func, world, image, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        func(world, image)


@pytest.mark.parametrize("normalize", [True, False])
def test_coplanar_points_raise(chapter, normalize):
    cam = chapter[0]
    face = ck.calibration_cube(faces=("y",))
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "the world points are coplanar: sigma3/sigma1 of the centred points is 0 "
            "(threshold 0.001); use control points on two faces of the cube")) as exc:
        ck.calibrate_projection(face.points, cam.project(face.points), normalize=normalize)
    assert exc.value.quantity == "sigma3/sigma1 of the centred world points"
    assert exc.value.value == 0.0 and exc.value.threshold == 1e-3


def test_collinear_points_raise(chapter):
    cam = chapter[0]
    line = np.outer(np.linspace(0, 1, 10), [100.0, 200.0, 300.0]) + 50.0
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "the world points are collinear: sigma2/sigma1 of the centred points is ")) as exc:
        ck.calibrate_projection(line, cam.project(line))
    assert exc.value.quantity == "sigma2/sigma1 of the centred world points"
    assert exc.value.value < 1e-12


def test_coincident_image_points_raise_when_normalising(chapter):
    world = chapter[1]
    with pytest.raises(DegenerateConfigurationError, match="^all points coincide$"):
        ck.calibrate_projection(world, np.tile([100.0, 200.0], (32, 1)))


def test_rank_deficient_system_raises(chapter):
    """Every point imaged at the same pixel (x0, y0): M = [x0 r; y0 r; r] fits for any r, a
    four-dimensional null space."""
    world = chapter[1]
    with pytest.raises(DegenerateConfigurationError, match=(
            r"^the homogeneous system is rank deficient: sigma_11/sigma_1 = .* \(threshold "
            r"1e-10\), so its solution is not unique up to scale$")) as exc:
        ck.calibrate_projection(world, np.tile([100.0, 200.0], (32, 1)), normalize=False)
    assert exc.value.quantity == "sigma_11/sigma_1"
    assert exc.value.value < 1e-10 and exc.value.threshold == 1e-10


def test_raw_system_too_ill_conditioned_is_not_called_degenerate(chapter):
    """The same cube and camera with the world origin 30 m away: the raw system's columns
    differ so much in size that it fails the rank test, though the points determine M."""
    cam, world, _ = chapter
    shift = np.array([3e4, 3e4, 0.0])
    far = cam.replace(T=cam.T - cam.R @ shift)
    world = world + shift
    image = far.project(world)
    with pytest.raises(CalibrationError, match=(
            r"^the raw system of eq\. \(33\) is too ill-conditioned to solve here "
            r"\(sigma_11/sigma_1 = .* threshold 1e-10\), although the points determine M: its "
            r"columns differ in size by many orders of magnitude \(world coordinates up to "
            r"3\.07e\+04\)\. Normalise the points first \(normalize=True\), or move the world "
            r"origin near them$")) as exc:
        ck.calibrate_projection(world, image, normalize=False)
    assert not isinstance(exc.value, DegenerateConfigurationError)
    assert isinstance(exc.value.__cause__, DegenerateConfigurationError)
    estimate = ck.calibrate_projection(world, image)              # normalised: exact
    np.testing.assert_allclose(estimate.camera.fx, cam.fx, rtol=1e-12)


def test_mirrored_image_is_named_a_mirror(chapter):
    """A mirror image has det M[:, :3] < 0 for the M that puts the points in front; making the
    determinant positive puts them all behind, and the method names the reflection.  (More
    mirror cases: tests/test_handedness.py.)"""
    cam, world, image = chapter
    mirrored = image.copy()
    mirrored[:, 0] = 2 * cam.ox - mirrored[:, 0]
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(
            "all 32 control points come out behind the camera for the sign of M that gives a "
            "proper rotation (det M[:, :3] > 0), and only a reflection (det R = -1) puts them "
            "in front: the world frame is left-handed, or the image axes are flipped: negate "
            "one world coordinate, or swap x and y") + "$"):
        ck.calibrate_projection(world, mirrored)


@pytest.mark.parametrize("M", [
    np.zeros((3, 4)),
    [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]],           # q3 = 0
    [[1.0, 0, 0, 0], [2.0, 0, 0, 0], [0, 0, 1.0, 5.0]],          # rank 2 left block
    [[1.0, 0, 1e-13, 0], [0, 1.0, 0, 0], [1.0, 0, 0, 5.0]],      # q1 ~ q3: fx^2 ~ 0
])
def test_decompose_singular_M_raises(M):
    with pytest.raises(DegenerateConfigurationError, match=(
            r"^the left 3 x 3 block of M is singular \(\|det\| / \|\|M\[:, :3\]\|\|\^3 = .*, "
            r"threshold 1e-12\): it is not the matrix of a camera$")) as exc:
        ck.decompose_projection_matrix(M)
    assert exc.value.quantity == "|det M[:, :3]| / ||M[:, :3]||^3"
    assert 0 <= exc.value.value < SINGULAR_RTOL and exc.value.threshold == SINGULAR_RTOL


@pytest.mark.parametrize("M, message", [
    (np.ones((3, 3)), "M must have shape (3, 4); got shape (3, 3)"),
    (np.full((3, 4), np.nan), "M must be finite"),
])
def test_decompose_bad_input(M, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.decompose_projection_matrix(M)


def test_decompose_gives_a_rotation_for_a_noisy_M(chapter):
    cam = chapter[0]
    M = cam.projection_matrix() * (1 + np.random.default_rng(3).normal(0, 1e-7, (3, 4)))
    est = ck.decompose_projection_matrix(M)
    np.testing.assert_allclose(est.R.T @ est.R, np.eye(3), atol=1e-12)
    assert np.linalg.det(est.R) == pytest.approx(1.0)
    assert max(parameter_deviations(est, cam).values()) < 1e-3
