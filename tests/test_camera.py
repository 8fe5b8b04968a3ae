"""Tests for calibkit.chapter.camera: the chapter's pinhole model (eq. 1, 2, 31) and OpenCV's."""

import re

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from strategies import CUBE, angles, cube_views, floats, rotations

import calibkit as ck
from calibkit.chapter.camera import GIMBAL_LOCK_COS, D

SETTINGS = settings(deadline=None, max_examples=100)


def Rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(b):
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(g):
    c, s = np.cos(g), np.sin(g)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def simple_camera(**changes):
    params = dict(fx=800.0, fy=600.0, ox=320.0, oy=240.0,
                  R=ck.rotation_from_angles(0.1, -0.2, 0.3), T=[10.0, -20.0, 3000.0])
    params.update(changes)
    return ck.Camera(**params)


# -- rotation angles --------------------------------------------------------------------------

@SETTINGS
@given(angles())
def test_rotation_from_angles_is_rz_ry_rx(a):
    R = ck.rotation_from_angles(*a)
    np.testing.assert_allclose(R, Rz(a[2]) @ Ry(a[1]) @ Rx(a[0]), atol=1e-14)
    np.testing.assert_allclose(R, Rotation.from_euler("xyz", a).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)


def test_rotation_from_angles_degrees():
    np.testing.assert_allclose(ck.rotation_from_angles(30, -45, 60, degrees=True),
                               ck.rotation_from_angles(*np.radians([30, -45, 60])), atol=1e-15)


def test_rotation_from_angles_turns_about_fixed_axes_in_order():
    """alpha about X first: the X axis is left alone by it, then turned by beta and gamma."""
    R = ck.rotation_from_angles(np.pi / 2, 0, 0)
    np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    R = ck.rotation_from_angles(np.pi / 2, np.pi / 2, 0)   # Y -> Z (by alpha) -> -X (by beta)
    np.testing.assert_allclose(R @ [0, 1, 0], [1, 0, 0], atol=1e-15)


def test_rotation_from_angles_rejects_non_finite():
    with pytest.raises(ValueError, match=re.escape("angles must be finite; got [0.1 nan 0.3]")):
        ck.rotation_from_angles(0.1, np.nan, 0.3)


@SETTINGS
@given(angles())
def test_angles_round_trip(a):
    R = ck.rotation_from_angles(*a)
    back = ck.angles_from_rotation(R)
    np.testing.assert_allclose(ck.rotation_from_angles(*back), R, atol=1e-12)
    assert -np.pi <= back[0] <= np.pi and -np.pi / 2 <= back[1] <= np.pi / 2
    assert -np.pi <= back[2] <= np.pi
    if abs(abs(a[1]) - np.pi / 2) > 1e-3:       # away from gimbal lock the angles are unique
        wrapped = (back - a + np.pi) % (2 * np.pi) - np.pi
        np.testing.assert_allclose(wrapped, 0, atol=1e-9)


@SETTINGS
@given(angles(near_gimbal_lock=True))
def test_angles_round_trip_near_gimbal_lock(a):
    R = ck.rotation_from_angles(*a)
    back = ck.angles_from_rotation(R)
    np.testing.assert_allclose(ck.rotation_from_angles(*back), R, atol=1e-11)
    assert abs(back[1]) <= np.pi / 2


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("tiny", [1e-12, 1e-10, 1e-9, 1e-8, 5e-8, 9e-8, -1e-9])
def test_regression_angles_round_trip_within_scipys_gimbal_band(sign, tiny):
    """Regression: scipy's ``as_euler`` treats ``|beta -+ 90 deg| <= 1e-7`` as gimbal lock and
    sets gamma = 0, dropping a turn of size cos(beta): the round trip was off by up to 1e-7."""
    R = ck.rotation_from_angles(0.3, sign * (np.pi / 2 - tiny), -1.1)
    assert np.hypot(R[0, 0], R[1, 0]) < GIMBAL_LOCK_COS
    back = ck.angles_from_rotation(R)
    np.testing.assert_allclose(ck.rotation_from_angles(*back), R, atol=1e-14)
    # so close to the lock only alpha -+ gamma is well determined; beta is
    assert back[1] == pytest.approx(sign * (np.pi / 2 - abs(tiny)), abs=1e-15 + 1e-7 * tiny)


