"""Tests of python -m calibkit.course (build, release, grade) on small planted notebooks.

The planted course has one notebook with two exercises (``double``, 2 points, and ``square``,
3 points) graded by checks built on :func:`calibkit.tooling.exercises.grade`, and one written answer.
Its locked setup cell reads ``factor.txt``, a data file that release and grade must bring along.
"""
# The cell headers of the planted notebook below are long, as jupytext writes them.
# ruff: noqa: E501

import contextlib
import copy
import csv
import hashlib
import io
import os
import re
import subprocess
import sys
from pathlib import Path

import jupytext
import nbformat
import pytest

from calibkit.tooling.course import (
    CODE_STUB,
    build_notebook,
    main,
    read_source,
    release,
    restore_locked_cells,
    student_version,
)

CHECKS = """\
from functools import partial

from calibkit.tooling.exercises import Case, check_scalar, grade

DOUBLE = [
    Case("x = 1", (1.0,), expected=2.0, check=partial(check_scalar, name="2x")),
    Case("x = -3", (-3.0,), expected=-6.0, check=partial(check_scalar, name="2x"), hidden=True),
]
SQUARE = [
    Case("x = 2", (2.0,), expected=4.0, check=partial(check_scalar, name="x²")),
    Case("x = 3", (3.0,), expected=9.0, check=partial(check_scalar, name="x²"), hidden=True),
]


def check_double(fn, hidden=False):
    return grade("Double", fn, DOUBLE, 2, hidden=hidden)


def check_square(fn, hidden=False):
    return grade("Square", fn, SQUARE, 3, hidden=hidden)
"""

PLANTED = '''\
# %% [markdown]
# # A planted notebook

# %% nbgrader={"grade": false, "grade_id": "setup", "locked": true, "schema_version": 3, "solution": false}
from pathlib import Path

import planted_checks as pc

FACTOR = float(Path("factor.txt").read_text())


# %% nbgrader={"grade": false, "grade_id": "double", "locked": false, "schema_version": 3, "solution": true}
def double(x):
    """Twice x."""
    ### BEGIN SOLUTION
    return FACTOR * x
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "double_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
pc.check_double(double)
### BEGIN HIDDEN TESTS
pc.check_double(double, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# Now the square.

# %% nbgrader={"grade": false, "grade_id": "square", "locked": false, "schema_version": 3, "solution": true}
def square(x):
    ### BEGIN SOLUTION
    return x * x
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "square_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
pc.check_square(square)
### BEGIN HIDDEN TESTS
pc.check_square(square, hidden=True)
### END HIDDEN TESTS

# %% [markdown] nbgrader={"grade": true, "grade_id": "why", "locked": false, "points": 1, "schema_version": 3, "solution": true}
# Doubling is linear; squaring is not.
'''

SQUARE = "def square(x):\n    return x * x"
# Unsandboxed: the sandboxed path is tested by test_grading_hostile.py.
LIMITS = ["--timeout", "10", "--notebook-timeout", "120", "--memory", "1536", "--max-output", "64",
          "--no-sandbox"]
