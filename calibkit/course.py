"""Instructor tools for the course notebooks: ``python -m calibkit.course build|release|grade``.

``build [NOTEBOOK.py ...]``
    Regenerate each ``notebooks/NN_topic.ipynb`` from its jupytext source ``NN_topic.py``, execute
    it in ``notebooks/`` and store it with its outputs, deterministically (stable cell ids and
    metadata), so that rebuilding changes only outputs that really changed.
``release OUTDIR``
    Write the student version of every notebook into ``OUTDIR``: solutions replaced by
    ``raise NotImplementedError()`` stubs, written answers by ``YOUR ANSWER HERE``, hidden tests
    removed, outputs cleared, nbgrader metadata kept.
``grade SUBMISSION... --csv FILE``
    Grade submitted notebooks, each in a fresh kernel under time, memory and output limits,
    after restoring the locked cells from the instructor's version; one CSV row per graded cell.

The exercises follow nbgrader's format (schema version 3), so real nbgrader accepts the same
notebooks: a solution cell holds the answer between ``### BEGIN SOLUTION`` and
``### END SOLUTION``; the locked grading cell after it ends in a call into
:mod:`calibkit.exercises` that prints feedback and returns the points earned, the number both
nbgrader and :func:`grade_submissions` record.
"""

from __future__ import annotations

import argparse
import asyncio
import copy
import csv
import hashlib
import json
import math
import re
import shutil
import sys
import tempfile
import time
import uuid
from collections.abc import Iterable, Sequence
from dataclasses import astuple, dataclass, fields, replace
from pathlib import Path
from queue import Empty

import jupytext
import nbformat
from jupyter_client.manager import AsyncKernelManager
from jupyter_client.utils import ensure_async
from jupyter_core.paths import jupyter_runtime_dir
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError, DeadKernelError
from nbclient.output_widget import OutputWidget
from nbformat import NotebookNode
from traitlets import Integer

__all__ = [
    "BuildError",
    "Limits",
    "Row",
    "build_notebook",
    "execute_notebook",
    "grade_submissions",
    "main",
    "read_source",
    "release",
    "release_notebook",
    "restore_locked_cells",
    "student_version",
    "support_files",
]

BEGIN_SOLUTION, END_SOLUTION = "### BEGIN SOLUTION", "### END SOLUTION"
BEGIN_HIDDEN, END_HIDDEN = "### BEGIN HIDDEN TESTS", "### END HIDDEN TESTS"
CODE_STUB = ("# YOUR CODE HERE", "raise NotImplementedError()")
ANSWER_STUB = "YOUR ANSWER HERE"
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
# The cell and notebook metadata that the .py sources keep (as in jupytext.toml).
JUPYTEXT_FILTERS = {
    "notebook_metadata_filter": "-all",
    "cell_metadata_filter": "tags,nbgrader,-all",
}
NOTEBOOKS = Path("notebooks")
# Files in notebooks/ that only the test suite reads (nbval's output sanitizers).
MAINTAINER_FILES = {"sanitize.cfg"}


# ------------------------------------------------------------------------ reading notebooks


def is_notebook_source(path: Path) -> bool:
    """Whether ``path`` is a jupytext ``py:percent`` notebook (a ``.py`` with ``# %%`` cells)."""
    if path.suffix != ".py" or not path.is_file():
        return False
    return any(line.startswith("# %%") for line in path.read_text().splitlines())


def notebook_sources(folder: Path) -> list[Path]:
    """The notebook sources ``*.py`` of ``folder``, sorted by name."""
    return sorted(path for path in Path(folder).glob("*.py") if is_notebook_source(path))


def read_source(path: Path) -> NotebookNode:
    """Read a notebook source with jupytext and give it stable metadata and cell ids.

    Parameters
    ----------
    path : Path
        A ``py:percent`` notebook.

    Returns
    -------
    NotebookNode
        The notebook, with kernelspec ``python3`` and cell ids derived from the cells
        themselves (the ``grade_id`` of nbgrader cells, else a hash of type and source), so that
        the same source always gives the same notebook and the released and instructor versions
        share their ids.
    """
    nb = jupytext.read(path, fmt="py:percent")
    nb.metadata = NotebookNode(kernelspec=dict(KERNELSPEC))
    used: set[str] = set()
    for cell in nb.cells:
        base = grade_id(cell) or ""
        if not re.fullmatch(r"[a-zA-Z0-9_-]{1,60}", base):
            base = hashlib.sha1((cell.cell_type + "\n" + cell.source).encode()).hexdigest()[:12]
        cell.id, suffix = base, 1
        while cell.id in used:
            suffix += 1
            cell.id = f"{base}-{suffix}"
        used.add(cell.id)
    return nb


