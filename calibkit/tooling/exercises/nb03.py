r"""Exercise checks of notebook 03, the direct method's parameters (§2.4).

``check_scale(scale_and_aspect_ratio_student)``
    From the solution ``v`` of :math:`A v = 0`, the scale :math:`|\gamma|` (eq. 22) and the
    aspect ratio :math:`\alpha` (eq. 24), returned as the pair ``(gamma_abs, alpha)``.  2 points.
``check_sign(sign_of_scale_student)``
    The sign ``s`` of §2.4.3 from ``sR_1`` and ``sT_x``, by a vote of all points.  2 points.
``check_tz_fx(solve_tz_fx_student)``
    :math:`T_z` and :math:`f_x` by least squares (eq. 28-29), returned as ``(Tz, fx)``.
    2 points.

Mix-ups that are named: ``1/α`` for ``α``; the pair in the wrong order; the fourth or eighth
entry of ``v`` (a translation) counted into a row norm; a missing square root; a sign test that
asks for the *same* sign of ``X`` and ``x'`` (it is the opposite, eq. 26); a vote from the first
point alone (a hidden case with noise makes that point vote wrongly); ``(fx, Tz)`` for
``(Tz, fx)``; OpenCV's ``+f`` (which flips ``f_x``); a flipped right-hand side; pixel
coordinates not centred; only two points instead of least squares.
"""

from __future__ import annotations

import functools

import numpy as np

from ...chapter.camera import chapter_camera
from ...chapter.direct import (
    calibrate_direct,
    direct_system,
    rows_up_to_sign,
    scale_and_aspect_ratio,
    sign_of_scale,
    solve_tz_fx,
)
from ...chapter.svd import solve_homogeneous
from ...chapter.target import calibration_cube
from ._core import Case, _as_items, _as_number, _as_numbers, check_scalar, grade

__all__ = ["check_scale", "check_sign", "check_tz_fx", "check_calibrate_direct"]

SEED = 30_303

#: Relative tolerance of the numerical checks (the data are exact or the method is fixed).
RTOL = 1e-6


def _close(a, b, rtol=RTOL):
    return bool(np.isclose(a, b, rtol=rtol, atol=1e-12 * max(1.0, abs(b))))


def _camera(distance, tilt, azimuth, fx, alpha, center, target=(500.0, 500.0, 450.0)):
    """The chapter's camera moved and given other intrinsic parameters."""
    cam = chapter_camera(distance=distance, tilt=tilt, azimuth=azimuth, target=target)
    return cam.replace(fx=fx, fy=fx / alpha, ox=center[0], oy=center[1])


def _pair(actual, names):
    """``actual`` as two finite floats, or a message saying why it is not such a pair."""
    what = f"the pair ({names[0]}, {names[1]})"
    if actual is None:
        return None, f"returned None; return {what}"
    if isinstance(actual, dict | str | bytes):
        return None, f"returned a {type(actual).__name__}; return {what} as a tuple"
    try:
        values = list(actual)
    except TypeError:
        return None, f"returned a single {type(actual).__name__}; return {what}"
    if len(values) != 2:
        return None, f"returned {len(values)} values; return {what}, two numbers"
    numbers, message = _as_numbers(values, names)
    return (None, message) if message else (tuple(numbers), None)


def _first_match(got, variants):
    """The message of the first ``(message, values)`` whose values all equal ``got``."""
    for message, values in variants:
        if all(_close(g, v) for g, v in zip(got, values, strict=True)):
            return message
    return None


# -- exercise 1: |gamma| and alpha (eq. 22-24) ----------------------------------------------------


