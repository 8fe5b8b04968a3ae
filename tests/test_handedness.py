"""Mirror-image configurations and the skew of M (issue 11).

A left-handed world frame, or image axes that are flipped or swapped, reverses the orientation
a camera with a proper rotation gives: every method must name that cause and its fix rather than
report points behind the camera or a negative focal length.  And an estimated M with skew, which
the chapter's camera cannot hold, must say so.
"""

import re
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import CUBE, cube_views

import calibkit as ck
from calibkit.chapter.errors import MIRROR_IMAGE_FIX
from calibkit.chapter.projection import (
    SKEW_WARN_PX,
    SKEW_WARN_RATIO,
    matrix_reprojection_rms,
    skew_of_projection_matrix,
)

FIX = ("the world frame is left-handed, or the image axes are flipped: negate one world "
       "coordinate, or swap x and y")

PROJECTION_MESSAGE = (
    "all 32 control points come out behind the camera for the sign of M that gives a proper "
    "rotation (det M[:, :3] > 0), and only a reflection (det R = -1) puts them in front: " + FIX)


def direct_message(fx):
    return (f"the sign vote (margin 1.00) gives f_x = {-fx:.4g} and 32 of 32 points behind the "
            f"camera, while the reflected frame (det R = -1) fits with f_x = {fx:.4g} and every "
            f"point in front: " + FIX)


def mirror(kind, world, image, center, size=512.0):
    """``(world, image, center)`` of the same view, seen in a mirror of the given kind."""
    world, image, center = np.array(world), np.array(image), np.array(center, dtype=float)
    if kind == "world Z negated":
        world[:, 2] *= -1
    elif kind == "world X negated":
        world[:, 0] *= -1
    elif kind == "image axes swapped":
        image, center = image[:, ::-1], center[::-1]
    elif kind == "image y flipped":
        image[:, 1], center[1] = size - 1 - image[:, 1], size - 1 - center[1]
    elif kind == "image x flipped":
        image[:, 0], center[0] = size - 1 - image[:, 0], size - 1 - center[0]
    else:
        raise AssertionError(kind)
    return world, image, center


KINDS = ["world Z negated", "world X negated", "image axes swapped", "image y flipped",
         "image x flipped"]


@pytest.fixture(scope="module")
def chapter():
    cam = ck.chapter_camera()
    return cam, CUBE.points, cam.project(CUBE.points)


def test_the_fix_is_one_text():
    assert MIRROR_IMAGE_FIX == FIX


# -- the issue's snippets ---------------------------------------------------------------------

def test_issue_snippet_left_handed_world():
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    img = cam.project(cube.points)
    W = cube.points * [1, 1, -1]                   # the same scene in a left-handed frame
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(PROJECTION_MESSAGE) + "$"):
        ck.calibrate_projection(W, img)
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(direct_message(cam.fx)) + "$"):
        ck.calibrate_direct(W, img, (256, 256))


def test_issue_snippet_skew_warns_and_reports():
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    K = np.array([[-cam.fx, 20, cam.ox], [0, -cam.fy, cam.oy], [0, 0, 1]])
    P = K @ np.c_[cam.R, cam.T]
    h = np.c_[cube.points, np.ones(32)] @ P.T
    image = h[:, :2] / h[:, 2:]
    with pytest.warns(ck.SkewWarning, match="^" + re.escape(
            "M fits the data to 0.00 px RMS, but the zero-skew camera read out of it (eq. 31 "
            "has no skew) fits to 1.98 px: M has a skew of 20.00 px. ck.refine(result, world, "
            "image) finds the best zero-skew camera") + "$"):
        r = ck.calibrate_projection(cube.points, image)
    assert r.rms == pytest.approx(1.978, abs=1e-3)
    assert r.info["M_rms"] < 1e-9
    assert r.info["skew"] == pytest.approx(20.0, rel=1e-9)
    refined = ck.refine(r, cube.points, image)
    assert refined.rms < 0.7 * r.rms              # the best zero-skew camera, as suggested


# -- every method, every kind of mirror -------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_projection_method_names_the_mirror(chapter, kind):
    cam, world, image = chapter
    w, i, _ = mirror(kind, world, image, cam.center)
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(PROJECTION_MESSAGE) + "$"):
        ck.calibrate_projection(w, i)
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(PROJECTION_MESSAGE) + "$"):
        ck.calibrate_projection(w, i, normalize=False)


@pytest.mark.parametrize("kind", KINDS)
def test_direct_method_names_the_mirror(chapter, kind):
    cam, world, image = chapter
    w, i, c = mirror(kind, world, image, cam.center)
    fx = cam.fy if kind == "image axes swapped" else cam.fx      # swapping swaps fx and fy
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(direct_message(fx)) + "$"):
        ck.calibrate_direct(w, i, c)


@pytest.mark.parametrize("kind", KINDS)
def test_decomposition_names_the_mirror_given_the_points(chapter, kind):
    """M alone cannot tell a mirror image (its intrinsic parameters are those of a camera);
    with the points it was estimated from it can."""
    cam, world, image = chapter
    w, i, _ = mirror(kind, world, image, cam.center)
    M = ck.estimate_projection_matrix(w, i)
    alone = ck.decompose_projection_matrix(M)
    assert np.all(alone.depths(w) < 0)            # what the docstring warns about
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(PROJECTION_MESSAGE) + "$"):
        ck.decompose_projection_matrix(M, w)


