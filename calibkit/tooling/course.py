"""Instructor tools for the course notebooks: ``python -m calibkit.course build|release|grade``.

``build [NOTEBOOK.py ...]``
    Regenerate each ``notebooks/NN_topic.ipynb`` from its jupytext source ``NN_topic.py``, execute
    it in ``notebooks/`` and store it with its outputs, deterministically (stable cell ids and
    metadata), so that rebuilding changes only outputs that really changed.
``release OUTDIR``
    Write the student version of every notebook into ``OUTDIR``: solutions replaced by
    ``raise NotImplementedError()`` stubs, written answers by ``YOUR ANSWER HERE``, hidden tests
    removed, outputs cleared, nbgrader metadata kept.
``site OUTDIR``
    Build the course's website into ``OUTDIR`` (``OUTDIR/index.html``) with Sphinx: the start
    page, every notebook as a student sees it with the stored outputs, the guides of ``docs/``
    and the API reference (:mod:`calibkit.tooling.site`). Nothing is executed or downloaded.
``grade SUBMISSION... --csv FILE``
    Grade submitted notebooks, each in a fresh kernel (sandboxed with bubblewrap where
    available) under time, memory and output limits, after restoring the locked cells from the
    instructor's version; the checks run in the grader's process (:mod:`calibkit.tooling.grading`).
    One CSV row per graded cell.

The exercises follow nbgrader's format (schema version 3), so real nbgrader accepts the same
notebooks: a solution cell holds the answer between ``### BEGIN SOLUTION`` and
``### END SOLUTION``; the locked grading cell after it ends in a call into
:mod:`calibkit.tooling.exercises` that prints feedback and returns the points earned, the number
both
nbgrader and :func:`grade_submissions` record.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import re
import shutil
import sys
import time
import uuid
from collections.abc import Sequence
from pathlib import Path

import jupytext
import nbformat
from jupyter_client.manager import AsyncKernelManager
from jupyter_core.paths import jupyter_runtime_dir
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError, DeadKernelError
from nbclient.output_widget import OutputWidget
from nbformat import NotebookNode
from traitlets import Integer

__all__ = [
    "BuildError",
    "build_notebook",
    "execute_notebook",
    "main",
    "read_source",
    "release",
    "release_notebook",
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
    sources = notebook_sources(source)
    if not sources:
        raise ValueError(f"no instructor notebooks (NN_topic.py) in {source}: run the command "
                         "in the course's repository, or give --source path/to/notebooks")
    outdir.mkdir(parents=True, exist_ok=True)
    written = [release_notebook(path, outdir) for path in sources]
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

# Grading lives in calibkit.tooling.grading, which imports this module; these names stay importable
# here.
_GRADING_NAMES = {"Limits", "Row", "grade_submissions", "restore_locked_cells", "GradingError",
                  "summary_table", "match_instructor", "submission_notebooks", "score_cells"}


def __getattr__(name: str):
    if name in _GRADING_NAMES:
        from . import grading

        return getattr(grading, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    _build_parser(commands)
    _release_parser(commands)
    _grade_parser(commands)
    site = commands.add_parser("site", help="build the course's website (OUTDIR/index.html)")
    site.add_argument("outdir", type=Path, metavar="OUTDIR")
    site.set_defaults(run=_run_site)
    return parser


def _build_parser(commands) -> None:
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


def _release_parser(commands) -> None:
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


def _grade_parser(commands) -> None:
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
    from .grading import Limits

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
        help="everything a notebook's kernel may send, in total (%(default)s)",
    )
    grade.add_argument(
        "--disk",
        type=int,
        default=default.disk_mb,
        metavar="MB",
        help="the sandbox's /tmp and work folder, held in host memory besides --memory; also "
        "the largest file a kernel may write (%(default)s)",
    )
    isolation = grade.add_mutually_exclusive_group()
    isolation.add_argument(
        "--require-sandbox",
        action="store_const",
        dest="sandbox",
        const="require",
        default="auto",
        help="refuse to grade unless bubblewrap can sandbox every kernel",
    )
    isolation.add_argument(
        "--no-sandbox",
        action="store_const",
        dest="sandbox",
        const="off",
        help="run kernels unsandboxed even where bubblewrap is available",
    )
    grade.set_defaults(run=_run_grade)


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
    from .grading import GradingError, Limits, grade_submissions, summary_table

    if not notebook_sources(args.source):
        print(f"grade: no instructor notebooks (NN_topic.py) in {args.source}: run the command "
              "in the course's repository, or give --source path/to/notebooks", file=sys.stderr)
        return 2
    limits = Limits(args.timeout, args.notebook_timeout, args.memory, args.max_output, args.disk)
    for stream in (sys.stdout, sys.stderr):  # a name no encoding can show still prints
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError):  # not a text stream of a file (captured, say)
            pass
    try:
        rows = grade_submissions(
            args.submissions, args.csv, source=args.source, limits=limits, sandbox=args.sandbox
        )
    except GradingError as error:
        print(f"grade: {error}", file=sys.stderr)
        return 2
    print()
    print(summary_table(rows))
    print(f"\n{len(rows)} rows written to {args.csv}")
    return 0


def _run_site(args: argparse.Namespace) -> int:
    from calibkit.tooling.site import SiteError, build_site

    try:
        seconds = build_site(args.outdir)
    except SiteError as error:
        print(f"site: {error}", file=sys.stderr)
        return 2
    print(f"wrote {args.outdir / 'index.html'} in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
