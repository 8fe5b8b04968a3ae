"""The chapter's methods on stacks of data sets: the library's one rule (one data set raises, a
stack returns NaN for the items that would), leading batch axes of any shape, and every stacked
result equal to a loop over single data sets."""

import warnings

import numpy as np
import pytest

import calibkit as ck
from calibkit import experiments as ex
from calibkit.chapter import svd

CAMERA = ck.chapter_camera()
CUBE = ck.calibration_cube()
WORLD = CUBE.points
IMAGE = CAMERA.project(WORLD)


def noisy(trials, seed, pixel_noise=0.5, world_noise=0.1):
    return ex.add_noise(WORLD, IMAGE, world_noise, pixel_noise, np.random.default_rng(seed),
                        trials=trials)


def same_camera(stack, index, camera, rtol=1e-9):
    for name in ("fx", "fy", "ox", "oy", "R", "T"):
        mine, ref = np.asarray(getattr(stack, name)[index]), np.asarray(getattr(camera, name))
        assert np.max(np.abs(mine - ref)) <= rtol * max(1.0, float(np.linalg.norm(ref))), name


# ------------------------------------------------------------------------ leading batch axes


@pytest.mark.parametrize("method", ["projection", "direct"])
def test_any_leading_batch_axes(method):
    W, I = noisy(6, 1)
    W, I = W.reshape(2, 3, 32, 3), I.reshape(2, 3, 32, 2)
    run = (lambda w, i: ck.calibrate_projection(w, i)) if method == "projection" else \
        (lambda w, i: ck.calibrate_direct(w, i, CAMERA.center))
    stack = run(W, I)
    assert stack.camera.shape == (2, 3) and stack.camera.R.shape == (2, 3, 3, 3)
    assert stack.rms.shape == (2, 3) and stack.residuals.shape == (2, 3, 32, 2)
    assert stack.singular_values.shape[:2] == (2, 3)
    for a in range(2):
        for b in range(3):
            one = run(W[a, b], I[a, b])
            same_camera(stack.camera, (a, b), one.camera)
            assert stack.rms[a, b] == pytest.approx(one.rms, rel=1e-9)
            assert stack.condition_number[a, b] == pytest.approx(one.condition_number, rel=1e-6)


def test_world_points_shared_by_a_stack_of_images():
    _, I = noisy(5, 2, world_noise=0.0)
    shared = ck.calibrate_projection(WORLD, I)
    for t in range(5):
        same_camera(shared.camera, t, ck.calibrate_projection(WORLD, I[t]).camera)


def test_a_stack_of_one_is_a_stack():
    stack = ck.calibrate_projection(WORLD[None], IMAGE[None])
    assert isinstance(stack.camera, ck.Cameras) and stack.camera.shape == (1,)
    same_camera(stack.camera, 0, CAMERA, rtol=1e-9)
    assert isinstance(stack.camera[0], ck.Camera)


def test_mismatched_batch_axes_are_rejected():
    W, I = noisy(4, 3)
    with pytest.raises(ValueError, match=r"world and image must have the same batch axes"):
        ck.calibrate_projection(W[:3], I)


def test_bad_input_raises_for_a_stack_too():
    W, I = noisy(3, 4)
    I[1, 5, 0] = np.nan
    with pytest.raises(ValueError, match="image contains non-finite values"):
        ck.calibrate_projection(W, I)
    with pytest.raises(ValueError, match="needs at least 6 point pairs"):
        ck.calibrate_projection(W[:, :5], I[:, :5])


# ----------------------------------------------------------------------- the rule for stacks


def test_a_coplanar_item_is_nan_and_the_others_are_computed():
    W, I = noisy(4, 5)
    flat = W.copy()
    flat[2, :, 0] = 0.0                             # item 2: every point on the plane X = 0
    stack = ck.calibrate_projection(flat, I)
    assert np.array_equal(stack.camera.ok, [True, True, False, True])
    assert np.all(np.isnan(stack.camera.R[2])) and np.isnan(stack.camera.fx[2])
    for t in (0, 1, 3):
        same_camera(stack.camera, t, ck.calibrate_projection(W[t], I[t]).camera)
    with pytest.raises(ck.DegenerateConfigurationError, match="coplanar"):
        ck.calibrate_projection(flat[2], I[2])