def _check_scale(actual, expected, *, v):
    got, message = _pair(actual, ("|γ|", "α"))
    if message:
        return message
    g, a = expected
    if _close(got[0], g) and _close(got[1], a):
        return None
    n123, n567 = np.linalg.norm(v[:3]), np.linalg.norm(v[4:7])
    n1234, n5678 = np.linalg.norm(v[:4]), np.linalg.norm(v[4:8])
    variants = [
        ("the pair is in the wrong order: return (|γ|, α), the scale first", (a, g)),
        ("α is upside down: you returned 1/α = ‖(v5, v6, v7)‖⁻¹ ‖(v1, v2, v3)‖ = f_y/f_x. "
         "Since (v5, v6, v7) = γα R1 and (v1, v2, v3) = γ R2, α = ‖(v5, v6, v7)‖ / "
         "‖(v1, v2, v3)‖ (eq. 24)", (g, 1.0 / a)),
        ("you returned α|γ| = ‖(v5, v6, v7)‖ (eq. 23) as |γ|; |γ| is the norm of (v1, v2, v3), "
         "the scaled second row of R (eq. 22)", (n567, a)),
        ("v4 and v8 are translations: leave them out of both norms (eq. 22-24 use v1..v3 and "
         "v5..v7)", (n1234, n5678 / n1234)),
        ("|γ| should use v1, v2, v3 only (eq. 22): v4 = γ T_y is a translation, not part of "
         "the unit row R2", (n1234, n567 / n1234)),
        ("|γ| should use v1, v2, v3 only (eq. 22): v4 = γ T_y is a translation, not part of "
         "the unit row R2", (n1234, a)),
        ("α should use v5, v6, v7 only (eq. 23-24): v8 = γα T_x is a translation, not part of "
         "the unit row R1", (g, n5678 / n123)),
        ("a square root is missing: |γ| = sqrt(v1² + v2² + v3²) (eq. 22)", (g * g, a)),
        ("a square root is missing: α is the ratio of two norms, not of the sums of squares "
         "(eq. 24)", (g, a * a)),
        ("a square root is missing in both: |γ| = sqrt(v1² + v2² + v3²) and α is the ratio of "
         "two such norms (eq. 22, 24)", (g * g, a * a)),
    ]
    hint = _first_match(got, variants)
    if hint:
        return hint
    if _close(-got[0], g):
        first = "|γ| is negative: it is a norm, never negative"
    else:
        first = check_scalar(got[0], g, name="|γ|", rtol=RTOL)
    second = check_scalar(got[1], a, name="α", rtol=RTOL)
    return "; ".join(m for m in (first, second) if m)


def _v_of(world, image, center):
    v, _ = solve_homogeneous(direct_system(world, image, center))
    return v


def _scale_cases():
    rng = np.random.default_rng(SEED)
    cube = calibration_cube()
    cases = []

    def add(label, cam, scale, noise=0.0, hidden=False):
        image = cam.project(cube.points) + noise * rng.standard_normal((len(cube.points), 2))
        v = scale * _v_of(cube.points, image, cam.center)
        cases.append(Case(label, (v,), expected=scale_and_aspect_ratio(v),
                          check=functools.partial(_check_scale, v=v), hidden=hidden))

    add("unit v of a camera with α = 0.80", _camera(5000, 25, 35, 1050, 0.8, (300, 240)), 1.0)
    add("the same kind of v times -3.5 (any multiple solves A v = 0)",
        _camera(4200, 35, 50, 880, 1.25, (320, 256)), -3.5)
    add("v times 250, α = 0.60", _camera(4600, 20, 52, 1300, 0.6, (256, 300)), 250.0)
    add("hidden: 0.5 px noise, v times -0.01, α = 1.10",
        _camera(3900, 40, 30, 950, 1.1, (280, 230)), -0.01, noise=0.5, hidden=True)
    return cases


def check_scale(student, hidden=False):
    """Grade ``student(v) -> (gamma_abs, alpha)`` against eq. (22)-(24).  2 points."""
    return grade("Scale |γ| and aspect ratio α (eq. 22-24)", student, _scale_cases(), 2,
                 hidden=hidden, reference=(scale_and_aspect_ratio, calibrate_direct))


# -- exercise 2: the sign s (§2.4.3) ------------------------------------------------------------


def _vote(world, image, center, R1, Tx, *, x=None, same=False, tx=True, first=False):
    """The sign s by a vote, right (the defaults) or with one of the typical slips."""
    world, image = np.asarray(world, float), np.asarray(image, float)
    xp = image[:, 0] - center[0] if x is None else x
    X = world @ np.asarray(R1, float) + (Tx if tx else 0.0)
    votes = np.sign(xp * X) * (1 if same else -1)
    total = votes[0] if first else np.sum(votes)
    return 1 if total > 0 else -1


