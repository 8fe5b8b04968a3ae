"""Zhang's planar method (calibkit.beyond.planar): each step, the joint refinement against
cv2.calibrateCamera and the published results, and every error path."""

import dataclasses
import re

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit import planar
from calibkit.beyond.chessboard import board_points
from calibkit.beyond.datasets import load_opencv_chessboard, load_zhang
from calibkit.chapter.camera import DISTORTION_NAMES, D

BOARD = board_points((9, 6), 30.0)
K_TRUE = np.array([[800.0, 0, 330], [0, 790, 245], [0, 0, 1]])
DIST_TRUE = np.array([-0.25, 0.08, 0.001, -0.0015, -0.02])
ROTVECS = [(0.35, 0.05, 0.0), (-0.05, 0.4, 0.1), (-0.3, -0.3, 0.05), (0.25, -0.35, -0.1),
           (0.1, 0.3, 1.4), (-0.4, 0.1, -0.3)]
CENTRE = np.array([-120.0, -75.0, 0.0])


def views(K=K_TRUE, dist=DIST_TRUE, rotvecs=ROTVECS, distance=550.0):
    """Synthetic views of the 9 x 6 board: each turned about its centre, ``distance`` mm away."""
    out = []
    for r in rotvecs:
        R = Rotation.from_rotvec(r).as_matrix()
        t = R @ CENTRE + [0, 0, distance]
        out.append(ck.Camera.from_opencv(K, R, t, dist))
    return out


def synthetic(noise=0.0, seed=0, **kw):
    cams = views(**kw)
    rng = np.random.default_rng(seed)
    images = [c.project(BOARD) + rng.normal(0, noise, (len(BOARD), 2)) for c in cams]
    return cams, [BOARD] * len(cams), images


def f32(arrays):
    """The arrays as OpenCV sees them (float32), back in float64: both sides get the same data."""
    return [np.asarray(a, dtype=np.float32).astype(float) for a in arrays]


def cv2_calibrate(objs, imgs, size, distortion):
    flags = 0
    if "p1" not in distortion:
        flags |= cv2.CALIB_ZERO_TANGENT_DIST
    for name, flag in (("k1", cv2.CALIB_FIX_K1), ("k2", cv2.CALIB_FIX_K2),
                       ("k3", cv2.CALIB_FIX_K3)):
        if name not in distortion:
            flags |= flag
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 1000, 1e-16)
    out = cv2.calibrateCameraExtended([o.astype(np.float32) for o in objs],
                                      [i.astype(np.float32) for i in imgs], size, None, None,
                                      flags=flags, criteria=criteria)
    rms, K, dist, rvecs, tvecs, std_intrinsics = out[:6]
    return rms, K, dist.ravel()[:5], np.hstack(rvecs).T, np.hstack(tvecs).T, std_intrinsics.ravel()


# ------------------------------------------------------------------------------- each step


def test_homography_is_exact_for_exact_data():
    cam = views()[0].replace(k1=0, k2=0, p1=0, p2=0, k3=0)
    K, R, t = cam.to_opencv()
    H_true = K @ np.column_stack([R[:, 0], R[:, 1], t])
    for refine in (False, True):
        H = planar.estimate_homography(BOARD, cam.project(BOARD), refine=refine)
        np.testing.assert_allclose(H, H_true / np.linalg.norm(H_true), atol=1e-12)


def test_homography_refinement_lowers_the_image_error():
    cam = views()[2]                    # with distortion: the DLT does not fit exactly
    image = cam.project(BOARD)
    errors = []
    for refine in (False, True):
        H = planar.estimate_homography(BOARD, image, refine=refine)
        errors.append(np.sum((planar._apply(H, BOARD[:, :2]) - image) ** 2))
    assert errors[1] < 0.999 * errors[0]


def test_refined_homography_is_opencvs_least_squares_homography():
    """cv2.findHomography (method 0: DLT, then Levenberg-Marquardt on the image distance)
    reaches the same minimum; calibkit's is not higher."""
    _, _, imgs = synthetic(noise=0.3, seed=2)
    for image in imgs:
        H = planar.estimate_homography(BOARD, image)
        H_cv = cv2.findHomography(BOARD[:, :2], image, 0)[0]
        H_cv /= np.linalg.norm(H_cv)
        np.testing.assert_allclose(H, H_cv, atol=1e-7)
        cost, cost_cv = (np.sum((planar._apply(h, BOARD[:, :2]) - image) ** 2)
                         for h in (H, H_cv))
        assert cost <= cost_cv * (1 + 1e-12)