def test_a_mirror_image_item_is_nan_while_one_data_set_raises_mirror_image_error():
    W, I = noisy(3, 6)
    mirrored = W.copy()
    mirrored[1] = W[1] * [1.0, 1.0, -1.0]           # a left-handed copy of the world points
    images = I.copy()
    images[1] = CAMERA.project(WORLD * [1.0, 1.0, 1.0])
    stack = ck.calibrate_projection(mirrored, images)
    assert np.array_equal(stack.camera.ok, [True, False, True])
    with pytest.raises(ck.MirrorImageError):
        ck.calibrate_projection(mirrored[1], images[1])


def test_failed_direct_items_are_those_where_one_data_set_raises():
    target = ck.calibration_cube(squares=3)
    world, image = target.points, CAMERA.project(target.points)
    W, I = ex.add_noise(world, image, 0.0, 40.0, np.random.default_rng(5), trials=120)
    stack = ck.calibrate_direct(W, I, CAMERA.center)
    raised = []
    for t in range(len(W)):
        try:
            ck.calibrate_direct(W[t], I[t], CAMERA.center)
        except ck.CalibrationError:
            raised.append(True)
        else:
            raised.append(False)
    assert any(raised) and not all(raised)
    assert np.array_equal(~stack.camera.ok, raised)
    assert np.all(np.isnan(stack.camera.T[~stack.camera.ok]))


def test_cameras_failing_marks_items_nan():
    stack = ck.calibrate_projection(*noisy(3, 7)).camera
    marked = stack.failing(np.array([False, True, False]))
    assert np.array_equal(marked.ok, [True, False, True])
    assert np.isnan(marked.R[1]).all() and not np.isnan(stack.R[1]).any()
    assert "ok=2 of 3" in repr(marked)


# ----------------------------------------------------------------------- every step stacked


def test_every_projection_step_on_a_stack_equals_a_loop():
    W, I = noisy(5, 8)
    A = ck.projection_system(W, I)
    H = ck.normalizing_transform(I)
    M = ck.estimate_projection_matrix(W, I)
    cams = ck.decompose_projection_matrix(M)
    skew = ck.projection.skew_of_projection_matrix(M)
    for t in range(5):
        np.testing.assert_array_equal(A[t], ck.projection_system(W[t], I[t]))
        np.testing.assert_allclose(H[t], ck.normalizing_transform(I[t]), rtol=1e-14)
        np.testing.assert_allclose(M[t], ck.estimate_projection_matrix(W[t], I[t]),
                                   rtol=1e-9, atol=1e-12)
        same_camera(cams, t, ck.decompose_projection_matrix(M[t]))
        assert skew[t] == pytest.approx(ck.projection.skew_of_projection_matrix(M[t]),
                                        abs=1e-9)


def test_skew_by_gram_schmidt_is_the_skew_of_an_rq_decomposition():
    from scipy.linalg import rq

    rng = np.random.default_rng(9)
    for _ in range(20):
        M = CAMERA.projection_matrix() + rng.normal(0, 30, (3, 4)) * [[1], [1], [1e-3]]
        K, _ = rq(M[:, :3])
        K = K * (np.array([-1.0, -1.0, 1.0]) * np.sign(np.diag(K)))
        assert ck.projection.skew_of_projection_matrix(M) == pytest.approx(
            K[0, 1] / K[2, 2], rel=1e-9, abs=1e-9)