def nbgrader(cell: dict) -> dict:
    """The cell's nbgrader metadata (empty if none, or if it is not a dict)."""
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return meta if isinstance(meta, dict) else {}


def grade_id(cell: dict) -> str | None:
    """The cell's nbgrader ``grade_id``, or ``None``."""
    value = nbgrader(cell).get("grade_id")
    return value if isinstance(value, str) and value else None


def is_autograded(cell: dict) -> bool:
    """A grading cell: nbgrader ``grade`` without ``solution``, scored by running it."""
    meta = nbgrader(cell)
    return bool(meta.get("grade")) and not meta.get("solution")


def is_manual(cell: dict) -> bool:
    """A written (or manually graded code) answer: nbgrader ``grade`` and ``solution``."""
    meta = nbgrader(cell)
    return bool(meta.get("grade")) and bool(meta.get("solution"))


def is_protected(cell: dict) -> bool:
    """A cell the student may not change: locked, or a grading cell."""
    return grade_id(cell) is not None and (
        bool(nbgrader(cell).get("locked")) or is_autograded(cell)
    )


def write_notebook(nb: NotebookNode, path: Path) -> None:
    """Write ``nb`` as ``.ipynb`` (nbformat's sorted keys, one-space indent, final newline)."""
    nbformat.write(nb, str(path))


# ---------------------------------------------------------------------------------- kernels


# Runs as the kernel's first process: set the limits, then become the kernel itself.
_LIMITED_LAUNCH = (
    "import os, resource, sys; limit = int(sys.argv[1]); "
    "resource.setrlimit(resource.RLIMIT_AS, (limit, limit)); "
    "resource.setrlimit(resource.RLIMIT_CORE, (0, 0)); "
    "os.execv(sys.argv[2], sys.argv[2:])"
)


class _KernelManager(AsyncKernelManager):
    """A local kernel over IPC sockets, under an address-space limit if ``memory_bytes`` > 0."""

    memory_bytes = Integer(0)

    def __init__(self, **kwargs) -> None:
        runtime = Path(jupyter_runtime_dir())
        runtime.mkdir(parents=True, exist_ok=True)
        # An absolute socket path: the kernel runs in another folder than this process.
        super().__init__(
            transport="ipc", ip=str(runtime / f"kernel-{uuid.uuid4().hex[:12]}"), **kwargs
        )

    def format_kernel_cmd(self, extra_arguments: list[str] | None = None) -> list[str]:
        command = super().format_kernel_cmd(extra_arguments)
        if not self.memory_bytes:
            return command
        return [sys.executable, "-c", _LIMITED_LAUNCH, str(self.memory_bytes), *command]


# ------------------------------------------------------------------------------------ build


class BuildError(RuntimeError):
    """A cell of a notebook raised while it was built."""


def build_notebook(source: Path, *, timeout: int = 600) -> float:
    """Regenerate ``source``'s ``.ipynb``, executed, with its outputs.

    Parameters
    ----------
    source : Path
        The notebook's ``.py``; the kernel runs in its folder.
    timeout : int, optional
        Seconds allowed for each cell.

    Returns
    -------
    float
        The execution time in seconds.

    Raises
    ------
    BuildError
        If a cell raises or times out; the ``.ipynb`` is then left as it was.
    """
    source = Path(source)
    nb = read_source(source)
    start = time.monotonic()
    try:
        execute_notebook(nb, source.parent, timeout=timeout)
    except BuildError as error:
        raise BuildError(f"{source}: {error}") from None
    _number_widget_views(nb)
    write_notebook(nb, source.with_suffix(".ipynb"))
    return time.monotonic() - start


class _LocalOutputWidget(OutputWidget):
    """nbclient's stand-in for an Output widget, minus the echo of its state to the kernel.

    nbclient sends the captured outputs back to the kernel on the shell channel while it is still
    waiting for the cell's reply, and about one run in five the reply is then lost: the cell
    stalls for its whole timeout (nbclient issue #312; reproduced here on a one-``interact``
    notebook, 20 stalls in 30 runs, none in 20 without the echo).  Nothing reads the kernel's
    copy, so the outputs stay on the client only.
    """

    def sync_state(self) -> None:
        pass


class _Client(NotebookClient):
    """A :class:`NotebookClient` whose Output widgets do not echo their state (see above)."""

    def __init__(self, nb: NotebookNode, **kw) -> None:
        super().__init__(nb, **kw)
        self.widget_registry = {"@jupyter-widgets/output": {"OutputModel": _LocalOutputWidget}}