def _sign_slips(world, image, center, R1, Tx):
    """``(message, s)`` of each typical slip on this case."""
    image = np.asarray(image, float)
    return [
        ("a vote with the pixel coordinate x_im in place of x' = x_im - o_x (eq. 26 measures x' "
         "from the image centre)", _vote(world, image, center, R1, Tx, x=image[:, 0])),
        ("a vote that leaves T_x out of X = sR1·P_w + sT_x (with the camera moved sideways, "
         "R1·P_w alone has the wrong sign for many points)",
         _vote(world, image, center, R1, Tx, tx=False)),
        ("a vote with y' = y_im - o_y in place of x' (X = R1·P + T_x pairs with x')",
         _vote(world, image, center, R1, Tx, x=image[:, 1] - center[1])),
        ("the first point's vote alone (let every point vote and take the majority)",
         _vote(world, image, center, R1, Tx, first=True)),
    ]


def _check_sign(actual, expected, *, args, first_offset=None):
    """s, exactly +1 or -1.  The slips are computed on the case's own inputs and named only
    when they give the answer's sign here (a sign is one bit: each case is built so that the
    slips it names disagree with the right vote)."""
    if isinstance(actual, bool | np.bool_):
        return "s: returned a bool; return the number +1 or -1"
    value, message = _as_number(actual, "s")
    if message:
        return message + " (+1 or -1)"
    if value not in (1.0, -1.0):
        if value == 0:
            return "s is 0: return +1 or -1 (a vote never ties on this data)"
        return (f"s is {value:.6g}: s is a sign, +1 or -1 (did you return the vote's margin or "
                f"the sum of the votes?)")
    if value == expected:
        return None
    world, image, center, R1, Tx = args
    xp = np.asarray(image, float)[:, 0] - center[0]
    X = np.asarray(world, float) @ R1 + Tx
    against = int(np.sum(np.sign(xp * X) < 0))
    found = (f"s is {value:+.0f}, expected {expected:+.0f}: with x' = x_im - o_x and "
             f"X = sR1·P_w + sT_x, {against} of the {len(xp)} points have X and x' of opposite "
             f"signs, as eq. (26) wants for s = +1")
    slips = [text for text, s in _sign_slips(*args) if s == value]
    if first_offset is not None and any(text.startswith("the first point") for text in slips):
        slips = [text.replace("alone", f"alone: it lies only {first_offset:.2f} px from the "
                              "centre column, and the noise put it on the wrong side")
                 if text.startswith("the first point") else text for text in slips]
    tail = (" Also the opposite rule (asking for the same sign of X and x') gives your s on "
            "every case: X and x' have opposite signs (eq. 26).")
    if not slips:
        return found + "." + tail
    if len(slips) == 1:
        return f"{found}. What gives your s here: {slips[0]}.{tail}"
    return (f"{found}. Each of these gives your s here: " + "; ".join(slips) + "." + tail)


def _sign_inputs(world, image, center, flip, cam):
    """``(sR1, sTx)`` from the direct method's steps 4-7, with the sign s equal to ``flip``.

    ``s R1`` must equal the true ``R1`` times ``s``, so that the right answer is ``s = flip``.
    """
    v = _v_of(world, image, center)
    gamma_abs, alpha = scale_and_aspect_ratio(v)
    R1, _, Tx, _ = rows_up_to_sign(v, gamma_abs, alpha)
    s_now = 1 if np.dot(R1, cam.R[0]) > 0 else -1
    if s_now != flip:
        R1, Tx = -R1, -Tx
    return R1, Tx


