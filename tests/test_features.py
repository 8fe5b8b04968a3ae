"""Tests of calibkit.features: corners and edges of the rendered cube, against ground truth.

Run with ``-s`` to see the measured numbers (RMS errors, the ratio to OpenCV, focal errors).
"""

import os
from pathlib import Path

import numpy as np
import pytest

import calibkit as ck
from calibkit.errors import CalibrationError, DegenerateConfigurationError
from calibkit.features import (
    corner_error_experiment,
    detect_corners,
    fit_edge_lines,
    locate_control_points,
    match_corners,
    match_nearest,
    parabola_peak,
    project_with_matrix,
    refine_corners,
    saddle_response,
)
from calibkit.render import render_target

#: Hand-picked control points: two corners of the first and last rows of each face's 4 x 4 grid.
SEEDS = np.array([0, 3, 12, 15, 16, 19, 28, 31])


def _rms(errors):
    errors = np.asarray(errors)
    return float(np.sqrt(np.mean(np.sum(errors**2, axis=1))))


@pytest.fixture(scope="module")
def chapter():
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    truth = camera.project(cube.points)
    clean = render_target(camera, cube)
    noisy = render_target(camera, cube, blur=1.0, noise=2.0, seed=11)
    return camera, cube, truth, clean, noisy


def _clicks(truth, seed=5):
    """Simulated hand clicks: the true corners plus up to 1.5 px of error."""
    rng = np.random.default_rng(seed)
    return truth[SEEDS] + rng.uniform(-1.5, 1.5, (len(SEEDS), 2))


def _nearest(points, candidates):
    d = np.hypot(*(points[:, None, :] - candidates[None]).transpose(2, 0, 1))
    return d.min(axis=1), d.argmin(axis=1)


# --------------------------------------------------------------------------------- detection


def test_every_control_point_is_detected_within_a_pixel(chapter):
    _, _, truth, clean, noisy = chapter
    for image in (clean, noisy):
        found = detect_corners(image)
        dist, _ = _nearest(truth, found)
        assert dist.max() < 1.0


def test_saddle_response_is_strongest_at_the_chessboard_corners(chapter):
    _, _, truth, clean, _ = chapter
    found, response = detect_corners(clean, return_response=True)
    dist, _ = _nearest(found, truth)
    corner = dist < 1.0
    assert corner.sum() == 32
    # X corners answer more strongly than any other candidate (T, L and Y corners: 1.9 x here)
    assert response[corner].min() > 1.5 * response[~corner].max()
    assert np.all(np.diff(response) <= 0)            # strongest first


def test_detect_on_a_flat_image_finds_nothing():
    assert detect_corners(np.full((40, 40), 100.0)).shape == (0, 2)
    assert saddle_response(np.full((20, 20), 3.0)).max() <= 0


# -------------------------------------------------------------------------------- refinement


def test_refinement_rms_clean_render(chapter):
    _, _, truth, clean, _ = chapter
    start = truth + np.random.default_rng(1).uniform(-1.5, 1.5, truth.shape)
    refined = refine_corners(clean, start)
    assert np.all(np.isfinite(refined))
    rms = _rms(refined - truth)
    print(f"\nclean render: refinement RMS {rms:.4f} px (from truth +- 1.5 px)")
    assert rms <= 0.05


def test_refinement_rms_blur_1px_noise_2(chapter):
    camera, cube, truth, _, _ = chapter
    for seed in (11, 12, 13):
        image = render_target(camera, cube, blur=1.0, noise=2.0, seed=seed)
        start = truth + np.random.default_rng(seed).uniform(-1.5, 1.5, truth.shape)
        refined = refine_corners(image, start)
        assert np.all(np.isfinite(refined))
        rms = _rms(refined - truth)
        print(f"\nblur 1 px, noise 2: refinement RMS {rms:.4f} px (seed {seed})")
        assert rms <= 0.15


def _opencv_subpix(image, start, window):
    cv2 = pytest.importorskip("cv2")
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3)
    pts = np.ascontiguousarray(start, dtype=np.float32).reshape(-1, 1, 2)
    return cv2.cornerSubPix(image.astype(np.float32), pts, (window, window), (-1, -1),
                            criteria).reshape(-1, 2).astype(float)