def execute_notebook(nb: NotebookNode, cwd: Path, *, timeout: int = 600) -> None:
    """Execute ``nb`` in place, top to bottom, in a fresh ``python3`` kernel running in ``cwd``.

    Raises
    ------
    BuildError
        If a cell raises, takes longer than ``timeout`` seconds or kills the kernel; the message
        names the cell by index and first line.
    """
    client = _Client(
        nb,
        timeout=timeout,
        kernel_name="python3",
        kernel_manager_class=_KernelManager,
        record_timing=False,
        resources={"metadata": {"path": str(Path(cwd).resolve())}},
    )
    with client.setup_kernel():
        for index, cell in enumerate(nb.cells):
            try:
                client.execute_cell(cell, index, execution_count=client.code_cells_executed + 1)
            except CellExecutionError as error:
                problem = f"raised {error.ename}: {error.evalue}"
            except TimeoutError:
                problem = f"took longer than {timeout} s"
            except DeadKernelError:
                problem = "killed the kernel"
            else:
                continue
            raise BuildError(f"cell {index} ({_first_line(cell)}) {problem}")
    nb.metadata.language_info = {"name": "python", "pygments_lexer": "ipython3"}


def _first_line(cell: dict) -> str:
    lines = cell.get("source", "").strip().splitlines()
    return repr(lines[0][:60]) if lines else "empty"


def _number_widget_views(nb: NotebookNode) -> None:
    """Replace the random model ids of widget outputs with stable ones.

    The widgets' state is not stored in the notebook (:func:`execute_notebook` runs the cells one
    by one and never calls nbclient's ``set_widgets_metadata``), so these ids refer to nothing.
    """
    for cell in nb.cells:
        views = [
            output["data"]["application/vnd.jupyter.widget-view+json"]
            for output in cell.get("outputs", [])
            if "application/vnd.jupyter.widget-view+json" in output.get("data", {})
        ]
        for number, view in enumerate(views):
            view["model_id"] = f"{cell.id}-{number}"


# ---------------------------------------------------------------------------------- release


def student_version(nb: NotebookNode) -> NotebookNode:
    """The student version of an instructor notebook, as nbgrader's "generate assignment" does.

    Solution regions become ``# YOUR CODE HERE`` / ``raise NotImplementedError()`` (a whole
    solution cell without markers too) at the markers' indentation, written answers become
    ``YOUR ANSWER HERE``, hidden-test regions are removed, outputs and execution counts are
    cleared; metadata, nbgrader's included, is kept.

    Raises
    ------
    ValueError
        If a cell has a begin marker without its end marker (or the reverse).
    """
    student = copy.deepcopy(nb)
    for cell in student.cells:
        cell.source = _remove_region(cell.source, BEGIN_HIDDEN, END_HIDDEN, ())
        if nbgrader(cell).get("solution"):
            stub = CODE_STUB if cell.cell_type == "code" else (ANSWER_STUB,)
            if BEGIN_SOLUTION in cell.source:
                cell.source = _remove_region(cell.source, BEGIN_SOLUTION, END_SOLUTION, stub)
            else:
                cell.source = "\n".join(stub)
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    return student


def _remove_region(source: str, begin: str, end: str, stub: Sequence[str]) -> str:
    """Replace each ``begin``...``end`` region (markers included) by ``stub``, indented alike."""
    kept: list[str] = []
    inside = False
    for line in source.splitlines():
        marker = line.strip()
        if marker.startswith(begin):
            if inside:
                raise ValueError(f"{begin!r} inside another {begin!r} region")
            inside = True
            indent = line[: len(line) - len(line.lstrip())]
            kept.extend(indent + text for text in stub)
        elif marker.startswith(end):
            if not inside:
                raise ValueError(f"{end!r} without {begin!r}")
            inside = False
        elif not inside:
            kept.append(line)
    if inside:
        raise ValueError(f"{begin!r} without {end!r}")
    return "\n".join(kept)