def _point_near_centre_column(cam, depth_offset=0.0, x_prime=-0.4):
    """A point on the plane Y_w = 0 whose exact image is ``x_prime`` px from ``o_x``."""
    # On Y_w = 0 at height Z_w = 500: solve X_cam / Z_cam = -x_prime / f_x for X_w.
    k = -x_prime / cam.fx
    zw = 500.0 + depth_offset
    # X_cam - k Z_cam = (R0 - k R2) . (X_w, 0, zw) + (T0 - k T2) = 0
    a = cam.R[0] - k * cam.R[2]
    b = cam.T[0] - k * cam.T[2]
    xw = -(a[2] * zw + b) / a[0]
    return np.array([xw, 0.0, zw])


def _noisy_sign_case(cam, flip, rng, label, hidden=True):
    """32 noisy cube points and, first, an extra point 0.3 px from the centre column.

    ``sR1, sTx`` come from the direct method on the 32 cube points; the extra point's image is
    put on the side of the centre column where, with these rows, its vote is wrong: a single
    point near the centre is at the mercy of the noise, the majority is not.
    """
    cube = calibration_cube()
    world = np.vstack([_point_near_centre_column(cam), cube.points])
    image = cam.project(world) + 0.5 * rng.standard_normal((len(world), 2))
    center = np.array(cam.center)
    R1, Tx = _sign_inputs(world[1:], image[1:], center, flip, cam)
    X0 = world[0] @ R1 + Tx                # flip * (X_0 with the true sign)
    image[0, 0] = center[0] + 0.3 * np.sign(X0) * flip
    votes = -np.sign((image[:, 0] - center[0]) * (world @ R1 + Tx))
    if not (votes[0] == -flip and np.sum(votes == flip) > len(votes) / 2):
        raise RuntimeError(f"the noisy sign case is not as intended: votes {votes}")
    args = (world, image, center, R1, Tx)
    return Case(label, args, expected=flip, hidden=hidden,
                check=functools.partial(_check_sign, args=args, first_offset=0.3))


def _sideways(cam, dx):
    """``cam`` with its translation moved by ``dx`` mm along the camera's X axis."""
    return cam.replace(T=np.asarray(cam.T, float) + [dx, 0.0, 0.0])


