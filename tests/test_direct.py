"""Tests for calibkit.chapter.direct: the direct parameter method (§2.1, §2.3, §2.4, §2.6.1)."""

import re

import numpy as np
import pytest
from hypothesis import given, settings
from strategies import (
    CUBE,
    assert_recovers,
    cube_views,
    parameter_deviations,
    views_with_a_board_in_a_camera_plane,
    views_with_origin_behind,
)

import calibkit as ck
from calibkit.chapter.errors import CalibrationError, DegenerateConfigurationError

SETTINGS = settings(deadline=None, max_examples=200)


@pytest.fixture(scope="module")
def chapter():
    cam = ck.chapter_camera()
    return cam, CUBE.points, cam.project(CUBE.points)


def v_of(cam):
    """The vector of eq. (5): (r21, r22, r23, Ty, alpha r11, alpha r12, alpha r13, alpha Tx)."""
    a = cam.aspect_ratio
    return np.concatenate([cam.R[1], [cam.T[1]], a * cam.R[0], [a * cam.T[0]]])


# -- exact data: every parameter comes back --------------------------------------------------

def test_chapter_camera_recovered(chapter):
    cam, world, image = chapter
    result = ck.calibrate_direct(world, image, cam.center)
    assert_recovers(result, cam)
    assert result.method == "direct"
    assert result.rms < 1e-9 and np.abs(result.residuals).max() < 1e-9
    assert result.residuals.shape == (32, 2)


def test_chapter_camera_info(chapter):
    cam, world, image = chapter
    result = ck.calibrate_direct(world, image, cam.center)
    info = result.info
    v = info["v"]
    assert np.linalg.norm(v) == pytest.approx(1.0)
    v_true = v_of(cam)
    # v is the unit solution of eq. (6): gamma * v_true with |gamma| = 1 / ||v_true|| (eq. 20)
    assert abs(v @ v_true) / np.linalg.norm(v_true) == pytest.approx(1.0, abs=1e-12)
    assert info["gamma_abs"] == pytest.approx(1 / np.linalg.norm(v_true), rel=1e-9)
    assert info["alpha"] == pytest.approx(cam.aspect_ratio, rel=1e-9)
    assert info["sign"] in (1, -1)
    np.testing.assert_allclose(info["sign"] * v / info["gamma_abs"], v_true, rtol=1e-9,
                               atol=1e-9 * np.abs(v_true).max())
    assert info["sign_margin"] == 1.0
    np.testing.assert_allclose(info["R_estimate"], cam.R, atol=1e-9)
    np.testing.assert_array_equal(info["center"], cam.center)


def test_chapter_camera_singular_values(chapter):
    """rank(A) = 7 for N >= 7 non-coplanar points (§2.1): one zero singular value."""
    cam, world, image = chapter
    result = ck.calibrate_direct(world, image, cam.center)
    s = result.singular_values
    assert s.shape == (8,)
    assert s[-1] < 1e-12 * s[0]
    assert s[-2] > 1e-6 * s[0]
    assert result.condition_number == pytest.approx(s[0] / s[-2])


@SETTINGS
@given(cube_views())
def test_random_cameras_recovered(view):
    cam, world = view
    assert_recovers(ck.calibrate_direct(world, cam.project(world), cam.center), cam)


@SETTINGS
@given(views_with_origin_behind())
def test_world_origin_behind_camera_recovered(view):
    cam, world = view
    assert cam.T[2] < 0 and np.all(cam.depths(world) > 0)
    assert_recovers(ck.calibrate_direct(world, cam.project(world), cam.center), cam)


@SETTINGS
@given(cube_views(near_gimbal_lock=True))
def test_gimbal_lock_rotations_recovered(view):
    cam, world = view
    assert_recovers(ck.calibrate_direct(world, cam.project(world), cam.center), cam)


def test_seven_points_suffice(chapter):
    cam, world, image = chapter
    idx = [0, 6, 9, 15, 17, 22, 28]             # both faces, so not coplanar
    assert_recovers(ck.calibrate_direct(world[idx], image[idx], cam.center), cam)


