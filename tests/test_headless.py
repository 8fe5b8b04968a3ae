"""Headless execution of the widget notebooks, the way nbconvert and nbgrader run them.

``jupyter nbconvert --execute`` and nbgrader drive the kernel with a plain
``nbclient.NotebookClient``, which mirrors every Output widget and, for ``ipywidgets.interact``,
used to hang now and then (jupyter/nbclient#312; see :func:`calibkit.tooling.widgets.interact`).
The
course's own builds and graders work around it; these tests run the notebooks as a student's
or an instructor's tools do, with nothing patched.
"""

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.output_widget import OutputWidget

from calibkit.tooling.course import release_notebook, support_files

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
WIDGET_NOTEBOOKS = [p for p in SOURCES if "interact(" in p.read_text()]

#: Per cell, in seconds: far above any cell's run time (the slowest take a few seconds), so that
#: only a hang reaches it.
CELL_TIMEOUT = 600


class CountingOutputWidget(OutputWidget):
    """nbclient's Output widget mirror, unchanged, counting the messages it sends the kernel.

    Each one goes out on the shell channel while nbclient waits there for the cell's reply:
    the race behind the hang.  Class-level count, reset by :func:`counting_client`.
    """

    sent = 0

    def send(self, *args, **kwargs):
        type(self).sent += 1
        return super().send(*args, **kwargs)


def counting_client(nb, path):
    CountingOutputWidget.sent = 0
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(path)}})
    client.widget_registry = {"@jupyter-widgets/output": {"OutputModel": CountingOutputWidget}}
    return client


def one_widget_notebook(call):
    """A notebook with one widget cell: a print and a figure, as the course's callbacks do."""
    setup = ("%matplotlib inline\nimport ipywidgets as widgets\nimport matplotlib.pyplot as plt\n"
             "import calibkit as ck\n")
    cell = ("def show(x=1.0):\n    print('x =', x)\n    plt.plot([0, x], [0, 1])\n"
            "    plt.show()\n\n"
            f"ui = {call}(show, x=widgets.FloatSlider(value=1.0, min=0.0, max=5.0))")
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(setup),
                                           nbformat.v4.new_code_cell(cell)])


@pytest.mark.parametrize("call, echoes", [("widgets.interact", True),
                                          ("ck.widgets.interact", False)])
def test_only_ipywidgets_interact_makes_nbclient_echo(call, echoes, tmp_path):
    """The mechanism, deterministically: ipywidgets' interact makes nbclient send the widget's
    outputs back to the kernel during the cell (the race that can lose the reply); the course's
    interact gives it nothing to send."""
    nb = one_widget_notebook(call)
    counting_client(nb, tmp_path).execute()
    assert (CountingOutputWidget.sent > 0) is echoes, CountingOutputWidget.sent


def test_there_are_widget_notebooks():
    assert len(WIDGET_NOTEBOOKS) >= 8, [p.name for p in WIDGET_NOTEBOOKS]


@pytest.mark.parametrize("source", SOURCES, ids=[p.stem for p in SOURCES])
def test_widgets_use_the_course_interact(source):
    """ipywidgets' own interact captures its output with an Output widget (the hang); every
    widget cell calls calibkit.tooling.widgets.interact instead."""
    text = source.read_text()
    plain = re.findall(r"(?<![\w.])(?:widgets\.|ipywidgets\.)?interact(?:_manual)?\(", text)
    assert not plain, f"{source.name}: use ck.widgets.interact, not {plain}"
    assert "interactive_output(" not in text and "widgets.Output(" not in text


@pytest.mark.parametrize("source", WIDGET_NOTEBOOKS, ids=[p.stem for p in WIDGET_NOTEBOOKS])
def test_student_version_executes_headless(source, tmp_path):
    """The student release, executed by nbclient (nbconvert's and nbgrader's engine) with its
    own Output widget mirror, which never has to echo anything to the kernel."""
    released = release_notebook(source, tmp_path)
    for data in support_files(NOTEBOOKS):
        (tmp_path / data.name).write_bytes(data.read_bytes())
    nb = nbformat.read(released, as_version=4)
    counting_client(nb, tmp_path).execute()
    assert CountingOutputWidget.sent == 0, "an Output widget echoed its outputs to the kernel"
    views = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs
             if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert views, "no widget was displayed"
    streams = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs
               if o.output_type == "stream" and o.name == "stderr"]
    assert not streams, [o.text[:200] for o in streams]