def _sign_cases():
    rng = np.random.default_rng(SEED + 1)
    cube = calibration_cube()
    cases = []

    def add(label, cam, flip, points=None, hidden=False, slip=None):
        if isinstance(points, str):
            # all of the cube is on one side of the image; keep the points whose R1·P_w alone
            # has the other sign than R1·P_w + T_x, and 4 of the others
            X = cube.points @ cam.R[0]
            apart = np.sign(X) != np.sign(X + cam.T[0])
            points = np.concatenate([np.flatnonzero(apart), np.flatnonzero(~apart)[:4]])
        world = cube.points if points is None else cube.points[points]
        image = cam.project(world)
        center = np.array(cam.center)
        R1, Tx = _sign_inputs(world, image, center, flip, cam)
        args = (world, image, center, R1, Tx)
        if slip is not None:     # the case is there to catch this slip: make sure it does
            if next(s for text, s in _sign_slips(*args) if slip in text) == flip:
                raise RuntimeError(f"{label}: the slip {slip!r} gives the right sign")
        cases.append(Case(label, args, expected=flip, hidden=hidden,
                          check=functools.partial(_check_sign, args=args)))

    # the first case catches none of the slips below, only the opposite rule
    add("exact data, the SVD happened to give s = +1",
        _camera(4800, 25, 55, 1000, 0.9, (310, 250), target=(400.0, 600.0, 500.0)), 1)
    # most of these points lie left of the centre (X > 0): a vote with x_im instead of x' fails
    add("exact data, s = -1, the camera aimed below the cube's corner",
        _camera(4500, 30, 45, 1000, 0.9, (300, 250), target=(500.0, 200.0, 100.0)), -1,
        slip="x_im in place")
    add("exact data, s = +1, the camera aimed past the X_w = 0 face",
        _camera(4500, 30, 45, 1000, 0.9, (300, 250), target=(200.0, 500.0, 100.0)), 1,
        slip="y' = y_im")
    add("the chapter's camera moved sideways, T + (-900, 0, 0), 20 points, s = -1",
        _sideways(chapter_camera(), -900.0), -1, points="sideways", slip="leaves T_x out")
    # aimed so that only the first point's vote goes wrong (x_im and y' votes come out right)
    cases.append(_noisy_sign_case(_camera(4500, 28, 55, 1100, 0.8, (290, 245),
                                          target=(400.0, 600.0, 500.0)), 1, rng,
                                  "0.5 px noise, one point 0.3 px from the centre column, s = +1",
                                  hidden=False))
    add("hidden: 12 points, s = -1", _camera(5200, 38, 47, 850, 0.7, (330, 270)), -1,
        points=rng.permutation(32)[:12], hidden=True)
    add("hidden: moved sideways, T + (-900, 0, 0), s = +1", _sideways(chapter_camera(), -900.0),
        1, points="sideways", hidden=True, slip="leaves T_x out")
    add("hidden: moved sideways, T + (+1000, 0, 0), s = +1",
        _sideways(_camera(4600, 32, 45, 1050, 0.9, (300, 250)), 1000.0), 1, points="sideways",
        hidden=True, slip="leaves T_x out")
    add("hidden: moved sideways, T + (-1100, 0, 0), s = -1",
        _sideways(_camera(5000, 27, 38, 900, 1.2, (280, 240)), -1100.0), -1, points="sideways",
        hidden=True, slip="leaves T_x out")
    for target, flip, slip in [((500.0, 200.0, 100.0), 1, "x_im in place"),
                               ((800.0, 200.0, 100.0), -1, "x_im in place"),
                               ((800.0, 200.0, 100.0), 1, "x_im in place"),
                               ((200.0, 500.0, 100.0), -1, "y' = y_im"),
                               ((200.0, 800.0, 100.0), 1, "y' = y_im"),
                               ((200.0, 800.0, 100.0), -1, "y' = y_im")]:
        add(f"hidden: the camera aimed at {target[:2]}, s = {flip:+d}",
            _camera(4500, 30, 45, 1000, 0.9, (300, 250), target=target), flip, hidden=True,
            slip=slip)
    cases.append(_noisy_sign_case(_camera(4700, 33, 36, 950, 1.15, (270, 260)), -1, rng,
                                  "hidden: 0.5 px noise, the first point votes wrongly, s = -1"))
    cases.append(_noisy_sign_case(_camera(4400, 29, 48, 1000, 0.9, (300, 250)), 1, rng,
                                  "hidden: 0.5 px noise, the first point votes wrongly, s = +1"))
    cases.append(_noisy_sign_case(_camera(4900, 35, 41, 1200, 0.75, (260, 270)), -1, rng,
                                  "hidden: 0.5 px noise, a near-centre first point, s = -1"))
    cases.append(_noisy_sign_case(_camera(4300, 31, 46, 1100, 1.05, (300, 240)), 1, rng,
                                  "hidden: 0.5 px noise, a near-centre first point, s = +1"))
    cases.append(_noisy_sign_case(_camera(5100, 26, 43, 980, 0.85, (280, 250)), -1, rng,
                                  "hidden: 0.5 px noise, another near-centre first point, "
                                  "s = -1"))
    add("hidden: moved sideways, T + (+1300, 0, 0), s = -1",
        _sideways(_camera(4400, 30, 42, 1000, 1.0, (290, 260)), 1300.0), -1, points="sideways",
        hidden=True, slip="leaves T_x out")
    add("hidden: moved sideways, T + (-1300, 0, 0), s = +1",
        _sideways(_camera(4800, 34, 47, 1150, 0.8, (310, 245)), -1300.0), 1, points="sideways",
        hidden=True, slip="leaves T_x out")
    return cases


def check_sign(student, hidden=False):
    """Grade ``student(world, image, center, R1, Tx) -> s`` (§2.4.3).  2 points."""
    return grade("The sign s by a vote of the points (§2.4.3)", student, _sign_cases(), 2,
                 hidden=hidden, reference=(sign_of_scale, calibrate_direct))


# -- exercise 3: Tz and fx (eq. 28-29) ----------------------------------------------------------


