"""Tests of calibkit.beyond.render: the calibration cube drawn as a grey-level image."""


import numpy as np
import pytest

import calibkit as ck
from calibkit.beyond.render import LEVELS, cube_polygons, degrade, render_target, visible_faces


@pytest.fixture(scope="module")
def scene():
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    return camera, cube, render_target(camera, cube)


def _pixel(image, xy):
    x, y = np.round(xy).astype(int)
    return image[y, x]


def _shoelace(poly):
    x, y = poly.T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_image_shape_type_and_range(scene):
    _, _, image = scene
    assert image.shape == (512, 512)
    assert image.dtype == np.float64
    assert image.min() >= 0 and image.max() <= 255


def test_grey_levels_of_the_scene(scene):
    camera, cube, image = scene
    assert image[0, 0] == LEVELS["background"]
    assert image[-1, -1] == LEVELS["background"]
    # the centre of every black square is black, and the centre of every white square white
    for square in cube.squares:
        assert _pixel(image, camera.project(square.mean(axis=0)[None])[0]) == LEVELS["black"]
    s, m, q = cube.size, cube.margin, cube.square
    white_centre = np.array([[0.0, m + 1.5 * q, m + 0.5 * q]])      # square (1, 0) of face x
    assert _pixel(image, camera.project(white_centre)[0]) == LEVELS["white"]
    margin_point = np.array([[m / 2, 0.0, s / 2]])                  # margin of face y
    assert _pixel(image, camera.project(margin_point)[0]) == LEVELS["surface"]
    top_centre = np.array([[s / 2, s / 2, s]])                      # blank top face
    assert _pixel(image, camera.project(top_centre)[0]) == LEVELS["surface"]


def test_levels_can_be_changed():
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    image = render_target(camera, cube, shape=(64, 64), levels={"background": 0.0},
                          supersample=2)
    assert image[0, 0] == 0.0


def test_antialiasing_preserves_the_area_of_the_squares():
    """The ink of the black squares, summed over their anti-aliased pixels, is their area."""
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    white = LEVELS["white"]
    image = render_target(camera, cube, levels={"background": white, "surface": white})
    ink = np.sum(white - image) / (white - LEVELS["black"])
    area = sum(_shoelace(camera.project(square)) for square in cube.squares)
    assert ink == pytest.approx(area, rel=1e-4)


def test_edge_pixel_is_its_covered_fraction():
    """A fronto-parallel board: a vertical edge at a known sub-pixel position."""
    cube = ck.calibration_cube()
    # camera on the -X side looking at face x head-on, world up = Z
    R, T = ck.look_at([-4000.0, 500.0, 500.0], [0.0, 500.0, 500.0])
    camera = ck.Camera(800.0, 800.0, 256.3, 256.0, R, T)
    image = render_target(camera, cube, supersample=16)
    # the board's left edge in the image (Y_w = margin at the image's ... side): find its column
    edge = camera.project(np.array([[0.0, cube.margin, 500.0]]))[0]
    col = int(np.round(edge[0]))
    row = int(np.round(edge[1]))
    left, right = image[row, col - 3], image[row, col + 3]
    frac = (image[row, col] - left) / (right - left)   # fraction of the pixel on the right side
    exact = np.clip((col + 0.5) - edge[0], 0, 1)
    assert frac == pytest.approx(exact, abs=1 / 16)


def test_back_faces_are_culled():
    cube = ck.calibration_cube()
    # from the +X, +Y side the two chessboards face away from the camera
    R, T = ck.look_at([4500.0, 4000.0, 2500.0], [500.0, 500.0, 500.0])
    camera = ck.Camera(900.0, 900.0, 256.0, 256.0, R, T)
    assert sorted(visible_faces(camera, cube)) == ["x_far", "y_far", "z"]
    image = render_target(camera, cube)
    levels = set(np.unique(image).tolist())
    assert LEVELS["black"] not in levels and LEVELS["white"] not in levels
    assert LEVELS["surface"] in levels
    # the chapter camera sees both boards and the top
    assert sorted(visible_faces(ck.chapter_camera(), cube)) == ["x", "y", "z"]


