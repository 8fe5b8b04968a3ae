"""Exercise checks of notebook 09, from pixels to control points (§1.1).

``check_parabola_peak(parabola_peak_student)``
    The sub-pixel peak of three samples: the vertex of the parabola through ``(-1, f_-)``,
    ``(0, f_0)``, ``(1, f_+)``, as an offset from the middle sample.
``check_match(match_student)``
    Pair predicted control points with detected corners: the unambiguous nearest neighbours
    within a radius, as :func:`calibkit.beyond.features.match_nearest`.

Each check builds seeded cases the notebook does not show, compares with calibkit's own
implementation (:func:`calibkit.beyond.features.parabola_peak`,
:func:`calibkit.beyond.features.match_nearest`),
prints feedback and returns the points earned.  Answers that are right in another convention are
named: a flipped sign (moving towards the smaller neighbour), a missing factor 2, a position
counted from the first sample instead of an offset from the middle one; pairs written as
(detection, control point), ambiguous or shared detections paired anyway, pairs beyond the
radius.
"""

from __future__ import annotations

import functools

import numpy as np

from ...beyond.features import match_nearest, parabola_peak
from ._core import Case, _as_number, grade

__all__ = ["check_match", "check_parabola_peak"]

SEED = 20_909  # different from every seed the notebooks use


# -- exercise 1: a sub-pixel peak from three samples --------------------------------------------


def _check_peak(actual, expected, *, samples):
    expected = float(expected) + 0.0                  # never print "-0"
    try:
        nan = bool(np.isnan(float(np.asarray(actual).reshape(()))))
    except (TypeError, ValueError):
        nan = False
    if nan:
        if samples[0] - 2 * samples[1] + samples[2] == 0:
            line = "" if samples[0] == samples[1] == samples[2] else (
                " (three samples on a sloped line have no curvature either, not only three "
                "equal ones)")
            return (f"offset is not a number (NaN) for samples {samples}: with no curvature the "
                    f"denominator f_minus - 2 f_zero + f_plus is 0; return 0.0 then{line}")
        return f"offset is not a number (NaN) for samples {samples}; expected {expected:.6g}"
    value, message = _as_number(actual, "offset")
    if message:
        return message
    value += 0.0
    if np.isclose(value, expected, rtol=1e-6, atol=1e-9):
        return None
    found = f"offset is {value:.6g}, expected {expected:.6g} for samples {samples}"
    if expected != 0 and np.isclose(value, -expected, rtol=1e-6, atol=1e-9):
        return (f"{found}: the sign is flipped: the peak lies towards the *larger* neighbour, "
                f"delta = (f_minus - f_plus) / (2 (f_minus - 2 f_zero + f_plus))")
    if expected != 0 and np.isclose(value, 2 * expected, rtol=1e-6, atol=1e-9):
        return f"{found}: twice the right value: the denominator has a factor 2"
    if expected != 0 and np.isclose(value, expected / 2, rtol=1e-6, atol=1e-9):
        return f"{found}: half the right value: the denominator is 2 (f_minus - 2 f_zero + f_plus)"
    if np.isclose(value, 1 + expected, rtol=1e-6, atol=1e-9):
        return (f"{found}: you returned the position counted from the first sample (1 + delta); "
                f"return the offset from the middle sample")
    if not np.isfinite(expected) or (samples[0] == samples[1] == samples[2] and value != 0):
        return f"{found}: three equal samples have no curvature: return 0.0"
    return found


def _peak_cases():
    rng = np.random.default_rng(SEED)
    cases = []

    def add(label, samples, hidden=False):
        samples = tuple(float(s) for s in samples)
        cases.append(Case(label, samples, expected=float(parabola_peak(*samples)),
                          check=functools.partial(_check_peak, samples=samples), hidden=hidden))

    def parabola(vertex, curvature, top, x):
        return top - curvature * (x - vertex) ** 2

    x = np.array([-1.0, 0.0, 1.0])
    add("a parabola with its vertex at +0.3", parabola(0.3, 2.0, 10.0, x))
    add("a parabola with its vertex at -0.45", parabola(-0.45, 0.5, 3.0, x))
    add("a nearly symmetric peak (vertex at +0.02)", parabola(0.02, 1.0, 1.0, x))
    sig, mu = 1.1, rng.uniform(-0.4, 0.4)
    add("samples of a Gaussian (not a parabola)", 200.0 * np.exp(-(x - mu) ** 2 / (2 * sig**2)))
    add("three equal samples (no curvature)", (5.0, 5.0, 5.0))
    add("three samples on a sloped line (no curvature either)", (1.0, 2.0, 3.0))
    add("hidden: a negative peak value, vertex at +0.123", parabola(0.123, 3.0, -7.0, x),
        hidden=True)
    add("hidden: a gradient profile across an edge", 40.0 * np.exp(-(x + 0.31) ** 2 / 2.0),
        hidden=True)
    add("hidden: three equal negative samples", (-3.0, -3.0, -3.0), hidden=True)
    for k, line in enumerate([(4.0, 2.5, 1.0), (-2.0, 0.0, 2.0), (10.0, 12.0, 14.0)]):
        add(f"hidden: samples on a line ({k + 1})", line, hidden=True)
    return cases


