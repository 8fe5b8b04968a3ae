r"""Exercise checks of notebook 04, vanishing points and the orthocenter (§2.5, §2.6.2, Q1).

``check_vanishing_point(vanishing_point_student)``
    The common point ``(x, y)`` of the lines through K image segments, by least squares over all
    of them.  2 points.
``check_orthocenter(orthocenter_student)``
    The point where the three altitudes of a triangle meet.  2 points.
``check_center(center_with_aspect_student)``
    The image centre from three vanishing points under an assumed aspect ratio
    :math:`\alpha = f_x/f_y`: multiply ``y`` by α, take the orthocenter, divide its ``y`` by α.
    2 points.

Mix-ups that are named: a homogeneous ``(3,)`` answer for the ``(2,)`` point; ``(y, x)``; the
meeting point of only the first two lines (a hidden case has noise, where it is far off); the
centroid, the circumcentre or the incentre instead of the orthocenter; α applied the wrong
way round (``y`` divided by α, or ``x`` scaled instead), α ignored, or the result left in the
rescaled coordinates.
"""

from __future__ import annotations

import functools

import numpy as np

from ...chapter.target import calibration_cube
from ...chapter.vanishing import (
    image_center_from_vanishing_points,
    image_segments,
    orthocenter,
    refine_center_and_aspect_ratio,
    vanishing_point,
)
from ._core import Case, _as_array, _as_number, diagnose, grade, shown_pair
from .nb03 import _camera

__all__ = ["check_center", "check_orthocenter", "check_refinement", "check_vanishing_point"]

SEED = 40_404

POINT = "(x, y) in pixels"


def _near(actual, value, tol):
    value = np.asarray(value, dtype=float)
    a = np.asarray(actual, dtype=float)
    return a.shape == value.shape and bool(np.all(np.isfinite(a))) and \
        float(np.linalg.norm(a - value)) <= tol


