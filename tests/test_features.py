"""Tests of calibkit.beyond.features: corners and edges of the rendered cube, against ground truth.

Run with ``-s`` to see the measured numbers (RMS errors, the ratio to OpenCV, focal errors).
"""

import os
from pathlib import Path

import numpy as np
import pytest

import calibkit as ck
from calibkit.beyond.features import (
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
from calibkit.beyond.render import render_target
from calibkit.chapter.errors import CalibrationError, DegenerateConfigurationError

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


def test_harris_refinement_finds_the_response_maximum_inside_the_wedge():
    image, corner = _l_corner()
    found, status = refine_corners(image, [[21.0, 21.0], [21.8, 20.3]], window=2,
                                   method="harris", return_status=True)
    assert status.tolist() == ["converged", "converged"]
    assert np.allclose(found[0], found[1], atol=1e-3)          # the same point from both starts
    # a Harris maximum lies inside the bright wedge, about sigma from each edge (1.1 px here,
    # 1.6 px from the vertex along the bisector)
    assert np.all((found[0] - corner > 0.8) & (found[0] - corner < 1.5))
    # its basin is narrow (the peak is about sigma wide): from the vertex itself, 1.6 px off,
    # the refinement fails, and says why
    out, status = refine_corners(image, [corner], window=2, method="harris", return_status=True)
    assert np.all(np.isnan(out)) and status[0] in ("not a maximum", "moved too far")


def test_refinement_reports_why_a_corner_failed():
    image, _ = _l_corner()
    edge_only = np.repeat(image[:, -1:], image.shape[1], axis=1)    # one straight edge
    _, status = refine_corners(edge_only, [[20.0, 20.0]], method="gradient", return_status=True)
    assert status.tolist() == ["no corner"]
    out, status = refine_corners(image, [[1.0, 1.0], [np.nan, 3.0], [20.0, 20.0]],
                                 return_status=True)
    assert status.tolist() == ["left the image", "invalid start", "moved too far"]   # runs away
    assert np.all(np.isnan(out))
    assert set(status) <= set(ck.features.REFINE_STATUS)
    _, status = refine_corners(image, np.zeros((0, 2)), return_status=True)
    assert status.shape == (0,)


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
    ({"method": "sift"}, "method must be 'saddle', 'gradient' or 'harris'"),
    ({"method": "harris", "integration": -1.0}, "integration must be a positive number"),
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


def _merton(view):
    path = _merton_dir()
    image = _grey(path / "images" / f"{view:03d}.jpg")
    published = np.loadtxt(path / "2D" / f"{view:03d}.corners")
    assert image.shape == (768, 1024) and published.shape[1] == 2
    return image, published


def _frame_offset(image, published):
    """Where the published corners sit in the JPEG's pixel frame, measured: the median move of
    a Harris refinement (window 3, large enough to reach across the offset) started at them."""
    found = refine_corners(image, published, window=3, sigma=1.0, method="harris")
    ok = np.all(np.isfinite(found), axis=1)
    return np.median(found[ok] - published[ok], axis=0), ok.mean()


def _harris(image, start):
    return refine_corners(image, start, window=2, sigma=1.0, method="harris",
                          return_status=True)


@pytest.mark.parametrize("view", [1, 2, 3])
def test_merton_refinement_near_the_published_corners(view):
    """Refinement started at VGG's published corners (affine multiscale Harris corners).

    Two facts about the published corners, both measured here.  (1) They are in a frame shifted
    by one pixel from the JPEGs': published ``(x, y)`` is image pixel ``(x + 1, y + 1)`` (the
    README's "top-left pixel is (0, 0)" holds one pixel off).  (2) They are Harris maxima, not
    edge intersections: the Harris refinement (sigma 1, integration 1.5 px) started at them
    returns to them, 0.38-0.39 px RMS (median 0.21-0.23 px) on nine in ten of them; the rest are no
    Harris maximum within 2 px (texture of the stone walls) and come back as NaN with a reason.
    The gradient method and ``cv2.cornerSubPix`` find edge intersections instead, 1.2-1.5 px
    away (5 x 5 window; more with larger windows), and disagree with each other by 0.7-0.8 px.
    """
    image, published = _merton(view)
    offset, reached = _frame_offset(image, published)
    print(f"\nMerton view {view}: published corners sit at image pixel + ({offset[0]:+.3f}, "
          f"{offset[1]:+.3f}) px (median over the {reached:.0%} that a window-3 Harris "
          f"refinement reaches from the raw positions)")
    assert np.all(np.abs(offset - 1.0) < 0.1)      # measured 0.93-0.95 in all three views
    shift = np.round(offset)                        # a frame offset is a whole pixel
    start = published + shift

    refined, status = _harris(image, start)
    ok = status == "converged"
    assert np.array_equal(ok, np.all(np.isfinite(refined), axis=1))
    assert set(status[~ok]) <= {"not a maximum", "moved too far", "did not settle"}
    diff = refined[ok] - start[ok]
    dist = np.hypot(*diff.T)
    reasons = ", ".join(f"{k} {v}" for k, v in zip(*np.unique(status[~ok], return_counts=True),
                                                       strict=True))
    print(f"Merton view {view}, {len(published)} corners: Harris refinement from the published "
          f"corners converged {ok.mean():.0%} ({reasons}); RMS difference "
          f"{_rms(diff):.3f} px, median {np.median(dist):.3f} px, mean "
          f"({diff[:, 0].mean():+.3f}, {diff[:, 1].mean():+.3f}) px")
    # measured per view: 89-92 % converged, RMS 0.38-0.39 px, median 0.21-0.23 px, mean < 0.03
    assert ok.mean() > 0.8
    assert _rms(diff) < 0.45
    assert np.median(dist) < 0.3
    assert np.all(np.abs(diff.mean(axis=0)) < 0.06)    # no frame offset left over

    # started near them: rounded to whole pixels, and +-1 px off; the same point comes back
    rounded, _ = _harris(image, np.round(start))
    both = ok & np.all(np.isfinite(rounded), axis=1)
    rng = np.random.default_rng(view)
    perturbed, _ = _harris(image, start + rng.uniform(-1, 1, start.shape))
    both_p = ok & np.all(np.isfinite(perturbed), axis=1)
    same_r = np.hypot(*(rounded[both] - refined[both]).T) < 0.01
    same_p = np.hypot(*(perturbed[both_p] - refined[both_p]).T) < 0.01
    print(f"Merton view {view}: from the rounded corners {np.mean(np.isfinite(rounded[:, 0])):.0%}"
          f" converge, {same_r.mean():.0%} of them to the same point (RMS difference to "
          f"published {_rms(rounded[both] - start[both]):.3f} px); from +-1 px "
          f"{np.mean(np.isfinite(perturbed[:, 0])):.0%} converge, {same_p.mean():.0%} to the same "
          f"point")
    assert np.mean(np.isfinite(rounded[:, 0])) > 0.8 and same_r.mean() > 0.95
    assert np.mean(np.isfinite(perturbed[:, 0])) > 0.6 and same_p.mean() > 0.95

    # the edge-intersection methods, on the same starts: they find other points
    gradient = refine_corners(image, start, window=2, sigma=0.7, method="gradient")
    ok_g = np.all(np.isfinite(gradient), axis=1)
    opencv = _opencv_subpix(image, start, 2)
    saddle = refine_corners(image, start, window=3, sigma=1.0, method="saddle")
    ok_s = np.all(np.isfinite(saddle), axis=1)
    print(f"Merton view {view}: gradient method (5 x 5) converged {ok_g.mean():.0%}, "
          f"{_rms(gradient[ok_g] - start[ok_g]):.3f} px RMS from the published corners; "
          f"cv2.cornerSubPix (5 x 5) {_rms(opencv - start):.3f} px RMS "
          f"({np.mean(np.hypot(*(opencv - start).T) < 1e-3):.0%} left unchanged); the two differ "
          f"by {_rms(gradient[ok_g] - opencv[ok_g]):.3f} px RMS; saddle fit converged "
          f"{ok_s.mean():.0%}")
    assert ok_s.mean() < 0.25                      # most real corners are not saddles
    assert _rms(gradient[ok_g] - start[ok_g]) > 1.0   # edge intersections, not Harris maxima
    assert _rms(opencv - start) > 1.0


def _triangulate(Ps, obs):
    """Linear triangulation of every point seen (finite) in at least two views."""
    X = np.full((len(obs), 3), np.nan)
    for i, rows in enumerate(obs):
        A = [r for P, (x, y) in zip(Ps, rows, strict=True) if np.isfinite(x)
             for r in (x * P[2] - P[0], y * P[2] - P[1])]
        if len(A) >= 4:
            A = np.array(A) / np.linalg.norm(A, axis=1, keepdims=True)
            h = np.linalg.svd(A)[2][-1]
            X[i] = h[:3] / h[3]
    return X


def _three_view_rms(Ps, obs, rounds=10):
    """Reprojection RMS per view after alternating triangulation and §3 projection matrices."""
    for _ in range(rounds + 1):
        X = _triangulate(Ps, obs)
        seen = [np.isfinite(obs[:, k, 0]) & np.isfinite(X[:, 0]) for k in range(3)]
        Ps = [ck.estimate_projection_matrix(X[s], obs[s, k]) for k, s in enumerate(seen)]
    X = _triangulate(Ps, obs)
    return [_rms(project_with_matrix(P, X[s]) - obs[s, k])
            for k, (P, s) in enumerate(zip(Ps, seen, strict=True))]


def test_merton_refined_corners_against_the_three_view_geometry():
    """An independent yardstick: how well do the corners fit one scene seen by three cameras?

    The published P and 3D points were fitted to the published corners, so comparing with them
    favours the published corners.  Here every set of corners gets the same treatment instead:
    3D points triangulated from all views, each view's projection matrix re-estimated from them
    (§3), repeated; the reprojection RMS measures how consistent the corners are with one rigid
    scene (a frame offset is absorbed by P).  On the same corners (converged in every view that
    sees them): published 0.19-0.22 px, Harris refinement 0.22-0.25 px, gradient method
    0.37-0.39 px.  The Harris refinement is about as consistent as VGG's own sub-pixel corners;
    moving the corners to edge intersections makes them less so.
    """
    from calibkit.beyond.datasets import load_merton

    views = [load_merton(v, _merton_dir().parent) for v in (1, 2, 3)]
    n = len(views[0].points3d)

    def table(corners):
        obs = np.full((n, 3, 2), np.nan)
        for k, m in enumerate(views):
            obs[m.point_ids, k] = corners[k][m.corner_ids]
        return obs

    images = [_grey(m.image_path) for m in views]
    shift = [np.round(_frame_offset(img, m.corners)[0]) for img, m in zip(images, views,
                                                                          strict=True)]
    harris = [_harris(img, m.corners + s)[0] - s
              for img, m, s in zip(images, views, shift, strict=True)]
    gradient = [refine_corners(img, m.corners + s, window=2, sigma=0.7, method="gradient") - s
                for img, m, s in zip(images, views, shift, strict=True)]
    published = table([m.corners for m in views])
    results = {}
    for name, corners in (("Harris", harris), ("gradient", gradient)):
        obs = table(corners)
        both = published.copy()
        both[~np.isfinite(obs)] = np.nan
        Ps = [m.P for m in views]
        results[name] = (_three_view_rms(Ps, obs), _three_view_rms(Ps, both))
        print(f"\nthree-view consistency, corners converged by the {name} refinement: "
              + "; ".join(f"view {k + 1} refined {a:.3f} px vs published {b:.3f} px"
                          for k, (a, b) in enumerate(zip(*results[name], strict=True))))
    h_ref, h_pub = map(np.array, results["Harris"])
    g_ref, g_pub = map(np.array, results["gradient"])
    assert np.all(h_ref < 1.25 * h_pub)            # measured ratio 1.10-1.14
    assert np.all(g_ref > h_ref)                   # edge intersections fit the scene worse


# ------------------------------------------------------- cv2.cornerSubPix's own iteration


def test_corner_subpix_reproduces_cv2_cornersubpix():
    """From the same starts, on a rendered board with noise and on corners near the border."""
    import cv2
    from hard_boards import render_photo

    from calibkit.beyond.features import corner_subpix

    image, truth = render_photo((9, 6), square_px=30, k1=-0.3, seed=4, noise=3.0)
    rng = np.random.default_rng(5)
    start = truth + rng.uniform(-1.5, 1.5, truth.shape)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.001)
    for window in (3, 5, 7):
        ref = cv2.cornerSubPix(image, start.astype(np.float32).reshape(-1, 1, 2).copy(),
                               (window, window), (-1, -1), criteria).reshape(-1, 2)
        ours = corner_subpix(image, start, window)
        ok = np.all(np.isfinite(ours), axis=1)
        assert ok.mean() > 0.95
        assert np.abs(ours[ok] - ref[ok]).max() < 2e-3
        assert np.sqrt(np.mean(np.sum((ours[ok] - truth[ok]) ** 2, axis=1))) < 0.15