@pytest.mark.parametrize("which", ["clean", "noisy"])
def test_at_least_as_accurate_as_opencv_cornersubpix(chapter, which):
    """Same images, same starting points (the detections), same window."""
    _, _, truth, clean, noisy = chapter
    image = clean if which == "clean" else noisy
    found = detect_corners(image)
    dist, index = _nearest(truth, found)
    start = found[index]                                    # the detection of each corner
    ours = refine_corners(image, start, window=5)
    theirs = _opencv_subpix(image, start, 5)
    rms_ours, rms_cv = _rms(ours - truth), _rms(theirs - truth)
    best_cv = min(_rms(_opencv_subpix(image, start, w) - truth) for w in (3, 4, 5, 6))
    print(f"\n{which}: ours {rms_ours:.4f} px, cv2.cornerSubPix {rms_cv:.4f} px "
          f"(best window {best_cv:.4f}), ratio ours/OpenCV {rms_ours / rms_cv:.3f}")
    assert rms_ours <= rms_cv
    assert rms_ours <= best_cv


def test_gradient_method_on_the_chessboard(chapter):
    _, _, truth, clean, _ = chapter
    start = truth + np.random.default_rng(2).uniform(-1, 1, truth.shape)
    refined = refine_corners(clean, start, method="gradient")
    assert np.all(np.isfinite(refined))
    assert _rms(refined - truth) < 0.1


def _l_corner(x0=20.3, y0=19.6, size=41, ss=8):
    """A bright quadrant x > x0, y > y0 on a dark ground, anti-aliased by supersampling."""
    c = (np.arange(size * ss) + 0.5) / ss - 0.5
    high = np.where((c[None, :] > x0) & (c[:, None] > y0), 200.0, 50.0)
    return high.reshape(size, ss, size, ss).mean(axis=(1, 3)), np.array([x0, y0])


def test_l_corner_is_not_a_saddle_but_the_gradient_method_finds_it():
    image, corner = _l_corner()
    start = np.array([[20.0, 20.0]])
    assert np.all(np.isnan(refine_corners(image, start, method="saddle")))
    found = refine_corners(image, start, method="gradient", sigma=0.7)[0]
    assert np.hypot(*(found - corner)) < 0.15
    # pulled into the bright wedge, by a fraction of the blur
    assert np.all(found - corner > 0)


def test_refinement_fails_loudly_far_from_any_corner():
    flat = np.full((50, 50), 120.0)
    assert np.all(np.isnan(refine_corners(flat, [[25.0, 25.0]])))
    image, _ = _l_corner()
    edge_only = np.repeat(image[:, -1:], image.shape[1], axis=1)    # one straight edge
    assert np.all(np.isnan(refine_corners(edge_only, [[20.0, 20.0]])))
    # out of the image, or a NaN start
    out = refine_corners(image, [[1.0, 1.0], [np.nan, 3.0]])
    assert np.all(np.isnan(out))


def test_refine_keeps_order_and_handles_empty_input(chapter):
    _, _, truth, clean, _ = chapter
    start = np.round(truth[::-1])
    refined = refine_corners(clean, start)
    assert np.all(np.hypot(*(refined - truth[::-1]).T) < 0.1)
    assert refine_corners(clean, np.zeros((0, 2))).shape == (0, 2)


@pytest.mark.parametrize("kwargs, message", [
    ({"initial": np.zeros(2)}, "initial must have shape (K, 2)"),
    ({"window": 1}, "window must be an integer >= 2"),
    ({"sigma": 0.0}, "sigma must be a positive number"),
    ({"method": "harris"}, "method must be 'saddle' or 'gradient'"),
])
def test_refine_bad_arguments(kwargs, message):
    args = {"image": np.zeros((20, 20)), "initial": np.zeros((1, 2)), **kwargs}
    with pytest.raises(ValueError) as info:
        refine_corners(**args)
    assert message in str(info.value)


