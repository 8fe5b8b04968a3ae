"""The exercise checks against a corpus of student answers written outside the project.

tests/student_corpus/ holds 359 answers to the 32 auto-graded exercises, written by a helper
who read only the student release (not the checks, their tests or the solutions): right
answers, valid variants and typical mistakes, each with a one-line description.  This file
asserts, for every answer:

- a right answer or a valid variant gets full marks, visible and final (except the few the
  corpus calls right that are not, listed in ``NOT_RIGHT`` with the reason: those must lose
  points);
- a mistake scores below full on the visible cases and at most 3/4 of the points in the end;
- for the development quarter (``measure.split``), read while the checks were fixed: the first
  failure the student sees contains the mistake's keyword (keywords.py), i.e. names it.

The held-out three quarters were only measured, never read for fixing (see the report in
README.md); where one of them is still misgraded it is marked here with the reason.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "student_corpus"))
from measure import NOTEBOOKS, answers, grade, split  # noqa: E402

#: Answers the corpus calls right that are not: they must lose points.
NOT_RIGHT = {
    "de_right_rq": "an RQ decomposition of M[:, :3] keeps the skew inside K, so on a noisy M its "
                   "R differs from the seven steps' by ~1e-3; the exercise asks for the seven "
                   "steps of §3.2 (the chapter's camera has no skew)",
    "rr_right_polar": "scipy.linalg.polar is the nearest orthogonal matrix itself: the prompt asks "
                      "for eq. (16)-(17) with np.linalg.svd, and the reference rule names polar",
    "ar_var_scipy": "scipy's Rotation.as_euler finds the angles, gimbal lock included: it does "
                    "the whole of exercise 4, whose prompt now says that it scores 0",
}

#: Answers the corpus calls mistakes that are right under the exercise's stated conventions:
#: they must get full marks.
NOT_A_MISTAKE = {
    "ws_tight_tol": "an orthogonality tolerance of 1e-12: the prompt now says that rounding leaves "
                    "R R^T - I at ~1e-15 and step 6's rows miss by 1e-3 or more, so any "
                    "tolerance between is right",
    "ho_h33_lstsq": "h33 = 1 by least squares is another valid DLT: it gives the same H on exact "
                    "corners and an RMS image error within 2 % of the SVD's with noise",
}

#: Answers still misgraded, with the reason.
KNOWN = {
    "ho_no_normalisation": "in float64 the unnormalised DLT is as accurate as the normalised one "
                           "on every view tried (RMS image error within 0.05 %), so no output "
                           "tells it apart; the exercise's normalisation cannot be graded by "
                           "the result",
    "ws_det_means_2": "it fails only the step-6 cases (4 of 51); with equal case weights every "
                      "other slip is tied to its own behaviour, and a quarter of the cases for "
                      "each of five slips leaves none for the sound calibrations",
    "pd_min_sign": "the smaller of |M - P| and |M + P| differs from the determinant's sign only "
                   "when the two matrices' det signs disagree in a way the closer sign hides; "
                   "3 of 17 cases catch it",
}


def _params():
    for nb in NOTEBOOKS:
        for answer in answers(nb):
            marks = []
            if answer["name"] in KNOWN:
                marks.append(pytest.mark.xfail(strict=True, reason=KNOWN[answer["name"]]))
            yield pytest.param(nb, answer, id=f"{nb}-{answer['name']}", marks=marks)


@pytest.mark.parametrize(("nb", "answer"), list(_params()))
def test_corpus_answer_is_graded_right(nb, answer):
    visible, points, first, out = grade(nb, answer, False)
    final, _, _, out_h = grade(nb, answer, True)
    right = (answer["kind"] in ("right", "variant") and answer["name"] not in NOT_RIGHT) or \
        answer["name"] in NOT_A_MISTAKE
    if right:
        assert visible == points and final == points, out + out_h
        return
    assert visible < points, out
    assert final <= 0.75 * points, out_h
    if answer["kind"] == "mistake" and split(answer["name"]) == "dev" and \
            answer["name"] not in NOT_RIGHT:
        assert answer["keyword"], f"no keyword for the development answer {answer['name']}"
        assert answer["keyword"] in first, f"{answer['mistake']}\n{out}"


def test_the_development_quarter_is_a_quarter():
    names = [a["name"] for nb in NOTEBOOKS for a in answers(nb)]
    dev = [n for n in names if split(n) == "dev"]
    assert len(names) == len(set(names)) and 0.2 < len(dev) / len(names) < 0.3