def test_homography_system_rows():
    A = planar.homography_system([[2.0, 3.0]], [[5.0, 7.0]])
    np.testing.assert_array_equal(A, [[2, 3, 1, 0, 0, 0, -10, -15, -5],
                                      [0, 0, 0, 2, 3, 1, -14, -21, -7]])


def test_v_b_is_zero_for_the_true_b_and_k_comes_back_with_skew():
    K = np.array([[800.0, 1.5, 330], [0, 790, 245], [0, 0, 1]])
    Kinv = np.linalg.inv(K)
    B = Kinv.T @ Kinv
    b = B[[0, 0, 1, 0, 1, 2], [0, 1, 1, 2, 2, 2]]
    H = []
    for cam in views(dist=np.zeros(5)):
        _, R, t = cam.to_opencv()
        H.append(K @ np.column_stack([R[:, 0], R[:, 1], t]))
    V = planar.intrinsic_system(np.array(H))
    assert V.shape == (12, 6)
    assert np.abs(V @ b).max() < 1e-12 * np.abs(V).max() * np.abs(b).max()
    np.testing.assert_allclose(planar.intrinsics_from_b(-3 * b), K, rtol=1e-9)
    K_closed, s = planar.closed_form_intrinsics(np.array(H), (640, 480))
    np.testing.assert_allclose(K_closed, K, rtol=1e-8)
    assert s[5] / s[0] < 1e-12 < planar.PARALLEL_RTOL < s[4] / s[0]


def test_extrinsics_from_homography_any_sign():
    cam = views(dist=np.zeros(5))[3]
    K, R, t = cam.to_opencv()
    H = K @ np.column_stack([R[:, 0], R[:, 1], t])
    for sign in (1, -1):
        R_est, t_est = planar.extrinsics_from_homography(K, sign * 0.01 * H)
        np.testing.assert_allclose(R_est, R, atol=1e-12)
        np.testing.assert_allclose(t_est, t, rtol=1e-12)


def test_analytic_jacobian_matches_finite_differences():
    """The model the joint refinement uses (calibkit.beyond.refine's, each point an item of the
    stack,
    poses in the chapter's frame R = D R_cv, T = D t_cv): OpenCV's pixels, and its Jacobian
    against differences, the pose columns also in OpenCV's frame (w_cv = D w, t_cv = D T)."""
    cams = views()
    K, _, _ = cams[0].to_opencv()
    R = np.stack([c.to_opencv()[1] for c in cams[:3]])
    t = np.stack([c.to_opencv()[2] for c in cams[:3]])
    board = np.concatenate([BOARD[::7]] * 3)
    view = np.repeat(np.arange(3), len(BOARD[::7]))
    intr = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]])
    pix, J, Z = planar._views_model(intr, DIST_TRUE, D @ R, t @ D, board, view,
                                    DISTORTION_NAMES)
    points = np.ascontiguousarray(BOARD[::7])
    expected = np.concatenate([
        cv2.projectPoints(points, Rotation.from_matrix(R[i]).as_rotvec(), t[i], K,
                          DIST_TRUE)[0][:, 0] for i in range(3)])
    np.testing.assert_allclose(pix, expected, atol=1e-9)
    np.testing.assert_allclose(Z, np.concatenate([c.depths(BOARD[::7]) for c in cams[:3]]))
    Ji = planar._intrinsic_columns(J, 5)
    Jp = J[..., 4:10] * np.array([-1, -1, 1, -1, -1, 1])     # OpenCV's pose columns

    def pixels(intr=intr, dist=DIST_TRUE, R=R, t=t):
        return planar._views_model(intr, dist, D @ R, t @ D, board, view, (),
                                   jacobian=False)[0]

    h = 1e-6
    for k in range(9):
        step = np.zeros(9)
        step[k] = h * (1 if k >= 4 else 100)
        plus = pixels(intr + step[:4], DIST_TRUE + step[4:])
        minus = pixels(intr - step[:4], DIST_TRUE - step[4:])
        np.testing.assert_allclose(Ji[..., k], (plus - minus) / (2 * step[k]), rtol=1e-6,
                                   atol=1e-6 * np.abs(Ji[..., k]).max())
    for k in range(6):
        d = np.zeros(3)
        d[k % 3] = h
        if k < 3:
            turn = Rotation.from_rotvec(d).as_matrix()
            plus, minus = pixels(R=turn @ R), pixels(R=turn.T @ R)
        else:
            plus, minus = pixels(t=t + d), pixels(t=t - d)
        np.testing.assert_allclose(Jp[..., k], (plus - minus) / (2 * h), rtol=1e-5,
                                   atol=1e-6 * np.abs(Jp[..., k]).max())