def test_seven_points_with_four_collinear_are_degenerate(chapter):
    """"N >= 7 and not coplanar gives rank 7" (§2.1) needs general position too: here four of
    the seven points lie on a diagonal of one board, and A (7 x 8) has rank 6."""
    cam, world, image = chapter
    idx = [0, 5, 10, 15, 16, 22, 31]            # 0, 5, 10, 15: the diagonal of face X = 0
    with pytest.raises(DegenerateConfigurationError,
                       match=r"^the homogeneous system is rank deficient: sigma_7/sigma_1"):
        ck.calibrate_direct(world[idx], image[idx], cam.center)


def test_three_faces(chapter):
    cam = chapter[0]
    cube = ck.calibration_cube(faces=("x", "y", "z"))
    assert_recovers(ck.calibrate_direct(cube.points, cam.project(cube.points), cam.center), cam)


def test_world_frame_change_is_equivariant(chapter):
    """Moving the world origin by o changes T into T - R o and nothing else."""
    cam, world, image = chapter
    o = np.array([3000.0, -2000.0, 1000.0])
    moved = ck.calibrate_direct(world + o, image, cam.center).camera
    assert_recovers(moved, cam.replace(T=cam.T - cam.R @ o))


def test_far_world_origin_centring_workaround(chapter):
    """The direct system (eq. 4) uses raw world coordinates, so a world origin ~1 km from the
    points makes the columns x X and x differ by ~10^6 and costs digits (measured: f_x to
    ~1e-9 at 1 km, 1e-10..1e-8 for origins 10-30 m away).  Shifting the world frame to the
    points' centroid first, and T back by R c, restores full accuracy."""
    cam, _, _ = chapter
    o = np.array([1e6, -6e5, 3e5])
    world = CUBE.points + o
    truth = cam.replace(T=cam.T - cam.R @ o)
    image = truth.project(world)
    c = world.mean(axis=0)
    centred = ck.calibrate_direct(world - c, image, cam.center).camera
    fixed = centred.replace(T=centred.T - centred.R @ c)
    assert_recovers(fixed, truth, rtol=1e-11)
    # the uncentred answer is still a camera, and close
    dev = parameter_deviations(ck.calibrate_direct(world, image, cam.center).camera, truth)
    assert max(dev.values()) < 1e-6


def test_noisy_data_give_a_close_physical_camera(chapter):
    cam, world, image = chapter
    rng = np.random.default_rng(0)
    result = ck.calibrate_direct(world, image + rng.normal(0, 0.2, image.shape), cam.center)
    est = result.camera
    assert np.linalg.det(est.R) == pytest.approx(1.0)
    np.testing.assert_allclose(est.R.T @ est.R, np.eye(3), atol=1e-12)
    assert abs(est.fx / cam.fx - 1) < 0.01 and abs(est.aspect_ratio / cam.aspect_ratio - 1) < 0.01
    assert 0.05 < result.rms < 1.0
    assert result.singular_values[-1] > 1e-12 * result.singular_values[0]    # rank 8 now
    assert result.info["sign_margin"] > 0.9


# -- the individual steps ----------------------------------------------------------------------

def test_direct_system_rows_are_eq_4(chapter):
    cam, world, image = chapter
    A = ck.direct_system(world, image, cam.center)
    assert A.shape == (32, 8)
    (X, Y, Z), (x, y) = world[3], image[3] - cam.center
    np.testing.assert_allclose(A[3], [x * X, x * Y, x * Z, x, -y * X, -y * Y, -y * Z, -y])
    np.testing.assert_allclose(A @ v_of(cam), 0, atol=1e-9 * np.abs(A).max())
    assert ck.numerical_rank(A) == 7


def test_scale_and_aspect_ratio_eq_22_24(chapter):
    cam = chapter[0]
    for c in (0.37, -2.5):
        gamma_abs, alpha = ck.scale_and_aspect_ratio(c * v_of(cam))
        assert gamma_abs == pytest.approx(abs(c))
        assert alpha == pytest.approx(cam.aspect_ratio)