def check_parabola_peak(student, hidden=False):
    """Grade ``student(f_minus, f_zero, f_plus) -> float`` (the parabola's vertex).  2 points."""
    return grade("Sub-pixel peak from three samples", student, _peak_cases(), 2, hidden=hidden,
                 reference=parabola_peak)


# -- exercise 2: matching detections to control points ------------------------------------------


def _as_pairs(actual):
    """The student's pairs as a set of (int, int), or a message saying why they are not."""
    if actual is None:
        return None, "pairs: returned None; did you forget to return them?"
    try:
        arr = np.asarray(actual)
    except Exception:
        return None, f"pairs: returned a {type(actual).__name__}; expected an array of shape (P, 2)"
    strict = isinstance(actual, np.ndarray)      # a list of pairs is read as one
    if arr.size == 0:
        if strict and arr.shape != (0, 2):
            return None, (f"pairs: nothing matches here, and the empty result must still have "
                          f"shape (0, 2) (one row per pair, two columns); got {arr.shape}: "
                          f"np.empty((0, 2), dtype=int)")
        return set(), None
    if arr.dtype.kind not in "biuf":
        return None, (f"pairs: returned a {type(actual).__name__} of {arr.dtype}; expected an "
                      f"integer array of shape (P, 2)")
    if arr.ndim != 2 or arr.shape[1] != 2:
        hint = "; did you forget to transpose?" if arr.ndim == 2 and arr.shape[0] == 2 else ""
        return None, (f"pairs: expected shape (P, 2) — one row (control point index, detection "
                      f"index) per pair — got {arr.shape}{hint}")
    if strict and arr.dtype.kind not in "iu":
        return None, (f"pairs: indices must be an integer array (the docstring: ndarray of "
                      f"int); got dtype {arr.dtype}: use dtype=int")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            return None, "pairs: indices must be whole numbers (integer array)"
    return {(int(a), int(b)) for a, b in arr}, None


def _reason_extra(i, j, within):
    n_ctrl, n_det = within.shape
    if not (0 <= i < n_ctrl and 0 <= j < n_det):
        return f"({i}, {j}) is not a valid (control point, detection) pair of indices"
    if not within[i, j]:
        return f"({i}, {j}): detection {j} is farther than the radius from control point {i}"
    cands = np.nonzero(within[i])[0]
    if len(cands) > 1:
        return (f"({i}, {j}): control point {i} has {len(cands)} detections within the radius "
                f"({', '.join(map(str, cands))}): ambiguous, leave it out")
    sharers = [int(k) for k in np.nonzero(within[:, j])[0]
               if k != i and np.count_nonzero(within[k]) == 1]
    if sharers:
        return (f"({i}, {j}): detection {j} is also the only candidate of control point "
                f"{sharers[0]}: a detection may serve one control point only, leave both out")
    return f"({i}, {j}) should not be there"


def _reason_missing(i, j, within, dist, radius):
    text = (f"({i}, {j}) is missing: detection {j} is the only one within the radius of control "
            f"point {i}")
    if dist[i, j] == radius:
        return (f"{text}; it lies exactly at the radius ({dist[i, j]:g} px), and 'within the "
                f"radius' includes the radius: compare with <=, not <")
    others = [int(k) for k in np.nonzero(within[:, j])[0] if k != i]
    if others:
        k = others[0]
        return (f"{text}; it is also within the radius of control point {k}, but {k} has "
                f"{np.count_nonzero(within[k])} candidates (ambiguous, left out), so detection "
                f"{j} is not shared by two points that each have it as their only one: keep "
                f"({i}, {j})")
    return text


def _check_match(actual, expected, *, predicted, detections, radius):
    got, message = _as_pairs(actual)
    if message:
        return message
    want = {(int(a), int(b)) for a, b in expected}
    if got == want:
        return None
    if want and {(b, a) for a, b in got} == want:
        return ("pairs: the columns are swapped: each row must be (control point index, "
                "detection index)")
    dist = np.hypot(*(np.asarray(predicted)[:, None, :] - np.asarray(detections)[None]
                      ).transpose(2, 0, 1))
    within = dist <= radius
    problems = [_reason_extra(i, j, within) for i, j in sorted(got - want)]
    problems += [_reason_missing(i, j, within, dist, radius) for i, j in sorted(want - got)]
    shown = "; ".join(problems[:3]) + ("; ..." if len(problems) > 3 else "")
    return f"{len(got & want)} of {len(want)} pairs right, {len(got - want)} wrong: {shown}"