def release(outdir: Path, *, source: Path = NOTEBOOKS) -> list[Path]:
    """Write the student version of every notebook of ``source`` into ``outdir``.

    Parameters
    ----------
    outdir : Path
        Where to write ``NN_topic.ipynb`` and its paired ``NN_topic.py``; created if needed. It
        may not be ``source`` or inside it.
    source : Path, optional
        The instructor's notebooks folder. Its other files (data the notebooks read) are copied
        too, except hidden ones and caches.

    Returns
    -------
    list of Path
        The ``.ipynb`` files written.
    """
    source, outdir = Path(source).resolve(), Path(outdir).resolve()
    if outdir == source or source in outdir.parents:
        raise ValueError(f"OUTDIR must be outside {source}, got {outdir}")
    outdir.mkdir(parents=True, exist_ok=True)
    written = [release_notebook(path, outdir) for path in notebook_sources(source)]
    for path in support_files(source):
        shutil.copy2(path, outdir / path.name)
    return written


def release_notebook(path: Path, outdir: Path) -> Path:
    """Write the student version of the notebook source ``path`` as a pair into ``outdir``.

    Returns
    -------
    Path
        The ``.ipynb`` written (its ``.py`` twin is beside it).
    """
    nb = student_version(read_source(path))
    target = Path(outdir) / f"{Path(path).stem}.ipynb"
    nb.metadata.jupytext = {"formats": "ipynb,py:percent", **JUPYTEXT_FILTERS}
    write_notebook(nb, target)
    jupytext.write(nb, target.with_suffix(".py"), fmt="py:percent")
    return target


def support_files(folder: Path) -> list[Path]:
    """Files of ``folder`` that notebooks may read: not notebooks, hidden, or for maintainers."""
    return sorted(
        path
        for path in Path(folder).iterdir()
        if path.is_file()
        and not path.name.startswith(".")
        and path.name not in MAINTAINER_FILES
        and path.suffix not in {".ipynb", ".pyc"}
        and not is_notebook_source(path)
    )


# ---------------------------------------------------------------------------------- grading


@dataclass(frozen=True)
class Limits:
    """What one submitted notebook may use while it is graded.

    Parameters
    ----------
    cell_timeout : float
        Seconds per cell; a cell still running then is interrupted and scores 0.
    notebook_timeout : float
        Seconds for the whole notebook, kernel start included; cells left are not run.
    memory_mb : int
        Address-space limit of the kernel process (``RLIMIT_AS``), in MiB.
    max_output_kb : int
        Output a cell may produce, in KiB; past it the output is dropped and the cell stopped.
    """

    cell_timeout: float = 60
    notebook_timeout: float = 600
    memory_mb: int = 4096
    max_output_kb: int = 1024


@dataclass(frozen=True)
class Row:
    """One line of the grades CSV: a graded cell of one submitted notebook."""

    submission: str
    notebook: str
    grade_id: str
    points: float | str
    max_points: float | str
    status: str  # ok, error, timeout, invalid or manual
    message: str