def test_scale_and_aspect_ratio_rejects_zero_second_row():
    with pytest.raises(CalibrationError, match=re.escape(
            "v1..v3 are all zero: the second row of R cannot be recovered")):
        ck.scale_and_aspect_ratio([0, 0, 0, 1, 1, 0, 0, 1])
    with pytest.raises(ValueError, match=re.escape("v must have shape (8,); got shape (7,)")):
        ck.scale_and_aspect_ratio(np.ones(7))


@pytest.mark.parametrize("s", [1, -1])
def test_rows_up_to_sign_and_sign_vote(chapter, s):
    """Eq. (25): the rows come out times s; the vote of all points (§2.4.3) finds s."""
    cam, world, image = chapter
    v = -0.5 * s * v_of(cam)        # gamma = -0.5 s
    gamma_abs, alpha = ck.scale_and_aspect_ratio(v)
    R1, R2, Tx, Ty = ck.rows_up_to_sign(v, gamma_abs, alpha)
    sign = -s
    np.testing.assert_allclose(R1, sign * cam.R[0], atol=1e-12)
    np.testing.assert_allclose(R2, sign * cam.R[1], atol=1e-12)
    assert Tx == pytest.approx(sign * cam.T[0]) and Ty == pytest.approx(sign * cam.T[1])
    vote, margin = ck.sign_of_scale(world, image, cam.center, R1, R2, Tx, Ty)
    assert vote == sign and margin == 1.0
    np.testing.assert_allclose(ck.third_row(R1, R2), cam.R[2], atol=1e-12)   # eq. (25b)


def test_regression_sign_vote_survives_one_bad_point(chapter):
    """Regression: the sign is a vote of all points, not the verdict of the first one.
    A point mirrored through the centre (as if mislocated) is outvoted."""
    cam, world, image = chapter
    image = image.copy()
    image[0] = 2 * cam.center - image[0]
    vote, margin = ck.sign_of_scale(world, image, cam.center, cam.R[0], cam.R[1], *cam.T[:2])
    assert vote == 1
    assert margin == pytest.approx(62 / 64)
    vote, _ = ck.sign_of_scale(world, image, cam.center, -cam.R[0], -cam.R[1], *-cam.T[:2])
    assert vote == -1


def test_sign_vote_tie_raises():
    world = np.array([[1.0, 1.0, 0.0], [-1.0, -1.0, 0.0]])
    image = np.array([[-1.0, -1.0], [-1.0, -1.0]])      # first votes +1 twice, second -1 twice
    with pytest.raises(CalibrationError, match=re.escape(
            "the vote for the sign s is tied (4 votes); the image points give no evidence of "
            "which side of the centre they lie")):
        ck.sign_of_scale(world, image, [0, 0], [1, 0, 0], [0, 1, 0], 0.0, 0.0)


def test_solve_tz_fx_eq_28_29(chapter):
    cam, world, image = chapter
    Tz, fx = ck.solve_tz_fx(world, image, cam.center, cam.R, cam.T[0])
    assert Tz == pytest.approx(cam.T[2], rel=1e-12)
    assert fx == pytest.approx(cam.fx, rel=1e-12)


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("world, image, center, message", [
    (np.zeros((32, 2)), np.zeros((32, 2)), (256, 256),
     "world must have shape (N, 3) world points (X, Y, Z); got shape (32, 2)"),
    (CUBE.points, np.zeros((32, 3)), (256, 256),
     "image must have shape (N, 2) image points (x, y); got shape (32, 3)"),
    (CUBE.points, np.zeros(64), (256, 256),
     "image must have shape (N, 2) image points (x, y); got shape (64,)"),
    (CUBE.points, np.zeros((31, 2)), (256, 256),
     "world and image must hold the same number of points; got 32 world and 31 image points"),
    (CUBE.points[:6], np.zeros((6, 2)), (256, 256),
     "the direct method needs at least 7 point pairs; got 6"),
    (np.where(np.arange(96).reshape(32, 3) == 7, np.nan, CUBE.points), np.zeros((32, 2)),
     (256, 256), "world contains non-finite values (NaN or inf) in 1 row(s)"),
    (CUBE.points, np.full((32, 2), np.inf), (256, 256),
     "image contains non-finite values (NaN or inf) in 32 row(s)"),
    (CUBE.points, np.zeros((32, 2)), (256, 256, 1), "center must have shape (2,); got shape (3,)"),
    (CUBE.points, np.zeros((32, 2)), (256, np.nan), "center must be finite; got [256.  nan]"),
])
def test_bad_input(world, image, center, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.calibrate_direct(world, image, center)


def test_coplanar_points_raise(chapter):
    cam = chapter[0]
    face = ck.calibration_cube(faces=("x",))
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "the world points are coplanar: sigma3/sigma1 of the centred points is 0 "
            "(threshold 0.001); use control points on two faces of the cube")) as exc:
        ck.calibrate_direct(face.points, cam.project(face.points), cam.center)
    assert exc.value.quantity == "sigma3/sigma1 of the centred world points"
    assert exc.value.value == 0.0 and exc.value.threshold == 1e-3