# ------------------------------------------------------------------------------ the method


def test_exact_views_give_the_camera_back():
    cams, objs, imgs = synthetic()
    result = ck.calibrate_planar(objs, imgs, (640, 480))
    assert result.rms < 1e-8
    np.testing.assert_allclose(result.K, K_TRUE, rtol=1e-9)
    np.testing.assert_allclose(result.dist, DIST_TRUE, rtol=1e-7, atol=1e-10)
    for cam, est in zip(cams, result.cameras, strict=True):
        np.testing.assert_allclose(est.R, cam.R, atol=1e-9)
        np.testing.assert_allclose(est.T, cam.T, rtol=1e-9)
    # the result's cameras are calibkit Cameras in the chapter's model: project = the data
    np.testing.assert_allclose(result.project(1, BOARD), imgs[1], atol=1e-6)
    assert result.camera is result.cameras[0]


def test_chapter_pinhole_model_and_fixed_terms_stay_zero():
    cams, objs, imgs = synthetic(dist=np.zeros(5))
    result = ck.calibrate_planar(objs, imgs, (640, 480), distortion=())
    assert result.distortion == () and result.intrinsic_names == ("fx", "fy", "cx", "cy")
    np.testing.assert_array_equal(result.dist, np.zeros(5))
    np.testing.assert_allclose(result.K, K_TRUE, rtol=1e-9)
    result = ck.calibrate_planar(objs, imgs, (640, 480), distortion=["k2", "k1"])
    assert result.distortion == ("k1", "k2")            # OpenCV's order
    assert result.dist[2:].tolist() == [0, 0, 0]
    assert result.standard_errors["p1"] == 0.0 and "(fixed)" in result.table()


def test_noisy_views_match_cv2_and_the_truth_within_3_sigma():
    cams, objs, imgs = synthetic(noise=0.2, seed=1)
    objs, imgs = f32(objs), f32(imgs)
    result = ck.calibrate_planar(objs, imgs, (640, 480))
    rms, K, dist, *_ = cv2_calibrate(objs, imgs, (640, 480), DISTORTION_NAMES)
    assert result.rms == pytest.approx(rms, rel=1e-6)
    np.testing.assert_allclose(result.K, K, rtol=1e-4)
    values = dict(zip(result.intrinsic_names, result.intrinsic_values, strict=True))
    truth = dict(fx=800, fy=790, cx=330, cy=245,
                 **dict(zip(DISTORTION_NAMES, DIST_TRUE, strict=True)))
    se = result.standard_errors
    for name in result.intrinsic_names:
        assert abs(values[name] - truth[name]) < 3 * se[name], name
    assert 0.15 < result.sigma < 0.25


# ------------------------------------------------------------------------------- real data


@pytest.fixture(scope="module")
def opencv_corners(data_dir):
    """OpenCV's own corners of its 13 left photos, as its regression test finds them."""
    photos = load_opencv_chessboard(data_dir=data_dir)
    corners = []
    for i in range(len(photos.paths)):
        gray = photos.read(i)
        found, c = cv2.findChessboardCorners(gray, photos.pattern_size)
        assert found, photos.paths[i].name
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.1)
        corners.append(cv2.cornerSubPix(gray, c, (5, 5), (-1, -1), criteria).reshape(-1, 2))
    return photos, f32([photos.object_points()] * len(corners)), f32(corners)