def _point(actual, expected, name, tol):
    """``actual`` as a finite (2,) array, or a message (with a hint for the homogeneous form)."""
    expected = np.asarray(expected, dtype=float)
    try:
        arr = np.asarray(actual, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is not None and arr.shape == (3,) and np.all(np.isfinite(arr)):
        if arr[2] != 0 and _near(arr[:2] / arr[2], expected, tol):
            return None, (f"{name}: you returned the homogeneous vector (x̃, ỹ, w̃) of shape "
                          f"(3,); it is the right point, but return (x, y) = (x̃/w̃, ỹ/w̃), "
                          f"shape (2,)")
        return None, (f"{name}: expected shape (2,) — {POINT} — got (3,); if that is a "
                      f"homogeneous vector (x̃, ỹ, w̃), divide by w̃ and keep (x, y)")
    values, message = _as_array(actual, expected, name, POINT)
    return (None, message) if message else (values, None)


def _distance_message(name, got, expected):
    d = float(np.linalg.norm(got - expected))
    return (f"{name} is ({got[0]:.6g}, {got[1]:.6g}), expected ({expected[0]:.6g}, "
            f"{expected[1]:.6g}): {d:.3g} px away")


def _diagnose(got, tol, variants):
    return diagnose(got, variants, match=lambda a, v: _near(a, v, tol))


# -- exercise 1: a vanishing point from segments -------------------------------------------------


def _two_lines(segments):
    seg = np.asarray(segments, dtype=float)
    p = np.column_stack([seg[:2, 0], np.ones(2)])
    q = np.column_stack([seg[:2, 1], np.ones(2)])
    lines = np.cross(p, q)
    v = np.cross(lines[0], lines[1])
    return v[:2] / v[2]


def _lines(segments, unit=True):
    seg = np.asarray(segments, dtype=float)
    ones = np.ones((len(seg), 1))
    lines = np.cross(np.hstack([seg[:, 0], ones]), np.hstack([seg[:, 1], ones]))
    return lines / np.linalg.norm(lines[:, :2], axis=1, keepdims=True) if unit else lines


def _plain(segments):
    v = np.linalg.svd(_lines(segments))[2][-1]
    return v[:2] / v[2]


def _valid_answers(segments):
    """The least-squares point of all the unit lines, by the recipe (SVD in pixels), with
    Hartley's normalisation first (calibkit), or with the third coordinate fixed to 1: three
    correct ways that differ a little under noise."""
    return [vanishing_point(segments), _plain(segments), _inhomogeneous(segments)]


def _centred(segments, scale):
    """The recipe on points moved to their centroid and scaled: ``"rms"`` (RMS distance √2,
    calibkit's), ``"mean"`` (mean distance √2, Hartley's paper) or ``"none"``."""
    seg = np.asarray(segments, dtype=float)
    points = seg.reshape(-1, 2)
    c = points.mean(axis=0)
    d = np.linalg.norm(points - c, axis=1)
    k = {"rms": np.sqrt(2.0) / np.sqrt(np.mean(d**2)), "mean": np.sqrt(2.0) / np.mean(d),
         "none": 1.0}[scale]
    return _plain((seg - c) * k) / k + c


def _centred_band(segments):
    """Centred-and-scaled forms and the band around them that counts as one of them.

    Any centring on the centroid and scaling to an O(1) size is what the prompt means by
    "centred and scaled"; those forms lie within ~1 px of each other (the SVD's weighting of
    the third coordinate changes a little with the scale), while a slip (lines not unit, two
    lines only) moves the point by several px or more.  The band is three times the largest
    distance among the three forms."""
    forms = [_centred(segments, scale) for scale in ("rms", "mean", "none")]
    width = max(float(np.linalg.norm(a - b)) for a in forms for b in forms)
    return forms, 3.0 * width


def _unnormalised(segments):
    v = np.linalg.svd(_lines(segments, unit=False))[2][-1]
    return v[:2] / v[2]


def _inhomogeneous(segments):
    lines = _lines(segments)
    return np.linalg.lstsq(lines[:, :2], -lines[:, 2], rcond=None)[0]


def _check_vp(actual, expected, *, segments, tol):
    valid = _valid_answers(segments)
    for answer in valid:                  # the homogeneous-form hint for any of the valid ones
        got, message = _point(actual, answer, "vanishing point", tol)
        if message and "it is the right point" in message:
            return message
    if message:
        return message
    if any(_near(got, answer, tol) for answer in valid):
        return None
    forms, band = _centred_band(segments)
    if any(_near(got, answer, tol + band) for answer in forms):
        return None
    if any(_near(got, answer[::-1], tol) for answer in valid):
        return "x and y are swapped: return (x, y), the column coordinate first"
    expected = min(valid, key=lambda answer: float(np.linalg.norm(got - answer)))
    hint = _diagnose(got, tol, [
        ("that is where the first two lines meet; with noise every pair of lines meets "
         "somewhere else. Use all the segments: stack one homogeneous line per segment and "
         "take the SVD's least-squares solution (§2.2.4)", lambda: _two_lines(segments)),
        ("the lines are not normalised: scale each l_k so that (l_k1, l_k2) has unit length, "
         "then l_k . x is the distance of x from the line and every segment counts alike",
         lambda: _unnormalised(segments)),
        ("you scaled the whole 3-vector l_k to unit length; scale it so that (l_k1, l_k2) has "
         "unit length: then l_k . x is the distance of x from the line",
         lambda: _dehomogenised(_svd_rows(_unit3(segments))[-1])),
        ("that comes from the last *column* of V^T; the singular vectors are its rows: take "
         "Vt[-1]", lambda: _dehomogenised(np.linalg.svd(_lines(segments))[2][:, -1])),
        ("that comes from the first row of V^T, the *largest* singular value; the "
         "least-squares point belongs to the smallest, the last row",
         lambda: _dehomogenised(_svd_rows(_lines(segments))[0])),
        ("that is the mean of the pairwise intersections of the lines; a pair of nearly "
         "parallel lines meets far away and pulls the mean off. The least-squares point of "
         "all the lines is the SVD's solution (§2.2.4)", lambda: _pairwise_mean(segments)),
    ])
    return hint or _distance_message("vanishing point", got, expected)


def _svd_rows(lines):
    return np.linalg.svd(lines)[2]


def _unit3(segments):
    lines = _lines(segments, unit=False)
    return lines / np.linalg.norm(lines, axis=1, keepdims=True)


def _dehomogenised(v):
    return v[:2] / v[2]


def _pairwise_mean(segments):
    L = _lines(segments)
    points = [_dehomogenised(np.cross(L[i], L[j])) for i in range(len(L))
              for j in range(i + 1, len(L))]
    return np.mean(points, axis=0)


def _vp_cases():
    rng = np.random.default_rng(SEED)
    cube = calibration_cube()
    cases = []

    def add(label, cam, family, noise, hidden=False):
        seg = image_segments(cam, cube.segments[family])
        # every other segment cut to a fifth of its length (a detector finds pieces of edges):
        # the same lines, but lines left unnormalised would weigh them differently
        short = seg[::2]
        seg[::2] = np.stack([short[:, 0], short[:, 0] + 0.2 * (short[:, 1] - short[:, 0])], 1)
        seg = seg + noise * rng.standard_normal(seg.shape)
        expected = vanishing_point(seg)
        spread = float(np.linalg.norm(expected - seg.reshape(-1, 2).mean(axis=0)))
        # the recipe is fixed (unit lines, SVD), so one answer: a tight tolerance
        tol = 1e-6 * max(spread, 1.0)
        cases.append(Case(label, (seg,), expected=expected, hidden=hidden,
                          check=functools.partial(_check_vp, segments=seg, tol=tol)))

    # every case is noisy: on exact segments any pair of lines, weighted or not, meets at the
    # vanishing point and a wrong recipe would pass
    add("the 6 X-segments of a camera 4.7 m away, 0.3 px noise",
        _camera(4700, 26, 48, 1000, 0.9, (300, 250)), 0, 0.3)
    add("12 vertical (Z) segments, 0.5 px noise", _camera(4200, 35, 37, 1150, 0.8, (320, 240)),
        2, 0.5)
    add("6 Y-segments, 0.2 px noise", _camera(5000, 30, 55, 900, 1.2, (256, 256)), 1, 0.2)
    add("hidden: 0.5 px noise on the end points of 12 segments",
        _camera(4700, 26, 48, 1000, 0.9, (300, 250)), 2, 0.5, hidden=True)
    add("hidden: a vanishing point about 25 000 px away (tilt 3 deg), 0.1 px noise",
        _camera(4400, 3, 42, 1000, 0.75, (256, 256)), 2, 0.1, hidden=True)
    return cases


def check_vanishing_point(student, hidden=False):
    """Grade ``student(segments) -> (2,)``, the least-squares vanishing point.  2 points."""
    return grade("A vanishing point from image segments (§2.5.1)", student, _vp_cases(), 2,
                 reference=vanishing_point,
                 hidden=hidden)


# -- exercise 2: the orthocenter -----------------------------------------------------------------


def _centroid(V):
    return V.mean(axis=0)


def _circumcenter(V):
    a, b, c = V
    # |x - a|^2 = |x - b|^2 = |x - c|^2: two linear equations
    M = 2 * np.array([b - a, c - a])
    rhs = np.array([b @ b - a @ a, c @ c - a @ a])
    return np.linalg.solve(M, rhs)


def _incenter(V):
    a, b, c = V
    la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)
    return (la * a + lb * b + lc * c) / (la + lb + lc)


