"""Tests of the exercise checks of notebook 09 (calibkit.tooling.exercises.nb09)."""

import numpy as np

from calibkit.tooling.exercises import nb09

# --------------------------------------------------------------------------- parabola peak


def peak_right(f_minus, f_zero, f_plus):
    denom = f_minus - 2 * f_zero + f_plus
    return 0.0 if denom == 0 else (f_minus - f_plus) / (2 * denom)


def peak_sign_flipped(f_minus, f_zero, f_plus):
    return -peak_right(f_minus, f_zero, f_plus)


def peak_no_factor_two(f_minus, f_zero, f_plus):
    denom = f_minus - 2 * f_zero + f_plus
    return 0.0 if denom == 0 else (f_minus - f_plus) / denom


def peak_from_first_sample(f_minus, f_zero, f_plus):
    return 1.0 + peak_right(f_minus, f_zero, f_plus)


def peak_divides_by_zero(f_minus, f_zero, f_plus):
    return (f_minus - f_plus) / (2 * (f_minus - 2 * f_zero + f_plus))


def peak_unattempted(f_minus, f_zero, f_plus):
    raise NotImplementedError()


def test_peak_right_answer_gets_full_points(capsys):
    assert nb09.check_parabola_peak(peak_right) == 2.0
    assert nb09.check_parabola_peak(peak_right, hidden=True) == 2.0
    out = capsys.readouterr().out
    assert "✗" not in out and "Score: 2 / 2" in out


def test_peak_sign_flipped_is_named(capsys):
    points = nb09.check_parabola_peak(peak_sign_flipped)
    out = capsys.readouterr().out
    assert points < 1.0
    assert "the sign is flipped: the peak lies towards the *larger* neighbour" in out


def test_peak_missing_factor_two_is_named(capsys):
    nb09.check_parabola_peak(peak_no_factor_two)
    assert "twice the right value: the denominator has a factor 2" in capsys.readouterr().out


def test_peak_counted_from_the_first_sample_is_named(capsys):
    assert nb09.check_parabola_peak(peak_from_first_sample) == 0.0
    assert "position counted from the first sample (1 + delta)" in capsys.readouterr().out


def test_peak_flat_samples_division_by_zero(capsys):
    points = nb09.check_parabola_peak(peak_divides_by_zero)
    out = capsys.readouterr().out
    assert 0 < points < 2.0
    assert "✗ three equal samples (no curvature)" in out
    assert "RuntimeWarning" in out or "ZeroDivisionError" in out or "nan" in out


def test_peak_unattempted_scores_zero(capsys):
    assert nb09.check_parabola_peak(peak_unattempted) == 0.0
    assert "not attempted yet" in capsys.readouterr().out


def test_peak_wrong_type(capsys):
    assert nb09.check_parabola_peak(lambda a, b, c: "0.3") == 0.0
    assert "expected a number" in capsys.readouterr().out


# -------------------------------------------------------------------------------- matching


def _within(predicted, detections, radius):
    predicted, detections = np.asarray(predicted, float), np.asarray(detections, float)
    if len(detections) == 0:
        return np.zeros((len(predicted), 0), bool)
    d = np.linalg.norm(predicted[:, None, :] - detections[None, :, :], axis=2)
    return d <= radius


def match_right(predicted, detections, radius):
    within = _within(predicted, detections, radius)
    only = [(i, int(np.flatnonzero(row)[0])) for i, row in enumerate(within) if row.sum() == 1]
    used = np.bincount([j for _, j in only], minlength=within.shape[1])
    return np.array([(i, j) for i, j in only if used[j] == 1], dtype=int).reshape(-1, 2)


def match_swapped(predicted, detections, radius):
    return match_right(predicted, detections, radius)[:, ::-1]


def match_greedy_nearest(predicted, detections, radius):
    """Nearest neighbour within the radius, no check for ambiguity or sharing."""
    predicted, detections = np.asarray(predicted, float), np.asarray(detections, float)
    pairs = []
    for i, p in enumerate(predicted):
        if len(detections) == 0:
            continue
        d = np.linalg.norm(detections - p, axis=1)
        if d.min() <= radius:
            pairs.append((i, int(d.argmin())))
    return np.array(pairs, dtype=int).reshape(-1, 2)


def match_no_radius(predicted, detections, radius):
    predicted, detections = np.asarray(predicted, float), np.asarray(detections, float)
    d = np.linalg.norm(predicted[:, None, :] - detections[None], axis=2)
    return np.column_stack([np.arange(len(predicted)), d.argmin(axis=1)])