@pytest.mark.parametrize("distortion", [DISTORTION_NAMES, ("k1", "k2", "p1", "p2"),
                                        ("k1", "k2"), ("k1",), ()])
def test_opencv_photos_reach_calibrateCameras_minimum(opencv_corners, distortion):
    photos, objs, imgs = opencv_corners
    result = ck.calibrate_planar(objs, imgs, photos.image_size, distortion=distortion)
    rms, K, dist, rvecs, tvecs, std = cv2_calibrate(objs, imgs, photos.image_size, distortion)
    assert result.rms == pytest.approx(rms, rel=1e-6)
    np.testing.assert_allclose(result.K, K, rtol=1e-4)
    free = [DISTORTION_NAMES.index(n) for n in distortion]
    np.testing.assert_allclose(result.dist[free], dist[free], rtol=1e-4)
    np.testing.assert_allclose(result.tvecs, tvecs, rtol=1e-4)
    np.testing.assert_allclose(result.rvecs, rvecs, rtol=1e-4, atol=1e-6)
    # the covariance is OpenCV's too (calibrateCameraExtended's stdDeviationsIntrinsics)
    se = result.standard_errors
    np.testing.assert_allclose([se[n] for n in ("fx", "fy", "cx", "cy")], std[:4], rtol=1e-3)
    np.testing.assert_allclose([se[n] for n in distortion], std[4:9][free], rtol=1e-3)


def test_opencv_photos_pass_opencvs_regression_test(opencv_corners):
    """OpenCV's test_calibration.py: |rms - ref| < 0.01, L1(K) < 10, L1(dist) < 0.05."""
    photos, objs, imgs = opencv_corners
    ref = photos.reference
    result = ck.calibrate_planar(objs, imgs, photos.image_size)
    assert abs(result.rms - ref["rms"]) < 0.01
    assert np.abs(result.K - ref["K"]).sum() < 10
    assert np.abs(result.dist - ref["dist"]).sum() < 0.05
    # and the per-view RMS average to the overall one
    n = np.array([len(r) for r in result.residuals])
    assert np.sqrt(np.sum(n * result.view_rms**2) / n.sum()) == pytest.approx(result.rms)


def test_zhang_data_reach_calibrateCameras_minimum(data_dir):
    zhang = load_zhang(data_dir)
    objs, imgs = f32([zhang.model] * 5), f32(zhang.image)
    for distortion in (("k1", "k2"), DISTORTION_NAMES):
        result = ck.calibrate_planar(objs, imgs, zhang.image_size, distortion=distortion)
        rms, K, dist, _, tvecs, _ = cv2_calibrate(objs, imgs, zhang.image_size, distortion)
        assert result.rms == pytest.approx(rms, rel=1e-6)
        np.testing.assert_allclose(result.K, K, rtol=1e-4)
        free = [DISTORTION_NAMES.index(n) for n in distortion]
        np.testing.assert_allclose(result.dist[free], dist[free], rtol=1e-4)
        np.testing.assert_allclose(result.tvecs, tvecs, rtol=1e-4)


def test_zhang_data_agree_with_zhangs_published_result(data_dir):
    """Like with like: Zhang fitted radial k1, k2 only (no tangential, no k3), so we estimate
    distortion=("k1", "k2").  His model also has a skew gamma = 0.2045 px that ours (and
    OpenCV's) lacks: an angle of 0.014 degrees between the pixel axes, which moves u0 by about
    gamma v0 / beta = 0.05 px; the remaining differences (0.3 px) are within his data's
    3-sigma.  His poses are in inches in the same frame as OpenCV's."""
    zhang = load_zhang(data_dir)
    pub = zhang.published
    result = ck.calibrate_planar([zhang.model] * 5, list(zhang.image), zhang.image_size,
                                 distortion=("k1", "k2"))
    fx, fy, cx, cy = result.K[0, 0], result.K[1, 1], result.K[0, 2], result.K[1, 2]
    assert abs(fx - pub["alpha"]) < 1 and abs(fy - pub["beta"]) < 1
    assert abs(cx - pub["u0"]) < 1 and abs(cy - pub["v0"]) < 1
    assert abs(result.dist[0] - pub["k1"]) < 0.005 and abs(result.dist[1] - pub["k2"]) < 0.005
    np.testing.assert_allclose(result.tvecs, pub["t"], atol=0.02)
    R = Rotation.from_rotvec(result.rvecs).as_matrix()
    np.testing.assert_allclose(R, pub["R"], atol=2e-3)
    # the closed form (with skew) is already near: Zhang's initial guess
    assert abs(result.closed_form[0, 1]) < 1 and abs(result.closed_form[0, 0] - fx) < 0.1 * fx