def test_skew_of_a_stack_item_with_fy_squared_zero_is_nan_without_a_warning():
    # q2 nearly parallel to q3: det M[:, :3] passes the singular test (1.9e-11 > 1e-12), but
    # f_y^2 = q2.q2 - (q2.q3)^2 rounds to 0, so its skew is 0 / 0
    from calibkit.chapter.projection import _row_products, _skew

    M = np.array([[1.0, 0, 0, 0], [0, 1e-10, 1, 0], [0, 0, 1, 5.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        skew = _skew(_row_products(np.stack([CAMERA.projection_matrix(), M])))
    assert np.isfinite(skew[0]) and np.isnan(skew[1])


def test_every_direct_step_on_a_stack_equals_a_loop():
    W, I = noisy(5, 10)
    c = CAMERA.center
    A = ck.direct_system(W, I, c)
    v = np.array([ck.solve_homogeneous(a)[0] for a in A])
    g, alpha = ck.scale_and_aspect_ratio(v)
    R1, R2, Tx, Ty = ck.rows_up_to_sign(v, g, alpha)
    s, margin = ck.sign_of_scale(W, I, c, R1, R2, Tx, Ty)
    R3 = ck.third_row(R1, R2)
    for t in range(5):
        np.testing.assert_array_equal(A[t], ck.direct_system(W[t], I[t], c))
        g1, a1 = ck.scale_and_aspect_ratio(v[t])
        assert (g[t], alpha[t]) == pytest.approx((g1, a1), rel=1e-14)
        r1, r2, tx, ty = ck.rows_up_to_sign(v[t], g1, a1)
        np.testing.assert_allclose(R1[t], r1, rtol=1e-14)
        assert (Tx[t], Ty[t]) == pytest.approx((tx, ty), rel=1e-14)
        assert (s[t], margin[t]) == ck.sign_of_scale(W[t], I[t], c, r1, r2, tx, ty)
        np.testing.assert_allclose(R3[t], ck.third_row(r1, r2), rtol=1e-14, atol=1e-15)


def test_vanishing_points_and_orthocenters_on_stacks_equal_a_loop():
    S = ex.add_segment_noise([ck.image_segments(CAMERA, s) for s in CUBE.segments], 0.5, 11,
                             trials=6)
    V = [ck.vanishing_point(f) for f in S]
    h = ck.orthocenter(*V)
    centre = ck.image_center_from_vanishing_points(*V, aspect_ratio=np.full(6, 0.75))
    for t in range(6):
        vt = [ck.vanishing_point(f[t]) for f in S]
        for k in range(3):
            np.testing.assert_allclose(V[k][t], vt[k], rtol=1e-12)
        np.testing.assert_allclose(h[t], ck.orthocenter(*vt), rtol=1e-12)
        np.testing.assert_allclose(centre[t], ck.image_center_from_vanishing_points(
            *vt, aspect_ratio=0.75), rtol=1e-12)


def test_parallel_segments_in_a_stack_give_a_nan_vanishing_point():
    seg = np.array([[[0.0, 0.0], [10.0, 0.0]], [[0.0, 5.0], [10.0, 5.0]]])    # parallel lines
    meet = np.array([[[0.0, 0.0], [10.0, 0.0]], [[0.0, 5.0], [10.0, 4.0]]])
    v = ck.vanishing_point(np.stack([meet, seg]))
    assert np.isfinite(v[0]).all() and np.isnan(v[1]).all()
    with pytest.raises(ck.DegenerateConfigurationError, match="parallel"):
        ck.vanishing_point(seg)


def test_collinear_vanishing_points_in_a_stack_give_a_nan_orthocenter():
    v1 = np.array([[0.0, 0.0], [0.0, 0.0]])
    v2 = np.array([[1.0, 0.0], [1.0, 0.0]])
    v3 = np.array([[0.0, 1.0], [2.0, 0.0]])
    h = ck.orthocenter(v1, v2, v3)
    assert np.allclose(h[0], [0.0, 0.0]) and np.isnan(h[1]).all()


# ---------------------------------------------------------------------- the SVD cores


def test_stacked_homogeneous_core_equals_solve_homogeneous_up_to_sign():
    rng = np.random.default_rng(12)
    A = rng.normal(size=(40, 20, 8))
    A[5] *= np.logspace(0, 5, 8)                    # a worse conditioned item: the QR route
    x, s = svd._solve_homogeneous(A)
    for t in range(40):
        x1, s1 = ck.solve_homogeneous(A[t])
        assert min(np.abs(x[t] - x1).max(), np.abs(x[t] + x1).max()) < 1e-10
        np.testing.assert_allclose(s[t], s1, rtol=1e-6, atol=1e-8 * s1[0])


def test_a_rank_deficient_item_of_a_stack_is_nan():
    rng = np.random.default_rng(13)
    A = rng.normal(size=(3, 12, 6))
    A[1] = rng.normal(size=(12, 4)) @ rng.normal(size=(4, 6))      # rank 4: null space of 2
    x, _ = svd._solve_homogeneous(A)
    assert np.isfinite(x[[0, 2]]).all() and np.isnan(x[1]).all()
    with pytest.raises(ck.DegenerateConfigurationError, match="rank deficient"):
        ck.solve_homogeneous(A[1])


def test_stacked_nearest_orthogonal_core_equals_the_svd_and_marks_reflections():
    rng = np.random.default_rng(14)
    M = np.array([ck.rotation_from_angles(*rng.normal(size=3)) for _ in range(10)])
    M = M + rng.normal(0, 0.05, M.shape)
    M[3] = -M[3]                                    # det < 0: nearest to a reflection
    R = svd._nearest_orthogonal(M)
    assert np.isnan(R[3]).all()
    for t in (0, 1, 2, 4, 9):
        np.testing.assert_allclose(R[t], ck.nearest_orthogonal(M[t]), atol=1e-12)
    assert np.isfinite(svd._nearest_orthogonal(M, proper=False)[3]).all()


def test_stacked_least_squares_core_equals_solve_least_squares():
    rng = np.random.default_rng(15)
    A, b = rng.normal(size=(7, 30, 2)), rng.normal(size=(7, 30))
    A[4, :, 1] = 2 * A[4, :, 0]                    # rank 1
    x = svd._solve_least_squares(A, b)
    assert np.isnan(x[4]).all()
    for t in (0, 1, 6):
        np.testing.assert_allclose(x[t], ck.solve_least_squares(A[t], b[t]), rtol=1e-12)


# ------------------------------------------------------------- the centre/aspect iteration


def test_refine_center_on_a_stack_reports_per_item_iterations_and_history():
    W, I = noisy(8, 16)
    S = ex.add_segment_noise([ck.image_segments(CAMERA, s) for s in CUBE.segments], 0.5, 17,
                             trials=8)
    vps = [ck.vanishing_point(f) for f in S]
    stack = ck.refine_center_and_aspect_ratio(W, I, vps)
    assert stack.iterations.shape == (8,) and stack.center.shape == (8, 2)
    assert len(stack.history) == stack.iterations.max() + 1
    for t in range(8):
        one = ck.refine_center_and_aspect_ratio(W[t], I[t], [v[t] for v in vps])
        assert stack.iterations[t] == one.iterations
        np.testing.assert_allclose(stack.center[t], one.center, rtol=1e-9)
        assert stack.aspect_ratio[t] == pytest.approx(one.aspect_ratio, rel=1e-9)


# ------------------------------------------------------- the reasons of failed stack items


def one_set_message(calibrate, *args):
    """The message one data set raises, or "" if it calibrates."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ck.SkewWarning)
            calibrate(*args)
    except ck.CalibrationError as error:
        return str(error)
    return ""


def failing_stack():
    """Eight data sets of the cube: good ones and one of each way the methods refuse."""
    W, I = noisy(8, 21)
    W, I = W.copy(), I.copy()
    W[1] = W[1] * [1.0, 1.0, -1.0]                 # left-handed world frame: a mirror image
    W[2, :, 0] = 0.0                               # coplanar
    W[3] = WORLD[0] + np.outer(np.arange(32.0), [1.0, 2.0, 3.0])     # collinear
    I[4] = I[4, ::-1]                              # scrambled correspondences
    I[5] = I[5] * [1.0, -1.0]                      # image y axis flipped
    return W, I


@pytest.mark.parametrize("method", ["projection", "projection (raw)", "direct"])
def test_each_failed_item_keeps_the_message_its_single_data_set_raises(method):
    W, I = failing_stack()
    run = {"projection": lambda w, i: ck.calibrate_projection(w, i),
           "projection (raw)": lambda w, i: ck.calibrate_projection(w, i, normalize=False),
           "direct": lambda w, i: ck.calibrate_direct(w, i, CAMERA.center)}[method]
    stack = run(W, I)
    failure = stack.info["failure"]
    assert failure.shape == (8,)
    expected = [one_set_message(run, W[t], I[t]) for t in range(8)]
    assert list(failure) == expected
    assert np.array_equal(failure != "", ~stack.camera.ok)
    assert {"coplanar", "collinear", "left-handed"} <= {
        word for message in expected for word in ("coplanar", "collinear", "left-handed")
        if word in message}
    assert expected[0] == expected[6] == expected[7] == ""


def test_reasons_keep_the_leading_batch_axes():
    W, I = failing_stack()
    stack = ck.calibrate_projection(W.reshape(2, 4, 32, 3), I.reshape(2, 4, 32, 2))
    failure = stack.info["failure"]
    assert failure.shape == (2, 4)
    assert failure[0, 2] == one_set_message(ck.calibrate_projection, W[2], I[2])
    assert failure[0, 0] == ""


def test_a_rank_deficient_direct_item_keeps_the_explained_message():
    W, I = noisy(3, 22)
    I = I.copy()
    centre = CAMERA.center
    I[1, :, 1] = centre[1]                          # every point on the row y' = 0
    stack = ck.calibrate_direct(W, I, centre)
    expected = one_set_message(ck.calibrate_direct, W[1], I[1], centre)
    assert "rank deficient" in expected and "row y' = 0" in expected
    assert stack.info["failure"][1] == expected
    assert list(stack.info["failure"][[0, 2]]) == ["", ""]


def test_a_failed_refine_center_item_keeps_its_message():
    W, I = noisy(4, 23)
    S = ex.add_segment_noise([ck.image_segments(CAMERA, s) for s in CUBE.segments], 0.5, 24,
                             trials=4)
    vps = [ck.vanishing_point(f) for f in S]
    vps[2] = vps[2].copy()
    vps[2][3] = (vps[0][3] + vps[1][3]) / 2         # item 3: collinear vanishing points
    stack = ck.refine_center_and_aspect_ratio(W, I, vps)
    failure = stack.calibration.info["failure"]
    expected = one_set_message(ck.refine_center_and_aspect_ratio, W[3], I[3],
                               [v[3] for v in vps])
    assert expected and failure[3] == expected
    assert list(failure[:3]) == ["", "", ""]


def test_every_failed_refine_center_item_of_a_small_board_keeps_its_single_message():
    target = ck.calibration_cube(squares=3)                # 8 points: many trials fail
    world, image = target.points, CAMERA.project(target.points)
    W, I = ex.add_noise(world, image, 0.1, 0.5, np.random.default_rng(25), trials=40)
    S = ex.add_segment_noise([ck.image_segments(CAMERA, s) for s in target.segments], 0.5, 26,
                             trials=40)
    vps = [ck.vanishing_point(f) for f in S]
    stack = ck.refine_center_and_aspect_ratio(W, I, vps)
    expected = [one_set_message(ck.refine_center_and_aspect_ratio, W[t], I[t],
                                [v[t] for v in vps]) for t in range(40)]
    assert 0 < sum(m != "" for m in expected) < 40
    assert list(stack.calibration.info["failure"]) == expected
