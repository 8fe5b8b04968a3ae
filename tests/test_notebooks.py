"""Checks of the notebooks in notebooks/: pairing, execution, nbgrader format, release, grading.

One test per notebook and check. The slow ones execute the notebook again: the student release
top to bottom, and the instructor version through ``python -m calibkit.course grade``.
"""

import re
from pathlib import Path

import jupytext
import nbformat
import pytest

from calibkit.beyond.datasets import data_directory
from calibkit.tooling.course import (
    BEGIN_SOLUTION,
    END_SOLUTION,
    Limits,
    execute_notebook,
    grade_submissions,
    is_autograded,
    nbgrader,
    release_notebook,
    support_files,
)

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PAIRS = sorted(NOTEBOOKS.glob("*.ipynb"))
GRADE_ID = re.compile(r"^[a-zA-Z0-9_-]*$")

per_notebook = pytest.mark.parametrize("path", PAIRS, ids=[p.stem for p in PAIRS])


def read(path):
    return nbformat.read(path, as_version=4)


def code_cells(nb):
    return [cell for cell in nb.cells if cell.cell_type == "code"]


@per_notebook
def test_ipynb_matches_its_py(path):
    source = path.with_suffix(".py")
    assert source.exists(), f"{path.name} has no paired {source.name}"
    paired, stored = jupytext.read(source), read(path)
    assert [(c.cell_type, c.source) for c in paired.cells] == [
        (c.cell_type, c.source) for c in stored.cells
    ], f"{path.name} is out of date: run python -m calibkit.course build {source}"
    for text_cell, cell in zip(paired.cells, stored.cells, strict=True):
        for key in ("tags", "nbgrader"):
            assert text_cell.metadata.get(key) == cell.metadata.get(key), cell.source[:60]


@per_notebook
def test_ipynb_is_executed_with_outputs(path):
    cells = [cell for cell in code_cells(read(path)) if cell.source.strip()]
    counts = [cell.execution_count for cell in cells]
    assert counts == list(range(1, len(cells) + 1)), "not executed top to bottom in one run"
    assert any(cell.outputs for cell in cells), "no outputs stored"
    for cell in cells:
        errors = [out for out in cell.outputs if out.output_type == "error"]
        assert not errors, f"stored error in {cell.source[:60]!r}"


@per_notebook
def test_nbgrader_format(path):
    nb = read(path)
    ids = [nbgrader(cell)["grade_id"] for cell in nb.cells if nbgrader(cell)]
    assert len(ids) == len(set(ids)), f"duplicate grade_id: {sorted(ids)}"
    for cell in nb.cells:
        meta = nbgrader(cell)
        if not meta:
            continue
        where = f"{meta.get('grade_id')!r}"
        assert GRADE_ID.match(meta["grade_id"]) and meta["grade_id"], where
        assert meta.get("schema_version") == 3, where
        assert {"grade", "solution", "locked"} <= set(meta), where
        if meta["grade"]:
            assert isinstance(meta.get("points"), int | float) and meta["points"] > 0, where
        if meta["solution"]:
            assert meta["locked"] is False, f"{where}: a student must be able to edit it"
        if meta["solution"] and cell.cell_type == "code":
            assert BEGIN_SOLUTION in cell.source and END_SOLUTION in cell.source, where
        if is_autograded(cell):
            assert meta["locked"] is True, where
            code = [line for line in cell.source.splitlines() if line.strip()[:1] not in "#"]
            assert code and "ck.exercises." in code[-1], f"{where}: last code line {code[-1:]}"


@per_notebook
def test_widget_cells_ignore_output(path):
    for cell in code_cells(read(path)):
        if re.search(r"\binteract(_manual)?\(", cell.source):
            assert "nbval-ignore-output" in cell.metadata.get("tags", []), cell.source[:60]


def skip_without_data(path):
    """Skip a notebook that reads the real data (calibkit.beyond.datasets) when they are absent."""
    if "datasets" in path.with_suffix(".py").read_text():
        try:
            data_directory()
        except FileNotFoundError as error:
            pytest.skip(f"{path.name} needs the real data: {error}")


@per_notebook
def test_student_release_runs_top_to_bottom(path, tmp_path):
    skip_without_data(path)
    released = release_notebook(path.with_suffix(".py"), tmp_path)
    for data in support_files(NOTEBOOKS):
        (tmp_path / data.name).write_bytes(data.read_bytes())
    execute_notebook(read(released), tmp_path, timeout=600)


@per_notebook
def test_instructor_version_scores_full_marks(path, tmp_path):
    skip_without_data(path)
    limits = Limits(cell_timeout=600, notebook_timeout=3600)
    rows = grade_submissions([path], tmp_path / "grades.csv", source=NOTEBOOKS, limits=limits)
    graded = [row for row in rows if row.status != "manual"]
    assert graded, f"{path.name} has no auto-graded cells"
    for row in graded:
        assert (row.status, row.points) == ("ok", row.max_points), row