def _triangle_variants(V, expected):
    return [
        ("that is the centroid, the mean of the three vertices (where the medians meet). The "
         "orthocenter is where the altitudes meet: the lines through each vertex perpendicular "
         "to the opposite side", lambda: _centroid(V)),
        ("that is the circumcentre, where the perpendicular bisectors of the sides meet (the "
         "point equally far from the three vertices). The orthocenter is where the altitudes "
         "meet: through each vertex, perpendicular to the opposite side",
         lambda: _circumcenter(V)),
        ("that is the incentre, where the angle bisectors meet. The orthocenter is where the "
         "altitudes meet: through each vertex, perpendicular to the opposite side",
         lambda: _incenter(V)),
        ("x and y are swapped: return (x, y)", expected[::-1]),
    ] + [(f"that is vertex v{i + 1}; the orthocenter is a vertex only for a right triangle",
          V[i]) for i in range(3)] + [
        ("the right-hand side has the wrong sign: the altitude through v1 is "
         "(v2 - v3) · h = (v2 - v3) · v1", -np.asarray(expected)),
        ("the 2 x 2 matrix is transposed: each *row* is a side direction, (v2 - v3) and "
         "(v1 - v3), one altitude equation per row", lambda: _transposed_system(V)),
    ]


def _transposed_system(V):
    v1, v2, v3 = np.asarray(V, dtype=float)
    A = np.array([v2 - v3, v1 - v3])
    b = np.array([v1 @ (v2 - v3), v2 @ (v1 - v3)])
    return np.linalg.solve(A.T, b)


