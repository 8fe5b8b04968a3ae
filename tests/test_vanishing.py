"""Tests for calibkit.chapter.vanishing: vanishing points and the orthocenter theorem (§2.5,
§2.6.2, Q1)."""

import itertools
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import CUBE, analytic_vanishing_point, assert_recovers, floats, oblique_cube_views

import calibkit as ck
from calibkit.chapter.errors import CalibrationError, DegenerateConfigurationError
from calibkit.chapter.vanishing import COLLINEAR_RTOL, INFINITY_RATIO

SETTINGS = settings(deadline=None, max_examples=100)
AXES = np.eye(3)


def vanishing_points(cam, target=CUBE):
    return [ck.vanishing_point(ck.image_segments(cam, family)) for family in target.segments]


@pytest.fixture(scope="module")
def chapter():
    cam = ck.chapter_camera()
    return cam, vanishing_points(cam)


@st.composite
def triangles(draw):
    """Triangles that are not too thin, built so: a vertex ``a`` in [-1000, 1000]^2, an edge
    ``b - a`` of length L in [1, 2000] in any direction, and ``c = a + t (b - a) + h L n`` with
    n the edge's unit normal, t in [-1, 2] and |h| in [0.15, 2].  Then the longest edge is at
    most sqrt(8) L and 2 x area = |h| L^2 >= 0.15 L^2 > 1.8% of the longest edge squared."""
    a = np.array([draw(floats(-1000, 1000)), draw(floats(-1000, 1000))])
    length, angle = draw(floats(1, 2000)), draw(floats(-np.pi, np.pi))
    u = np.array([np.cos(angle), np.sin(angle)])
    t = draw(floats(-1, 2))
    h = draw(floats(0.15, 2)) * draw(st.sampled_from([-1.0, 1.0]))
    b = a + length * u
    c = a + t * length * u + h * length * np.array([-u[1], u[0]])
    return [a, b, c]


# -- vanishing points (§2.5.1) ---------------------------------------------------------------

def test_chapter_vanishing_points_are_analytic(chapter):
    cam, vps = chapter
    for k, v in enumerate(vps):
        expected = analytic_vanishing_point(cam, AXES[k])
        np.testing.assert_allclose(v, expected, rtol=1e-12, atol=1e-9)


def test_vanishing_point_direction_is_parallel_to_the_lines(chapter):
    """§2.5.1: the ray from the centre of projection to a vanishing point is parallel to its
    family of 3D lines."""
    cam, vps = chapter
    for k, v in enumerate(vps):
        # back-project pixel v to a camera-frame direction by inverting eq. (1) with Z = 1
        ray = np.array([-(v[0] - cam.ox) / cam.fx, -(v[1] - cam.oy) / cam.fy, 1.0])
        d = cam.R @ AXES[k]
        assert abs(ray @ d) / np.linalg.norm(ray) == pytest.approx(1.0, abs=1e-12)


@SETTINGS
@given(oblique_cube_views())
def test_vanishing_points_of_random_views_are_analytic(view):
    cam = view[0]
    for k, v in enumerate(vanishing_points(cam)):
        expected = analytic_vanishing_point(cam, AXES[k])
        scale = np.linalg.norm(expected - cam.center) + cam.fx
        assert np.linalg.norm(v - expected) <= 1e-9 * scale


def test_vanishing_point_of_two_lines_is_their_intersection():
    segs = [[[0.0, 0.0], [1.0, 1.0]], [[10.0, 0.0], [9.0, 1.0]]]
    np.testing.assert_allclose(ck.vanishing_point(segs), [5.0, 5.0], atol=1e-12)


@pytest.mark.parametrize("scale, shift", [(1e-3, 0.0), (1e3, 0.0), (1.0, 1e5), (1e4, -3e6)])
def test_vanishing_point_is_similarity_equivariant(chapter, scale, shift):
    cam = chapter[0]
    segs = ck.image_segments(cam, CUBE.segments[2])
    v = ck.vanishing_point(segs)
    np.testing.assert_allclose(ck.vanishing_point(segs * scale + shift), v * scale + shift,
                               rtol=1e-9, atol=1e-9 * scale * np.abs(v).max())


def test_vanishing_point_of_noisy_segments_is_close(chapter):
    cam, vps = chapter
    rng = np.random.default_rng(0)
    segs = ck.image_segments(cam, CUBE.segments[2])
    v = ck.vanishing_point(segs + rng.normal(0, 0.1, segs.shape))
    assert np.linalg.norm(v - vps[2]) < 0.05 * np.linalg.norm(vps[2] - cam.center)