# --------------------------------------------------------------------------------- errors


def test_parallel_views_raise_with_the_singular_values():
    # every board turned the same way (rotations about the optical axis only differ)
    rotvecs = [(0.3, 0.0, 0.0), (0.3, 0.0, 0.0), (0.3, 0.0, 0.0)]
    cams = views(rotvecs=rotvecs)
    imgs = [c.project(BOARD + [30.0 * i, 10.0 * i, 0]) for i, c in enumerate(cams)]
    with pytest.raises(ck.DegenerateConfigurationError) as info:
        ck.calibrate_planar([BOARD + [30.0 * i, 10.0 * i, 0] for i in range(3)], imgs,
                            (640, 480))
    error = info.value
    assert error.quantity == "sigma5/sigma1 of V" and error.threshold == planar.PARALLEL_RTOL
    assert error.value < planar.PARALLEL_RTOL
    assert re.match(r"^the views are too close to parallel to determine the intrinsics: "
                    r"sigma5/sigma1 of V = \S+ \(threshold 0\.002; singular values of V: "
                    r"(\S+, ){5}\S+\)\. Tilt the board by 20-45 degrees, in different "
                    r"directions, from view to view$", str(error)), str(error)


def test_nearly_parallel_views_raise_too():
    """Boards within 0.3 degrees of one plane, turned about their own normal from view to view."""
    rng = np.random.default_rng(0)
    rotvecs = [(Rotation.from_rotvec([0.3 + 0.005 * rng.normal(), 0.005 * rng.normal(), 0])
                * Rotation.from_rotvec([0, 0, 0.5 * i])).as_rotvec() for i in range(5)]
    _, objs, imgs = synthetic(noise=0.1, rotvecs=rotvecs)
    with pytest.raises(ck.DegenerateConfigurationError, match="too close to parallel"):
        ck.calibrate_planar(objs, imgs, (640, 480))


def test_well_spread_views_are_far_above_the_threshold(data_dir):
    zhang = load_zhang(data_dir)
    result = ck.calibrate_planar([zhang.model] * 5, list(zhang.image), zhang.image_size)
    s = result.singular_values
    assert s[4] / s[0] > 5 * planar.PARALLEL_RTOL


@pytest.mark.parametrize("n_views", [1, 2])
def test_fewer_than_three_views(n_views):
    _, objs, imgs = synthetic()
    with pytest.raises(ck.CalibrationError, match=re.escape(
            f"Zhang's method needs at least 3 views of the board in different orientations; "
            f"got {n_views}")):
        ck.calibrate_planar(objs[:n_views], imgs[:n_views], (640, 480))


def bad(objs, imgs, size=(640, 480), distortion=DISTORTION_NAMES):
    return ck.calibrate_planar(objs, imgs, size, distortion=distortion)


