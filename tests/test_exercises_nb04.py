"""Tests of the notebook 04 exercise checks: right, wrong, mixed-up and unattempted answers."""

import numpy as np
import pytest
from grading import both, not_attempted, run

import calibkit as ck
from calibkit.tooling.exercises import nb04

# -- exercise 1: a vanishing point ----------------------------------------------------------------


def homogeneous_lines(segments):
    seg = np.asarray(segments, dtype=float)
    p = np.column_stack([seg[:, 0], np.ones(len(seg))])
    q = np.column_stack([seg[:, 1], np.ones(len(seg))])
    return np.cross(p, q)


def vp_svd(segments):
    lines = homogeneous_lines(segments)
    lines /= np.linalg.norm(lines[:, :2], axis=1, keepdims=True)
    v = np.linalg.svd(lines)[2][-1]
    return v[:2] / v[2]


def vp_unnormalised(segments):
    v = np.linalg.svd(homogeneous_lines(segments))[2][-1]
    return v[:2] / v[2]


def vp_point_to_line_least_squares(segments):
    lines = homogeneous_lines(segments)
    lines /= np.linalg.norm(lines[:, :2], axis=1, keepdims=True)
    return np.linalg.lstsq(lines[:, :2], -lines[:, 2], rcond=None)[0]


@pytest.mark.parametrize("student", [vp_svd, vp_point_to_line_least_squares,
                                     lambda s: list(vp_svd(s)),
                                     lambda s: vp_svd(s).astype(np.float32).astype(float)])
def test_vanishing_point_least_squares_variants_score_full(student, capsys):
    visible, hidden, out = both(nb04.check_vanishing_point, student, capsys)
    assert (visible, hidden) == (2.0, 2.0), out


def test_unnormalised_lines_are_named_in_every_case(capsys):
    visible, hidden, out = both(nb04.check_vanishing_point, vp_unnormalised, capsys)
    assert visible == 0.0 and hidden == 0.0
    assert out.count("the lines are not normalised") == 5


def test_homogeneous_vanishing_point_is_named(capsys):
    def homogeneous(segments):
        lines = homogeneous_lines(segments)
        lines /= np.linalg.norm(lines[:, :2], axis=1, keepdims=True)
        return 7.0 * np.linalg.svd(lines)[2][-1]

    visible, hidden, out = both(nb04.check_vanishing_point, homogeneous, capsys)
    assert visible == 0.0 and hidden == 0.0
    assert "you returned the homogeneous vector (x̃, ỹ, w̃) of shape (3,)" in out
    assert "return (x, y) = (x̃/w̃, ỹ/w̃), shape (2,)" in out


def test_a_three_vector_that_is_not_the_point_gets_the_shape_message(capsys):
    score, out = run(nb04.check_vanishing_point, lambda s: np.array([1.0, 2.0, 3.0]), capsys)
    assert score == 0.0
    assert "expected shape (2,) — (x, y) in pixels — got (3,)" in out


def test_the_first_two_lines_fail_every_case(capsys):
    visible, hidden, out = both(nb04.check_vanishing_point, nb04._two_lines, capsys)
    assert visible == 0.0 and hidden == 0.0
    assert "that is where the first two lines meet" in out


def test_swapped_vanishing_point_is_named(capsys):
    score, out = run(nb04.check_vanishing_point, lambda s: vp_svd(s)[::-1], capsys)
    assert score == 0.0 and "x and y are swapped" in out


def test_wrong_vanishing_point_reports_the_distance(capsys):
    score, out = run(nb04.check_vanishing_point, lambda s: vp_svd(s) + [5.0, 0.0], capsys)
    assert score == 0.0 and "5 px away" in out


def test_vanishing_point_not_attempted(capsys):
    score, out = run(nb04.check_vanishing_point, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


# -- exercise 2: the orthocenter ------------------------------------------------------------------


def orthocenter_right(v1, v2, v3):
    M = np.array([v2 - v3, v1 - v3])
    return np.linalg.solve(M, [M[0] @ v1, M[1] @ v2])


def test_orthocenter_right_answers_score_full(capsys):
    for student in (orthocenter_right, lambda a, b, c: orthocenter_right(a, b, c).tolist()):
        visible, hidden, out = both(nb04.check_orthocenter, student, capsys)
        assert (visible, hidden) == (2.0, 2.0), out


@pytest.mark.parametrize("student, message", [
    (lambda a, b, c: (a + b + c) / 3, "that is the centroid"),
    (lambda a, b, c: nb04._circumcenter(np.array([a, b, c])), "that is the circumcentre"),
    (lambda a, b, c: nb04._incenter(np.array([a, b, c])), "that is the incentre"),
    (lambda a, b, c: np.append(orthocenter_right(a, b, c), 1.0), "homogeneous vector"),
    (lambda a, b, c: orthocenter_right(a, b, c)[::-1], "x and y are swapped"),
    (lambda a, b, c: a, "that is vertex v1"),
])
def test_orthocenter_mistakes_are_named(student, message, capsys):
    visible, hidden, out = both(nb04.check_orthocenter, student, capsys)
    assert visible == 0.0 and hidden == 0.0
    assert message in out


def test_the_named_centres_really_are_those_centres():
    V = np.array([[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]])        # a 3-4-5 right triangle
    assert nb04._centroid(V) == pytest.approx([4 / 3, 1.0])
    assert nb04._circumcenter(V) == pytest.approx([2.0, 1.5])   # the hypotenuse's midpoint
    assert nb04._incenter(V) == pytest.approx([1.0, 1.0])       # inradius (3 + 4 - 5) / 2
    assert ck.orthocenter(*V) == pytest.approx([0.0, 0.0])      # the right-angle vertex


def test_orthocenter_not_attempted(capsys):
    score, out = run(nb04.check_orthocenter, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


# -- exercise 3: the centre under an aspect ratio -------------------------------------------------


def center_right(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, aspect_ratio])
    return ck.orthocenter(v1 * s, v2 * s, v3 * s) / s


def test_center_right_answers_score_full(capsys):
    visible, hidden, out = both(nb04.check_center, center_right, capsys)
    assert (visible, hidden) == (2.0, 2.0), out


def divide_y(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, 1.0 / aspect_ratio])
    return ck.orthocenter(v1 * s, v2 * s, v3 * s) / s