def _check_orthocenter(actual, expected, *, vertices, tol):
    got, message = _point(actual, expected, "orthocenter", tol)
    if message:
        return message
    if _near(got, expected, tol):
        return None
    hint = _diagnose(got, tol, _triangle_variants(vertices, expected))
    return hint or _distance_message("orthocenter", got, expected)


def _orthocenter_cases():
    rng = np.random.default_rng(SEED + 1)
    cube = calibration_cube()
    cases = []

    def add(label, V, hidden=False):
        V = np.asarray(V, dtype=float)
        expected = orthocenter(*V)
        size = float(np.ptp(V, axis=0).max())
        tol = 1e-7 * size
        cases.append(Case(label, tuple(V), expected=expected, hidden=hidden,
                          check=functools.partial(_check_orthocenter, vertices=V, tol=tol)))

    cam = _camera(4600, 32, 44, 1100, 1.0, (300, 240))
    add("the vanishing triangle of a camera with square pixels",
        [vanishing_point(image_segments(cam, s)) for s in cube.segments])
    add("an obtuse triangle: the orthocenter lies outside it", [[0, 0], [10, 0], [3, 1]])
    add("a scalene acute triangle", [[1.0, 2.0], [9.0, 1.0], [4.0, 7.0]])
    cam = _camera(4400, 4, 50, 950, 1.0, (300, 240))
    add("hidden: a vanishing point about 14 000 px away",
        [vanishing_point(image_segments(cam, s)) for s in cube.segments], hidden=True)
    add("hidden: a random triangle", rng.uniform(-500, 500, (3, 2)), hidden=True)
    return cases


def check_orthocenter(student, hidden=False):
    """Grade ``student(v1, v2, v3) -> (2,)``, the orthocenter of the triangle.  2 points."""
    return grade("The orthocenter of a triangle (§2.5.2)", student, _orthocenter_cases(), 2,
                 hidden=hidden, reference=(orthocenter, image_center_from_vanishing_points))


# -- exercise 3: the centre under an assumed aspect ratio ----------------------------------------


def _check_center(actual, expected, *, vertices, aspect_ratio, tol):
    got, message = _point(actual, expected, "image centre", tol)
    if message:
        return message
    if _near(got, expected, tol):
        return None
    a = float(aspect_ratio)
    V = np.asarray(vertices, dtype=float)
    s = np.array([1.0, a])
    hint = _diagnose(got, tol, [
        ("α is applied the wrong way round: you divided y by α (or scaled x instead of y). "
         "With α = f_x/f_y, multiplying y by α gives both axes the focal length f_x (square "
         "pixels); take the orthocenter there, then divide its y by α",
         lambda: image_center_from_vanishing_points(*V, aspect_ratio=1.0 / a)),
        ("you ignored the aspect ratio: that is the orthocenter of the pixel triangle. Multiply "
         "the y coordinates by α first, then divide the orthocenter's y by α",
         lambda: orthocenter(*V)),
        ("your centre is still in the rescaled coordinates (x, α y): divide its y by α to come "
         "back to pixels", lambda: orthocenter(*(V * s))),
        ("α is applied the wrong way round (you divided y by α), and the result is left in "
         "those coordinates. Multiply y by α, take the orthocenter, divide its y by α",
         lambda: orthocenter(*(V / s))),
        ("x and y are swapped: return (o_x, o_y)", expected[::-1]),
    ])
    return hint or _distance_message("image centre", got, expected)