class _GradingClient(_Client):
    """Executes a submission cell by cell under :class:`Limits`.

    Each code cell ends with an outcome: ``ok`` (it ran; it may still have raised), ``timeout``,
    ``deadline`` (the notebook's time ran out during it), ``cut`` (too much output), ``dead``
    (the kernel died; it is restarted and the cells that ran before are run again) or
    ``not run`` (no time left).
    """

    def __init__(self, nb: NotebookNode, limits: Limits, cwd: Path) -> None:
        super().__init__(
            nb,
            kernel_name="python3",
            allow_errors=True,
            interrupt_on_timeout=True,
            error_on_timeout={"ename": "Timeout", "evalue": "", "traceback": []},
            record_timing=False,
            shutdown_kernel="immediate",
            resources={"metadata": {"path": str(cwd)}},
        )
        self.limits = limits
        self.outcomes: dict[int, str] = {}
        self._timed_out = self._cut = False
        self._output_bytes = 0

    def create_kernel_manager(self) -> AsyncKernelManager:
        self.km = _KernelManager(
            kernel_name=self.kernel_name, memory_bytes=self.limits.memory_mb * 2**20
        )
        return self.km

    def output(self, outs, msg, display_id, cell_index):
        """Store an output, unless the cell has printed more than ``max_output_kb``: stop it."""
        self._output_bytes += len(json.dumps(msg["content"]))
        if self._output_bytes <= self.limits.max_output_kb * 1024:
            return super().output(outs, msg, display_id, cell_index)
        if not self._cut:
            self._cut = True
            asyncio.ensure_future(ensure_async(self.km.interrupt_kernel()))
        return None

    async def _async_handle_timeout(self, timeout, cell=None):
        """Note the timeout; nbclient then interrupts the kernel."""
        self._timed_out = True
        return await super()._async_handle_timeout(timeout, cell)

    async def run(self, deadline: float) -> None:
        """Execute every code cell, recording its outcome in ``self.outcomes``."""
        async with self.async_setup_kernel():
            for index, cell in enumerate(self.nb.cells):
                if cell.cell_type != "code":
                    continue
                left = deadline - time.monotonic()
                if left <= 0:
                    self.outcomes[index] = "not run"
                    continue
                self.outcomes[index] = outcome = await self._run_cell(cell, index, left)
                if outcome == "dead" or (outcome != "ok" and not await self._responsive()):
                    await self._restart(deadline)

    async def _run_cell(self, cell: NotebookNode, index: int, left: float) -> str:
        self.timeout = max(1, math.ceil(min(self.limits.cell_timeout, left)))
        self._timed_out = self._cut = False
        self._output_bytes = 0
        try:
            await self.async_execute_cell(cell, index, execution_count=self.code_cells_executed + 1)
        except DeadKernelError:
            return "dead"
        if self._cut:
            return "cut"
        if self._timed_out:
            return "timeout" if self.timeout >= self.limits.cell_timeout else "deadline"
        return "ok"

    async def _responsive(self, grace: float = 3.0) -> bool:
        """Whether the kernel answers an empty request within ``grace`` seconds."""
        msg_id = await ensure_async(self.kc.execute("", silent=True, store_history=False))
        end = time.monotonic() + grace
        while (left := end - time.monotonic()) > 0:
            try:
                reply = await ensure_async(self.kc.shell_channel.get_msg(timeout=left))
            except Empty:
                return False
            if reply["parent_header"].get("msg_id") == msg_id:
                return True
        return False

    async def _restart(self, deadline: float) -> None:
        """Start a fresh kernel and run again the cells that ran to the end before."""
        await self._async_cleanup_kernel()
        self.km = self.create_kernel_manager()
        await self.async_start_new_kernel()
        await self.async_start_new_kernel_client()
        for index, outcome in list(self.outcomes.items()):
            cell = self.nb.cells[index]
            left = deadline - time.monotonic()
            if outcome != "ok" or is_autograded(cell) or left <= 0:
                continue
            replayed = copy.deepcopy(cell)
            if await self._run_cell(replayed, index, left) == "dead":
                break
            self.nb.cells[index] = cell  # keep the outputs of the first run


def restore_locked_cells(student: NotebookNode, instructor: NotebookNode) -> NotebookNode:
    """The submission with every protected cell of the instructor's version put back.

    A protected cell (locked, or a grading cell) is found by its ``grade_id``: an edited one gets
    the instructor's cell back, a duplicate is dropped, and a deleted one is inserted again after
    the nearest cell that preceded it in the instructor's version (matched by ``grade_id`` or
    cell id), or before the nearest one that followed it.

    Parameters
    ----------
    student, instructor : NotebookNode
        The submitted notebook (not modified) and the instructor's version.

    Returns
    -------
    NotebookNode
        A new notebook, ready to execute.
    """
    protected = {grade_id(cell): cell for cell in instructor.cells if is_protected(cell)}
    merged = copy.deepcopy(student)
    cells, placed = [], set()
    for cell in merged.cells:
        key = grade_id(cell)
        if key in protected:
            if key not in placed:
                cells.append(copy.deepcopy(protected[key]))
                placed.add(key)
        else:
            cells.append(cell)
    for position, cell in enumerate(instructor.cells):
        key = grade_id(cell)
        if key in protected and key not in placed:
            cells.insert(_insert_position(cells, instructor.cells, position), copy.deepcopy(cell))
            placed.add(key)
    merged.cells = cells
    return merged


def _cell_key(cell: dict) -> str | None:
    return grade_id(cell) or (f"id:{cell['id']}" if cell.get("id") else None)


def _insert_position(cells: list, reference: list, position: int) -> int:
    """Where to put ``reference[position]`` among ``cells``: next to its old neighbours."""
    found: dict[str, int] = {}
    for index, cell in enumerate(cells):
        found.setdefault(_cell_key(cell), index)  # a copied cell does not move the anchor
    found.pop(None, None)
    for before in reversed(reference[:position]):
        if _cell_key(before) in found:
            return found[_cell_key(before)] + 1
    for after in reference[position + 1 :]:
        if _cell_key(after) in found:
            return found[_cell_key(after)]
    return min(position, len(cells))


def read_instructor_notebooks(source: Path) -> dict[str, NotebookNode]:
    """The instructor's notebooks of ``source`` by name (``NN_topic``), from their ``.py``."""
    return {path.stem: read_source(path) for path in notebook_sources(source)}