def test_image_checks():
    with pytest.raises(ValueError, match="image must be a 2D grey-level array"):
        detect_corners(np.zeros((4, 4, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        detect_corners(np.full((10, 10), np.nan))


# ----------------------------------------------------------------------------------- matching


def test_match_corners_finds_every_control_point(chapter):
    _, cube, truth, clean, _ = chapter
    detections = refine_corners(clean, detect_corners(clean))
    seeds = refine_corners(clean, _clicks(truth))
    matches = match_corners(detections, cube.points, SEEDS, seeds)
    assert len(matches.matched) == 32 and len(matches.missing) == 0
    assert matches.ambiguous == ()
    # every pair is right: the detection lies on its control point's true image
    world, image = matches.pairs(cube.points, detections)
    assert np.all(np.hypot(*(image - truth[matches.matched[:, 0]]).T) < 0.1)
    # the candidates that are not chessboard corners are reported, not paired
    assert len(matches.unmatched) == len(detections) - 32
    assert matches.iterations >= 2
    assert "32 matched, 0 missing, 0 ambiguous" in matches.summary()


def test_match_reports_missing_duplicated_and_unmatched(chapter):
    _, cube, truth, _, _ = chapter
    seeds = truth[SEEDS]
    detections = truth.copy()
    detections = np.delete(detections, 5, axis=0)            # corner 5 not detected
    # index 5 of the detections is now control point 6; a second detection next to it
    extra = np.vstack([detections, truth[6] + [1.0, 0.5], [[5.0, 5.0]], [[np.nan, np.nan]]])
    matches = match_corners(extra, cube.points, SEEDS, seeds)
    assert matches.missing.tolist() == [5]
    assert matches.ambiguous == ((6, (5, 31)),)
    assert 6 not in matches.matched[:, 0]
    assert sorted(matches.unmatched.tolist()) == [5, 31, 32, 33]   # the two near 6, clutter, NaN
    assert len(matches.matched) == 30


def test_match_nearest_shared_detection_is_ambiguous():
    predicted = np.array([[0.0, 0.0], [6.0, 0.0], [50.0, 50.0]])
    detections = np.array([[3.0, 0.2], [50.5, 49.0]])
    m = match_nearest(predicted, detections, radius=4.0)
    assert m.matched.tolist() == [[2, 1]]
    assert m.ambiguous == ((0, (0,)), (1, (0,)))
    assert m.unmatched.tolist() == [0]
    assert m.missing.tolist() == []
    # the default radius (0.4 x the nearest neighbour distance, 2.4 px here) leaves both out
    m = match_nearest(predicted, detections)
    assert m.missing.tolist() == [0, 1] and m.matched.tolist() == [[2, 1]]


def test_match_with_no_detections():
    m = match_nearest(np.array([[0.0, 0.0], [10.0, 0.0]]), np.zeros((0, 2)))
    assert m.matched.shape == (0, 2) and m.missing.tolist() == [0, 1]


def test_match_corners_bad_seeds(chapter):
    _, cube, truth, _, _ = chapter
    with pytest.raises(ValueError, match="at least 6 hand-picked pairs"):
        match_corners(truth, cube.points, SEEDS[:5], truth[SEEDS[:5]])
    with pytest.raises(ValueError, match=r"seed_indices must lie in \[0, 32\)"):
        match_corners(truth, cube.points, [0, 1, 2, 3, 4, 40], truth[:6])
    with pytest.raises(ValueError, match="must not repeat"):
        match_corners(truth, cube.points, [0, 0, 1, 2, 3, 4], truth[:6])
    with pytest.raises(ValueError, match="one point per seed index"):
        match_corners(truth, cube.points, SEEDS, truth[:3])
    with pytest.raises(DegenerateConfigurationError, match="coplanar"):
        face_x = np.arange(8)                                     # all on one face
        match_corners(truth, cube.points, face_x, truth[face_x])
    with pytest.raises(DegenerateConfigurationError,
                       match=r"only \d control points matched a detection \(6 are needed"):
        match_corners(truth + 100.0, cube.points, SEEDS, truth[SEEDS])


def test_project_with_matrix_is_eq_30(chapter):
    camera, cube, truth, _, _ = chapter
    assert np.allclose(project_with_matrix(camera.projection_matrix(), cube.points), truth)


# ----------------------------------------------------------------------------- the pipeline


def test_pipeline_image_to_focal_lengths(chapter):
    """Clean render -> detect -> refine -> match -> projection matrix method (§3)."""
    camera, cube, truth, clean, _ = chapter
    matches, detections = locate_control_points(clean, cube.points, SEEDS, _clicks(truth))
    assert len(matches.matched) == 32
    result = ck.calibrate_projection(*matches.pairs(cube.points, detections))
    dfx = result.camera.fx / camera.fx - 1
    dfy = result.camera.fy / camera.fy - 1
    print(f"\npipeline, clean render: fx error {100 * dfx:+.4f} %, fy error {100 * dfy:+.4f} %, "
          f"reprojection RMS {result.rms:.4f} px")
    assert abs(dfx) < 0.005 and abs(dfy) < 0.005


def test_pipeline_on_the_blurred_noisy_render(chapter):
    camera, cube, truth, _, noisy = chapter
    matches, detections = locate_control_points(noisy, cube.points, SEEDS, _clicks(truth),
                                                refine_sigma=1.0)
    assert len(matches.matched) == 32
    result = ck.calibrate_projection(*matches.pairs(cube.points, detections))
    dfx = result.camera.fx / camera.fx - 1
    dfy = result.camera.fy / camera.fy - 1
    print(f"\npipeline, blur 1 noise 2: fx error {100 * dfx:+.4f} %, fy error {100 * dfy:+.4f} %")
    assert abs(dfx) < 0.005 and abs(dfy) < 0.005


def test_pipeline_rejects_a_bad_click(chapter):
    _, cube, truth, clean, _ = chapter
    clicks = _clicks(truth)
    clicks[2] = [5.0, 5.0]                                       # in the background
    with pytest.raises(CalibrationError, match=r"seed clicks \[2\] did not refine"):
        locate_control_points(clean, cube.points, SEEDS, clicks)


def test_corner_error_experiment_is_pure(chapter):
    camera, cube, truth, clean, _ = chapter
    a = corner_error_experiment(clean, camera, cube.points, blur=1.0, noise=2.0, seed=3)
    b = corner_error_experiment(clean, camera, cube.points, blur=1.0, noise=2.0, seed=3)
    assert a.rms == b.rms and np.array_equal(a.refined, b.refined)
    assert a.failed == 0 and a.rms < 0.15
    assert abs(a.focal_errors["fx"]) < 0.005 and abs(a.focal_errors["fy"]) < 0.005
    assert np.allclose(a.errors, a.refined - truth)


# --------------------------------------------------------------------------------- edge lines


def _line_distance(segments, lines):
    """Distance of each end point of ``segments`` from the infinite line of ``lines``."""
    d = lines[:, 1] - lines[:, 0]
    n = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1, keepdims=True)
    return np.abs(np.einsum("kij,kj->ki", segments - lines[:, :1], n))


@pytest.mark.parametrize("which", ["clean", "noisy"])
def test_fit_edge_lines_and_vanishing_points(chapter, which):
    camera, cube, _, clean, noisy = chapter
    image = clean if which == "clean" else noisy
    rng = np.random.default_rng(4)
    worst, vp_errors = 0.0, []
    for family in cube.segments:
        true = ck.image_segments(camera, family)
        predicted = true + rng.normal(0, 1.0, true.shape)         # a rough first guess
        fitted, counts, rms = fit_edge_lines(image, predicted, return_info=True)
        assert np.all(np.isfinite(fitted)) and np.all(counts >= 50)
        worst = max(worst, _line_distance(fitted, true).max())
        vp_errors.append(np.hypot(*(ck.vanishing_point(fitted) - ck.vanishing_point(true))))
    print(f"\n{which}: edge lines within {worst:.4f} px of the truth; vanishing point errors "
          f"{', '.join(f'{e:.2f}' for e in vp_errors)} px")
    assert worst < (0.1 if which == "clean" else 0.2)
    assert max(vp_errors) < 10.0


def test_fit_edge_lines_off_image_is_nan(chapter):
    _, _, _, clean, _ = chapter
    out = fit_edge_lines(clean, np.array([[[-50.0, -50.0], [-10.0, -60.0]]]))
    assert np.all(np.isnan(out))
    with pytest.raises(ValueError, match=r"predicted_segments must have shape \(K, 2, 2\)"):
        fit_edge_lines(clean, np.zeros((3, 2)))


# ---------------------------------------------------------------------------------- 1D peaks


def test_parabola_peak():
    x = np.array([-1.0, 0.0, 1.0])
    for vertex in (-0.5, -0.2, 0.0, 0.37):
        f = 4.0 - 2.5 * (x - vertex) ** 2
        assert parabola_peak(*f) == pytest.approx(vertex)
    assert parabola_peak(3.0, 3.0, 3.0) == 0.0
    out = parabola_peak(np.array([1.0, 2.0]), np.array([3.0, 3.0]), np.array([2.0, 1.0]))
    assert out.shape == (2,) and out[0] == -out[1]


# ----------------------------------------------------------------------- real photographs


def _merton_dir():
    root = Path(os.environ.get("CALIBKIT_DATA") or "/work/shared/data")
    path = root / "vgg-merton-college-1"
    if not (path / "images").is_dir() or not (path / "2D").is_dir():
        pytest.skip(f"real data not found at {path}: set CALIBKIT_DATA to the folder that holds "
                    f"vgg-merton-college-1 (Oxford VGG Merton College I)")
    return path


def _grey(path):
    import matplotlib.image

    rgb = matplotlib.image.imread(path).astype(float)
    return rgb[..., :3] @ [0.299, 0.587, 0.114] if rgb.ndim == 3 else rgb


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_refinement_near_the_published_corners(view):
    """Refinement started at VGG's published corners (affine multiscale Harris corners).

    These are corners of buildings, windows and texture, not chessboard saddles: the saddle fit
    rejects about nine in ten of them; the gradient method converges on about a third within a
    5 x 5 window, and the rest drift farther than the window's 2 px and are reported as NaN.
    The converged ones differ from the published positions by about 1.3 px RMS: a Harris corner
    detected at a larger scale is not the edge intersection that the gradient method finds.
    """
    path = _merton_dir()
    image = _grey(path / "images" / f"{view:03d}.jpg")
    published = np.loadtxt(path / "2D" / f"{view:03d}.corners")
    assert image.shape == (768, 1024) and published.shape[1] == 2
    gradient = refine_corners(image, published, window=2, sigma=0.7, method="gradient")
    saddle = refine_corners(image, published, window=3, sigma=1.0, method="saddle")
    ok_g = np.all(np.isfinite(gradient), axis=1)
    ok_s = np.all(np.isfinite(saddle), axis=1)
    d_g = np.hypot(*(gradient[ok_g] - published[ok_g]).T)
    d_s = np.hypot(*(saddle[ok_s] - published[ok_s]).T)
    # OpenCV, same 5 x 5 window, for comparison (printed only)
    opencv = _opencv_subpix(image, published, 2)
    d_cv = np.hypot(*(opencv - published).T)
    moved_cv = np.sqrt(np.mean(d_cv[d_cv >= 1e-3] ** 2))
    print(f"\nMerton view {view}: cv2.cornerSubPix (same 5 x 5 window) returns "
          f"{np.mean(d_cv < 1e-3):.0%} of the corners unchanged (it resets a corner that "
          f"drifts out of the window to its start) and moves the others by {moved_cv:.3f} px RMS")
    print(f"Merton view {view}, {len(published)} corners: gradient method converged "
          f"{ok_g.mean():.0%}, RMS difference {np.sqrt(np.mean(d_g**2)):.3f} px, median "
          f"{np.median(d_g):.3f} px; saddle fit converged {ok_s.mean():.0%}, RMS difference "
          f"{np.sqrt(np.mean(d_s**2)):.3f} px")
    assert ok_s.mean() < 0.25                      # most real corners are not saddles
    assert ok_g.mean() > 0.25
    assert np.median(d_g) < 1.5                    # within the Harris detection scale
    assert np.all(d_g <= 2.0)                      # a corner never leaves its window