def match_list_of_tuples(predicted, detections, radius):
    return [tuple(row) for row in match_right(predicted, detections, radius).tolist()]


def match_unattempted(predicted, detections, radius):
    raise NotImplementedError()


def test_match_right_answer_gets_full_points(capsys):
    assert nb09.check_match(match_right) == 3.0
    assert nb09.check_match(match_right, hidden=True) == 3.0
    assert "✗" not in capsys.readouterr().out


def test_match_any_row_order_and_lists_are_fine():
    assert nb09.check_match(lambda p, d, r: match_right(p, d, r)[::-1]) == 3.0
    assert nb09.check_match(match_list_of_tuples) == 3.0


def test_match_swapped_columns_is_named(capsys):
    assert nb09.check_match(match_swapped) < 1.0
    assert "the columns are swapped: each row must be (control point index, detection index)" \
        in capsys.readouterr().out


def test_match_greedy_pairs_ambiguous_and_shared(capsys):
    """Every visible case but the empty one has an ambiguous point and a shared detection:
    plain nearest neighbours earn only that one."""
    points = nb09.check_match(match_greedy_nearest)
    out = capsys.readouterr().out
    assert points == 0.43
    assert nb09.check_match(match_greedy_nearest, hidden=True) <= 1.0      # the empty cases
    assert "detections within the radius" in out and "ambiguous, leave it out" in out
    assert "a detection may serve one control point only" in out


def test_match_without_radius(capsys):
    points = nb09.check_match(match_no_radius)
    out = capsys.readouterr().out
    assert points < 3.0
    assert "is farther than the radius from control point" in out


def test_match_wrong_shapes(capsys):
    assert nb09.check_match(lambda p, d, r: match_right(p, d, r).T) < 3.0
    assert "did you forget to transpose?" in capsys.readouterr().out
    assert nb09.check_match(lambda p, d, r: None) == 0.0
    assert "did you forget to return them?" in capsys.readouterr().out
    assert nb09.check_match(lambda p, d, r: match_right(p, d, r) + 0.5) < 1.0
    assert "indices must be an integer array" in capsys.readouterr().out


def test_match_missing_pairs_are_named(capsys):
    nb09.check_match(lambda p, d, r: match_right(p, d, r)[1:])
    assert "is missing: detection" in capsys.readouterr().out


def test_match_unattempted_scores_zero(capsys):
    assert nb09.check_match(match_unattempted) == 0.0
    assert "not attempted yet" in capsys.readouterr().out


def test_peak_feedback_never_prints_nan_or_minus_zero(capsys):
    def nan_on_flat(f_minus, f_zero, f_plus):
        with np.errstate(all="ignore"):
            return np.float64(f_minus - f_plus) / (2 * np.float64(f_minus - 2 * f_zero + f_plus))

    nb09.check_parabola_peak(nan_on_flat)
    out = capsys.readouterr().out
    assert "is nan" not in out and "-0" not in out.replace("-0.", "")
    assert "with no curvature the denominator f_minus - 2 f_zero + f_plus is 0; return 0.0" in out

    def one_for_flat(f_minus, f_zero, f_plus):
        return 1.0 if f_minus == f_zero == f_plus else peak_right(f_minus, f_zero, f_plus)

    nb09.check_parabola_peak(one_for_flat)
    out = capsys.readouterr().out
    assert "expected 0 for samples (5.0, 5.0, 5.0)" in out and "expected -0" not in out


def test_empty_and_float_results_are_told_the_format(capsys):
    from grading import assert_caught

    def flat_empty(predicted, detections, radius):
        pairs = match_right(predicted, detections, radius)
        return pairs if len(pairs) else np.array([], dtype=int)

    assert_caught(nb09.check_match, flat_empty, capsys, 3, "must still have shape (0, 2)")
    assert_caught(nb09.check_match, lambda *a: match_right(*a).astype(float), capsys, 3,
                  "indices must be an integer array")


def test_a_line_that_is_not_flat_has_no_curvature_either(capsys):
    from grading import assert_caught

    def equal_only(f_minus, f_zero, f_plus):
        if f_minus == f_zero == f_plus:
            return 0.0
        return (f_minus - f_plus) / (2 * (f_minus - 2 * f_zero + f_plus))

    out = assert_caught(nb09.check_parabola_peak, equal_only, capsys, 2,
                        "on a sloped line (no curvature either): your function raised")
    assert "ZeroDivisionError" in out
