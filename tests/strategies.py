"""Hypothesis strategies and assertion helpers shared by the calibkit test suites.

Every strategy draws a *physical* configuration: focal lengths 300-3000 px, aspect ratio
0.5-2, a principal point inside a plausible frame, any rotation, and the 1 m calibration cube
entirely in front of the camera.  The ranges are the ones where exact data must give every
parameter to 1e-9 relative; the numbers behind those choices are in the docstrings.

Every draw is a valid case by construction: no strategy filters and no test ``assume``s most
draws away (Hypothesis' ``filter_too_much`` health check would then fail at random, and no
health check is suppressed).  Views that are degenerate for a method are left out by
construction and tested on their own: the optical centre stays :data:`BOARD_PLANE_MARGIN` away
from the plane of each board, because a board whose plane holds the optical centre is seen
edge-on, and when that plane is also the camera's plane ``X = 0`` or ``Y = 0`` its points image
onto the column ``x' = 0`` or the row ``y' = 0`` and the direct method's system is rank
deficient (``test_direct.py::test_board_in_the_cameras_plane_y_zero_is_named``).
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

import calibkit as ck

#: The default target: 16 + 16 inner corners on the faces X = 0 and Y = 0 of a 1 m cube.
CUBE = ck.calibration_cube()
CUBE_CENTRE = np.full(3, CUBE.size / 2)

#: Relative accuracy demanded of every parameter recovered from exact data.
RTOL = 1e-9

#: The optical centre stays at least this far (mm) from the plane of each board of the cube.
#: Measured on the worst case (a board in the camera's plane Y = 0, T_y -> 0): the direct
#: method loses accuracy only within ~1 um of the plane (1e-7 relative at 1e-6 mm, 3e-11 at
#: 1e-3 mm, 8e-13 at 0.1 mm), so 10 mm leaves a wide margin.
BOARD_PLANE_MARGIN = 10.0

#: The boards of :data:`CUBE`: (axis, offset) for the planes X_w = 0 and Y_w = 0.
CUBE_BOARD_PLANES = ((0, 0.0), (1, 0.0))


def off_the_board_planes(R, T, planes=CUBE_BOARD_PLANES, margin=BOARD_PLANE_MARGIN):
    """``T`` with the optical centre moved (rotation kept) at least ``margin`` from each plane.

    ``planes`` lists ``(axis, offset)`` for boards lying in ``P_w[axis] = offset``.  A centre
    closer than ``margin`` is pushed out to ``margin`` on its own side (a map from draws to valid
    views, not a filter); it moves by at most ``margin`` in each of two axes, so depths and
    offsets from the optical axis change by less than 15 mm.
    """
    C = -R.T @ T
    for axis, offset in planes:
        gap = C[axis] - offset
        if abs(gap) < margin:
            C[axis] = offset + (margin if gap >= 0 else -margin)
    return -R @ C


def floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def angles(draw, near_gimbal_lock=False):
    """Angles ``(alpha, beta, gamma)`` in radians; optionally ``beta = +-pi/2 +- tiny``."""
    alpha = draw(floats(-np.pi, np.pi))
    gamma = draw(floats(-np.pi, np.pi))
    if near_gimbal_lock:
        sign = draw(st.sampled_from([-1.0, 1.0]))
        tiny = draw(st.sampled_from([0.0, 1e-12, -1e-12, 1e-9, -1e-9, 5e-8, -5e-8, 1e-6, -1e-6])
                    | floats(-1e-5, 1e-5))
        beta = sign * np.pi / 2 + tiny
    else:
        beta = draw(floats(-np.pi / 2, np.pi / 2))
    return np.array([alpha, beta, gamma])


@st.composite
def rotations(draw, near_gimbal_lock=False):
    return ck.rotation_from_angles(*draw(angles(near_gimbal_lock=near_gimbal_lock)))


@st.composite
def intrinsics(draw, aspect=(0.5, 2.0)):
    """``(fx, fy, ox, oy)``: fx in [300, 3000] px, alpha = fx/fy in ``aspect`` ([0.5, 2] by
    default), centre in [100, 2000]^2 px (so that "relative to the centre" is meaningful)."""
    fx = draw(floats(300.0, 3000.0))
    aspect = draw(floats(*aspect))
    ox = draw(floats(100.0, 2000.0))
    oy = draw(floats(100.0, 2000.0))
    return fx, fx / aspect, ox, oy


@st.composite
def cube_views(draw, near_gimbal_lock=False, max_distance=10000.0, rotation=None):
    """A camera looking at :data:`CUBE`, and the cube's control points: ``(camera, world)``.

    The cube's centre sits at depth ``d`` in [2, 10] m, up to 0.3 d off the optical axis, so
    every point has depth > d - 866 mm - 15 mm > 0.  Beyond ~10 m the cube covers a few dozen
    pixels, the view is nearly affine and ``f_x`` and ``T_z`` become hard to separate (eq. 28
    loses digits in proportion to ``d / depth range``), which is physics, not a bug.  The
    optical centre keeps :data:`BOARD_PLANE_MARGIN` from both boards' planes
    (:func:`off_the_board_planes`).  ``rotation``, a strategy of rotation matrices, replaces
    :func:`rotations`.
    """
    fx, fy, ox, oy = draw(intrinsics())
    R = draw(rotation if rotation is not None else rotations(near_gimbal_lock=near_gimbal_lock))
    d = draw(floats(2000.0, max_distance))
    u, v = draw(floats(-0.3, 0.3)), draw(floats(-0.3, 0.3))
    T = off_the_board_planes(R, np.array([u * d, v * d, d]) - R @ CUBE_CENTRE)
    return ck.Camera(fx, fy, ox, oy, R, T), CUBE.points.copy()


@st.composite
def oblique_cube_views(draw, max_distance=10000.0, aspect=(0.5, 2.0)):
    """Like :func:`cube_views`, but the way Figure 7 sees the cube: from outside both boards
    (camera at ``X_w < 0``, ``Y_w < 0``), obliquely, so that neither board is seen edge-on and
    no axis is parallel to the image plane: all three vanishing points are finite.

    The camera sits at azimuth 205-245 deg and elevation +-(15-40) deg from the cube's centre,
    at 3-10 m, looking at it (up to 0.05 d off-axis) with any roll, so that
    ``|d_Z| = |R[2, k]| >= sin 15 deg = 0.26`` for every axis ``k``.  The optical centre is
    then at least 470 mm from both boards' planes.  ``aspect`` bounds alpha = fx/fy.
    """
    fx, fy, ox, oy = draw(intrinsics(aspect=aspect))
    az = np.radians(draw(floats(205.0, 245.0)))
    el = np.radians(draw(floats(15.0, 40.0)) * draw(st.sampled_from([-1.0, 1.0])))
    z = -np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    base = np.vstack([x, np.cross(z, x), z])              # rows: camera axes in the world
    roll = draw(floats(-np.pi, np.pi))
    R = ck.rotation_from_angles(0.0, 0.0, roll) @ base
    d = draw(floats(3000.0, max_distance))
    u, v = draw(floats(-0.05, 0.05)), draw(floats(-0.05, 0.05))
    T = np.array([u * d, v * d, d]) - R @ CUBE_CENTRE
    camera = ck.Camera(fx, fy, ox, oy, R, T)
    assert camera.position[0] < -100 and camera.position[1] < -100
    return camera, CUBE.points.copy()


@st.composite
def views_with_origin_behind(draw):
    """A camera with the world origin *behind* it (``T_z < 0``) and the cube, translated far
    from the origin, in front of it: ``(camera, world)``.

    The origin lies ``b`` in [0.1, 3] m behind the camera (up to ``b`` off-axis) and the cube's
    centre at depth ``d`` in [2, 6] m, so the world points are up to ~10 m from the origin.
    The optical centre keeps :data:`BOARD_PLANE_MARGIN` from both boards' (moved) planes, which
    changes ``T`` by less than 15 mm: ``T_z < -85 mm`` still.
    The direct method's system (eq. 4) is built from raw world coordinates, so its accuracy
    degrades as the world origin moves away from the points (see test_direct.py's
    ``test_regression_far_world_origin_costs_digits_in_direct_method``).
    """
    fx, fy, ox, oy = draw(intrinsics())
    R = draw(rotations())
    b = draw(floats(100.0, 3000.0))
    p, q = draw(floats(-1.0, 1.0)) * b, draw(floats(-1.0, 1.0)) * b
    d = draw(floats(2000.0, 6000.0))
    u, v = draw(floats(-0.3, 0.3)), draw(floats(-0.3, 0.3))
    T = np.array([p, q, -b])                       # the world origin in camera coordinates
    centre = R.T @ (np.array([u * d, v * d, d]) - T)
    shift = centre - CUBE_CENTRE
    T = off_the_board_planes(R, T, [(axis, offset + shift[axis])
                                    for axis, offset in CUBE_BOARD_PLANES])
    return ck.Camera(fx, fy, ox, oy, R, T), CUBE.points + shift


@st.composite
def views_with_a_board_in_a_camera_plane(draw):
    """The degenerate views :func:`cube_views` leaves out: a board lies in the camera's plane
    ``X = 0`` or ``Y = 0``.  Returns ``(camera, world, axis)`` with ``axis`` 0 (the board images
    onto the column ``x' = 0``) or 1 (the row ``y' = 0``).

    The board ``P_w[a] = 0`` (a = 0 or 1) has normal ``n = e_a``; row ``axis`` of R is
    ``+-n``, the optical axis ``z`` (row 2) any unit vector perpendicular to ``n``, and the
    optical centre lies in the board's plane at 2-10 m from the cube's centre along ``-z``
    (up to 0.3 d sideways within the plane), so every point has depth > d - 866 mm > 0.
    """
    fx, fy, ox, oy = draw(intrinsics())
    a = draw(st.sampled_from([0, 1]))
    axis = draw(st.sampled_from([0, 1]))
    n = np.eye(3)[a] * draw(st.sampled_from([-1.0, 1.0]))
    e1, e2 = np.eye(3)[1 - a], np.eye(3)[2]                # an orthonormal basis of n's plane
    phi = draw(floats(-np.pi, np.pi))
    z = np.cos(phi) * e1 + np.sin(phi) * e2
    rows = [None, None, z]
    rows[axis] = n
    rows[1 - axis] = np.cross(n, z) if axis == 1 else np.cross(z, n)   # det R = +1
    R = np.vstack(rows)
    d = draw(floats(2000.0, 10000.0))
    side = draw(floats(-0.3, 0.3)) * d
    on_plane = CUBE_CENTRE.copy()
    on_plane[a] = 0.0
    C = on_plane - d * z + side * np.cross(n, z)          # sideways, still in the plane
    camera = ck.Camera(fx, fy, ox, oy, R, -R @ C)
    return camera, CUBE.points.copy(), axis


def parameter_deviations(estimate, truth):
    """Relative deviation of every parameter of ``estimate`` from ``truth``.

    fx, fy, ox, oy relative to their true values, ``R`` absolute (max entry), ``T`` relative to
    ``||T||``.
    """
    return {
        "fx": abs(estimate.fx - truth.fx) / truth.fx,
        "fy": abs(estimate.fy - truth.fy) / truth.fy,
        "ox": abs(estimate.ox - truth.ox) / abs(truth.ox),
        "oy": abs(estimate.oy - truth.oy) / abs(truth.oy),
        "R": float(np.abs(estimate.R - truth.R).max()),
        "T": float(np.linalg.norm(estimate.T - truth.T) / np.linalg.norm(truth.T)),
    }


def assert_recovers(estimate, truth, rtol=RTOL):
    """Assert that every parameter of ``estimate`` equals ``truth``'s to ``rtol``."""
    estimate = getattr(estimate, "camera", estimate)
    dev = parameter_deviations(estimate, truth)
    bad = {k: v for k, v in dev.items() if not v <= rtol}
    assert not bad, f"parameters off by more than {rtol:g}: {bad}\nestimate {estimate}\n" \
                    f"truth    {truth}"
    assert np.linalg.det(estimate.R) > 0
    assert estimate.fx > 0 and estimate.fy > 0


def analytic_vanishing_point(camera, direction):
    """``o - (f_x d_X/d_Z, f_y d_Y/d_Z)`` with ``(d_X, d_Y, d_Z) = R d`` (§2.5.1)."""
    dX, dY, dZ = camera.R @ np.asarray(direction, dtype=float)
    return camera.center - np.array([camera.fx * dX / dZ, camera.fy * dY / dZ])