@pytest.mark.parametrize("beta, combined", [(np.pi / 2, 0.3 - (-1.1)),
                                            (-np.pi / 2, 0.3 + (-1.1))])
def test_angles_at_exact_gimbal_lock_put_the_turn_into_alpha(beta, combined):
    R = ck.rotation_from_angles(0.3, beta, -1.1)
    back = ck.angles_from_rotation(R)
    np.testing.assert_allclose(back, [combined, beta, 0.0], atol=1e-12)
    np.testing.assert_allclose(ck.rotation_from_angles(*back), R, atol=1e-12)


def test_angles_degrees():
    R = ck.rotation_from_angles(10, 20, 30, degrees=True)
    np.testing.assert_allclose(ck.angles_from_rotation(R, degrees=True), [10, 20, 30])
    np.testing.assert_allclose(ck.angles_from_rotation(ck.rotation_from_angles(
        0, 90, 0, degrees=True), degrees=True), [0, 90, 0], atol=1e-12)


def test_angles_from_rotation_rejects_reflection():
    with pytest.raises(ValueError, match=re.escape(
            "R must be a proper rotation (det R = +1); got det R = -1.000000 (a reflection)")):
        ck.angles_from_rotation(np.diag([1.0, 1.0, -1.0]) @ ck.rotation_from_angles(1, 2, 3))