def _center_cases():
    cube = calibration_cube()
    cases = []

    def add(label, cam, assumed=None, hidden=False):
        V = np.array([vanishing_point(image_segments(cam, s)) for s in cube.segments])
        a = cam.aspect_ratio if assumed is None else float(assumed)
        expected = image_center_from_vanishing_points(*V, aspect_ratio=a)
        tol = 1e-7 * float(np.ptp(V, axis=0).max())
        cases.append(Case(label, (*V, a), expected=expected, hidden=hidden,
                          check=functools.partial(_check_center, vertices=V, aspect_ratio=a,
                                                  tol=tol)))

    add("α = 0.80, the true value", _camera(4500, 30, 46, 1000, 0.8, (300, 230)))
    add("α = 1.30, the true value", _camera(4900, 25, 38, 900, 1.3, (330, 260)))
    add("α = 0.65, centre (256, 290)", _camera(4100, 36, 52, 1200, 0.65, (256, 290)))
    add("hidden: an assumed α = 1.10 that is wrong (the camera has 0.85)",
        _camera(4600, 28, 41, 1050, 0.85, (280, 250)), assumed=1.1, hidden=True)
    add("hidden: α = 0.70, vanishing points far away (tilt 5 deg)",
        _camera(4300, 5, 44, 980, 0.7, (310, 240)), hidden=True)
    return cases


def check_center(student, hidden=False):
    """Grade ``student(v1, v2, v3, aspect_ratio) -> (2,)``, the image centre.  2 points."""
    return grade("The image centre under an assumed aspect ratio (Figure 6)", student,
                 _center_cases(), 2, hidden=hidden, reference=image_center_from_vanishing_points)


# -- exercise 4: the centre/aspect-ratio iteration (§2.6.2) ---------------------------------------


def _rounds(world, image, V, start, n):
    """``[(centre, α)]`` after 1, 2, ... n rounds of §2.6.2 from ``start``."""
    from ...chapter.direct import calibrate_direct

    a, out = start, []
    for _ in range(n):
        centre = image_center_from_vanishing_points(*V, aspect_ratio=a)
        a = calibrate_direct(world, image, centre).camera.aspect_ratio
        out.append((np.asarray(centre), a))
    return out


def _refinement_variants(world, image, V, start):
    """Answers of typical mistakes: one round, α never updated, α upside down."""
    from ...chapter.direct import calibrate_direct

    def one_round():
        centre = image_center_from_vanishing_points(*V, aspect_ratio=start)
        a = calibrate_direct(world, image, centre).camera.aspect_ratio
        return image_center_from_vanishing_points(*V, aspect_ratio=a), a

    def upside_down():
        a = start
        for _ in range(30):
            centre = image_center_from_vanishing_points(*V, aspect_ratio=a)
            a = 1.0 / calibrate_direct(world, image, centre).camera.aspect_ratio
        return image_center_from_vanishing_points(*V, aspect_ratio=a), a

    return [
        ("that is the centre after one round: repeat the two steps until neither the centre nor "
         "α changes any more (§2.6.2)", one_round),
        ("α was never updated: that is the orthocenter for the starting α. Each round takes the "
         "α that the direct method returns at the current centre", lambda: (
             image_center_from_vanishing_points(*V, aspect_ratio=start), start)),
        ("α is upside down: the direct method's α is f_x/f_y (camera.aspect_ratio), not f_y/f_x",
         upside_down),
    ]