def test_nearly_coplanar_points_raise_whatever_the_units(chapter):
    """The flatness test is relative: a 1 um bump on a 1 m board is flat in mm and in km."""
    cam = chapter[0]
    face = ck.calibration_cube(faces=("x",)).points.copy()
    face[5, 0] = 1e-3
    for scale in (1.0, 1e-6):
        scaled = cam.replace(T=cam.T * scale)
        with pytest.raises(DegenerateConfigurationError, match="coplanar") as exc:
            ck.calibrate_direct(face * scale, scaled.project(face * scale), cam.center)
        assert 0 < exc.value.value < 1e-3


def test_collinear_points_raise(chapter):
    cam = chapter[0]
    line = np.outer(np.linspace(0, 1, 10), [300.0, 600.0, 900.0]) + [100.0, 50.0, 20.0]
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "the world points are collinear: sigma2/sigma1 of the centred points is ")) as exc:
        ck.calibrate_direct(line, cam.project(line), cam.center)
    assert exc.value.quantity == "sigma2/sigma1 of the centred world points"
    assert exc.value.value < 1e-12 and exc.value.threshold == 1e-3


def test_identical_points_raise(chapter):
    cam = chapter[0]
    same = np.tile([100.0, 200.0, 300.0], (8, 1))
    with pytest.raises(DegenerateConfigurationError, match="collinear") as exc:
        ck.calibrate_direct(same, cam.project(same), cam.center)
    assert exc.value.value == 0.0


def test_rank_deficient_system_raises(chapter):
    """Image points all on the vertical line through the centre: x' = 0 zeroes the first four
    columns of A, which then has rank 4 < 7."""
    cam, world, image = chapter
    image = image.copy()
    image[:, 0] = cam.ox
    with pytest.raises(DegenerateConfigurationError, match=(
            r"^the homogeneous system is rank deficient: sigma_7/sigma_1 = .* \(threshold "
            r"1e-10\), so its solution is not unique up to scale; 32 of 32 image points lie on "
            r"the image column x' = 0 through the centre, where eq\. \(3\) gives no equation "
            r"for the second row of R \(it reads y' X = 0\): a board whose plane contains the "
            r"optical centre is seen edge-on there; move the camera off that plane$")) as exc:
        ck.calibrate_direct(world, image, cam.center)
    assert exc.value.quantity == "sigma_7/sigma_1"
    assert exc.value.value < 1e-10 and exc.value.threshold == 1e-10


def test_board_in_the_cameras_plane_y_zero_is_named():
    """Regression (issue 11): with T_y = 0 and R's second row (0, 1, 0) the face Y_w = 0 lies in
    the camera's plane Y = 0; its 16 points image onto the row y' = 0, where eq. (3) only says
    Y = 0, and the other 16 are coplanar.  The projection matrix method has no such blind spot."""
    cam = ck.Camera(300, 300, 100, 100, R=[[0, 0, -1], [0, 1, 0], [1, 0, 0]], T=(500, 0, 1500))
    image = cam.project(CUBE.points)
    with pytest.raises(DegenerateConfigurationError, match=(
            r"^the homogeneous system is rank deficient: sigma_7/sigma_1 = .* \(threshold "
            r"1e-10\), so its solution is not unique up to scale; 16 of 32 image points lie on "
            r"the image row y' = 0 through the centre, where eq\. \(3\) gives no equation "
            r"for the first row of R \(it reads x' Y = 0\): a board whose plane contains the "
            r"optical centre is seen edge-on there; move the camera off that plane$")) as exc:
        ck.calibrate_direct(CUBE.points, image, cam.center)
    assert exc.value.quantity == "sigma_7/sigma_1" and exc.value.value < 1e-10
    assert_recovers(ck.calibrate_projection(CUBE.points, image), cam)
    moved = cam.replace(T=(500, 1.0, 1500))         # 1 mm off that plane: well posed again
    assert_recovers(ck.calibrate_direct(CUBE.points, moved.project(CUBE.points), cam.center),
                    moved)


