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
NOT_RIGHT = {}

#: Held-out answers still misgraded: name -> why (measured, not fixed against).
KNOWN = {}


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
    right = answer["kind"] in ("right", "variant") and answer["name"] not in NOT_RIGHT
    if right:
        assert visible == points and final == points, out + out_h
        return
    assert visible < points, out
    assert final <= 0.75 * points, out_h
    if answer["kind"] == "mistake" and split(answer["name"]) == "dev":
        assert answer["keyword"], f"no keyword for the development answer {answer['name']}"
        assert answer["keyword"] in first, f"{answer['mistake']}\n{out}"


def test_the_development_quarter_is_a_quarter():
    names = [a["name"] for nb in NOTEBOOKS for a in answers(nb)]
    dev = [n for n in names if split(n) == "dev"]
    assert len(names) == len(set(names)) and 0.2 < len(dev) / len(names) < 0.3