def _check_tz_fx(actual, expected, *, args):
    got, message = _pair(actual, ("T_z", "f_x"))
    if message:
        return message
    tz, fx = expected
    if _close(got[0], tz) and _close(got[1], fx):
        return None
    world, image, center, R, Tx = args
    variants = [
        ("the pair is in the wrong order: return (Tz, fx), as eq. (29) stacks them", (fx, tz)),
        ("f_x came out negative: you wrote the projection with OpenCV's x' = +f_x X/Z; the "
         "chapter's eq. (1) has x' = -f_x X/Z, so the row is x' T_z + (R1·P + T_x) f_x = "
         "-x' (R3·P) (eq. 28)", (tz, -fx)),
        ("the pair is in the wrong order, and f_x has OpenCV's sign: return (Tz, fx) with "
         "x' = -f_x X/Z (eq. 1)", (-fx, tz)),
        ("both values have the wrong sign: the right-hand side is b_i = -x'_i (R3·P_i) with "
         "a minus sign (eq. 28)", (-tz, -fx)),
        ("T_z has the wrong sign and f_x the right one: that is OpenCV's x' = +f_x X/Z with "
         "|f_x| taken afterwards; with the chapter's x' = -f_x X/Z (eq. 1) both come out "
         "right, no absolute value needed", (-tz, fx)),
    ]
    try:
        columns = solve_tz_fx(world, image, center, np.asarray(R).T, Tx)
        variants.append(("you used the columns of R: R1 and R3 in eq. (28) are its first and "
                         "third *rows* (X = R1·P + T_x, Z = R3·P + T_z)", columns))
    except Exception:
        pass
    try:
        raw = solve_tz_fx(world, image, np.zeros(2), R, Tx)
        variants.append(("you used the pixel coordinate x_im; eq. (28) needs x' = x_im - o_x, "
                         "relative to the image centre", raw))
        two = solve_tz_fx(world[:2], image[:2], center, R, Tx)
        variants.append(("that is the exact solution through the first two points; eq. (29) "
                         "is the least-squares solution over all N points (with noise they "
                         "differ)", two))
    except Exception:  # a degenerate variant is simply not offered
        pass
    hint = _first_match(got, variants)
    if hint:
        return hint
    first = check_scalar(got[0], tz, name="T_z", rtol=RTOL)
    second = check_scalar(got[1], fx, name="f_x", rtol=RTOL)
    return "; ".join(m for m in (first, second) if m)


def _tz_fx_cases():
    rng = np.random.default_rng(SEED + 2)
    cube = calibration_cube()
    cases = []

    def add(label, cam, noise=0.0, points=None, hidden=False):
        world = cube.points if points is None else cube.points[points]
        image = cam.project(world) + noise * rng.standard_normal((len(world), 2))
        center = np.array(cam.center)
        if noise:
            est = calibrate_direct(world, image, center).camera
            R, Tx = np.array(est.R), float(est.T[0])
        else:
            R, Tx = np.array(cam.R), float(cam.T[0])
        args = (world, image, center, R, Tx)
        cases.append(Case(label, args, expected=solve_tz_fx(*args),
                          check=functools.partial(_check_tz_fx, args=args), hidden=hidden))

    add("exact data, f_x = 1000 px, 32 points",
        _camera(4600, 27, 44, 1000, 0.9, (300, 250)))
    add("exact data, centre (330, 210)", _camera(3800, 35, 52, 1250, 1.2, (330, 210)))
    add("0.5 px noise, R and T_x from the direct method",
        _camera(4400, 31, 41, 1100, 0.8, (280, 240)), noise=0.5)
    add("hidden: exact data, only 8 points", _camera(5100, 24, 39, 900, 0.75, (256, 256)),
        points=rng.permutation(32)[:8], hidden=True)
    add("hidden: 1 px noise, 20 points", _camera(3900, 26, 47, 1300, 1.1, (270, 300)),
        noise=1.0, points=rng.permutation(32)[:20], hidden=True)
    return cases


def check_tz_fx(student, hidden=False):
    """Grade ``student(world, image, center, R, Tx) -> (Tz, fx)`` by eq. (28)-(29).  2 points."""
    return grade("T_z and f_x by least squares (eq. 28-29)", student, _tz_fx_cases(), 2,
                 hidden=hidden, reference=(solve_tz_fx, calibrate_direct))