@SETTINGS
@given(views_with_a_board_in_a_camera_plane())
def test_every_board_in_a_camera_plane_is_named(view):
    """The views cube_views leaves out, by construction: a board in the camera's plane X = 0 or
    Y = 0.  The direct method raises and counts the board's 16 points on that image line; the
    projection matrix method calibrates them."""
    cam, world, axis = view
    image = cam.project(world)
    line = "row y' = 0" if axis == 1 else "column x' = 0"
    with pytest.raises(DegenerateConfigurationError,
                       match=re.escape(f"16 of 32 image points lie on the image {line}")):
        ck.calibrate_direct(world, image, cam.center)
    assert_recovers(ck.calibrate_projection(world, image), cam)


def test_mirrored_image_is_named_a_mirror(chapter):
    """A mirror image (x' -> -x') fits eq. (4) with a reflected frame; the sign vote cannot make
    f_x positive, and the method names the reflection rather than return one.  (More mirror
    cases: tests/test_handedness.py.)"""
    cam, world, image = chapter
    mirrored = image.copy()
    mirrored[:, 0] = 2 * cam.ox - mirrored[:, 0]
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(
            "the sign vote (margin 1.00) gives f_x = -930.9 and 32 of 32 points behind the "
            "camera, while the reflected frame (det R = -1) fits with f_x = 930.9 and every "
            "point in front: the world frame is left-handed, or the image axes are flipped: "
            "negate one world coordinate, or swap x and y") + "$"):
        ck.calibrate_direct(world, mirrored, cam.center)


def test_inconsistent_data_still_raise_negative_fx(chapter):
    """f_x <= 0 that no reflection explains (here: image x' scaled by -1 for half of the points
    only) keeps the plain message."""
    cam, world, image = chapter
    bad = image.copy()
    bad[::2, 0] = 2 * cam.ox - bad[::2, 0]
    with pytest.raises(CalibrationError) as exc:
        ck.calibrate_direct(world, bad, cam.center)
    assert not isinstance(exc.value, ck.MirrorImageError)


def test_half_turned_image_is_a_valid_camera(chapter):
    """Turning the image by 180 deg about the centre is not a mirror: it is the same camera
    rolled by a half turn about its optical axis (R -> D R, T -> D T)."""
    cam, world, image = chapter
    D = np.diag([-1.0, -1.0, 1.0])
    result = ck.calibrate_direct(world, 2 * cam.center - image, cam.center)
    assert_recovers(result, cam.replace(R=D @ cam.R, T=D @ cam.T))


def test_far_wrong_centre_raises_points_behind(chapter):
    cam, world, image = chapter
    with pytest.raises(CalibrationError, match=re.escape(
            "11 of 32 control points come out behind the camera (Z <= 0)")):
        ck.calibrate_direct(world, image, cam.center + [-1500, 1500])


def test_wrong_centre_gives_a_wrong_but_flagged_camera(chapter):
    """§2.6.2 (1): an arbitrary centre does not work.  Eq. (4) still fits exactly (an offset
    centre is an affine change of the rows of R), so the error shows in the parameters, not in
    the singular values."""
    cam, world, image = chapter
    result = ck.calibrate_direct(world, image, cam.center + [20.0, -15.0])
    assert result.singular_values[-1] < 1e-12 * result.singular_values[0]
    dev = parameter_deviations(result.camera, cam)
    assert dev["fx"] > 1e-3 and dev["R"] > 1e-3
    assert result.rms > 0.1