def test_vanishing_point_order_of_end_points_does_not_matter(chapter):
    cam, vps = chapter
    segs = ck.image_segments(cam, CUBE.segments[0])
    np.testing.assert_allclose(ck.vanishing_point(segs[:, ::-1]), vps[0], rtol=1e-12)
    np.testing.assert_allclose(ck.vanishing_point(segs[::-1]), vps[0], rtol=1e-12)


def test_image_segments():
    cam = ck.chapter_camera()
    segs = ck.image_segments(cam, CUBE.segments[1])
    assert segs.shape == (6, 2, 2)
    np.testing.assert_allclose(segs[:, 0], cam.project(CUBE.segments[1][:, 0]))
    with pytest.raises(ValueError, match=re.escape(
            "segments must have shape (K, 2, 3); got (6, 3)")):
        ck.image_segments(cam, np.zeros((6, 3)))


@pytest.mark.parametrize("k", [0, 2])
def test_parallel_image_lines_raise(k):
    """§2.5.2: a camera looking straight along Y_w has the X_w and Z_w families parallel to its
    image plane; their images stay parallel and the vanishing point is at infinity."""
    R, T = ck.look_at([500.0, -4000.0, 500.0], [500.0, 0.0, 500.0])
    cam = ck.Camera(800.0, 800.0, 256.0, 256.0, R, T)
    segs = ck.image_segments(cam, CUBE.segments[k])
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "the image lines are parallel: their vanishing point is at infinity (farther than "
            "1e+08 x the segments' spread); turn the camera so that these 3D lines are not "
            "parallel to the image plane")) as exc:
        ck.vanishing_point(segs)
    assert exc.value.quantity == "vanishing point distance / spread"
    assert exc.value.value > INFINITY_RATIO and exc.value.threshold == INFINITY_RATIO
    # the third family, along the optical axis, vanishes at the centre
    np.testing.assert_allclose(ck.vanishing_point(ck.image_segments(cam, CUBE.segments[1])),
                               [256, 256], atol=1e-9)


def test_nearly_parallel_image_lines_raise_with_a_finite_distance():
    segs = np.array([[[0.0, 0.0], [100.0, 0.0]], [[0.0, 10.0], [100.0, 10.0 + 1e-9]]])
    with pytest.raises(DegenerateConfigurationError, match="the image lines are parallel") as exc:
        ck.vanishing_point(segs)
    assert INFINITY_RATIO < exc.value.value < np.inf


def test_collinear_segments_raise():
    segs = [[[0.0, 0.0], [1.0, 1.0]], [[2.0, 2.0], [3.0, 3.0]], [[5.0, 5.0], [4.0, 4.0]]]
    with pytest.raises(DegenerateConfigurationError, match=(
            r"^all 3 segments lie on one image line: their common point is not determined "
            r"\(sigma_2/sigma_1 = .*\)$")) as exc:
        ck.vanishing_point(segs)
    assert exc.value.quantity == "sigma_2/sigma_1"
    assert exc.value.value <= 1e-10 and exc.value.threshold == 1e-10


def test_zero_length_segment_raises():
    segs = [[[0.0, 0.0], [1.0, 1.0]], [[2.0, 5.0], [2.0, 5.0]]]
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "segment 1 has zero length and defines no line")) as exc:
        ck.vanishing_point(segs)
    assert exc.value.quantity == "segment length / spread"
    assert exc.value.value == 0.0 and exc.value.threshold == 1e-12


@pytest.mark.filterwarnings("error")
def test_regression_all_segments_at_one_point():
    """Regression: all end points equal made spread 0 and reported 0/0 = nan (with a
    RuntimeWarning) as the measured value."""
    with pytest.raises(DegenerateConfigurationError, match="segment 0 has zero length") as exc:
        ck.vanishing_point(np.ones((3, 2, 2)))
    assert exc.value.value == 0.0