def test_corner_subpix_gives_nan_where_opencv_gives_up():
    from calibkit.beyond.features import corner_subpix

    flat = np.full((40, 40), 100.0)
    edge = np.where(np.arange(40)[None, :] < 20, 50.0, 200.0) * np.ones((40, 1))
    assert np.isnan(corner_subpix(flat, [[20.0, 20.0]])).all()      # no gradient
    assert np.isnan(corner_subpix(edge, [[20.0, 20.0]])).all()      # one direction
    assert np.isnan(corner_subpix(flat, [[np.nan, 3.0]])).all()
    with pytest.raises(ValueError, match=r"initial must have shape \(K, 2\)"):
        corner_subpix(flat, [1.0, 2.0])
    with pytest.raises(ValueError, match=r"window must be a positive integer"):
        corner_subpix(flat, [[20.0, 20.0]], window=0)


@pytest.mark.parametrize("call, name", [
    (lambda bad: refine_corners(np.zeros((20, 20)), bad), "initial"),
    (lambda bad: ck.beyond.features.corner_subpix(np.zeros((20, 20)), bad), "initial"),
    (lambda bad: match_nearest([[1.0, 2.0]], bad), "detections"),
])
def test_point_rows_of_another_shape_are_refused_with_their_name(call, name):
    with pytest.raises(ValueError, match=rf"^{name} must have shape \(K, 2\), one \(x, y\) per "
                                         r"corner; got shape \(3,\)$"):
        call([1.0, 2.0, 3.0])
