"""Tests for calibkit.chapter.target: the virtual calibration cube (§1.1, Figure 1, 7; §5.2 a)."""

import itertools
import re

import numpy as np
import pytest

import calibkit as ck

AXIS_OF_FACE = {"x": 0, "y": 1, "z": 2}


def test_default_cube_has_16_plus_16_points():
    cube = ck.calibration_cube()
    assert cube.points.shape == (32, 3)
    assert list(cube.face).count("x") == 16 and list(cube.face).count("y") == 16
    assert cube.size == 1000.0 and cube.margin == 100.0 and cube.square == 160.0


@pytest.mark.parametrize("squares", [2, 3, 5, 8])
@pytest.mark.parametrize("faces", [("x",), ("y",), ("z",), ("x", "y"), ("x", "y", "z"),
                                   ("z", "x")])
def test_counts_for_other_boards(squares, faces):
    cube = ck.calibration_cube(squares=squares, faces=faces)
    per_face = (squares - 1) ** 2
    assert cube.points.shape == (len(faces) * per_face, 3)
    assert tuple(dict.fromkeys(cube.face)) == faces               # face by face, in order
    for f in faces:
        assert np.count_nonzero(cube.face == f) == per_face
    # black squares: half of each board, rounded up
    assert len(cube.squares) == len(faces) * ((squares * squares + 1) // 2)
    # segments: every grid line (squares + 1 per direction) of every board
    assert sum(len(s) for s in cube.segments) == len(faces) * 2 * (squares + 1)


@pytest.mark.parametrize("faces", [("x", "y"), ("x", "y", "z")])
def test_points_lie_on_their_faces(faces):
    cube = ck.calibration_cube(faces=faces)
    for p, f in zip(cube.points, cube.face, strict=True):
        k = AXIS_OF_FACE[f]
        assert p[k] == (cube.size if f == "z" else 0.0)
        assert np.all((p >= 0) & (p <= cube.size))


def test_points_are_inner_corners_only():
    """Only corners where four squares meet: none on the board's border, none repeated."""
    cube = ck.calibration_cube(faces=("x", "y", "z"))
    lo, hi = cube.margin, cube.size - cube.margin
    ticks = lo + cube.square * np.arange(6)
    for p, f in zip(cube.points, cube.face, strict=True):
        in_plane = np.delete(p, AXIS_OF_FACE[f])
        assert np.all((in_plane > lo + 1e-9) & (in_plane < hi - 1e-9)), p
        assert all(np.min(np.abs(ticks - c)) < 1e-9 for c in in_plane)   # on the grid
    assert len(np.unique(cube.points, axis=0)) == len(cube.points)
    # the two boards meet at the cube's edge X = Y = 0, which carries no control point
    assert not np.any((cube.points[:, 0] == 0) & (cube.points[:, 1] == 0))


def test_inner_corners_are_where_four_squares_meet():
    cube = ck.calibration_cube(faces=("x",))
    for p in cube.points:
        touching = [sq for sq in cube.squares if np.any(np.all(np.isclose(sq, p), axis=1))]
        assert len(touching) == 2       # two black (and so two white) squares meet there


def test_points_are_row_major_within_a_face():
    cube = ck.calibration_cube(faces=("y",))
    inner = 100.0 + 160.0 * np.arange(1, 5)
    expected = [[a, 0.0, b] for b in inner for a in inner]
    np.testing.assert_allclose(cube.points, expected)


@pytest.mark.parametrize("faces", [("x", "y"), ("x", "y", "z")])
def test_segments_are_parallel_to_their_axes(faces):
    cube = ck.calibration_cube(faces=faces)
    assert len(cube.segments) == 3
    for k, family in enumerate(cube.segments):
        assert family.ndim == 3 and family.shape[1:] == (2, 3)
        d = family[:, 1] - family[:, 0]
        assert np.all(np.linalg.norm(d, axis=1) == pytest.approx(cube.size - 2 * cube.margin))
        np.testing.assert_array_equal(np.delete(d, k, axis=1), 0)       # along axis k only
        # every end point lies on a board face
        ends = family.reshape(-1, 3)
        on_face = (ends[:, 0] == 0) | (ends[:, 1] == 0) | (ends[:, 2] == cube.size)
        assert np.all(on_face)


def test_families_are_mutually_orthogonal():
    cube = ck.calibration_cube()
    dirs = [f[0, 1] - f[0, 0] for f in cube.segments]
    for a, b in itertools.combinations(dirs, 2):
        assert a @ b == 0
    assert abs(np.linalg.det(np.array(dirs))) > 0


def test_default_family_sizes():
    """The X family lies on face Y = 0 only, the Y family on X = 0 only, Z on both."""
    cube = ck.calibration_cube()
    assert [len(f) for f in cube.segments] == [6, 6, 12]
    np.testing.assert_array_equal(cube.segments[0][:, :, 1], 0)
    np.testing.assert_array_equal(cube.segments[1][:, :, 0], 0)


def test_squares_are_black_squares_of_the_right_size():
    cube = ck.calibration_cube()
    assert cube.squares.shape == (2 * 13, 4, 3)
    for sq in cube.squares:
        sides = np.linalg.norm(np.roll(sq, -1, axis=0) - sq, axis=1)
        np.testing.assert_allclose(sides, cube.square)


def test_corners_and_edges():
    cube = ck.calibration_cube(size=2.0, margin=0.5)
    assert cube.corners.shape == (8, 3)
    assert set(map(tuple, cube.corners)) == set(itertools.product((0.0, 2.0), repeat=3))
    assert cube.edges.shape == (12, 2, 3)
    np.testing.assert_allclose(np.linalg.norm(cube.edges[:, 1] - cube.edges[:, 0], axis=1), 2.0)


def test_points_span_3d_only_with_two_faces():
    def flatness(points):
        s = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
        return s[2] / s[0]
    assert flatness(ck.calibration_cube().points) > 0.3
    assert flatness(ck.calibration_cube(faces=("x",)).points) < 1e-15


def test_everything_is_visible_in_the_chapter_camera():
    """Figure 7: all 16 + 16 points, all segments and the whole cube inside the 512 x 512 image."""
    cam, cube = ck.chapter_camera(), ck.calibration_cube()
    for pts in (cube.points, cube.corners, np.concatenate(cube.segments).reshape(-1, 3),
                cube.squares.reshape(-1, 3)):
        assert np.all(cam.depths(pts) > 0)
        xy = cam.project(pts)
        assert np.all((xy >= 0) & (xy <= 512)), xy
    # and the points are not bunched up: they cover a good part of the frame
    xy = cam.project(cube.points)
    assert np.ptp(xy[:, 0]) > 200 and np.ptp(xy[:, 1]) > 150


def test_scaled_cube():
    cube = ck.calibration_cube(size=2000.0, squares=4, margin=0.0)
    assert cube.square == 500.0
    np.testing.assert_allclose(np.unique(cube.points[cube.face == "x"][:, 1]), [500, 1000, 1500])


@pytest.mark.parametrize("kwargs, message", [
    (dict(size=0), "size must be positive; got 0.0"),
    (dict(size=np.nan), "size must be positive; got nan"),
    (dict(squares=1), "squares must be an integer >= 2; got 1"),
    (dict(squares=2.5), "squares must be an integer >= 2; got 2.5"),
    (dict(margin=-1), "margin must lie in [0, size/2) = [0, 500); got -1.0"),
    (dict(margin=500), "margin must lie in [0, size/2) = [0, 500); got 500.0"),
    (dict(faces=()), "faces must be distinct names from ('x', 'y', 'z'); got ()"),
    (dict(faces=("x", "x")), "faces must be distinct names from ('x', 'y', 'z'); got ('x', 'x')"),
    (dict(faces=("w",)), "faces must be distinct names from ('x', 'y', 'z'); got ('w',)"),
])
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        ck.calibration_cube(**kwargs)