def test_decomposition_with_points_on_both_sides(chapter):
    cam, world, _ = chapter
    M = cam.projection_matrix()
    ck.decompose_projection_matrix(M, world)      # all in front: fine
    both = np.vstack([world, cam.position + (cam.position - world[:3])])   # 3 points behind
    with pytest.raises(ck.CalibrationError, match="^" + re.escape(
            "3 of 35 control points come out behind the camera (Z <= 0)") + "$") as exc:
        ck.decompose_projection_matrix(M, both)
    assert not isinstance(exc.value, ck.MirrorImageError)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("start", ["true camera", "unmirrored projection"])
def test_refine_names_the_mirror_whatever_the_start(chapter, kind, start):
    """A start in front of the points does not hide a mirror image: refinement checks the data
    themselves."""
    cam, world, image = chapter
    w, i, _ = mirror(kind, world, image, cam.center)
    begin = cam if start == "true camera" else ck.calibrate_projection(world, image)
    with pytest.raises(ck.MirrorImageError, match="^" + re.escape(
            "the linear estimate of M from these data: " + PROJECTION_MESSAGE) + "$"):
        ck.refine(begin, w, i)


def test_mirror_error_is_a_calibration_error():
    assert issubclass(ck.MirrorImageError, ck.CalibrationError)
    assert issubclass(ck.MirrorImageError, ValueError)
    assert not issubclass(ck.MirrorImageError, ck.DegenerateConfigurationError)


@settings(deadline=None, max_examples=100)
@given(cube_views(), st.sampled_from(KINDS))
def test_every_mirrored_view_is_named(view, kind):
    cam, world = view
    w, i, c = mirror(kind, world, cam.project(world), cam.center, size=4096.0)
    for calibrate in (lambda: ck.calibrate_projection(w, i),
                      lambda: ck.calibrate_direct(w, i, c),
                      lambda: ck.refine(cam, w, i)):
        with pytest.raises(ck.MirrorImageError, match=re.escape(FIX) + "$"):
            calibrate()


@settings(deadline=None, max_examples=100)
@given(cube_views())
def test_two_mirrors_make_a_camera(view):
    """A left-handed world seen through flipped image axes is a right-handed view again (two
    reflections make a rotation): it calibrates, and is not called a mirror."""
    cam, world = view
    w, i, c = mirror("world Z negated", world, cam.project(world), cam.center)
    w, i, c = mirror("image y flipped", w, i, c, size=4096.0)
    for result in (ck.calibrate_projection(w, i), ck.calibrate_direct(w, i, c)):
        assert result.rms < 1e-6 * cam.fx
        assert np.linalg.det(result.camera.R) > 0


# -- skew ---------------------------------------------------------------------------------------

def skewed_camera_image(cam, world, skew):
    K = np.array([[-cam.fx, skew, cam.ox], [0, -cam.fy, cam.oy], [0, 0, 1]])
    h = np.c_[world, np.ones(len(world))] @ (K @ np.c_[cam.R, cam.T]).T
    return h[:, :2] / h[:, 2:], K @ np.c_[cam.R, cam.T]


@pytest.mark.parametrize("skew", [-35.0, -1.0, 0.5, 7.0, 20.0])
@pytest.mark.parametrize("scale", [1.0, -1.0, 3e-4, -250.0])
def test_skew_reading_of_M(chapter, skew, scale):
    """The RQ reading gives back the K[0, 1] that built M, whatever M's scale and sign."""
    cam, world, _ = chapter
    _, P = skewed_camera_image(cam, world, skew)
    assert skew_of_projection_matrix(scale * P) == pytest.approx(skew, rel=1e-9)


def test_chapter_M_has_no_skew(chapter):
    cam, world, image = chapter
    assert abs(skew_of_projection_matrix(cam.projection_matrix())) < 1e-9
    r = ck.calibrate_projection(world, image)
    assert abs(r.info["skew"]) < 1e-9 and r.info["M_rms"] < 1e-9
    assert matrix_reprojection_rms(r.info["M"], world, image) == r.info["M_rms"]


def test_small_skew_does_not_warn(chapter):
    """One pixel of skew costs the zero-skew camera about 0.1 px here: below the 0.5 px bar."""
    cam, world, _ = chapter
    image, _ = skewed_camera_image(cam, world, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = ck.calibrate_projection(world, image)
    assert r.rms < SKEW_WARN_PX and r.info["skew"] == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("sigma", [0.1, 0.5])
def test_zero_skew_camera_with_small_noise_does_not_warn(chapter, sigma):
    """Image noise of half a pixel gives M a little skew, never a warning: the zero-skew camera
    cannot fall 0.5 px behind M when both fit to about 0.7 px."""
    cam, world, image = chapter
    rng = np.random.default_rng(11)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(50):
            ck.calibrate_projection(world, image + rng.normal(0, sigma, image.shape))


def test_warning_follows_the_rule_and_refine_closes_the_gap(chapter):
    """With 3 px of noise, M's skew (tens of pixels) sometimes makes the zero-skew reading of
    §3.2 fit far worse than M: the warning comes exactly then, and refining gets close to M."""
    cam, world, image = chapter
    rng = np.random.default_rng(5)
    warned = 0
    for _ in range(40):
        noisy = image + rng.normal(0, 3.0, image.shape)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = ck.calibrate_projection(world, noisy)
        rule = r.rms > SKEW_WARN_RATIO * r.info["M_rms"] and r.rms - r.info["M_rms"] > SKEW_WARN_PX
        assert [w.category for w in caught] == ([ck.SkewWarning] if rule else [])
        if rule:
            warned += 1
            assert f"M has a skew of {r.info['skew']:.2f} px" in str(caught[0].message)
            assert ck.refine(r, world, noisy).rms < 1.1 * r.info["M_rms"]
    assert warned > 0
