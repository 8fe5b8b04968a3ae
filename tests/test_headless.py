"""Headless execution of the widget notebooks, the way nbconvert and nbgrader run them.

``jupyter nbconvert --execute`` and nbgrader drive the kernel with a plain
``nbclient.NotebookClient``, which mirrors every Output widget and, for ``ipywidgets.interact``,
used to hang now and then (jupyter/nbclient#312; see :func:`calibkit.widgets.interact`).  The
course's own builds and graders work around it; these tests run the notebooks as a student's
or an instructor's tools do, with nothing patched.
"""

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from calibkit.course import release_notebook, support_files

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
WIDGET_NOTEBOOKS = [p for p in SOURCES if "interact(" in p.read_text()]

#: Per cell, in seconds: far above any cell's run time (the slowest take a few seconds), so that
#: only a hang reaches it.
CELL_TIMEOUT = 600


def test_there_are_widget_notebooks():
    assert len(WIDGET_NOTEBOOKS) >= 8, [p.name for p in WIDGET_NOTEBOOKS]


@pytest.mark.parametrize("source", SOURCES, ids=[p.stem for p in SOURCES])
def test_widgets_use_the_course_interact(source):
    """ipywidgets' own interact captures its output with an Output widget (the hang); every
    widget cell calls calibkit.widgets.interact instead."""
    text = source.read_text()
    plain = re.findall(r"(?<![\w.])(?:widgets\.|ipywidgets\.)?interact(?:_manual)?\(", text)
    assert not plain, f"{source.name}: use ck.widgets.interact, not {plain}"
    assert "interactive_output(" not in text and "widgets.Output(" not in text


@pytest.mark.parametrize("source", WIDGET_NOTEBOOKS, ids=[p.stem for p in WIDGET_NOTEBOOKS])
def test_student_version_executes_headless(source, tmp_path):
    """The student release, executed by a plain nbclient (nbconvert's and nbgrader's engine)."""
    released = release_notebook(source, tmp_path)
    for data in support_files(NOTEBOOKS):
        (tmp_path / data.name).write_bytes(data.read_bytes())
    nb = nbformat.read(released, as_version=4)
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    views = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs
             if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert views, "no widget was displayed"
    streams = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs
               if o.output_type == "stream" and o.name == "stderr"]
    assert not streams, [o.text[:200] for o in streams]