@pytest.mark.parametrize("change, message", [
    (lambda o, i: (o[0], i), "object_points must be a list of (N_i, 3) arrays, one per view; "
                             "got one array of shape (54, 3) (wrap it in a list)"),
    (lambda o, i: (o, i[:-1]), "object_points and image_points must hold the same number of "
                               "views; got 6 and 5"),
    (lambda o, i: ([o[0][:, :2]] + o[1:], i), "object_points[0] must have shape (N, 3) (board "
                                              "points X, Y, Z = 0); got shape (54, 2)"),
    (lambda o, i: (o, i[:2] + [i[2][:, :1]] + i[3:]), "image_points[2] must have shape (N, 2) "
                                                      "(pixels x, y); got shape (54, 1)"),
    (lambda o, i: (o, [i[0][:50]] + i[1:]), "object_points[0] has 54 points but "
                                            "image_points[0] has 50"),
    (lambda o, i: (o, [np.where(np.arange(54)[:, None] == 3, np.nan, i[0])] + i[1:]),
     "image_points[0] contains non-finite values (NaN or inf)"),
    (lambda o, i: ([o[0] + [0, 0, 1.0]] + o[1:], i), "object_points[0] must lie in the board's "
                                                     "plane Z = 0; max |Z| = 1"),
    (lambda o, i: ([o[0][:3]] + o[1:], [i[0][:3]] + i[1:]), "view 0 has 3 points; a homography "
                                                            "needs at least 4"),
    (lambda o, i: (o, i, (640,)), "image_size must be (width, height) in pixels, two positive "
                                  "numbers; got (640,)"),
    (lambda o, i: (o, i, (640, 0)), "image_size must be (width, height) in pixels, two positive "
                                    "numbers; got (640, 0)"),
    (lambda o, i: (o, i, (640, 480), ("k1", "k4")), "distortion must name distinct terms among "
                                                    "('k1', 'k2', 'p1', 'p2', 'k3') to estimate; "
                                                    "got ('k1', 'k4')"),
    (lambda o, i: (o, i, (640, 480), ("k1", "k1")), "distortion must name distinct terms among "
                                                    "('k1', 'k2', 'p1', 'p2', 'k3') to estimate; "
                                                    "got ('k1', 'k1')"),
])
def test_bad_input_names_the_argument(change, message):
    _, objs, imgs = synthetic()
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        bad(*change(list(objs), list(imgs)))


def test_collinear_board_points():
    _, objs, imgs = synthetic()
    line = BOARD[:9]                      # the first row of corners
    with pytest.raises(ck.DegenerateConfigurationError, match=re.escape(
            "the board points of view 1 are collinear (sigma2/sigma1 = 0); a homography needs "
            "points that span the plane")):
        ck.calibrate_planar([objs[0], line], [imgs[0], imgs[1][:9]], (640, 480))


def test_b_not_positive_definite():
    with pytest.raises(ck.DegenerateConfigurationError, match=re.escape(
            "B = K^-T K^-1 from V b = 0 is not positive definite (B11 = 1, B11 B22 - B12^2 = "
            "-3): these views do not determine the intrinsics")):
        planar.intrinsics_from_b([1, 2, 1, 0, 0, 1])


def test_accepts_opencv_shaped_corners():
    _, objs, imgs = synthetic()
    result = ck.calibrate_planar(objs, [i[:, None, :].astype(np.float32) for i in imgs],
                                 (640, 480))
    np.testing.assert_allclose(result.K, K_TRUE, rtol=1e-5)


# ------------------------------------------------------------------ using the calibration


def test_undistort_points_inverts_the_distortion():
    cams, objs, imgs = synthetic()
    result = ck.calibrate_planar(objs, imgs, (640, 480))
    K, R, t = cams[2].to_opencv()
    P = BOARD @ R.T + t
    ab = planar.undistort_points(result, imgs[2])
    np.testing.assert_allclose(ab, P[:, :2] / P[:, 2:], atol=1e-9)


def test_undistort_image_moves_a_dot_to_its_pinhole_position():
    cam = ck.Camera.from_opencv(K_TRUE, np.eye(3), [0, 0, 0], DIST_TRUE)
    pinhole = cam.replace(k1=0, k2=0, p1=0, p2=0, k3=0)
    corner = np.array([[-350.0, -280.0, 1000.0]])          # near the top-left of the frame
    y, x = np.mgrid[0:480, 0:640]
    u, v = cam.project(corner)[0]
    image = np.exp(-((x - u) ** 2 + (y - v) ** 2) / 8.0)
    out = planar.undistort_image(image, cam)
    peak = np.unravel_index(np.argmax(out), out.shape)
    expected = pinhole.project(corner)[0]
    assert np.hypot(peak[1] - expected[0], peak[0] - expected[1]) <= 1.0
    assert np.hypot(u - expected[0], v - expected[1]) > 10           # the dot did move


