"""The student's path through the released course (issue 15, "the student's path").

- In the student release, every manually graded answer cell (a written question's
  ``YOUR ANSWER HERE`` cell) comes right after the markdown cell that asks the question, and that
  cell says how many points the answer is worth: the question survives the release.
- Notebook 08 without its real data: "Run All" goes through, the cells that need the data say
  that they are missing, and both exercises (which need no data) run and score, in the
  instructor's version (full points) and in the student release (not attempted yet, 0 points).
"""

import re
from pathlib import Path

import nbformat
import pytest

from calibkit.tooling import course

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"


@pytest.fixture(scope="module")
def released(tmp_path_factory):
    outdir = tmp_path_factory.mktemp("release") / "my-course"
    course.release(outdir, source=NOTEBOOKS)
    return outdir


def manual_answers(nb):
    """``(index, cell)`` of each manually graded answer cell."""
    return [(i, cell) for i, cell in enumerate(nb.cells) if course.is_manual(cell)]


def test_the_course_has_written_questions(released):
    count = sum(len(manual_answers(nbformat.read(p, as_version=4)))
                for p in sorted(released.glob("*.ipynb")))
    assert count >= 5


@pytest.mark.parametrize("name", sorted(p.stem for p in NOTEBOOKS.glob("[0-9][0-9]_*.py")))
def test_every_written_answer_follows_its_question(released, name):
    nb = nbformat.read(released / f"{name}.ipynb", as_version=4)
    for index, cell in manual_answers(nb):
        grade_id = course.grade_id(cell)
        assert "YOUR ANSWER HERE" in cell.source, grade_id
        assert index > 0, f"{grade_id}: the answer cell is the first cell"
        question = nb.cells[index - 1]
        assert question.cell_type == "markdown", f"{grade_id}: no question cell before it"
        assert not course.nbgrader(question).get("solution"), \
            f"{grade_id}: the cell before the answer is another answer cell"
        points = course.nbgrader(cell)["points"]
        assert re.search(rf"\b{points:g} points?\b", question.source), \
            f"{grade_id}: the question before the answer does not say '{points:g} points'"
        asks = r"\b(explain|derive|prove|compare|write|show|state)\b"
        assert "?" in question.source or re.search(asks, question.source, re.IGNORECASE), \
            f"{grade_id}: the cell before the answer asks nothing"


def test_a_question_inside_the_answer_cell_is_caught(released):
    """The test above fails for the layout it forbids: question text inside the answer cell."""
    nb = nbformat.v4.new_notebook()
    answer = nbformat.v4.new_markdown_cell(
        "**Question (2 points).** Why?\n\n**Model answer.** Because.",
        metadata={"nbgrader": {"grade": True, "solution": True, "locked": False,
                               "points": 2, "grade_id": "q", "schema_version": 3}})
    nb.cells = [nbformat.v4.new_markdown_cell("# Title"), answer]
    student = course.student_version(nb)
    index, cell = manual_answers(student)[0]
    assert cell.source.strip() == "YOUR ANSWER HERE"
    assert not re.search(r"\b2 points?\b", student.cells[index - 1].source)


# ------------------------------------------------------------------ notebook 08 without data


def run_without_data(path, tmp_path, monkeypatch):
    monkeypatch.setenv("CALIBKIT_DATA", str(tmp_path / "no-data-here"))
    nb = nbformat.read(path, as_version=4)
    course.execute_notebook(nb, tmp_path, timeout=120)
    return nb


def cell_text(cell):
    return "".join(o.get("text", "") for o in cell.get("outputs", []) if "text" in o)


@pytest.mark.parametrize("version", ["instructor", "student"])
def test_notebook_08_runs_without_its_data(version, released, tmp_path, monkeypatch):
    source = NOTEBOOKS if version == "instructor" else released
    nb = run_without_data(source / "08_real_data.ipynb", tmp_path, monkeypatch)
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    first = next(cell_text(c) for c in nb.cells if c.cell_type == "code" and cell_text(c))
    assert "The real data are missing: real data not found at" in first
    missing = [c for c in nb.cells if "the real data are missing" in cell_text(c)]
    assert len(missing) >= 10                      # every data cell says so
    grading = [c for c in nb.cells if course.is_autograded(c)]
    assert len(grading) == 2
    for cell in grading:
        text = cell_text(cell)
        if version == "instructor":
            assert text.rstrip().endswith("Score: 2 / 2"), text
        else:
            assert "not attempted yet" in text, text