def _match_cases():
    rng = np.random.default_rng(SEED + 1)
    cases = []

    def add(label, predicted, detections, radius, hidden=False):
        predicted, detections = np.asarray(predicted, float), np.asarray(detections, float)
        expected = match_nearest(predicted, detections, radius).matched
        cases.append(Case(label, (predicted, detections, float(radius)), expected=expected,
                          check=functools.partial(_check_match, predicted=predicted,
                                                  detections=detections, radius=radius),
                          hidden=hidden))

    grid = np.array([[x, y] for y in (100.0, 140.0) for x in (50.0, 90.0, 130.0)])
    pair = np.array([[300.0, 300.0], [306.0, 300.0]])     # two control points 6 px apart
    perm = rng.permutation(6)
    dets = grid[perm] + rng.normal(0, 1.0, (6, 2))
    clutter = np.array([[300.0, 20.0], [10.0, 400.0]])
    extra = grid[perm[0]] + [3.0, -2.0]                   # a second detection near one point
    between = [[303.0, 300.5]]                            # the only detection of both of `pair`
    add("6 shuffled detections, 2 far-off clutter points, one control point with two "
        "detections (ambiguous) and one detection shared by two control points",
        np.vstack([grid, pair]), np.vstack([dets, clutter, extra, between]), 5.0)
    add("one corner not detected, and one detection between two control points (shared)",
        np.vstack([grid, pair]), np.vstack([np.delete(dets, 2, axis=0), between]), 5.0)
    add("clutter, a shared detection and an ambiguous control point together",
        np.vstack([pair, grid]), np.vstack([clutter, between, dets, extra]), 5.0)
    add("clutter, one clean detection, two detections near one control point and one "
        "between two others", np.vstack([grid, pair]),
        np.vstack([clutter, grid[3] + [2.0, 1.0], grid[3] + [-1.5, 2.0], between,
                   grid[1] + [0.5, -1.0]]), 5.0)
    # detections exactly at the radius (3-4-5 offsets from integer positions: the distance is
    # exactly 5.0 in floating point): "within the radius" includes it
    corners = np.array([[40.0, 40.0], [120.0, 40.0], [200.0, 40.0], [40.0, 120.0]])
    at_radius = (corners + [[3.0, 4.0], [-4.0, 3.0], [0.0, -5.0], [1.0, 1.0]])[[2, 0, 3, 1]]
    at_radius = np.vstack([[[500.0, 500.0]], at_radius])   # clutter first: no index is its own
    # and, as in every visible case, a shared detection and an ambiguous control point
    corners = np.vstack([corners, pair])
    at_radius = np.vstack([at_radius, between, [[42.0, 119.0]]])
    add("three detections exactly at the radius (5 px), a shared one, an ambiguous point",
        corners, at_radius, 5.0)
    # a detection that is one control point's only candidate and also lies within the radius of
    # a neighbour that has two candidates (ambiguous): the first keeps it
    near = np.array([[300.0, 200.0], [308.0, 200.0], [60.0, 300.0]])
    shared_dets = np.array([[61.0, 301.0], [520.0, 80.0], [311.0, 199.0], [304.0, 200.5]])
    add("a detection that is one point's only candidate and one of an ambiguous neighbour's two",
        near, shared_dets, 5.0)
    for k, shift in enumerate([(17.0, 0.0), (0.0, 23.0), (-31.0, 11.0), (44.0, -13.0),
                               (-9.0, 37.0)]):
        add(f"hidden: detections at the radius again ({k + 1})", corners + shift,
            at_radius + shift, 5.0, hidden=True)
        flip = np.array([[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [1.0, 1.0]][k])
        add(f"hidden: an only candidate shared with an ambiguous neighbour ({k + 1})",
            near * flip + [600.0 * (flip[0] < 0), 600.0 * (flip[1] < 0) + 90.0 * k],
            shared_dets * flip + [600.0 * (flip[0] < 0), 600.0 * (flip[1] < 0) + 90.0 * k], 5.0,
            hidden=True)
    add("nothing within the radius: no pairs", corners[:3], corners[:3] + [9.0, 0.0], 5.0)
    for k, offset in enumerate([(0.0, 6.0), (-7.0, 3.0), (40.0, 40.0), (5.5, 0.0),
                                (-3.0, -4.5)]):
        add(f"hidden: no detection within the radius ({k + 1})", corners[:4],
            corners[:4] + offset, 5.0, hidden=True)
    pts = rng.uniform(0, 500, (30, 2))
    noisy = np.vstack([pts[rng.permutation(30)[:26]] + rng.normal(0, 1.5, (26, 2)),
                       rng.uniform(0, 500, (10, 2)), pts[:2] + [3.0, -3.0]])
    add("hidden: 30 random control points, 26 detections, 10 clutter points and two "
        "ambiguous points", pts, noisy, 6.0, hidden=True)
    twins = np.vstack([pts[:5], pts[:5] + [7.0, 0.0]])
    twins = np.vstack([twins, pts[10:12]])
    add("hidden: five pairs of control points 7 px apart, one detection between each, and two "
        "clean detections", twins,
        np.vstack([pts[:5] + [3.5, 0.4], rng.uniform(600, 900, (4, 2)), pts[10:12] + 0.7]), 5.0,
        hidden=True)
    return cases


def check_match(student, hidden=False):
    """Grade ``student(predicted, detections, radius) -> (P, 2)`` pairs.  3 points."""
    return grade("Match detections to control points", student, _match_cases(), 3,
                 hidden=hidden, reference=match_nearest)