def _tied_projections(result, poses, points, distance):
    """Where ``result`` sees points given in the true camera frame, carried through the boards.

    Each point goes into every board's frame with the true pose, back out with ``result``'s
    pose of that board, averaged over the boards (a direction at infinity), and is projected
    with ``result``'s intrinsics: the nonlinear quantity that projection_uncertainty linearises.
    """
    moved = []
    for (R0, t0), R, t in zip(poses, Rotation.from_rotvec(result.rvecs).as_matrix(),
                              result.tvecs, strict=True):
        turn = R @ R0.T
        moved.append(points @ turn.T if distance is None else (points - t0) @ turn.T + t)
    cam = ck.Camera.from_opencv(result.K, np.eye(3), [0, 0, 0], result.dist)
    return cam.project(np.mean(moved, axis=0))


def test_projection_uncertainty_agrees_with_a_monte_carlo_of_the_calibration():
    """mrcal's check: calibrate again and again from fresh noise, carry fixed points through
    each calibration's boards, and compare the spread of their pixels with the prediction (the
    worst direction, within 10 %).  Pixels inside the boards' coverage, at 600 mm and at
    infinity; the map that holds the poses fixed overstates the centre several times over."""
    cams, objs, _ = synthetic()
    poses = [c.to_opencv()[1:] for c in cams]
    truth = ck.Camera.from_opencv(K_TRUE, np.eye(3), [0, 0, 0], DIST_TRUE)
    pixels = np.array([[330.0, 245.0], [320.0, 20.0], [160.0, 360.0], [480.0, 150.0]])
    ab = planar.undistort_points(truth, pixels)
    ray = np.column_stack([ab, np.ones(len(ab))])
    points = {None: ray, 600.0: 600.0 * ray / np.linalg.norm(ray, axis=1)[:, None]}
    noise, rng = 0.2, np.random.default_rng(7)
    seen = {d: [] for d in points}
    first = None
    for _ in range(300):
        images = [c.project(BOARD) + rng.normal(0, noise, (len(BOARD), 2)) for c in cams]
        result = ck.calibrate_planar(objs, images, (640, 480))
        first = first or result
        for d, p in points.items():
            seen[d].append(_tied_projections(result, poses, p, d))
    for d in points:
        q = np.array(seen[d])                                      # (trials, pixels, 2)
        observed = [np.sqrt(np.linalg.eigvalsh(np.cov(q[:, j].T))[-1]) for j in range(4)]
        # the prediction of one calibration, with the true noise in place of its estimate
        predicted = planar.projection_uncertainty(first, pixels, d) * noise / first.sigma
        np.testing.assert_allclose(predicted, observed, rtol=0.1)
    held = planar.projection_uncertainty(first, pixels[:1], fixed_poses=True) * noise / first.sigma
    assert held[0] > 3 * observed[0]


def test_projection_uncertainty_is_the_jacobian_of_the_tied_projection():
    """The linearisation itself: a tiny change of every parameter moves the tied point's pixel
    by J dx (finite differences, both distances)."""
    _, objs, imgs = synthetic(noise=0.3, seed=2)
    result = ck.calibrate_planar(objs, imgs, (640, 480))
    pixels = np.array([[320.0, 240.0], [160.0, 360.0], [560.0, 60.0]])
    dx = np.random.default_rng(0).normal(size=len(result.parameter_names)) * 1e-6
    k = len(result.intrinsic_names)
    values = result.intrinsic_values + dx[:k]
    K = np.array([[values[0], 0, values[2]], [0, values[1], values[3]], [0, 0, 1]])
    poses = dx[k:].reshape(-1, 6)
    R = Rotation.from_rotvec(poses[:, :3]) * Rotation.from_rotvec(result.rvecs)
    moved = dataclasses.replace(result, K=K, dist=values[4:], rvecs=R.as_rotvec(),
                                tvecs=result.tvecs + poses[:, 3:])
    own = [(Rotation.from_rotvec(r).as_matrix(), t) for r, t in zip(result.rvecs, result.tvecs,
                                                                      strict=True)]
    ab = planar.undistort_points(result, pixels)
    ray = np.column_stack([ab, np.ones(3)])
    for d, p in ((None, ray), (600.0, 600.0 * ray / np.linalg.norm(ray, axis=1)[:, None])):
        J, valid = planar._tied_point_jacobian(result, pixels, d)
        assert valid.all()
        change = _tied_projections(moved, own, p, d) - _tied_projections(result, own, p, d)
        np.testing.assert_allclose(change, J @ dx, rtol=1e-4, atol=1e-12)
    sigma, cov = planar.projection_uncertainty(result, pixels, covariance=True)
    np.testing.assert_allclose(sigma**2, np.linalg.eigvalsh(cov)[:, -1])
    with pytest.raises(ValueError, match=r"^distance must be a positive number of board units "
                                         r"or None \(infinity\); got -1$"):
        planar.projection_uncertainty(result, pixels, -1)