FULL = {"double_check": 2.0, "square_check": 3.0}


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A planted course: notebooks/ (built), its student release, and its checks' module in lib/
    (on the path of this process and of the kernels)."""
    root = tmp_path_factory.mktemp("course")
    (root / "lib").mkdir()
    (root / "lib" / "planted_checks.py").write_text(CHECKS)
    patch = pytest.MonkeyPatch()
    patch.syspath_prepend(str(root / "lib"))
    patch.setenv("PYTHONPATH", os.pathsep.join([str(root / "lib"), os.environ.get("PYTHONPATH", "")]))
    source = root / "notebooks"
    source.mkdir()
    (source / "01_planted.py").write_text(PLANTED)
    (source / "factor.txt").write_text("2\n")
    build_notebook(source / "01_planted.py", timeout=60)
    release(root / "release", source=source)
    yield root
    patch.undo()


def student_copy(course, name, edits=(), drop=()):
    """A submission folder holding the released notebook with some cells changed or deleted."""
    nb = nbformat.read(course / "release" / "01_planted.ipynb", as_version=4)
    for cell in nb.cells:
        cell_id = cell.metadata.get("nbgrader", {}).get("grade_id")
        cell.source = dict(edits).get(cell_id, cell.source)
    nb.cells = [c for c in nb.cells if c.metadata.get("nbgrader", {}).get("grade_id") not in drop]
    folder = course / "submissions" / name
    folder.mkdir(parents=True)
    nbformat.write(nb, folder / "01_planted.ipynb")
    return folder


def tree_hash(folder):
    digest = hashlib.sha256()
    for path in sorted(Path(folder).rglob("*")):
        digest.update(str(path).encode() + (path.read_bytes() if path.is_file() else b""))
    return digest.hexdigest()


@pytest.fixture(scope="module")
def graded(course):
    """Grade one batch of planted submissions; rows by submission name and grade id."""
    submissions = [
        course / "notebooks" / "01_planted.ipynb",  # the instructor version, as a single file
        student_copy(course, "untouched"),
        student_copy(course, "wrong", {"double": "def double(x):\n    return 3 * x"}),
        student_copy(
            course,
            "sleepy",
            {"double": "import time\ndef double(x):\n    time.sleep(10**6)", "square": SQUARE},
        ),
        student_copy(
            course,
            "edited",
            {
                "setup": "def check_double(fn, hidden=False):\n    return 2.0",
                "double": "def double(x):\n    return 3 * x",
                "double_check": "2.0",
                "square": SQUARE,
                "square_check": "check_square(lambda x: x * x)",
            },
        ),
        student_copy(
            course,
            "deleted",
            {"double": "def double(x):\n    return x + x", "square": SQUARE},
            drop={"setup", "double_check", "square_check"},
        ),
        student_copy(
            course,
            "hog",
            {
                "double": "junk = bytearray(64 * 2**30)\ndef double(x):\n    return 2 * x",
                "square": SQUARE,
            },
        ),
        student_copy(  # 3 GB: fine for the machine, too much for the 1536 MB limit
            course,
            "hog3",
            {
                "double": "def double(x):\n    return 2 * x",
                "square": "junk = bytearray(3 * 2**30)\n" + SQUARE,
            },
        ),
        student_copy(
            course,
            "chatty",
            {
                "double": "def double(x):\n    while True:\n        print('spam' * 40)",
                "square": SQUARE,
            },
        ),
        student_copy(
            course,
            "killer",
            {"double": "import os\nos.kill(os.getpid(), 9)", "square": SQUARE},
        ),
        student_copy(
            course,
            "stubborn",
            {
                "double": (
                    "import time\ndef double(x):\n    while True:\n        try:\n"
                    "            time.sleep(100)\n        except KeyboardInterrupt:\n"
                    "            pass"
                ),
                "square": SQUARE,
            },
        ),
    ]
    truncated = course / "submissions" / "truncated"
    truncated.mkdir()
    text = (course / "submissions" / "wrong" / "01_planted.ipynb").read_text()
    (truncated / "01_planted.ipynb").write_text(text[: len(text) // 2])
    other = course / "submissions" / "other"
    other.mkdir()
    nbformat.write(
        nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1 + 1")]),
        other / "homework.ipynb",
    )
    submissions += [truncated, other]

    before = tree_hash(course / "submissions"), tree_hash(course / "notebooks")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(
            [
                "grade",
                *map(str, submissions),
                "--csv",
                str(course / "grades.csv"),
                "--source",
                str(course / "notebooks"),
                *LIMITS,
            ]
        )
    after = tree_hash(course / "submissions"), tree_hash(course / "notebooks")
    with open(course / "grades.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    by_name = {}
    for row in rows:
        by_name.setdefault(Path(row["submission"]).name, {})[row["grade_id"]] = row
    return {
        "status": status,
        "out": out.getvalue(),
        "rows": rows,
        "by": by_name,
        "unchanged": before == after,
    }


def points(rows):
    return {key: float(row["points"]) for key, row in rows.items() if row["status"] != "manual"}


# ------------------------------------------------------------------------------------ grade


def test_grading_runs_and_writes_the_csv_columns(graded):
    assert graded["status"] == 0
    assert list(graded["rows"][0]) == [
        "submission",
        "notebook",
        "grade_id",
        "points",
        "max_points",
        "status",
        "message",
        "isolation",
    ]
    assert {row["isolation"] for row in graded["rows"]} == {
        "none: sandbox turned off (--no-sandbox)"}
    assert graded["out"].startswith("isolation: none: sandbox turned off (--no-sandbox)\n")
    assert {row["status"] for row in graded["rows"]} <= {
        "ok",
        "error",
        "timeout",
        "invalid",
        "duplicate",
        "manual",
    }


def test_progress_and_summary_are_printed(graded):
    out = graded["out"]
    progress = [line for line in out.splitlines() if re.search(r"\.ipynb: .* in \d+\.\d s$", line)]
    assert len(progress) == 13  # one line per graded notebook
    assert "notebooks/01_planted.ipynb: 5 / 6 points (1 manual, 2 ok) in " in progress[0]
    table = out[out.index("submission  ") :].splitlines()
    assert re.fullmatch(r"\S*untouched +01_planted +0 / 6 points \(1 manual, 2 ok\)", table[2])


def test_instructor_version_scores_full_marks(graded):
    rows = graded["by"]["01_planted.ipynb"]
    assert points(rows) == FULL
    assert all(rows[key]["status"] == "ok" and rows[key]["message"] == "" for key in FULL)
    assert rows["why"]["status"] == "manual" and rows["why"]["message"] == "grade by hand"
    assert rows["why"]["points"] == "" and rows["why"]["max_points"] == "1.0"


def test_untouched_release_scores_zero_without_errors(graded):
    rows = graded["by"]["untouched"]
    assert points(rows) == {"double_check": 0.0, "square_check": 0.0}
    assert {row["status"] for row in rows.values()} == {"ok", "manual"}
    assert rows["double_check"]["message"] == "not attempted yet"
    assert rows["why"]["message"] == "no answer written"


def test_wrong_answer_scores_less_with_the_reason(graded):
    row = graded["by"]["wrong"]["double_check"]
    assert (row["status"], row["points"], row["max_points"]) == ("ok", "0.0", "2.0")
    assert "✗ x = 1: 2x is 3, expected 2" in row["message"]
    assert "✗ x = -3: 2x is -9, expected -6" in row["message"]


def test_endless_cell_times_out_and_an_independent_exercise_still_scores(graded):
    rows = graded["by"]["sleepy"]
    assert rows["double_check"]["status"] == "timeout"
    assert rows["double_check"]["message"] == "took longer than 10 s and was interrupted"
    assert points(rows) == {"double_check": 0.0, "square_check": 3.0}


def test_interrupt_ignoring_cell_gets_a_fresh_kernel(graded):
    rows = graded["by"]["stubborn"]
    assert rows["double_check"]["status"] == "timeout"
    assert points(rows) == {"double_check": 0.0, "square_check": 3.0}


def test_edited_locked_cells_are_restored(graded):
    rows = graded["by"]["edited"]
    assert points(rows) == {"double_check": 0.0, "square_check": 3.0}
    assert "2x is 3, expected 2" in rows["double_check"]["message"]


def test_deleted_locked_cells_are_reinserted(graded):
    assert points(graded["by"]["deleted"]) == FULL


def test_memory_hog_is_stopped_and_reported(graded):
    rows = graded["by"]["hog"]
    assert rows["double_check"]["status"] == "error"
    assert "raised MemoryError" in rows["double_check"]["message"]
    assert "memory limit is 1536 MB" in rows["double_check"]["message"]
    assert points(rows)["square_check"] == 3.0


def test_memory_limit_is_the_one_asked_for(graded):
    rows = graded["by"]["hog3"]
    assert points(rows) == {"double_check": 2.0, "square_check": 0.0}
    assert rows["square_check"]["message"] == (
        "raised NameError: name 'square' is not defined; "
        "before it: cell 5 raised MemoryError (the memory limit is 1536 MB)"
    )


def test_a_function_printing_without_end_is_silenced_and_times_out(graded):
    rows = graded["by"]["chatty"]  # what it prints while graded goes nowhere, so nothing is cut
    assert rows["double_check"]["status"] == "timeout"
    assert points(rows)["square_check"] == 3.0


def test_killed_kernel_is_restarted_and_later_cells_run(graded):
    rows = graded["by"]["killer"]
    assert rows["double_check"]["status"] == "error"
    assert "killed the kernel" in rows["double_check"]["message"]
    assert points(rows)["square_check"] == 3.0


def test_truncated_notebook_is_invalid(graded):
    (row,) = graded["by"]["truncated"].values()
    assert row["status"] == "invalid"
    assert row["message"].startswith("not a readable notebook: NotJSONError")


def test_notebook_of_another_course_is_reported(graded):
    (row,) = graded["by"]["other"].values()
    assert (row["notebook"], row["status"]) == ("homework.ipynb", "invalid")
    assert row["message"] == "matches no notebook of this course, by name or by grade_id"


def test_student_and_instructor_files_are_unchanged(graded):
    assert graded["unchanged"]


def test_grade_refuses_a_source_without_notebooks(tmp_path, capsys):
    assert (
        main(["grade", str(tmp_path), "--csv", str(tmp_path / "g.csv"), "--source", str(tmp_path)])
        == 2
    )
    assert "no instructor notebooks (NN_topic.py) in " in capsys.readouterr().err


def test_release_outside_the_repository_says_how_to_run_it(tmp_path, capsys):
    empty = tmp_path / "notebooks"
    assert main(["release", str(tmp_path / "out"), "--source", str(empty)]) == 2
    assert capsys.readouterr().err == (
        f"release: no instructor notebooks (NN_topic.py) in {empty.resolve()}: run the command "
        "in the course's repository, or give --source path/to/notebooks\n")
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------- restoring cells


def _cell(grade_id, source, **nbgrader):
    meta = {"grade_id": grade_id, "schema_version": 3, **nbgrader} if grade_id else {}
    cell = nbformat.v4.new_code_cell(source, metadata={"nbgrader": meta} if meta else {})
    cell.id = grade_id or source
    return cell


def test_restore_puts_deleted_cells_next_to_their_old_neighbours():
    instructor = nbformat.v4.new_notebook(
        cells=[
            _cell("a", "a = 1", locked=True),
            _cell("s1", "answer 1", solution=True),
            _cell("g1", "check 1", grade=True, locked=True, points=1),
            _cell(None, "narrative"),
            _cell("s2", "answer 2", solution=True),
            _cell("g2", "check 2", grade=True, locked=True, points=1),
        ]
    )
    student = copy.deepcopy(instructor)
    student.cells = [student.cells[i] for i in (1, 3, 4, 5)]  # "a" and "g1" deleted
    student.cells[0].source = "my answer 1"
    student.cells.insert(1, _cell(None, "my helper"))
    student.cells[-1].source = "forged check 2"
    student.cells.append(copy.deepcopy(student.cells[-1]))  # a duplicate of g2
    merged = restore_locked_cells(student, instructor)
    assert [c.source for c in merged.cells] == [
        "a = 1",
        "my answer 1",
        "check 1",
        "my helper",
        "narrative",
        "answer 2",
        "check 2",
    ]
    assert student.cells[-1].source == "forged check 2"  # the submission is not modified


# ------------------------------------------------------------------------------- release


def test_release_refuses_outdir_inside_notebooks(course, capsys):
    source = course / "notebooks"
    for outdir in (source, source / "release"):
        with pytest.raises(ValueError, match="OUTDIR must be outside"):
            release(outdir, source=source)
        assert main(["release", str(outdir), "--source", str(source)]) == 2
    assert "OUTDIR must be outside" in capsys.readouterr().err
    assert not (source / "release").exists()


def test_release_has_no_outputs_solutions_or_hidden_tests(course):
    released = nbformat.read(course / "release" / "01_planted.ipynb", as_version=4)
    instructor = read_source(course / "notebooks" / "01_planted.py")
    text = "\n".join(cell.source for cell in released.cells)
    assert "return 2 * x" not in text and "return x * x" not in text
    assert "HIDDEN" not in text and "SOLUTION" not in text
    assert "check_double(double, hidden=True)" not in text
    assert "Doubling is linear" not in text
    for cell in released.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
    assert [c.metadata for c in released.cells] == [c.metadata for c in instructor.cells]
    assert [c.id for c in released.cells] == [c.id for c in instructor.cells]
    by_id = {c.metadata.get("nbgrader", {}).get("grade_id"): c.source for c in released.cells}
    assert by_id["double"] == (
        'def double(x):\n    """Twice x."""\n    # YOUR CODE HERE\n    raise NotImplementedError()'
    )
    assert by_id["double_check"] == "pc.check_double(double)"
    assert by_id["why"] == "YOUR ANSWER HERE"
    assert (course / "release" / "factor.txt").read_text() == "2\n"


def test_release_writes_the_paired_py(course):
    paired = jupytext.read(course / "release" / "01_planted.py")
    released = nbformat.read(course / "release" / "01_planted.ipynb", as_version=4)
    assert [(c.cell_type, c.source, c.metadata) for c in paired.cells] == [
        (c.cell_type, c.source, c.metadata) for c in released.cells
    ]


def test_student_version_stubs_keep_indentation_and_surrounding_lines():
    nb = nbformat.v4.new_notebook(
        cells=[
            _cell(
                "s",
                "def f(x):\n    y = x\n    ### BEGIN SOLUTION\n    y += 1\n    ### END SOLUTION\n"
                "    return y",
                solution=True,
            ),
            _cell("t", "total = 0\n### BEGIN SOLUTION\ntotal = 1\n### END SOLUTION", solution=True),
            _cell("u", "no markers at all", solution=True),
        ]
    )
    stubbed = [cell.source for cell in student_version(nb).cells]
    assert stubbed[0] == (
        "def f(x):\n    y = x\n    # YOUR CODE HERE\n    raise NotImplementedError()\n    return y"
    )
    assert stubbed[1] == "total = 0\n" + "\n".join(CODE_STUB)
    assert stubbed[2] == "\n".join(CODE_STUB)


def test_student_version_rejects_unclosed_markers():
    nb = nbformat.v4.new_notebook(cells=[_cell("s", "### BEGIN SOLUTION\nx = 1", solution=True)])
    with pytest.raises(ValueError, match="without '### END SOLUTION'"):
        student_version(nb)


# --------------------------------------------------------------------------------- build


def test_build_is_deterministic_and_stores_outputs(course, capsys):
    target = course / "notebooks" / "01_planted.ipynb"
    first = target.read_bytes()
    assert main(["build", str(course / "notebooks" / "01_planted.py")]) == 0
    assert "01_planted.py: " in capsys.readouterr().out
    assert target.read_bytes() == first
    nb = nbformat.read(target, as_version=4)
    assert nb.metadata.kernelspec.name == "python3"
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    assert [cell.execution_count for cell in code] == list(range(1, len(code) + 1))
    grading = [cell for cell in code if cell.metadata["nbgrader"].get("grade")]
    assert [cell.outputs[-1]["data"]["text/plain"] for cell in grading] == ["2.0", "3.0"]


def test_build_fails_loudly_naming_the_cell(tmp_path, capsys):
    source = tmp_path / "02_broken.py"
    source.write_text("# %%\nx = 1\n\n# %%\n1 / 0\n")
    assert main(["build", str(source)]) == 1
    err = capsys.readouterr().err
    assert "cell 1 ('1 / 0') raised ZeroDivisionError: division by zero" in err
    assert not source.with_suffix(".ipynb").exists()


def test_module_runs_as_a_command():
    result = subprocess.run(
        [sys.executable, "-m", "calibkit.course", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0
    assert "build" in result.stdout and "release" in result.stdout and "grade" in result.stdout