# -- exercise 4: the whole direct method (§2.6.1) ---------------------------------------------


def _rotation_angle(A, B):
    """Angle in degrees of the rotation A B^T (0 when A = B)."""
    cosine = (np.trace(np.asarray(A) @ np.asarray(B).T) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))


def _camera_parts(actual):
    """``(fx, fy, R, T)`` as floats and arrays, or a message saying why not."""
    actual, message = _as_items(actual, 4, "return the tuple (fx, fy, R, T)", ": four items")
    if message:
        return None, message
    focal, message = _as_numbers(actual[:2], ("f_x", "f_y"))
    if message:
        return None, message
    try:
        R = np.asarray(actual[2], dtype=float)
        T = np.asarray(actual[3], dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None, "R and T must be arrays of numbers: R of shape (3, 3), T of shape (3,)"
    if R.shape != (3, 3) or T.shape != (3,):
        return None, f"R must have shape (3, 3) and T shape (3,); got {R.shape} and {T.shape}"
    if not (np.all(np.isfinite(R)) and np.all(np.isfinite(T))):
        return None, "R or T contains NaN or inf"
    return (*focal, R, T), None


def _check_direct(actual, expected, *, alpha, R_estimate, behind, args):
    parts, message = _camera_parts(actual)
    if message:
        return message
    fx, fy, R, T = parts
    efx, efy, eR, eT = expected
    ok = [_close(fx, efx), _close(fy, efy), np.allclose(R, eR, atol=1e-7),
          np.allclose(T, eT, rtol=1e-6, atol=1e-6 * np.abs(eT).max())]
    if all(ok):
        return None
    if fx < 0:
        return (f"f_x = {fx:.1f} px is negative: the sign s is wrong (§2.4.3: let every point "
                f"vote, X and x' have opposite signs), or eq. (28) has OpenCV's +f")
    if np.linalg.det(R) < 0:
        return "R is a reflection (det R = -1): the third row is R_3 = R_1 x R_2 (eq. 25b)"
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-6:
        if np.allclose(R, R_estimate, atol=1e-6):
            return ("R is the estimate (R_1, R_2, R_1 x R_2) as it came out: on noisy data it "
                    "is not orthogonal; replace it by the nearest rotation first (§2.4.4)")
        return "R is not orthogonal: make it a rotation with eq. (16)-(17) (§2.4.4)"
    world, image, center = args
    if ok[2] and not ok[0]:
        try:
            fx_e = solve_tz_fx(world, image, center, R_estimate, eT[0])[1]
        except Exception:
            fx_e = None
        if fx_e is not None and _close(fx, fx_e, 1e-5) and not _close(fx_e, efx, 1e-5):
            return ("f_x and T_z come from eq. (28) with the estimated rows (R_1, R_2, R_1 x R_2) "
                    "before §2.4.4; solve eq. (28) with the orthogonal R you return")
    try:
        raw = calibrate_direct(world, image, np.zeros(2)).camera
    except Exception:
        raw = None
    if raw is not None and _close(fx, raw.fx, 1e-5):
        return ("you used the pixel coordinates x_im, y_im; every step needs them relative to the "
                "given centre: x' = x_im - o_x, y' = y_im - o_y")
    if ok[0] and not ok[1] and _close(fy, efx * alpha):
        return "f_y = f_x α is upside down: α = f_x/f_y, so f_y = f_x / α"
    if ok[0] and not ok[1] and _close(fy, efx):
        return "f_y = f_x: the pixels are not square here (α ≠ 1); f_y = f_x / α"
    if behind and T[2] > 0 and np.isclose(T[2], -eT[2], rtol=1e-3):
        return ("T_z came out positive, but here the world origin lies behind the camera and "
                "T_z < 0 is right; T_z cannot tell the two signs of s apart in the direct "
                "method: decide s by the vote of the points (§2.4.3)")
    wrong = []
    if not ok[0]:
        wrong.append(f"f_x is {fx:.2f} px, expected {efx:.2f}")
    if not ok[1]:
        wrong.append(f"f_y is {fy:.2f} px, expected {efy:.2f}")
    if not ok[2]:
        wrong.append(f"R is {_rotation_angle(R, eR):.3g}° from the expected rotation")
    if not ok[3]:
        wrong.append(f"T is {np.linalg.norm(T - eT):.3g} mm from the expected translation")
    hint = ""
    if not ok[2] and _rotation_angle(R, eR) < 1.0 and not np.allclose(R_estimate, eR):
        hint = (" (a small turn: was R made orthogonal before eq. (28), and did you centre the "
                "image points on the given centre?)")
    return "; ".join(wrong) + hint


def _direct_cases():
    rng = np.random.default_rng(SEED + 3)
    cube = calibration_cube()
    cases = []

    def add(label, cam, noise=0.0, offset=None, hidden=False, near_first=False):
        world = np.array(cube.points)
        if near_first:   # first, a point just off the centre column, on its wrong side
            world = np.vstack([_point_near_centre_column(cam), world])
        image = cam.project(world) + noise * rng.standard_normal((len(world), 2))
        if near_first:   # its x' gets the sign of X as the other points' rows estimate it
            rest = calibrate_direct(world[1:], image[1:], cam.center).camera
            image[0, 0] = cam.ox + 0.3 * np.sign(rest.R[0] @ world[0] + rest.T[0])
        behind = offset is not None
        if behind:      # the same points measured from an origin behind the camera
            world = world - offset
        fit = calibrate_direct(world, image, cam.center)
        est = fit.camera
        if near_first and np.sign(est.R[0] @ world[0] + est.T[0]) != np.sign(
                image[0, 0] - cam.ox):
            raise RuntimeError("the near-centre point does not vote wrongly as intended")
        expected = (est.fx, est.fy, np.array(est.R), np.array(est.T))
        args = (world, image, np.array(cam.center))
        cases.append(Case(label, args, expected=expected, hidden=hidden,
                          check=functools.partial(_check_direct, alpha=est.aspect_ratio,
                                                  R_estimate=fit.info["R_estimate"],
                                                  behind=behind, args=args)))

    add("exact data, α = 0.80, centre (300, 240)", _camera(4600, 28, 44, 1000, 0.8, (300, 240)))
    add("0.5 px noise, α = 1.25, centre (330, 210), one point 0.3 px from the centre column",
        _camera(4200, 33, 50, 1150, 1.25, (330, 210)), noise=0.5, near_first=True)
    cam = _camera(4400, 30, 40, 950, 0.75, (270, 260))
    origin = cam.position - 2000.0 * cam.R[2] + 300.0 * cam.R[0]
    add("the world origin 2 m behind the camera (T_z < 0), 0.3 px noise", cam, noise=0.3,
        offset=origin)
    add("hidden: 1 px noise, α = 0.6, one point 0.3 px from the centre column",
        _camera(5000, 25, 37, 1300, 0.6, (256, 300)), noise=1.0, hidden=True, near_first=True)
    cam = _camera(3900, 36, 48, 1100, 1.1, (290, 230))
    add("hidden: exact data, the world origin behind the camera", cam,
        offset=cam.position - 1500.0 * cam.R[2] - 200.0 * cam.R[1], hidden=True)
    # numpy's SVD (and eigh of A^T A) return this view's null vector with the wrong sign, so an
    # assembly that never decides the sign s (§2.4.3) fails here (drawn last: exact data take
    # no noise, but the other cases keep their draws)
    add("exact data, α = 1.2, centre (280, 250): the SVD gives this view's v with the wrong sign",
        _camera(4100, 26, 35, 1050, 1.2, (280, 250)))
    return cases


def check_calibrate_direct(student, hidden=False):
    """Grade ``student(world, image, center) -> (fx, fy, R, T)``, §2.6.1 end to end.  4 points.
    """
    return grade("The direct method, assembled (§2.6.1)", student, _direct_cases(), 4,
                 hidden=hidden, reference=(calibrate_direct, scale_and_aspect_ratio,
                                           rows_up_to_sign, sign_of_scale, solve_tz_fx))