def test_fit_pose_recovers_a_view_the_calibration_did_not_see():
    cams, objs, imgs = synthetic()
    result = ck.calibrate_planar(objs[:-1], imgs[:-1], (640, 480))
    rvec, tvec, rms = planar.fit_pose(result, objs[-1], imgs[-1])
    K, R, t = cams[-1].to_opencv()
    np.testing.assert_allclose(Rotation.from_rotvec(rvec).as_matrix(), R, atol=1e-8)
    np.testing.assert_allclose(tvec, t, rtol=1e-8)
    assert rms < 1e-6


def test_fit_pose_reaches_solvePnPs_minimum_on_noisy_distorted_data():
    cams, objs, imgs = synthetic(noise=0.3, seed=4)
    result = ck.calibrate_planar(objs[:-1], imgs[:-1], (640, 480))
    rvec, tvec, rms = planar.fit_pose(result, objs[-1], imgs[-1])
    ok, rvec_cv, tvec_cv = cv2.solvePnP(BOARD, imgs[-1], result.K, result.dist,
                                        flags=cv2.SOLVEPNP_ITERATIVE)
    rvec_cv, tvec_cv = cv2.solvePnPRefineLM(BOARD, imgs[-1], result.K, result.dist, rvec_cv,
                                            tvec_cv, (3, 1000, 1e-15))
    np.testing.assert_allclose(rvec, rvec_cv.ravel(), atol=1e-8)
    np.testing.assert_allclose(tvec, tvec_cv.ravel(), rtol=1e-8)
    residual = imgs[-1] - cv2.projectPoints(BOARD, rvec_cv, tvec_cv, result.K, result.dist)[0][:, 0]
    assert rms == pytest.approx(np.sqrt(np.mean(np.sum(residual**2, axis=1))), rel=1e-9)


def test_a_joint_refinement_out_of_iterations_raises():
    _, objs, imgs = synthetic(noise=0.2, seed=1)
    with pytest.raises(ck.CalibrationError, match=r"^the joint refinement did not converge "
                       r"within 2 iterations \(reprojection RMS [0-9.]+ px\); allow more with "
                       r"max_nfev$"):
        ck.calibrate_planar(objs, imgs, (640, 480), max_nfev=3)


def test_leave_one_out_is_close_to_the_fit_for_a_right_model_and_worse_for_a_wrong_one():
    _, objs, imgs = synthetic(noise=0.2, seed=3)
    full = ck.calibrate_planar(objs, imgs, (640, 480))
    validation = planar.leave_one_out(objs, imgs, (640, 480))
    assert validation.shape == (6,) and np.all(validation >= full.view_rms)
    assert np.median(validation / full.view_rms) < 1.5
    pinhole = planar.leave_one_out(objs, imgs, (640, 480), distortion=())
    assert np.all(pinhole > 1.5 * validation)        # without the distortion model: worse


def test_calibkits_own_corners_pass_opencvs_regression_test_too(data_dir):
    """find_chessboard's corners instead of OpenCV's: the same tolerances, and a fit no worse."""
    photos = load_opencv_chessboard(data_dir=data_dir)
    corners = [ck.find_chessboard(photos.read(i), photos.pattern_size)
               for i in range(len(photos.paths))]
    assert all(c is not None for c in corners)
    result = ck.calibrate_planar([photos.object_points()] * 13, corners, photos.image_size)
    ref = photos.reference
    assert abs(result.rms - ref["rms"]) < 0.01
    assert np.abs(result.K - ref["K"]).sum() < 10
    assert np.abs(result.dist - ref["dist"]).sum() < 0.05
    assert result.rms <= ref["rms"]