def stretch_x(v1, v2, v3, aspect_ratio):
    s = np.array([aspect_ratio, 1.0])
    return ck.orthocenter(v1 * s, v2 * s, v3 * s) / s


def not_back(v1, v2, v3, aspect_ratio):
    s = np.array([1.0, aspect_ratio])
    return ck.orthocenter(v1 * s, v2 * s, v3 * s)


@pytest.mark.parametrize("student, message", [
    (divide_y, "α is applied the wrong way round: you divided y by α"),
    (stretch_x, "α is applied the wrong way round: you divided y by α (or scaled x"),
    (lambda v1, v2, v3, a: ck.orthocenter(v1, v2, v3), "you ignored the aspect ratio"),
    (not_back, "your centre is still in the rescaled coordinates"),
])
def test_center_mistakes_are_named(student, message, capsys):
    visible, hidden, out = both(nb04.check_center, student, capsys)
    # no case has α = 1, where these could not be told from the right answer
    assert visible == 0.0 and hidden == 0.0
    assert message in out


def test_no_centre_case_has_square_pixels():
    assert all(not np.isclose(c.args[3], 1.0) for c in nb04._center_cases())


def test_the_hidden_centre_case_with_a_wrong_alpha_expects_the_library_answer():
    case = next(c for c in nb04._center_cases() if "wrong" in c.label)
    v1, v2, v3, a = case.args
    assert a == 1.1
    assert case.expected == pytest.approx(ck.image_center_from_vanishing_points(v1, v2, v3, a))
    assert np.linalg.norm(case.expected - np.array([280.0, 250.0])) > 50    # not the true one


def test_center_not_attempted(capsys):
    score, out = run(nb04.check_center, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


# -- exercise 4: the centre/aspect-ratio iteration --------------------------------------------


def refine_right(world, image, V, alpha):
    for _ in range(100):
        centre = ck.image_center_from_vanishing_points(*V, aspect_ratio=alpha)
        new = ck.calibrate_direct(world, image, centre).camera.aspect_ratio
        if abs(new - alpha) < 1e-13:
            break
        alpha = new
    return ck.image_center_from_vanishing_points(*V, aspect_ratio=new), new


def rounds(n):
    def student(world, image, V, alpha):
        for _ in range(n):
            centre = ck.image_center_from_vanishing_points(*V, aspect_ratio=alpha)
            alpha = ck.calibrate_direct(world, image, centre).camera.aspect_ratio
        return ck.image_center_from_vanishing_points(*V, aspect_ratio=alpha), alpha
    return student


@pytest.mark.parametrize("hidden", [False, True])
@pytest.mark.parametrize("student", [refine_right, rounds(25),
                                     lambda *a: [list(refine_right(*a)[0]), refine_right(*a)[1]]])
def test_refinement_right_answers_score_full(student, hidden, capsys):
    score, out = run(nb04.check_refinement, student, capsys, hidden)
    assert score == 3.0 and "✗" not in out


@pytest.mark.parametrize("student, message", [
    (rounds(1), "that is the centre after one round"),
    (lambda w, i, V, a: (ck.image_center_from_vanishing_points(*V, aspect_ratio=a), a),
     "α was never updated"),
])
def test_refinement_mistakes_are_named(student, message, capsys):
    visible, hidden, out = both(nb04.check_refinement, student, capsys)
    assert visible == 0.0 and hidden == 0.0 and message in out


def test_stopping_too_early_loses_the_noisy_case(capsys):
    visible, hidden, out = both(nb04.check_refinement, rounds(3), capsys)
    assert visible < 3.0 and hidden <= 2.25
    assert "rounds, and it has not settled" in out


@pytest.mark.parametrize("student, message", [
    (lambda *a: None, "returned None"),
    (lambda *a: (1.0, 2.0, 3.0), "return the pair (center, alpha)"),
    (lambda *a: (np.zeros(3), 1.0), "expected shape (2,)"),
])
def test_refinement_in_the_wrong_form(student, message, capsys):
    score, out = run(nb04.check_refinement, student, capsys)
    assert score == 0.0 and message in out


def test_refinement_not_attempted(capsys):
    score, out = run(nb04.check_refinement, not_attempted, capsys)
    assert score == 0.0 and "not attempted yet" in out


@pytest.mark.parametrize("check, library, name", [
    (nb04.check_vanishing_point, ck.vanishing_point, "vanishing_point"),
    (nb04.check_orthocenter, ck.orthocenter, "orthocenter"),
    (nb04.check_center, ck.image_center_from_vanishing_points,
     "image_center_from_vanishing_points"),
    (nb04.check_refinement,
     lambda w, i, V, a: (ck.refine_center_and_aspect_ratio(w, i, V, a).center, 1.0),
     "refine_center_and_aspect_ratio"),
])
def test_calling_the_library_earns_nothing(check, library, name, capsys):
    visible, hidden, out = both(check, library, capsys)
    assert (visible, hidden) == (0.0, 0.0)
    assert f"calls calibkit's own {name}" in out