@pytest.mark.parametrize("segs, message", [
    (np.zeros((3, 2, 3)), "segments must have shape (K, 2, 2), a pair of end points (x, y) per "
                          "segment; got shape (3, 2, 3)"),
    (np.zeros((4, 2)), "segments must have shape (K, 2, 2), a pair of end points (x, y) per "
                       "segment; got shape (4, 2)"),
    (np.zeros((1, 2, 2)), "a vanishing point needs at least 2 segments; got 1"),
    (np.full((2, 2, 2), np.nan), "segments contain non-finite values (NaN or inf)"),
])
def test_vanishing_point_bad_input(segs, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.vanishing_point(segs)


# -- the orthocenter (§2.5.2, Figure 4) ------------------------------------------------------

@SETTINGS
@given(triangles())
def test_orthocenter_lies_on_all_three_altitudes(tri):
    h = ck.orthocenter(*tri)
    scale = max(np.linalg.norm(a - b) for a, b in itertools.combinations(tri, 2))
    for i in range(3):
        v, a, b = tri[i], tri[(i + 1) % 3], tri[(i + 2) % 3]
        assert abs((h - v) @ (a - b)) <= 1e-8 * scale * (np.linalg.norm(h - v) + scale)


@SETTINGS
@given(triangles(), st.permutations([0, 1, 2]), floats(-np.pi, np.pi), floats(0.01, 100),
       st.tuples(floats(-1e4, 1e4), floats(-1e4, 1e4)))
def test_orthocenter_is_permutation_invariant_and_similarity_equivariant(tri, perm, angle, k,
                                                                        shift):
    h = ck.orthocenter(*tri)
    size = np.abs(np.array(tri)).max() + np.abs(h).max()
    np.testing.assert_allclose(ck.orthocenter(*(tri[i] for i in perm)), h, rtol=1e-8,
                               atol=1e-8 * size)
    c, s = np.cos(angle), np.sin(angle)
    Q = np.array([[c, -s], [s, c]])
    moved = [k * Q @ p + shift for p in tri]
    expected = k * Q @ h + shift
    np.testing.assert_allclose(ck.orthocenter(*moved), expected, rtol=1e-7,
                               atol=1e-7 * (np.abs(expected).max() + k * size))


def test_orthocenter_of_special_triangles():
    np.testing.assert_allclose(ck.orthocenter([0, 0], [4, 0], [0, 3]), [0, 0], atol=1e-12)
    eq = [np.array([np.cos(t), np.sin(t)]) for t in (0.3, 0.3 + 2 * np.pi / 3,
                                                      0.3 + 4 * np.pi / 3)]
    np.testing.assert_allclose(ck.orthocenter(*eq), np.mean(eq, axis=0), atol=1e-12)
    # an obtuse triangle has its orthocenter outside
    np.testing.assert_allclose(ck.orthocenter([0, 0], [10, 0], [1, 1]), [1, 9])


def test_orthocenter_collinear_raises():
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "the vanishing points are collinear (2 x area / longest edge^2 = 0, threshold "
            "1e-09): they form no triangle")) as exc:
        ck.orthocenter([0, 0], [1, 1], [3, 3])
    assert exc.value.quantity == "2 x area / longest edge^2"
    assert exc.value.value == 0.0 and exc.value.threshold == COLLINEAR_RTOL


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_orthocenter_collinearity_test_is_scale_invariant(scale):
    pts = scale * np.array([[0.0, 0.0], [1.0, 1e-12], [2.0, 0.0]])
    with pytest.raises(DegenerateConfigurationError, match="collinear"):
        ck.orthocenter(*pts)
    pts = scale * np.array([[0.0, 0.0], [1.0, 1e-6], [2.0, 0.0]])
    ck.orthocenter(*pts)


def test_orthocenter_coincident_points_raise():
    with pytest.raises(DegenerateConfigurationError, match="collinear") as exc:
        ck.orthocenter([1, 1], [1, 1], [1, 1])
    assert exc.value.value == 0.0