def submission_notebooks(submission: Path) -> list[Path]:
    """The notebooks of a submission: the file itself, or the ``.ipynb`` files of a folder."""
    if submission.is_dir():
        return sorted(
            path for path in submission.rglob("*.ipynb") if ".ipynb_checkpoints" not in path.parts
        )
    return [submission]


def grade_submissions(
    submissions: Iterable[Path],
    csv_path: Path,
    *,
    source: Path = NOTEBOOKS,
    limits: Limits | None = None,
) -> list[Row]:
    """Grade every notebook of every submission and write the rows to ``csv_path``.

    Parameters
    ----------
    submissions : iterable of Path
        Each a submitted ``.ipynb`` or a folder of one student's notebooks.
    csv_path : Path
        The CSV file to write (columns as :class:`Row`); rows are written as notebooks finish.
    source : Path, optional
        The instructor's notebooks folder.
    limits : Limits, optional
        Time, memory and output limits for each notebook (default: ``Limits()``).

    Returns
    -------
    list of Row
        All rows, in the order written.
    """
    limits = limits or Limits()
    instructor = read_instructor_notebooks(source)
    support = support_files(source)
    rows: list[Row] = []
    with open(csv_path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([field.name for field in fields(Row)])
        for submission in map(Path, submissions):
            for path in submission_notebooks(submission) or [submission]:
                start = time.monotonic()
                graded = grade_notebook(path, submission, instructor, support, limits)
                writer.writerows(astuple(row) for row in graded)
                handle.flush()
                rows.extend(graded)
                seconds = time.monotonic() - start
                print(f"{path}: {_totals(graded)} in {seconds:.1f} s", flush=True)
    return rows


def grade_notebook(
    path: Path,
    submission: Path,
    instructor: dict[str, NotebookNode],
    support: Sequence[Path],
    limits: Limits,
) -> list[Row]:
    """Grade one submitted notebook; never raises for what the submission contains."""
    name = str(submission)

    def invalid(message: str) -> list[Row]:
        return [Row(name, path.name, "", 0.0, "", "invalid", message)]

    if path.is_dir():
        return invalid("no notebooks in this folder")
    try:
        student = nbformat.read(str(path), as_version=4, capture_validation_error={})
        if not isinstance(student.cells, list) or not all(map(_well_formed, student.cells)):
            raise ValueError("a cell lacks its type, source or metadata")
    except Exception as error:  # anything unreadable is reported, not raised
        return invalid(f"not a readable notebook: {type(error).__name__}: {error}"[:300])
    key = match_instructor(student, path, instructor)
    if key is None:
        return invalid("matches no notebook of this course, by name or by grade_id")
    merged = restore_locked_cells(student, instructor[key])
    with tempfile.TemporaryDirectory(
        prefix="calibkit-grade-", ignore_cleanup_errors=True
    ) as folder:
        try:
            workdir = _copy_submission(path, submission, support, Path(folder))
            client = _GradingClient(merged, limits, workdir)
            asyncio.run(client.run(time.monotonic() + limits.notebook_timeout))
        except Exception as error:  # an uncopyable submission, a kernel that cannot start
            failure = f"grading failed: {type(error).__name__}: {error}"[:300]
            rows = score_cells(instructor[key], merged, {}, name, key, limits)
            return [
                row if row.status == "manual" else replace(row, message=failure, status="error")
                for row in rows
            ]
    return score_cells(instructor[key], merged, client.outcomes, name, key, limits)


def _well_formed(cell: object) -> bool:
    return (
        isinstance(cell, dict)
        and cell.get("cell_type") in {"code", "markdown", "raw"}
        and isinstance(cell.get("source"), str)
        and isinstance(cell.get("metadata", {}), dict)
    )


def match_instructor(
    student: NotebookNode, path: Path, instructor: dict[str, NotebookNode]
) -> str | None:
    """The instructor notebook a submitted one answers: same name, else most shared grade ids."""
    if path.stem in instructor:
        return path.stem
    ids = {grade_id(cell) for cell in student.cells} - {None}
    shared = {key: len(ids & {grade_id(c) for c in nb.cells}) for key, nb in instructor.items()}
    best = max(shared, key=shared.get, default=None)
    return best if best is not None and shared[best] > 0 else None


def _copy_submission(path: Path, submission: Path, support: Sequence[Path], folder: Path) -> Path:
    """Copy the submission (a file or a folder) and the course's data files into ``folder``."""
    if submission.is_dir():
        workdir = folder / "submission"
        shutil.copytree(submission, workdir, symlinks=True)
        workdir = workdir / path.parent.relative_to(submission)
    else:
        workdir = folder
        shutil.copy(path, folder / path.name)
    for data in support:
        target = workdir / data.name
        target.unlink(missing_ok=True)  # never write through a student's symlink
        shutil.copy(data, target)
    return workdir


def score_cells(
    instructor: NotebookNode,
    merged: NotebookNode,
    outcomes: dict[int, str],
    submission: str,
    notebook: str,
    limits: Limits,
) -> list[Row]:
    """One row per graded cell of ``instructor``, scored from the executed ``merged``."""
    rows, notes = [], []
    positions = {grade_id(cell): index for index, cell in enumerate(merged.cells)}
    autograded = {grade_id(cell) for cell in instructor.cells if is_autograded(cell)}
    for index, cell in enumerate(merged.cells):
        key = grade_id(cell)
        outcome = outcomes.get(index, "not run")
        if key in autograded:  # restored from the instructor's version, so really a grading cell
            points, status, message = _score(cell, outcome, limits)
            if notes:
                message = "; ".join([*filter(None, [message]), "before it: " + "; ".join(notes)])
            notes = []
            rows.append(Row(submission, notebook, key, points, _number(cell), status, message))
        elif cell.cell_type == "code" and (problem := _problem(cell, outcome, limits)):
            notes.append(f"cell {index} {problem}")
    for cell in instructor.cells:
        if is_manual(cell):
            answer = (
                merged.cells[positions[grade_id(cell)]] if grade_id(cell) in positions else None
            )
            rows.append(_manual_row(cell, answer, submission, notebook))
    return rows


def _number(cell: dict) -> float:
    value = nbgrader(cell).get("points", 0)
    return float(value) if isinstance(value, int | float) else 0.0


def _score(cell: NotebookNode, outcome: str, limits: Limits) -> tuple[float, str, str]:
    """``(points, status, message)`` of an executed grading cell."""
    problem = _problem(cell, outcome, limits)
    if problem:
        status = "timeout" if outcome in {"timeout", "deadline", "not run"} else "error"
        return 0.0, status, problem
    stdout = "".join(o.get("text", "") for o in cell.outputs if o.get("name") == "stdout")
    feedback = [line.strip() for line in stdout.splitlines() if line.strip().startswith("✗")]
    if not feedback and "not attempted yet" in stdout:
        feedback = ["not attempted yet"]
    for output in cell.outputs:
        if output.get("output_type") == "execute_result":
            try:
                earned = float(output["data"]["text/plain"])
            except (KeyError, TypeError, ValueError):
                break
            points = min(max(earned, 0.0), _number(cell))
            return round(points, 2), "ok", "; ".join(feedback)[:500]
    return 0.0, "error", "the grading cell returned no score"


def _problem(cell: NotebookNode, outcome: str, limits: Limits) -> str | None:
    """What went wrong when the cell ran, if anything (``None`` for a clean run)."""
    if outcome != "ok":
        return {
            "timeout": f"took longer than {limits.cell_timeout:g} s and was interrupted",
            "deadline": f"was interrupted: notebook time limit of {limits.notebook_timeout:g} s",
            "not run": f"was not run: notebook time limit of {limits.notebook_timeout:g} s",
            "cut": f"printed more than {limits.max_output_kb} KB and was stopped",
            "dead": f"killed the kernel (memory limit {limits.memory_mb} MB?); kernel restarted",
        }[outcome]
    for output in cell.outputs:
        if output.get("output_type") == "error":
            name, value = output.get("ename", "an error"), output.get("evalue", "")
            text = f"raised {name}: {value}" if value else f"raised {name}"
            if "MemoryError" in name:
                text += f" (the memory limit is {limits.memory_mb} MB)"
            return text[:300]
    for output in cell.outputs:
        if output.get("name") == "stderr":
            return f"wrote to stderr: {output.get('text', '').strip()[:200]}"
    return None


def _manual_row(cell: dict, answer: dict | None, submission: str, notebook: str) -> Row:
    text = (answer or {}).get("source", "").strip()
    points = _number(cell)
    if not text or text == ANSWER_STUB:
        return Row(submission, notebook, grade_id(cell), 0.0, points, "manual", "no answer written")
    return Row(submission, notebook, grade_id(cell), "", points, "manual", "grade by hand")


def _totals(rows: Sequence[Row]) -> str:
    """``"3.5 / 6 points (1 manual, 2 ok)"``: the points and statuses of some rows."""
    earned = sum(row.points for row in rows if isinstance(row.points, int | float))
    total = sum(row.max_points for row in rows if isinstance(row.max_points, int | float))
    statuses = [row.status for row in rows]
    counts = ", ".join(f"{statuses.count(s)} {s}" for s in sorted(set(statuses)))
    return f"{earned:g} / {total:g} points ({counts or 'nothing graded'})"


def summary_table(rows: Sequence[Row]) -> str:
    """A plain-text table: one line per submission and notebook, with its points and statuses."""
    groups: dict[tuple[str, str], list[Row]] = {}
    for row in rows:
        groups.setdefault((row.submission, row.notebook), []).append(row)
    lines = [("submission", "notebook", "points")]
    lines += [(sub, notebook, _totals(group)) for (sub, notebook), group in groups.items()]
    widths = [max(len(line[i]) for line in lines) for i in range(2)]
    return "\n".join(
        f"{line[0].ljust(widths[0])}  {line[1].ljust(widths[1])}  {line[2]}" for line in lines
    )


# ---------------------------------------------------------------------------------- the CLI


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    args = _parser().parse_args(argv)
    return args.run(args)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m calibkit.course",
        description="Build, release and grade the course notebooks.",
    )
    commands = parser.add_subparsers(required=True, metavar="COMMAND")

    build = commands.add_parser("build", help="execute notebooks/*.py into their .ipynb")
    build.add_argument(
        "notebooks",
        nargs="*",
        type=Path,
        metavar="NOTEBOOK.py",
        help="notebook sources (default: notebooks/*.py)",
    )
    build.add_argument("--timeout", type=int, default=600, metavar="SECONDS", help="per cell (600)")
    build.set_defaults(run=_run_build)

    rel = commands.add_parser("release", help="write the student version of every notebook")
    rel.add_argument("outdir", type=Path, metavar="OUTDIR")
    rel.add_argument(
        "--source",
        type=Path,
        default=NOTEBOOKS,
        metavar="DIR",
        help="instructor notebooks (notebooks)",
    )
    rel.set_defaults(run=_run_release)

    grade = commands.add_parser("grade", help="grade submitted notebooks into a CSV file")
    grade.add_argument(
        "submissions",
        nargs="+",
        type=Path,
        metavar="SUBMISSION",
        help="a submitted .ipynb, or a folder of one student's notebooks",
    )
    grade.add_argument("--csv", type=Path, required=True, metavar="FILE", help="grades to write")
    grade.add_argument(
        "--source",
        type=Path,
        default=NOTEBOOKS,
        metavar="DIR",
        help="instructor notebooks (notebooks)",
    )
    default = Limits()
    grade.add_argument(
        "--timeout",
        type=float,
        default=default.cell_timeout,
        metavar="SECONDS",
        help="per cell (%(default)s)",
    )
    grade.add_argument(
        "--notebook-timeout",
        type=float,
        default=default.notebook_timeout,
        metavar="SECONDS",
        help="per notebook (%(default)s)",
    )
    grade.add_argument(
        "--memory",
        type=int,
        default=default.memory_mb,
        metavar="MB",
        help="address space of the kernel (%(default)s)",
    )
    grade.add_argument(
        "--max-output",
        type=int,
        default=default.max_output_kb,
        metavar="KB",
        help="output per cell (%(default)s)",
    )
    grade.set_defaults(run=_run_grade)
    return parser


def _run_build(args: argparse.Namespace) -> int:
    sources = args.notebooks or notebook_sources(NOTEBOOKS)
    if not sources:
        print("no notebooks to build", file=sys.stderr)
        return 1
    failed = 0
    for source in sources:
        try:
            seconds = build_notebook(source, timeout=args.timeout)
        except BuildError as error:
            print(f"FAILED {error}", file=sys.stderr)
            failed += 1
        else:
            print(f"{source}: {seconds:.1f} s")
    return 1 if failed else 0


def _run_release(args: argparse.Namespace) -> int:
    try:
        written = release(args.outdir, source=args.source)
    except ValueError as error:
        print(f"release: {error}", file=sys.stderr)
        return 2
    print(f"wrote {len(written)} student notebooks to {args.outdir}")
    return 0


def _run_grade(args: argparse.Namespace) -> int:
    if not notebook_sources(args.source):
        print(f"grade: no instructor notebooks in {args.source}", file=sys.stderr)
        return 2
    limits = Limits(args.timeout, args.notebook_timeout, args.memory, args.max_output)
    rows = grade_submissions(args.submissions, args.csv, source=args.source, limits=limits)
    print()
    print(summary_table(rows))
    print(f"\n{len(rows)} rows written to {args.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