@pytest.mark.parametrize("R, message", [
    (2 * np.eye(3), "R must be a rotation matrix: max |R^T R - I| = 3 exceeds 1e-06"),
    (np.eye(3) + 1e-5, "R must be a rotation matrix: max |R^T R - I| = 2e-05 exceeds 1e-06"),
    (np.eye(2), "R must have shape (3, 3); got shape (2, 2)"),
    (np.full((3, 3), np.inf), "R must be finite"),
])
def test_angles_from_rotation_rejects_non_rotations(R, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.angles_from_rotation(R)


def test_angles_of_camera():
    cam = simple_camera()
    np.testing.assert_allclose(cam.angles(), [0.1, -0.2, 0.3])
    np.testing.assert_allclose(cam.angles(degrees=True), np.degrees([0.1, -0.2, 0.3]))


# -- Camera construction and validation -------------------------------------------------------

def test_camera_stores_floats_and_read_only_arrays():
    cam = simple_camera(fx=800, ox=np.float32(320))
    assert type(cam.fx) is float and type(cam.ox) is float
    assert not cam.R.flags.writeable and not cam.T.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        cam.T[0] = 1.0
    with pytest.raises(AttributeError):
        cam.fx = 1.0


def test_camera_copies_its_inputs():
    R, T = np.eye(3), np.array([0.0, 0.0, 100.0])
    cam = ck.Camera(1, 1, 0, 0, R, T)
    R[0, 0], T[2] = 5.0, -1.0
    assert cam.R[0, 0] == 1.0 and cam.T[2] == 100.0


@pytest.mark.parametrize("changes, message", [
    (dict(fx=-1.0), "fx must be positive; got -1.0"),
    (dict(fx=0), "fx must be positive; got 0.0"),
    (dict(fy=-600.0), "fy must be positive; got -600.0"),
    (dict(fx=np.nan), "fx must be finite; got nan"),
    (dict(oy=np.inf), "oy must be finite; got inf"),
    (dict(ox=[1.0, 2.0]), "ox must be a number; got list"),
    (dict(R=2 * np.eye(3)), "R must be a rotation matrix: max |R^T R - I| = 3 exceeds 1e-06"),
    (dict(R=np.diag([1.0, 1.0, -1.0])),
     "R must be a proper rotation (det R = +1); got det R = -1.000000 (a reflection)"),
    (dict(R=np.eye(4)), "R must have shape (3, 3); got shape (4, 4)"),
    (dict(T=[1.0, 2.0]), "T must have shape (3,); got shape (2,)"),
    (dict(T=[1.0, np.nan, 2.0]), "T must be finite; got [ 1. nan  2.]"),
])
def test_camera_bad_input(changes, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        simple_camera(**changes)


def test_camera_accepts_nearly_orthogonal_rotation():
    R = ck.rotation_from_angles(0.1, 0.2, 0.3) + 1e-9
    simple_camera(R=R)


def test_camera_properties():
    cam = simple_camera()
    assert cam.aspect_ratio == pytest.approx(800 / 600)
    np.testing.assert_array_equal(cam.center, [320, 240])
    np.testing.assert_allclose(cam.R @ cam.position + cam.T, 0, atol=1e-12)
    np.testing.assert_allclose(cam.depths([cam.position]), [0], atol=1e-9)


def test_camera_equality_and_replace():
    cam = simple_camera()
    assert cam == simple_camera()
    moved = cam.replace(ox=260.0)
    assert moved.ox == 260.0 and moved != cam and moved.fx == cam.fx
    assert cam != "a camera"
    with pytest.raises(ValueError, match="fx must be positive"):
        cam.replace(fx=-1.0)


def test_camera_repr():
    assert repr(simple_camera()) == ("Camera(fx=800, fy=600, ox=320, oy=240, "
                                     "angles_deg=(5.73, -11.46, 17.19), T=(10, -20, 3000))")


# -- projection (eq. 1) -----------------------------------------------------------------------

def test_project_is_eq_1():
    cam = simple_camera()
    world = np.array([[0.0, 0.0, 0.0], [100.0, -50.0, 400.0], [-300.0, 200.0, 10.0]])
    P = world @ cam.R.T + cam.T
    expected = np.column_stack([cam.ox - cam.fx * P[:, 0] / P[:, 2],
                                cam.oy - cam.fy * P[:, 1] / P[:, 2]])
    np.testing.assert_allclose(cam.project(world), expected, rtol=1e-15)
    np.testing.assert_allclose(cam.to_camera(world), P)
    np.testing.assert_allclose(cam.depths(world), P[:, 2])


def test_project_axis_directions():
    """Because of eq. (1)'s minus signs camera X points to the image's left and Y up."""
    cam = ck.Camera(500, 500, 256, 256, np.eye(3), [0, 0, 1000])
    (xl, yl), (xu, yu) = cam.project([[100.0, 0, 0], [0, 100.0, 0]])
    assert xl < 256 and yl == 256
    assert xu == 256 and yu < 256


def test_project_optical_axis_hits_centre():
    cam = simple_camera()
    on_axis = cam.position + 1234.0 * cam.R[2]
    np.testing.assert_allclose(cam.project([on_axis]), [cam.center], atol=1e-9)


def test_project_rejects_points_behind():
    cam = ck.Camera(500, 500, 256, 256, np.eye(3), [0, 0, 1000])
    with pytest.raises(ValueError, match=re.escape(
            "2 of 3 points are not in front of the camera (Z <= 0); they have no image")):
        cam.project([[0, 0, 0], [0, 0, -1000], [0, 0, -2000]])


@pytest.mark.parametrize("world, message", [
    (np.zeros((4, 2)), "world must have shape (N, 3) world points (X, Y, Z); got shape (4, 2)"),
    (np.zeros(3), "world must have shape (N, 3) world points (X, Y, Z); got shape (3,)"),
    ([[0.0, np.nan, 1.0]], "world contains non-finite values (NaN or inf) in 1 row(s)"),
])
def test_project_bad_input(world, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        simple_camera().project(world)


# -- the projection matrix (eq. 30-31) --------------------------------------------------------

@SETTINGS
@given(cube_views())
def test_projection_matrix_projects_like_project(view):
    cam, world = view
    M = cam.projection_matrix()
    uvw = np.column_stack([world, np.ones(len(world))]) @ M.T
    np.testing.assert_allclose(uvw[:, :2] / uvw[:, 2:], cam.project(world), rtol=1e-12,
                               atol=1e-9 * cam.fx)
    np.testing.assert_allclose(uvw[:, 2], cam.depths(world), rtol=1e-12)     # w = Z
    assert np.linalg.det(M[:, :3]) == pytest.approx(cam.fx * cam.fy, rel=1e-9)
    assert np.linalg.det(M[:, :3]) > 0


def test_projection_matrix_is_eq_31():
    cam = ck.chapter_camera()
    (r11, r12, r13), (r21, r22, r23), (r31, r32, r33) = cam.R
    Tx, Ty, Tz = cam.T
    fx, fy, ox, oy = cam.fx, cam.fy, cam.ox, cam.oy
    expected = np.array([
        [-fx * r11 + ox * r31, -fx * r12 + ox * r32, -fx * r13 + ox * r33, -fx * Tx + ox * Tz],
        [-fy * r21 + oy * r31, -fy * r22 + oy * r32, -fy * r23 + oy * r33, -fy * Ty + oy * Tz],
        [r31, r32, r33, Tz]])
    np.testing.assert_allclose(cam.projection_matrix(), expected, rtol=1e-14, atol=1e-10)


@SETTINGS
@given(cube_views())
def test_projection_matrix_is_opencvs_P(view):
    """K_ch = K D, so M = K D [R | T] = K [R_cv | t_cv]: the same matrix in both conventions."""
    cam = view[0]
    K, R_cv, t_cv = cam.to_opencv()
    np.testing.assert_allclose(cam.projection_matrix(), K @ np.column_stack([R_cv, t_cv]),
                               rtol=1e-14, atol=1e-9 * cam.fx)


# -- OpenCV's convention ----------------------------------------------------------------------

def test_to_opencv_form():
    cam = simple_camera()
    K, R_cv, t_cv = cam.to_opencv()
    np.testing.assert_array_equal(K, [[800, 0, 320], [0, 600, 240], [0, 0, 1]])
    np.testing.assert_array_equal(R_cv, D @ cam.R)
    np.testing.assert_array_equal(t_cv, D @ cam.T)
    assert np.linalg.det(R_cv) == pytest.approx(1.0)      # D is a half turn, not a mirror


def cv2_rodrigues_is_faithful(R_cv, atol=1e-12):
    """True if cv2.Rodrigues (matrix -> vector -> matrix) gives ``R_cv`` back.

    It does not near half turns: measured over random axes, within 1e-4 rad of 180 deg it is
    off by up to ~2e-5, and for half turns about axes near the optical axis (the chapter's R
    within ~0.03 rad of the identity, since R_cv = D R and D is a half turn) by up to ~3e-3.
    scipy's ``as_rotvec`` is exact there.  It is not exact near the identity either (measured
    over 5000 random axes per range: up to 1e-5 for turns below 1e-5 rad, 3e-12 below 1e-3 rad,
    3e-13 below 0.01 rad).  The OpenCV comparisons leave such turns out by construction
    (:func:`opencv_friendly_rotations`): they test calibkit's mapping, not cv2.Rodrigues.
    """
    return np.abs(cv2.Rodrigues(cv2.Rodrigues(R_cv)[0])[0] - R_cv).max() <= atol


#: OpenCV's rotation turns by this much or more, and by pi minus this or less.
CV2_TURN_MARGIN = 0.01


@st.composite
def opencv_friendly_rotations(draw):
    """Chapter rotations R whose OpenCV twin ``R_cv = D R`` turns by 0.01 to pi - 0.01 rad
    about any axis, where cv2.Rodrigues round-trips to 3e-13 or better (measured over 5000
    random axes per range; see :func:`cv2_rodrigues_is_faithful`)."""
    az, el = draw(floats(-np.pi, np.pi)), draw(floats(-np.pi / 2, np.pi / 2))
    axis = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    theta = draw(floats(CV2_TURN_MARGIN, np.pi - CV2_TURN_MARGIN))
    return D @ Rotation.from_rotvec(theta * axis).as_matrix()


def test_cv2_rodrigues_pitfall_near_identity_rotation():
    """Why the OpenCV tests avoid cv2.Rodrigues near a half turn: scipy's rotation vector is
    exact there, OpenCV's is not, and from_opencv accepts either."""
    cam = simple_camera(R=ck.rotation_from_angles(1e-3, 1e-3, 0.0))
    K, R_cv, t_cv = cam.to_opencv()
    assert not cv2_rodrigues_is_faithful(R_cv)
    rvec = Rotation.from_matrix(R_cv).as_rotvec()
    np.testing.assert_allclose(ck.Camera.from_opencv(K, rvec, t_cv).R, cam.R, atol=1e-15)
    pixels, _ = cv2.projectPoints(CUBE.points, rvec, t_cv, K, None)
    np.testing.assert_allclose(pixels.reshape(-1, 2), cam.project(CUBE.points), rtol=1e-12)


@SETTINGS
@given(cube_views(rotation=opencv_friendly_rotations()))
def test_project_matches_cv2_projectPoints(view):
    cam, world = view
    K, R_cv, t_cv = cam.to_opencv()
    assert cv2_rodrigues_is_faithful(R_cv)
    rvec, _ = cv2.Rodrigues(R_cv)
    pixels, _ = cv2.projectPoints(world, rvec, t_cv, K, None)
    np.testing.assert_allclose(pixels.reshape(-1, 2), cam.project(world), rtol=1e-9,
                               atol=1e-9 * cam.fx)


@pytest.mark.parametrize("k1, k2", [(-0.2, 0.05), (0.1, 0.0), (0.0, -0.03)])
def test_project_with_radial_distortion_matches_cv2(k1, k2):
    cam = ck.chapter_camera().replace(k1=k1, k2=k2)
    K, R_cv, t_cv = cam.to_opencv()
    pixels, _ = cv2.projectPoints(CUBE.points, cv2.Rodrigues(R_cv)[0], t_cv, K, cam.dist_coeffs)
    np.testing.assert_allclose(pixels.reshape(-1, 2), cam.project(CUBE.points), rtol=1e-12)


@pytest.mark.parametrize("dist", [(-0.2, 0.05, 0.001, -0.002, 0.01), (0.0, 0.0, 0.003, 0.0, 0.0),
                                  (0.0, 0.0, 0.0, -0.003, 0.0), (0.0, 0.0, 0.0, 0.0, -0.05)])
def test_project_with_opencv_five_coefficients_matches_cv2(dist):
    names = ("k1", "k2", "p1", "p2", "k3")
    cam = ck.chapter_camera().replace(**dict(zip(names, dist, strict=True)))
    K, R_cv, t_cv = cam.to_opencv()
    rvec = Rotation.from_matrix(R_cv).as_rotvec()
    pixels, _ = cv2.projectPoints(CUBE.points, rvec, t_cv, K, np.array(dist))
    np.testing.assert_allclose(pixels.reshape(-1, 2), cam.project(CUBE.points), rtol=1e-12)
    back = ck.Camera.from_opencv(K, R_cv, t_cv, dist=dist)
    np.testing.assert_array_equal(back.dist_coeffs, dist)
    assert back.has_distortion and not cam.replace(k1=0, k2=0, p1=0, p2=0, k3=0).has_distortion


def test_from_opencv_pads_short_dist_with_zeros():
    K, R_cv, t_cv = simple_camera().to_opencv()
    cam = ck.Camera.from_opencv(K, R_cv, t_cv, dist=[0.1, 0.0, 0.01, 0.0])
    np.testing.assert_array_equal(cam.dist_coeffs, [0.1, 0, 0.01, 0, 0])
    assert "p1=0.01" in repr(cam) and cam != cam.replace(p1=0.0)


@SETTINGS
@given(st.sampled_from(["matrix", "rvec (3,)", "rvec (3, 1)", "t (3, 1)"]).flatmap(
    lambda form: st.tuples(cube_views() if form in ("matrix", "t (3, 1)")
                           else cube_views(rotation=opencv_friendly_rotations()), st.just(form))))
def test_from_opencv_round_trip(view_and_form):
    """R_cv as a matrix takes any rotation; as a cv2.Rodrigues vector, only the turns that
    cv2.Rodrigues itself round-trips (:func:`opencv_friendly_rotations`)."""
    (cam, _), form = view_and_form
    K, R_cv, t_cv = cam.to_opencv()
    if form == "matrix":
        back = ck.Camera.from_opencv(K, R_cv, t_cv)
    elif form == "rvec (3,)":
        assert cv2_rodrigues_is_faithful(R_cv)
        back = ck.Camera.from_opencv(K, cv2.Rodrigues(R_cv)[0].ravel(), t_cv)
    elif form == "rvec (3, 1)":
        assert cv2_rodrigues_is_faithful(R_cv)
        back = ck.Camera.from_opencv(K, cv2.Rodrigues(R_cv)[0], t_cv)
    else:
        back = ck.Camera.from_opencv(K, R_cv, t_cv.reshape(3, 1))
    assert (back.fx, back.fy, back.ox, back.oy) == (cam.fx, cam.fy, cam.ox, cam.oy)
    np.testing.assert_allclose(back.R, cam.R, atol=1e-12)
    np.testing.assert_allclose(back.T, cam.T, rtol=1e-12, atol=1e-12 * np.linalg.norm(cam.T))


def test_from_opencv_of_cv2_solvePnP_pose():
    """End to end: OpenCV's own pose estimate, mapped back, is the chapter's camera."""
    cam = ck.chapter_camera()
    K, _, _ = cam.to_opencv()
    ok, rvec, tvec = cv2.solvePnP(CUBE.points, cam.project(CUBE.points), K, None,
                                  flags=cv2.SOLVEPNP_ITERATIVE)
    assert ok
    back = ck.Camera.from_opencv(K, rvec, tvec)
    np.testing.assert_allclose(back.R, cam.R, atol=1e-6)
    np.testing.assert_allclose(back.T, cam.T, rtol=1e-6, atol=1e-3)


def test_from_opencv_distortion():
    K, R_cv, t_cv = simple_camera().to_opencv()
    cam = ck.Camera.from_opencv(K, R_cv, t_cv, dist=[-0.1, 0.02, 0, 0, 0])
    assert (cam.k1, cam.k2) == (-0.1, 0.02)
    np.testing.assert_array_equal(cam.dist_coeffs, [-0.1, 0.02, 0, 0, 0])


@pytest.mark.parametrize("K, R, t, dist, message", [
    ([[800, 1, 320], [0, 600, 240], [0, 0, 1]], np.eye(3), [0, 0, 1], None,
     "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; got [[800.0, 1.0, 320.0], "
     "[0.0, 600.0, 240.0], [0.0, 0.0, 1.0]]"),
    ([[800, 0, 320], [0, 600, 240], [0, 0, 2]], np.eye(3), [0, 0, 1], None,
     "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; got [[800.0, 0.0, 320.0], "
     "[0.0, 600.0, 240.0], [0.0, 0.0, 2.0]]"),
    (np.eye(2), np.eye(3), [0, 0, 1], None, "K must have shape (3, 3); got shape (2, 2)"),
    (np.diag([800, 600, 1]), 2 * np.eye(3), [0, 0, 1], None,
     "R must be a rotation matrix: max |R^T R - I| = 3 exceeds 1e-06"),
    (np.diag([800, 600, 1]), np.diag([1.0, 1, -1]), [0, 0, 1], None,
     "R must be a proper rotation (det R = +1); got det R = -1.000000 (a reflection)"),
    (np.diag([800, 600, 1]), np.eye(3), [0, 1], None, "t must have shape (3,); got shape (2,)"),
    (np.diag([-800, 600, 1]), np.eye(3), [0, 0, 1], None, "fx must be positive; got -800.0"),
    (np.diag([800, 600, 1]), np.eye(3), [0, 0, 1], [0.1, 0, 0],
     "dist must hold 2, 4 or 5 finite OpenCV coefficients (k1, k2[, p1, p2[, k3]]); got "
     "[0.1, 0.0, 0.0]"),
])
def test_from_opencv_bad_input(K, R, t, dist, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.Camera.from_opencv(K, R, t, dist=dist)


# -- from_sensor and the chapter's camera (eq. 2, §5.2 b) ------------------------------------

def test_from_sensor_is_eq_2():
    cam = ck.Camera.from_sensor(16.0, (0.01, 0.02), (640, 480), np.eye(3), [0, 0, 1000])
    assert (cam.fx, cam.fy, cam.ox, cam.oy) == (1600.0, 800.0, 320.0, 240.0)
    assert cam.aspect_ratio == pytest.approx(0.02 / 0.01)       # alpha = s_y / s_x
    cam = ck.Camera.from_sensor(16.0, (0.01, 0.02), (640, 480), np.eye(3), [0, 0, 1000],
                                center=(300, 250))
    assert (cam.ox, cam.oy) == (300.0, 250.0)


@pytest.mark.parametrize("args, message", [
    ((0.0, (0.01, 0.01), (640, 480)), "focal_length must be positive and finite; got 0.0"),
    ((np.inf, (0.01, 0.01), (640, 480)), "focal_length must be positive and finite; got inf"),
    ((16.0, (0.0, 0.01), (640, 480)), "pixel_size must be positive; got (0.0, 0.01)"),
    ((16.0, (0.01,), (640, 480)), "pixel_size must have shape (2,); got shape (1,)"),
    ((16.0, (0.01, 0.01), (640, -480)), "image_size must be positive; got (640.0, -480.0)"),
])
def test_from_sensor_bad_input(args, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.Camera.from_sensor(*args, np.eye(3), [0, 0, 1000])


def test_chapter_camera_intrinsics():
    cam = ck.chapter_camera()
    assert cam.fx == pytest.approx(16 / (8.8 / 512))
    assert cam.fy == pytest.approx(16 / (6.6 / 512))
    assert cam.fx == pytest.approx(930.909, abs=1e-3)
    assert cam.fy == pytest.approx(1241.212, abs=1e-3)
    assert cam.aspect_ratio == pytest.approx(0.75)
    assert (cam.ox, cam.oy) == (256.0, 256.0)


def test_chapter_camera_pose():
    """4.4 m from the target, looking down 30 degrees, at it."""
    cam = ck.chapter_camera()
    target = np.array([500.0, 500.0, 450.0])
    assert np.linalg.norm(cam.position - target) == pytest.approx(4400.0)
    np.testing.assert_allclose(cam.project([target]), [[256, 256]], atol=1e-9)
    assert np.degrees(np.arcsin(-cam.R[2, 2])) == pytest.approx(30.0)   # optical axis . Z_w
    assert np.all(cam.depths(CUBE.corners) > 0)


def test_chapter_camera_sees_up_as_up():
    cam = ck.chapter_camera()
    low, high = cam.project([[0, 0, 100.0], [0, 0, 900.0]])
    assert high[1] < low[1]                      # image rows grow downwards


# -- look_at ----------------------------------------------------------------------------------

@SETTINGS
@given(st.tuples(floats(-500, 500), floats(-500, 500), floats(-500, 500)),
       floats(100, 8000), floats(-np.pi, np.pi), floats(-1.5, 1.5))
def test_look_at_points_the_optical_axis_at_the_target(target, distance, azimuth, elevation):
    """The eye at ``distance`` from the target in any direction up to 1.5 rad of elevation (so
    never along the up vector, which look_at refuses: test_look_at_bad_input)."""
    target = np.array(target)
    eye = target + distance * np.array([np.cos(elevation) * np.cos(azimuth),
                                        np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    R, T = ck.look_at(eye, target)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(T, -R @ eye)
    cam = ck.Camera(700, 700, 300, 200, R, T)
    np.testing.assert_allclose(cam.project([target]), [[300, 200]], atol=1e-8)
    assert R[1] @ [0, 0, 1] >= -1e-12          # world up appears upwards (camera Y is up)


@pytest.mark.parametrize("eye, target, message", [
    ([1, 2, 3], [1, 2, 3], "eye and target must differ"),
    ([0, 0, 1000], [0, 0, 0], "the viewing direction is parallel to up; choose another up vector"),
    ([0, 0], [0, 0, 0], "eye must have shape (3,); got shape (2,)"),
])
def test_look_at_bad_input(eye, target, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.look_at(eye, target)


@SETTINGS
@given(rotations())
def test_camera_position_round_trip(R):
    eye = np.array([100.0, -2000.0, 300.0])
    cam = ck.Camera(1000, 1000, 0, 0, R, -R @ eye)
    np.testing.assert_allclose(cam.position, eye, atol=1e-9)


def test_chapter_camera_with_an_off_centre_principal_point():
    from calibkit import chapter_camera

    middle, off = chapter_camera(), chapter_camera(center=(268.0, 249.0))
    assert (middle.ox, middle.oy) == (256.0, 256.0)
    assert (off.ox, off.oy) == (268.0, 249.0)
    assert np.allclose(off.R, middle.R) and np.allclose(off.T, middle.T)
    assert (off.fx, off.fy) == (middle.fx, middle.fy)
    with pytest.raises(ValueError, match="center"):
        chapter_camera(center=(1.0, 2.0, 3.0))