@pytest.mark.parametrize("args, message", [
    (([0, 0, 0], [1, 0], [0, 1]), "v1 must have shape (2,); got shape (3,)"),
    (([0, 0], [np.inf, 0], [0, 1]), "v2 must be finite; got [inf  0.]"),
])
def test_orthocenter_bad_input(args, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.orthocenter(*args)


# -- image centre from vanishing points (§2.5.2, Figure 6) -----------------------------------

def test_chapter_centre_with_true_aspect_ratio(chapter):
    cam, vps = chapter
    centre = ck.image_center_from_vanishing_points(*vps, aspect_ratio=cam.aspect_ratio)
    np.testing.assert_allclose(centre, cam.center, atol=1e-9 * cam.fx)


def test_chapter_centre_with_aspect_ratio_one_is_wrong(chapter):
    """Figure 6: with the wrong alpha the orthocenter is not the image centre."""
    cam, vps = chapter
    assert cam.aspect_ratio == pytest.approx(0.75)
    centre = ck.image_center_from_vanishing_points(*vps)
    assert np.linalg.norm(centre - cam.center) > 100
    np.testing.assert_allclose(centre, ck.orthocenter(*vps))           # alpha = 1: plain


@SETTINGS
@given(oblique_cube_views())
def test_centre_from_vanishing_points_of_random_views(view):
    cam = view[0]
    vps = vanishing_points(cam)
    centre = ck.image_center_from_vanishing_points(*vps, aspect_ratio=cam.aspect_ratio)
    assert np.linalg.norm(centre - cam.center) <= 1e-9 * cam.fx * max(
        1.0, max(np.linalg.norm(v - cam.center) for v in vps) / cam.fx)
    if abs(cam.aspect_ratio - 1) > 0.05:
        wrong = ck.image_center_from_vanishing_points(*vps, aspect_ratio=1.0)
        assert np.linalg.norm(wrong - cam.center) > 1e-3 * cam.fx


def test_orthocenter_theorem_for_square_pixels():
    """alpha = 1: the centre is the plain orthocenter of the vanishing triangle (Figure 4)."""
    cam = ck.chapter_camera().replace(fy=ck.chapter_camera().fx)
    vps = vanishing_points(cam)
    np.testing.assert_allclose(ck.orthocenter(*vps), cam.center, atol=1e-9 * cam.fx)


@pytest.mark.parametrize("alpha, message", [
    (0.0, "aspect_ratio must be positive and finite; got 0.0"),
    (-1.0, "aspect_ratio must be positive and finite; got -1.0"),
    (np.nan, "aspect_ratio must be positive and finite; got nan"),
])
def test_centre_bad_aspect_ratio(chapter, alpha, message):
    vps = chapter[1]
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.image_center_from_vanishing_points(*vps, aspect_ratio=alpha)
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.focal_length_from_vanishing_points(*vps, chapter[0].center, aspect_ratio=alpha)


def test_centre_collinear_vanishing_points_raise():
    with pytest.raises(DegenerateConfigurationError, match="the vanishing points are collinear"):
        ck.image_center_from_vanishing_points([0, 0], [100, 50], [300, 150], aspect_ratio=0.5)


# -- focal length from vanishing points (Question 1.2) ---------------------------------------

def test_chapter_focal_lengths(chapter):
    cam, vps = chapter
    fx, fy = ck.focal_length_from_vanishing_points(*vps, cam.center, cam.aspect_ratio)
    assert fx == pytest.approx(cam.fx, rel=1e-9)
    assert fy == pytest.approx(cam.fy, rel=1e-9)


def test_focal_length_pairs_agree(chapter):
    """Each pair of orthogonal directions gives f_x^2 on its own (the module's equation)."""
    cam, vps = chapter
    a = cam.aspect_ratio
    for i, j in itertools.combinations(range(3), 2):
        di, dj = vps[i] - cam.center, vps[j] - cam.center
        assert -(di[0] * dj[0] + a * a * di[1] * dj[1]) == pytest.approx(cam.fx**2, rel=1e-9)


@SETTINGS
@given(oblique_cube_views())
def test_focal_lengths_of_random_views(view):
    cam = view[0]
    fx, fy = ck.focal_length_from_vanishing_points(*vanishing_points(cam), cam.center,
                                                   cam.aspect_ratio)
    assert fx == pytest.approx(cam.fx, rel=1e-9)
    assert fy == pytest.approx(cam.fy, rel=1e-9)


def test_focal_length_f2_not_positive_raises():
    """An obtuse triangle cannot come from orthogonal directions: with its orthocenter as the
    centre, the pair at the obtuse angle gives f^2 < 0."""
    v1, v2, v3 = [0.0, 0.0], [10.0, 0.0], [1.0, 1.0]
    centre = ck.orthocenter(v1, v2, v3)
    with pytest.raises(DegenerateConfigurationError, match=re.escape(
            "f^2 = -72 <= 0 from the vanishing points: they are not those of three orthogonal "
            "directions for this centre and aspect ratio")) as exc:
        ck.focal_length_from_vanishing_points(v1, v2, v3, centre)
    assert exc.value.quantity == "f^2"
    assert exc.value.value == pytest.approx(-72.0) and exc.value.threshold == 0.0


def test_focal_length_centre_outside_raises(chapter):
    cam, vps = chapter
    with pytest.raises(DegenerateConfigurationError, match=r"^f\^2 = .* <= 0 from the vanishing"):
        ck.focal_length_from_vanishing_points(*vps, vps[0] + (vps[0] - cam.center),
                                              cam.aspect_ratio)


def test_focal_length_bad_centre(chapter):
    with pytest.raises(ValueError, match=re.escape("center must have shape (2,); got shape (3,)")):
        ck.focal_length_from_vanishing_points(*chapter[1], [1, 2, 3])


# -- the alternating refinement (§2.6.2) -----------------------------------------------------

def test_chapter_refinement_converges_from_alpha_one(chapter):
    cam, vps = chapter
    image = cam.project(CUBE.points)
    ref = ck.refine_center_and_aspect_ratio(CUBE.points, image, vps, aspect_ratio=1.0)
    assert isinstance(ref, ck.CenterRefinement)
    np.testing.assert_allclose(ref.center, cam.center, atol=1e-9 * cam.fx)
    assert ref.aspect_ratio == pytest.approx(cam.aspect_ratio, rel=1e-9)
    assert_recovers(ref.calibration, cam)
    # the history starts at the orthocenter of alpha = 1 and ends at the answer
    assert len(ref.history) == ref.iterations + 1
    np.testing.assert_allclose(ref.history[0][0], ck.image_center_from_vanishing_points(*vps))
    assert ref.history[0][1] == 1.0
    np.testing.assert_allclose(ref.history[-1][0], ref.center)
    errors = [np.linalg.norm(c - cam.center) for c, _ in ref.history]
    assert errors[0] > 100 and errors[-1] < 1e-6


@pytest.mark.parametrize("start", [4 / 3, 0.6, 0.75])
def test_chapter_refinement_from_other_starts(chapter, start):
    cam, vps = chapter
    ref = ck.refine_center_and_aspect_ratio(CUBE.points, cam.project(CUBE.points), vps,
                                            aspect_ratio=start)
    np.testing.assert_allclose(ref.center, cam.center, atol=1e-9 * cam.fx)
    assert ref.aspect_ratio == pytest.approx(cam.aspect_ratio, rel=1e-9)


@settings(deadline=None, max_examples=30)
@given(oblique_cube_views(aspect=(0.95, 1.05)))
def test_refinement_converges_for_random_views(view):
    """From alpha = 1 the iteration converges when the first orthocenter is not too far off
    (measured: always within 0.4 f_x; beyond, the direct method at that centre may fail).  With
    the true aspect ratio within 5% of 1 the first orthocenter lies within 0.16 f_x of the centre
    (measured over 400 oblique views; 0.31 f_x for 10%, 3.8 f_x for [0.5, 2]): these views
    converge by construction.  Any aspect ratio: test_refinement_is_right_or_raises."""
    cam, world = view
    vps = vanishing_points(cam)
    start = ck.image_center_from_vanishing_points(*vps)
    assert np.linalg.norm(start - cam.center) < 0.4 * cam.fx
    ref = ck.refine_center_and_aspect_ratio(world, cam.project(world), vps)
    assert np.linalg.norm(ref.center - cam.center) <= 1e-9 * cam.fx
    assert ref.aspect_ratio == pytest.approx(cam.aspect_ratio, rel=1e-9)


@settings(deadline=None, max_examples=30)
@given(oblique_cube_views())
def test_refinement_is_right_or_raises(view):
    """Whatever the start, never a silently wrong answer: the truth, or a CalibrationError."""
    cam, world = view
    try:
        ref = ck.refine_center_and_aspect_ratio(world, cam.project(world), vanishing_points(cam))
    except CalibrationError:
        return
    assert np.linalg.norm(ref.center - cam.center) <= 1e-9 * cam.fx
    assert ref.aspect_ratio == pytest.approx(cam.aspect_ratio, rel=1e-9)


def test_refinement_that_does_not_settle_raises(chapter):
    cam, vps = chapter
    with pytest.raises(CalibrationError, match=(
            r"^the centre/aspect-ratio iteration did not settle in 2 rounds \(last changes: "
            r"alpha .*, centre .*\)$")):
        ck.refine_center_and_aspect_ratio(CUBE.points, cam.project(CUBE.points), vps,
                                          max_iter=2)


def test_refinement_bad_input(chapter):
    cam, vps = chapter
    image = cam.project(CUBE.points)
    with pytest.raises(ValueError, match=re.escape(
            "the direct method needs at least 7 point pairs; got 6")):
        ck.refine_center_and_aspect_ratio(CUBE.points[:6], image[:6], vps)
    with pytest.raises(ValueError, match=re.escape(
            "vanishing_points[1] must have shape (2,); got shape (3,)")):
        ck.refine_center_and_aspect_ratio(CUBE.points, image, [vps[0], [1, 2, 3], vps[2]])
    with pytest.raises(ValueError, match=re.escape(
            "aspect_ratio must be positive and finite; got -1")):
        ck.refine_center_and_aspect_ratio(CUBE.points, image, vps, aspect_ratio=-1)