def test_faces_are_painted_far_to_near():
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    faces = {f["name"]: f for f in cube_polygons(cube)}
    order = visible_faces(camera, cube)
    depths = [camera.depths(faces[name]["layers"][0][0]).mean() for name in order]
    assert depths == sorted(depths, reverse=True)
    # seen from below, the bottom face is visible and the top is not
    R, T = ck.look_at([-2500.0, -3000.0, -2000.0], [500.0, 500.0, 500.0])
    below = ck.Camera(900.0, 900.0, 256.0, 256.0, R, T)
    assert sorted(visible_faces(below, cube)) == ["x", "y", "z_bottom"]


def test_near_plane_clipping():
    cube = ck.calibration_cube()
    # a camera 300 mm in front of face y, looking at its centre: parts of the cube are beside
    # and behind the image plane; the near plane clips them and the board fills the view
    R, T = ck.look_at([500.0, -300.0, 500.0], [500.0, 0.0, 500.0])
    camera = ck.Camera(400.0, 400.0, 128.0, 128.0, R, T)
    image = render_target(camera, cube, shape=(256, 256), supersample=2)
    assert LEVELS["background"] not in set(np.unique(image).tolist())
    # the camera looks at the centre of the middle square of face y, which is black
    assert image[128, 128] == LEVELS["black"]


def test_camera_facing_away_gives_background():
    cube = ck.calibration_cube()
    R, T = ck.look_at([-3000.0, -3000.0, 500.0], [-6000.0, -6000.0, 500.0])
    camera = ck.Camera(900.0, 900.0, 256.0, 256.0, R, T)
    image = render_target(camera, cube, shape=(32, 32), supersample=2)
    assert np.all(image == LEVELS["background"])


def test_cube_polygons_layers():
    faces = cube_polygons(ck.calibration_cube())
    assert len(faces) == 6
    layers = {f["name"]: len(f["layers"]) for f in faces}
    assert layers == {"x": 15, "x_far": 1, "y": 15, "y_far": 1, "z_bottom": 1, "z": 1}
    top = cube_polygons(ck.calibration_cube(faces=("x", "y", "z")))
    assert {f["name"]: len(f["layers"]) for f in top}["z"] == 15


def test_blur_and_noise_are_seeded(scene):
    camera, cube, clean = scene
    a = render_target(camera, cube, blur=1.0, noise=2.0, seed=3)
    b = render_target(camera, cube, blur=1.0, noise=2.0, seed=3)
    c = render_target(camera, cube, blur=1.0, noise=2.0, seed=4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    # noise: in the flat background the difference from the blurred image has std 2
    diff = a - degrade(clean, blur=1.0)
    assert np.std(diff[:40, :40]) == pytest.approx(2.0, rel=0.1)
    # blur spreads an edge: fewer pure black pixels
    assert np.sum(degrade(clean, blur=1.0) == LEVELS["black"]) < np.sum(clean == LEVELS["black"])


def test_degrade_does_not_change_its_input(scene):
    _, _, clean = scene
    copy = clean.copy()
    degrade(clean, blur=2.0, noise=5.0)
    assert np.array_equal(copy, clean)


@pytest.mark.parametrize("kwargs, message", [
    ({"shape": (512,)}, "shape must be (height, width)"),
    ({"shape": (0, 10)}, "shape must be (height, width)"),
    ({"shape": (10.5, 10)}, "shape must be (height, width)"),
    ({"blur": -1.0}, "blur must be a non-negative number"),
    ({"noise": float("nan")}, "noise must be a non-negative number"),
    ({"supersample": 0}, "supersample must be a positive integer"),
    ({"near": 0.0}, "near must be a positive distance"),
    ({"levels": {"grey": 3.0}}, "levels has unknown keys ['grey']"),
])
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError) as info:
        render_target(ck.chapter_camera(), ck.calibration_cube(), **kwargs)
    assert message in str(info.value)


def test_bad_camera_and_target():
    with pytest.raises(ValueError, match="camera must be a calibkit Camera"):
        render_target("camera", ck.calibration_cube())
    with pytest.raises(ValueError, match="target must be a calibkit Target"):
        render_target(ck.chapter_camera(), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="image must be a 2D grey-level array"):
        degrade(np.zeros(5))