def _check_refinement(actual, expected, *, args, tol):
    what = "the pair (center, alpha)"
    if actual is None:
        return f"returned None; return {what}"
    if isinstance(actual, dict | str) or not hasattr(actual, "__len__") or len(actual) != 2:
        return f"return {what}: the centre (o_x, o_y) and the aspect ratio"
    centre, message = _point(actual[0], expected[0], "centre", tol)
    if message:
        return message
    alpha, message = _as_number(actual[1], "α")
    if message:
        return message
    if _near(centre, expected[0], tol) and abs(alpha - expected[1]) <= 1e-6 * expected[1]:
        return None
    world, image, V, start = args
    for text, variant in _refinement_variants(world, image, V, start):
        try:
            c, a = variant()
        except Exception:
            continue
        if _near(centre, c, 10 * tol) and abs(alpha - a) <= 1e-5 * abs(a):
            return text
    rounds = _rounds(world, image, V, start, 12)
    for k in range(len(rounds)):
        (c, a) = rounds[k]
        c_prev, a_prev = rounds[k - 1] if k else (None, start)
        if (_near(centre, c, 10 * tol) and (abs(alpha - a) <= 1e-5 * abs(a)
                                            or abs(alpha - a_prev) <= 1e-5 * abs(a))):
            after = f"{k + 1} rounds" if k else "one round"
            moved = "" if c_prev is None else (
                f": the centre still moved by "
                f"{float(np.linalg.norm(np.asarray(c) - np.asarray(c_prev))):.2g} px in the last")
            return (f"that is where the iteration is after {after}, and it has not settled"
                    f"{moved}. Repeat the two steps until neither the centre nor α changes any "
                    f"more (to ~1e-6, §2.6.2)")
    wrong = []
    if not _near(centre, expected[0], tol):
        wrong.append(f"the centre is ({centre[0]:.3f}, {centre[1]:.3f}) px, "
                     f"{np.linalg.norm(centre - expected[0]):.3g} px from where the iteration "
                     f"settles, ({expected[0][0]:.3f}, {expected[0][1]:.3f}) px")
    if abs(alpha - expected[1]) > 1e-6 * expected[1]:
        got, want = shown_pair(alpha, expected[1])
        wrong.append(f"α is {got} instead of {want} (off by {alpha - expected[1]:+.2g})")
    return "; ".join(wrong)


def _refinement_cases():
    from ...chapter.camera import chapter_camera

    rng = np.random.default_rng(SEED + 4)
    cube = calibration_cube()
    cases = []

    def add(label, cam, start, noise=0.0, hidden=False):
        image = cam.project(cube.points) + noise * rng.standard_normal((len(cube.points), 2))
        V = np.array([vanishing_point(image_segments(cam, s)
                                      + noise * rng.standard_normal((len(s), 2, 2)))
                      for s in cube.segments])
        result = refine_center_and_aspect_ratio(cube.points, image, V, start)
        args = (np.array(cube.points), image, V, float(start))
        cases.append(Case(label, args, expected=(np.array(result.center),
                                                 float(result.aspect_ratio)),
                          hidden=hidden,
                          check=functools.partial(_check_refinement, args=args, tol=1e-3)))

    add("the chapter's camera, principal point (268, 249), exact data, start α = 1",
        chapter_camera(center=(268.0, 249.0)), 1.0)
    add("0.5 px noise on points and segments, α = 1.2, start α = 1",
        _camera(4500, 30, 46, 1000, 1.2, (300, 240)), 1.0, noise=0.5)
    add("exact data, α = 0.6, start from a data sheet's α = 0.65",
        _camera(4800, 25, 38, 1200, 0.6, (280, 260)), 0.65)
    add("hidden: 0.3 px noise, α = 0.85, start α = 1",
        _camera(4300, 34, 50, 950, 0.85, (250, 270)), 1.0, noise=0.3, hidden=True)
    add("hidden: exact data, α = 1.3, start α = 0.9",
        _camera(5000, 28, 42, 1100, 1.3, (320, 230)), 0.9, hidden=True)
    return cases


def check_refinement(student, hidden=False):
    """Grade ``student(world, image, vanishing_points, aspect_ratio) -> (center, alpha)``.

    The §2.6.2 iteration, compared with where :func:`calibkit.refine_center_and_aspect_ratio`
    settles.  3 points.
    """
    return grade("Centre and aspect ratio, alternated (§2.6.2)", student, _refinement_cases(), 3,
                 hidden=hidden, reference=refine_center_and_aspect_ratio)
