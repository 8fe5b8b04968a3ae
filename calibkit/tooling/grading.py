"""Batch grading of submitted notebooks: ``python -m calibkit.course grade``.

Each submitted notebook runs in a fresh kernel, after every locked cell has been restored from
the instructor's version, under time, memory and output limits, and in a bubblewrap sandbox
when one is available (:mod:`calibkit.tooling.sandbox`).  The kernel only runs the student's code:
a grading cell is not sent to it.  The grader parses the grading cell (calls such as
``ck.exercises.nb02.check_direct_system(direct_system_student, hidden=True)``), imports the
check in its own process and calls it with a stand-in for the student's function; the
stand-in sends each case's arguments to the kernel as data, runs the student's function there
and brings its result back as data (:mod:`calibkit.tooling.exercises._kernel`).  So the cases, the
comparison and the feedback run in the grader, with the code that the notebook's own grading
cell runs, and nothing the kernel prints, displays, patches or returns other than the student
function's results reaches a recorded point.

The kernel gets no descriptor of the grader (``/dev/null`` for stdin, stdout and stderr), so
everything it sends comes through the metered channel; the kernel side of a request is sent as
source and run as a fresh copy, and a request must get exactly one outcome, the one answering
it.  Every text that reaches the CSV or the terminal is made :func:`printable` first (the
student controls file names, messages and warnings), and each submission's cells that touch
the grading machinery are listed for the instructor (a ``review`` row).
"""

from __future__ import annotations

import ast
import asyncio
import contextlib
import copy
import csv
import importlib
import io
import json
import math
import os
import re
import stat
import subprocess
import sys
import tempfile
import time
import uuid
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import astuple, dataclass, field, fields
from pathlib import Path
from queue import Empty
from typing import Any

import nbformat
import zmq
from jupyter_client.asynchronous import AsyncKernelClient
from jupyter_client.channels import AsyncZMQSocketChannel
from jupyter_client.connect import channel_socket_types
from jupyter_client.utils import ensure_async
from nbclient.exceptions import DeadKernelError
from nbformat import NotebookNode
from traitlets import Type

from . import sandbox as _sandbox
from .course import (
    ANSWER_STUB,
    NOTEBOOKS,
    _Client,
    _KernelManager,
    grade_id,
    is_autograded,
    is_manual,
    is_protected,
    nbgrader,
    notebook_sources,
    read_source,
    support_files,
)
from .exercises import _core, _kernel
from .exercises._kernel import (
    MIME,
    decode,
    encode,
    printable,
    rebuild_error,
    rebuild_warning,
    unreadable,
)
from .exercises._references import PACKAGE, watch_for

__all__ = [
    "GradingError",
    "Limits",
    "Row",
    "grade_submissions",
    "restore_locked_cells",
]

MAX_NOTEBOOK_MB = 20  # a submitted .ipynb larger than this is not read
MAX_FRAME_MB = 4  # one ZMQ frame from the kernel; a larger one drops the connection
RESULT_MB = 3  # one result of a student's function, as data
CSV_FORMULA = ("=", "+", "-", "@", "\t", "\r")
# The kernel side of grading, sent with every request and run as a fresh copy (see _kernel).
KERNEL_SOURCE = Path(_kernel.__file__).read_text(encoding="utf-8") + "\n\nserve(__request__)\n"
# Runs as the kernel's first process: set the limits, then become the kernel (or the sandbox).
_GRADING_LAUNCH = (
    "import os, resource, sys; "
    "memory, disk = (int(a) or resource.RLIM_INFINITY for a in sys.argv[1:3]); "
    "resource.setrlimit(resource.RLIMIT_AS, (memory, memory)); "
    "resource.setrlimit(resource.RLIMIT_FSIZE, (disk, disk)); "
    "resource.setrlimit(resource.RLIMIT_CORE, (0, 0)); "
    "os.execv(sys.argv[3], sys.argv[3:])"
)


class GradingError(RuntimeError):
    """The instructor's course cannot be graded in batch (a grading cell of an unknown form)."""


@dataclass(frozen=True)
class Limits:
    """What one submitted notebook may use while it is graded.

    Parameters
    ----------
    cell_timeout : float
        Seconds per cell (a grading cell: per exercise); past it the cell is interrupted and
        scores 0.
    notebook_timeout : float
        Seconds for the whole notebook, kernel start included; cells left are not run.
    memory_mb : int
        Address-space limit of the kernel process (``RLIMIT_AS``), in MiB.
    disk_mb : int
        In the sandbox, the size of its ``/tmp``, which holds the notebook's work folder too (a
        tmpfs: host memory that ``memory_mb`` does not count); everywhere, the largest file the
        kernel may write (``RLIMIT_FSIZE``), in MiB.
    max_output_kb : int
        Everything the kernel may send in total, in KiB: every output, display, widget (comm)
        and grading message counts, as it arrives; past it the kernel is stopped and the rest of
        the notebook is not run.
    """

    cell_timeout: float = 60
    notebook_timeout: float = 600
    memory_mb: int = 4096
    max_output_kb: int = 16384
    disk_mb: int = 512


@dataclass(frozen=True)
class Row:
    """One line of the grades CSV: a graded cell of one submitted notebook."""

    submission: str
    notebook: str
    grade_id: str
    points: float | str
    max_points: float | str
    status: str  # ok, error, timeout, invalid, duplicate, manual or review
    message: str
    isolation: str = ""


# ------------------------------------------------------------------------ grading cells


@dataclass(frozen=True)
class _Call:
    """One statement of a grading cell: ``check(arg, ..., key=constant)``."""

    check: Any
    args: tuple  # ("name", str) for a variable of the kernel, ("value", v) for a constant
    kwargs: dict


def _imports(nb: NotebookNode) -> dict[str, str]:
    """``{name: module}`` bound by the imports of the instructor notebook's cells (its own
    version: what a student's notebook imports plays no part)."""
    names: dict[str, str] = {}
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        try:
            tree = ast.parse(_python(cell.source))
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.asname:
                        names[alias.asname] = alias.name
                    else:
                        top = alias.name.split(".")[0]
                        names[top] = top
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                for alias in node.names:
                    names[alias.asname or alias.name] = f"{node.module}.{alias.name}"
    return names


def _python(source: str) -> str:
    """A cell's source as plain Python, IPython's magics (``%matplotlib inline``) translated."""
    from IPython.core.inputtransformer2 import TransformerManager

    return TransformerManager().transform_cell(source)


def _resolve(dotted: list[str], imports: dict[str, str]) -> Any:
    if dotted[0] not in imports:
        raise GradingError(f"{dotted[0]!r} is not imported by a cell of the notebook")
    module = imports[dotted[0]]
    try:
        target = importlib.import_module(module)
    except ImportError:  # ``from package import function``
        parent, _, name = module.rpartition(".")
        target = getattr(importlib.import_module(parent), name)
    for part in dotted[1:]:
        target = getattr(target, part)
    return target


def _dotted(node: ast.expr) -> list[str] | None:
    if isinstance(node, ast.Name):
        return [node.id]
    if isinstance(node, ast.Attribute) and (base := _dotted(node.value)):
        return [*base, node.attr]
    return None


def grading_calls(cell: NotebookNode, imports: dict[str, str]) -> list[_Call]:
    """The calls of a grading cell, with their checks imported in this process.

    Raises
    ------
    GradingError
        If a statement is not ``module.check(name_or_constant, ..., key=constant)``.
    """
    where = f"grading cell {grade_id(cell)!r}"
    try:
        tree = ast.parse(cell.source)
    except SyntaxError as error:
        raise GradingError(f"{where} is not valid Python: {error}") from None
    calls = []
    for statement in tree.body:
        call = statement.value if isinstance(statement, ast.Expr) else None
        dotted = _dotted(call.func) if isinstance(call, ast.Call) else None
        if dotted is None:
            raise GradingError(
                f"{where}: batch grading understands only calls such as "
                f"ck.exercises.nb02.check_x(x, hidden=True); got {ast.unparse(statement)!r}"
            )
        args = []
        for arg in call.args:
            if isinstance(arg, ast.Name):
                args.append(("name", arg.id))
            elif isinstance(arg, ast.Constant):
                args.append(("value", arg.value))
            else:
                raise GradingError(f"{where}: argument {ast.unparse(arg)!r} is not a name")
        kwargs = {}
        for keyword in call.keywords:
            if keyword.arg is None or not isinstance(keyword.value, ast.Constant):
                raise GradingError(f"{where}: keyword {ast.unparse(keyword)!r} is not a constant")
            kwargs[keyword.arg] = keyword.value.value
        try:
            check = _resolve(dotted, imports)
        except (ImportError, AttributeError, GradingError) as error:
            raise GradingError(f"{where}: cannot import {'.'.join(dotted)}: {error}") from None
        if not callable(check):
            raise GradingError(f"{where}: {'.'.join(dotted)} is not callable")
        calls.append(_Call(check, tuple(args), kwargs))
    if not calls:
        raise GradingError(f"{where} has no call")
    return calls


@dataclass
class _Course:
    """The instructor's notebooks, with their grading cells parsed and checks imported."""

    notebooks: dict[str, NotebookNode]
    calls: dict[str, dict[str, list[_Call]]]
    support: list[Path]
    hidden: list[Path] = field(default_factory=list)  # modules the kernel must not see


def read_course(source: Path) -> _Course:
    """Read the instructor's notebooks of ``source`` and import every check they call."""
    notebooks = {path.stem: read_source(path) for path in notebook_sources(source)}
    calls: dict[str, dict[str, list[_Call]]] = {}
    hidden: set[Path] = set()
    for key, nb in notebooks.items():
        imports = _imports(nb)
        calls[key] = {}
        for cell in nb.cells:
            if cell.cell_type == "code" and is_autograded(cell):
                found = grading_calls(cell, imports)
                calls[key][grade_id(cell)] = found
                for call in found:
                    module = sys.modules.get(getattr(call.check, "__module__", ""), None)
                    if getattr(module, "__file__", None):
                        hidden.add(Path(module.__file__).resolve())
    return _Course(notebooks, calls, support_files(source), sorted(hidden))


# ------------------------------------------------------------------ the output budget


class _Meter:
    """Bytes the kernel has sent for one notebook, against its budget; ``on_over`` runs once."""

    def __init__(self, budget: int) -> None:
        self.budget, self.used, self.over = budget, 0, False
        self.on_over = None

    def add(self, size: int) -> bool:
        self.used += size
        if not self.over and self.used > self.budget:
            self.over = True
            if self.on_over is not None:
                self.on_over()
        return self.over


_DROPPED = {"header": {"msg_type": "calibkit_dropped", "msg_id": ""}, "msg_id": "",
            "msg_type": "calibkit_dropped", "parent_header": {}, "metadata": {}, "content": {},
            "buffers": []}


class _MeteredChannel(AsyncZMQSocketChannel):
    """A channel that counts every frame it receives; past the budget it keeps none."""

    meter: _Meter | None = None

    async def _recv(self, **kwargs: Any) -> dict:
        frames = await self.socket.recv_multipart(copy=False, **kwargs)
        size = sum(len(frame.buffer) for frame in frames)
        if self.meter is not None and self.meter.add(size):
            return copy.deepcopy(_DROPPED)
        _, message = self.session.feed_identities([frame.bytes for frame in frames])
        message = self.session.deserialize(message)
        content = message.get("content")
        if message.get("msg_type") == "stream" and isinstance(content, dict):
            content["text"] = _text(content.get("text"))  # nbformat allows a list; keep one form
        return message


class _MeteredClient(AsyncKernelClient):
    """A kernel client whose sockets refuse frames over ``MAX_FRAME_MB`` and count the rest."""

    shell_channel_class = Type(_MeteredChannel)
    iopub_channel_class = Type(_MeteredChannel)
    stdin_channel_class = Type(_MeteredChannel)
    control_channel_class = Type(_MeteredChannel)

    meter: _Meter | None = None
    monitors: list

    def _create_connected_socket(self, channel: str, identity: bytes | None = None):
        url = self._make_url(channel)
        sock = self.context.socket(channel_socket_types[channel])
        sock.linger = 1000
        sock.setsockopt(zmq.MAXMSGSIZE, MAX_FRAME_MB * 2**20)
        sock.setsockopt(zmq.RCVHWM, 64)
        if identity:
            sock.identity = identity
        if not hasattr(self, "monitors"):
            self.monitors = []
        address = f"inproc://calibkit-monitor-{uuid.uuid4().hex}"
        sock.monitor(address, zmq.EVENT_DISCONNECTED)
        monitor = zmq.Context.shadow(self.context.underlying).socket(zmq.PAIR)
        monitor.linger = 0
        monitor.connect(address)
        self.monitors.append(monitor)
        sock.connect(url)
        return sock

    def start_channels(self, *args: Any, **kwargs: Any) -> None:
        super().start_channels(*args, **kwargs)
        for channel in (self.shell_channel, self.iopub_channel, self.stdin_channel,
                        self.control_channel):
            channel.meter = self.meter

    def disconnected(self) -> bool:
        """Whether the kernel sent a frame over the limit (libzmq then drops the connection)."""
        return any(monitor.poll(0) for monitor in getattr(self, "monitors", []))

    def stop_channels(self) -> None:
        for monitor in getattr(self, "monitors", []):  # before the context is terminated
            monitor.close(linger=0)
        self.monitors = []
        super().stop_channels()


# --------------------------------------------------------------------------- kernels


class _GradingKernelManager(_KernelManager):
    """A kernel for grading: metered client, and optionally inside the bubblewrap sandbox."""

    def __init__(self, *, rundir: Path, workdir: Path, sandboxed: bool, hidden: Sequence[Path],
                 disk_bytes: int, **kwargs: Any) -> None:
        self._rundir, self._workdir, self._disk = rundir, workdir, disk_bytes
        self._sandboxed, self._hidden = sandboxed, list(hidden)
        super().__init__(client_class="calibkit.tooling.grading._MeteredClient", **kwargs)
        name = f"kernel-{uuid.uuid4().hex[:12]}"
        self.ip = str(rundir / name)
        self.connection_file = str(rundir / f"{name}.json")

    def format_kernel_cmd(self, extra_arguments: list[str] | None = None) -> list[str]:
        kernel = super(_KernelManager, self).format_kernel_cmd(extra_arguments)
        if self._sandboxed:
            from ..beyond import datasets

            try:
                data = datasets.data_directory()
            except FileNotFoundError:
                data = None
            kernel = _sandbox.command(
                kernel, workdir=self._workdir, rundir=self._rundir, hidden=self._hidden,
                packages=[Path(__file__).resolve().parents[1]], data=data,  # calibkit/
                tmp_bytes=self._disk,
            )
        return [sys.executable, "-c", _GRADING_LAUNCH, str(self.memory_bytes), str(self._disk),
                *kernel]

    async def _async_launch_kernel(self, kernel_cmd: list[str], **kw: Any) -> None:
        """Launch with no descriptor of the grader: ``/dev/null`` for stdin, stdout and stderr
        (jupyter_client passes the grader's own stdout and stderr otherwise), and no other."""
        kw.pop("pass_fds", None)
        kw.update(stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                  stderr=subprocess.DEVNULL, close_fds=True)
        return await super()._async_launch_kernel(kernel_cmd, **kw)

    async def _async_interrupt_kernel(self) -> None:
        """Interrupt by message: a signal cannot reach a kernel in its own session."""
        if not self._sandboxed:
            return await super()._async_interrupt_kernel()
        if self.has_kernel:
            self._connect_control_socket()
            self.session.send(self._control_socket,
                              self.session.msg("interrupt_request", content={}))

    interrupt_kernel = _async_interrupt_kernel


class _Stop(BaseException):  # noqa: N818 - not an error of the student's function
    """Ends a grading cell early: ``timeout``, ``deadline``, ``dead`` or ``cut``."""

    def __init__(self, outcome: str) -> None:
        super().__init__(outcome)
        self.outcome = outcome


class _Protocol(BaseException):  # noqa: N818 - not an error of the student's function
    """The kernel's answer to a request was not one outcome answering it."""


class _Remote:
    """Stands in for the student's function ``name`` of the kernel, in the grader."""

    def __init__(self, link: _GradingClient, name: str) -> None:
        self._link, self.__name__, self.__qualname__ = link, name, name

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        try:
            payload = {"args": encode(list(args)), "kwargs": encode(dict(kwargs))}
        except Exception as error:  # an instructor's case that cannot travel
            raise GradingError(f"cannot send the arguments: {error}") from None
        outcome = self._link.ask({
            "call": self.__name__, **payload, "limit": RESULT_MB * 2**20,
            "watch": watch_for(_core.active_reference()), "package": PACKAGE,
        })
        seen = {key: [printable(str(name))[:300] for name in outcome.get(key, [])[:5]]
                if isinstance(outcome.get(key), list) else [] for key in
                ("called", "used", "alongside")}
        if any(seen.values()):
            raise _core.ReferenceCalled(seen["called"], seen["used"], seen["alongside"])
        for data in outcome.get("warnings", [])[:20] if isinstance(outcome, dict) else []:
            category, text = rebuild_warning(data if isinstance(data, dict) else {})
            warnings.warn(text, category, stacklevel=1)
        if isinstance(outcome.get("raised"), dict):
            raise rebuild_error(outcome["raised"])
        if "value" not in outcome:
            return unreadable("nothing (the grader received no result)")
        return decode(outcome["value"])


class _GradingClient(_Client):
    """Executes a submission cell by cell under :class:`Limits`; scores grading cells itself.

    Each code cell ends with an outcome: ``ok`` (it ran; it may still have raised), ``timeout``,
    ``deadline`` (the notebook's time ran out during it), ``cut`` (the notebook's output budget
    is spent), ``dead`` (the kernel died; it is restarted and the cells that ran before are run
    again) or ``not run`` (no time left). A grading cell's ``(points, status, message)`` is in
    ``scores``.
    """

    def __init__(self, nb: NotebookNode, limits: Limits, workdir: Path, rundir: Path,
                 calls: dict[str, list[_Call]], sandboxed: bool, hidden: Sequence[Path]) -> None:
        super().__init__(
            nb,
            kernel_name="python3",
            allow_errors=True,
            interrupt_on_timeout=True,
            error_on_timeout={"ename": "Timeout", "evalue": "", "traceback": []},
            record_timing=False,
            shutdown_kernel="immediate",
            resources={"metadata": {"path": str(workdir)}},
        )
        self.limits, self.calls = limits, calls
        self.workdir, self.rundir, self.sandboxed, self.hidden = workdir, rundir, sandboxed, hidden
        self.meter = _Meter(limits.max_output_kb * 1024)
        self.meter.on_over = self._stop_kernel
        self.outcomes: dict[int, str] = {}
        self.scores: dict[int, tuple[float, str, str]] = {}
        self._timed_out = False
        self._loop: asyncio.AbstractEventLoop | None = None
        self._deadline = 0.0

    def create_kernel_manager(self) -> _GradingKernelManager:
        self.km = _GradingKernelManager(
            kernel_name=self.kernel_name, memory_bytes=self.limits.memory_mb * 2**20,
            rundir=self.rundir, workdir=self.workdir, sandboxed=self.sandboxed,
            hidden=self.hidden, disk_bytes=self.limits.disk_mb * 2**20,
        )
        return self.km

    async def async_start_new_kernel_client(self):
        self.kc = self.km.client()
        self.kc.meter = self.meter
        await ensure_async(self.kc.start_channels())
        try:
            await ensure_async(self.kc.wait_for_ready(timeout=self.startup_timeout))
        except RuntimeError:
            await self._async_cleanup_kernel()
            raise
        self.kc.allow_stdin = False
        # Part of starting the kernel, not of the first grading cell's time: the audit hook,
        # and what the kernel runs before the notebook (threads, processes) is not the student's.
        start = (f"__import__('calibkit.tooling.exercises._kernel', fromlist=['start'])"
                 f".start({self.sandboxed!r})")
        await ensure_async(self.kc.execute(start, silent=True, store_history=False, reply=True,
                                           timeout=self.startup_timeout))
        return self.kc

    async def _async_cleanup_kernel(self) -> None:
        """nbclient's cleanup, tolerant of a kernel already stopped (over the budget, say)."""
        if self.km is None:
            return
        try:
            await super()._async_cleanup_kernel()
        except Exception:  # the kernel is gone or going: make sure of it, and go on
            with contextlib.suppress(Exception):
                await ensure_async(self.km.shutdown_kernel(now=True))

    def _stop_kernel(self) -> None:
        """The budget is spent: kill the kernel now (nbclient then sees it dead)."""
        asyncio.ensure_future(ensure_async(self.km.shutdown_kernel(now=True)))

    async def _async_handle_timeout(self, timeout, cell=None):
        """Note the timeout; nbclient then interrupts the kernel."""
        self._timed_out = True
        return await super()._async_handle_timeout(timeout, cell)

    def _spent(self) -> bool:
        return self.meter.over or self.kc.disconnected()

    async def run(self, deadline: float) -> None:
        """Execute every code cell, recording its outcome in ``self.outcomes``."""
        self._loop, self._deadline = asyncio.get_running_loop(), deadline
        async with self.async_setup_kernel():
            for index, cell in enumerate(self.nb.cells):
                if cell.cell_type != "code":
                    continue
                left = deadline - time.monotonic()
                if left <= 0 or self.meter.over:
                    self.outcomes[index] = "not run" if left <= 0 else "cut"
                    continue
                if grade_id(cell) in self.calls:
                    outcome = await self._grade_cell(cell, index, left)
                else:
                    outcome = await self._run_cell(cell, index, left)
                self.outcomes[index] = outcome
                if outcome == "cut":  # the kernel is being stopped; nothing more is run
                    self.meter.over = True
                    continue
                if outcome == "dead" or (outcome != "ok" and not await self._responsive()):
                    await self._restart(deadline)

    async def _run_cell(self, cell: NotebookNode, index: int, left: float) -> str:
        self.timeout = max(1, math.ceil(min(self.limits.cell_timeout, left)))
        self._timed_out = False
        try:
            await self.async_execute_cell(cell, index, execution_count=self.code_cells_executed + 1)
        except DeadKernelError:  # killed by the student, or by the grader over the budget
            return "cut" if self.meter.over else "dead"
        if self._spent():
            return "cut"
        if self._timed_out:
            return "timeout" if self.timeout >= self.limits.cell_timeout else "deadline"
        return "ok"

    async def _grade_cell(self, cell: NotebookNode, index: int, left: float) -> str:
        """Score a grading cell in this process, the student's function running in the kernel."""
        cell.outputs = []
        end = time.monotonic() + min(self.limits.cell_timeout, left)
        short = left < self.limits.cell_timeout
        score, outcome = await asyncio.to_thread(self._score_calls, self.calls[grade_id(cell)],
                                                 end, short)
        self.scores[index] = score
        return outcome

    def _score_calls(self, calls: list[_Call], end: float, short: bool):
        """Run the checks of one grading cell (in a worker thread): ``(score, outcome)``."""
        self._end, self._short = end, short
        report = io.StringIO()
        value: Any = None
        try:
            with contextlib.redirect_stdout(report):
                for call in calls:
                    args = [self._argument(*arg) for arg in call.args]
                    value = call.check(*args, **call.kwargs)
        except _Stop as stop:
            return (0.0, _STATUS[stop.outcome], ""), stop.outcome
        except _Protocol as error:
            return (0.0, "error", str(error)), "ok"
        except NameError as error:  # a student's name that is not defined, as in the notebook
            return (0.0, "error", f"raised NameError: {error}"), "ok"
        except Exception as error:
            return (0.0, "error", f"the check raised {type(error).__name__}: {error}"[:300]), "ok"
        return _points(value, report.getvalue()), "ok"

    def _argument(self, kind: str, value: Any) -> Any:
        if kind == "value":
            return value
        probe = self.ask({"probe": value})
        if not probe:
            raise _Protocol("the kernel sent no answer to the grader's request (a cell of the "
                            "notebook changed how the kernel runs code?)")
        if not probe.get("defined"):
            raise NameError(f"name {value!r} is not defined")
        if not probe.get("callable"):
            return unreadable(str(probe.get("type", "object")))
        return _Remote(self, value)

    def ask(self, request: dict) -> dict:
        """Send ``request`` to :func:`calibkit.tooling.exercises._kernel.serve`; its outcome (any
        thread
        but the event loop's)."""
        future = asyncio.run_coroutine_threadsafe(self._exchange(request), self._loop)
        return future.result()

    async def _exchange(self, request: dict) -> dict:
        """Run :func:`_kernel.serve` on ``request`` in the kernel, as a fresh copy of its source
        (patching the kernel's own module changes nothing), and return its one outcome.

        Raises
        ------
        _Protocol
            If the kernel sent more than one outcome for the request, or one for another.
        """
        request = {**request, "id": uuid.uuid4().hex}
        # Whatever ends it (an interrupt, the student's MemoryError) ends it without a
        # traceback: one would quote this cell's long lines back, against the output budget.
        code = (f"try:\n    exec(compile({KERNEL_SOURCE!r}, '<calibkit-grading>', 'exec'), "
                f"{{'__name__': 'calibkit_grading', '__request__': {json.dumps(request)!r}}})\n"
                f"except BaseException:\n    pass\n")
        # silent: no execute_input echo of the request (the arguments) on IOPub
        msg_id = self.kc.execute(code, silent=True, store_history=False, allow_stdin=False)
        outcomes: list = []
        while True:
            left = self._end - time.monotonic()
            if left <= 0:
                await self._interrupt(msg_id)
                raise _Stop("deadline" if self._short else "timeout")
            try:
                msg = await self.kc.iopub_channel.get_msg(timeout=min(left, 1.0))
            except Empty:
                if not await ensure_async(self.km.is_alive()):
                    raise _Stop("dead") from None
                continue
            if self._spent():
                raise _Stop("cut")
            if msg.get("parent_header", {}).get("msg_id") != msg_id:
                continue
            kind, content = msg.get("msg_type"), msg.get("content", {})
            if kind in ("display_data", "update_display_data", "execute_result") and isinstance(
                    content.get("data"), dict) and MIME in content["data"]:
                outcomes.append(content["data"][MIME])
            elif kind == "status" and content.get("execution_state") == "idle":
                return _one_outcome(outcomes, request["id"])

    async def _interrupt(self, msg_id: str) -> None:
        await ensure_async(self.km.interrupt_kernel())
        end = time.monotonic() + 3
        while (left := end - time.monotonic()) > 0:
            try:
                msg = await self.kc.iopub_channel.get_msg(timeout=left)
            except Empty:
                return
            if (msg.get("parent_header", {}).get("msg_id") == msg_id
                    and msg.get("msg_type") == "status"
                    and msg.get("content", {}).get("execution_state") == "idle"):
                return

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
            if outcome != "ok" or grade_id(cell) in self.calls or left <= 0:
                continue
            replayed = copy.deepcopy(cell)
            if await self._run_cell(replayed, index, left) in {"dead", "cut"}:
                break
            self.nb.cells[index] = cell  # keep the outputs of the first run


def _one_outcome(outcomes: list, request_id: str) -> dict:
    """The outcome of a request: exactly one, answering it, or :class:`_Protocol`."""
    if len(outcomes) > 1:
        raise _Protocol(f"the kernel sent {len(outcomes)} outcomes for one request (your code "
                        f"published grading data of its own?); this exercise scores 0")
    if not outcomes:
        return {}
    try:
        found = json.loads(outcomes[0]) if isinstance(outcomes[0], str) else None
    except ValueError:
        found = None
    if not isinstance(found, dict) or found.get("id") != request_id:
        raise _Protocol("the kernel's outcome does not answer the grader's request (your code "
                        "published grading data of its own?); this exercise scores 0")
    return found


_STATUS = {"timeout": "timeout", "deadline": "timeout", "not run": "timeout", "dead": "error",
           "cut": "error"}


def _points(value: Any, report: str) -> tuple[float, str, str]:
    """``(points, status, message)`` from the value of a grading cell and its printed report."""
    lines = [line.strip() for line in report.splitlines()]
    feedback = list(dict.fromkeys(line for line in lines if line.startswith(("✗", "0 points"))))
    if isinstance(value, bool) or not isinstance(value, int | float):
        return 0.0, "error", f"the check returned {type(value).__name__}, not points"
    if not math.isfinite(value):
        return 0.0, "error", f"the check returned {value}, not points"
    if not feedback and value == 0 and any(line.endswith("not attempted yet") for line in lines):
        feedback = ["not attempted yet"]
    return float(value), "ok", "; ".join(feedback)[:500]


# ---------------------------------------------------------------------- restoring cells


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


# -------------------------------------------------------------------- the submissions


@dataclass
class _Submitted:
    """One ``.ipynb`` of a submission, read (or why it could not be)."""

    path: Path
    notebook: NotebookNode | None = None
    problem: str | None = None
    key: str | None = None


def submission_notebooks(submission: Path) -> list[Path]:
    """The ``.ipynb`` files of a submission (itself if a file), never through a symlink."""
    if submission.is_symlink() or not submission.is_dir():
        return [submission]
    found = []
    for folder, dirs, files in os.walk(submission, followlinks=False):
        dirs[:] = sorted(d for d in dirs if d != ".ipynb_checkpoints")
        found += [Path(folder) / name for name in sorted(files) if name.endswith(".ipynb")]
    return found


def _read(path: Path) -> _Submitted:
    """Read a submitted notebook: only a regular file, not followed through a symlink."""
    item = _Submitted(path)
    try:
        info = os.lstat(path)
    except OSError as error:
        item.problem = f"cannot be read: {type(error).__name__}"
        return item
    if stat.S_ISLNK(info.st_mode):
        item.problem = "is a symbolic link; submit the notebook itself"
    elif stat.S_ISDIR(info.st_mode):
        item.problem = "no notebooks in this folder"
    elif not stat.S_ISREG(info.st_mode):
        item.problem = "is not a regular file"
    elif info.st_size > MAX_NOTEBOOK_MB * 2**20:
        item.problem = f"is larger than {MAX_NOTEBOOK_MB} MB"
    if item.problem:
        return item
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        with os.fdopen(fd, encoding="utf-8") as handle:
            if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
                raise ValueError("not a regular file")
            text = handle.read(MAX_NOTEBOOK_MB * 2**20 + 1)
        nb = nbformat.reads(text, as_version=4, capture_validation_error={})
        if not isinstance(nb.cells, list) or not all(map(_well_formed, nb.cells)):
            raise ValueError("a cell lacks its type, source or metadata")
    except Exception as error:  # anything unreadable is reported, never echoed
        item.problem = f"not a readable notebook: {type(error).__name__}"
        return item
    item.notebook = nb
    return item


def _well_formed(cell: object) -> bool:
    return (
        isinstance(cell, dict)
        and cell.get("cell_type") in {"code", "markdown", "raw"}
        and isinstance(cell.get("source"), str)
        and isinstance(cell.get("metadata", {}), dict)
        and all(isinstance(v, dict) for v in [nbgrader(cell)])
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


def _choose(items: list[_Submitted], submission: Path) -> dict[int, str]:
    """``{index: winner}`` for the notebooks that lose to another answering the same one."""
    groups: dict[str, list[int]] = {}
    for index, item in enumerate(items):
        if item.key is not None:
            groups.setdefault(item.key, []).append(index)
    losers = {}
    for key, members in groups.items():
        def rank(i, key=key):
            path = items[i].path
            depth = len(path.relative_to(submission).parts) if path != submission else 0
            return (path.name != f"{key}.ipynb", depth, str(path))

        winner, *others = sorted(members, key=rank)
        for index in others:
            losers[index] = _shown(items[winner].path, submission)
    return losers


def _shown(path: Path, submission: Path) -> str:
    try:
        return str(path.relative_to(submission)) if path != submission else path.name
    except ValueError:
        return path.name


# ------------------------------------------------------------------------------ grading


def grade_submissions(
    submissions: Iterable[Path],
    csv_path: Path,
    *,
    source: Path = NOTEBOOKS,
    limits: Limits | None = None,
    sandbox: str = "auto",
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
    sandbox : {"auto", "require", "off"}, optional
        Run each kernel in the bubblewrap sandbox when available (``auto``), always (``require``:
        raise :class:`GradingError` if it is not available) or never (``off``).

    Returns
    -------
    list of Row
        All rows, in the order written.
    """
    limits = limits or Limits()
    reason = _sandbox.available() if sandbox != "off" else "sandbox turned off (--no-sandbox)"
    if sandbox == "require" and reason:
        raise GradingError(f"--require-sandbox: {reason}")
    isolation = "sandbox" if reason is None else f"none: {reason}"
    print(f"isolation: {isolation}", flush=True)
    course = read_course(source)
    rows: list[Row] = []
    with open(csv_path, "w", newline="", encoding="utf-8", errors="backslashreplace") as handle:
        writer = csv.writer(handle)
        writer.writerow([f.name for f in fields(Row)])
        for submission in map(Path, submissions):
            items = [_read(path) for path in submission_notebooks(submission)]
            for item in items:
                if item.notebook is not None:
                    item.key = match_instructor(item.notebook, item.path, course.notebooks)
            losers = _choose(items, submission)
            for index, item in enumerate(items or [_Submitted(submission, problem="empty")]):
                start = time.monotonic()
                graded = _grade_item(item, submission, course, limits, reason is None,
                                     losers.get(index))
                graded = [_printable_row(Row(*astuple(row)[:-1], isolation)) for row in graded]
                writer.writerows([_csv_safe(value) for value in astuple(row)] for row in graded)
                handle.flush()
                rows.extend(graded)
                seconds = time.monotonic() - start
                print(f"{printable(str(item.path))}: {_totals(graded)} in {seconds:.1f} s",
                      flush=True)
                for row in graded:
                    if row.status == "review":
                        print(f"  review: {row.message}", flush=True)
    return rows


def _grade_item(item: _Submitted, submission: Path, course: _Course, limits: Limits,
                sandboxed: bool, winner: str | None) -> list[Row]:
    name, shown = str(submission), item.path.name
    if item.problem == "empty":
        return [Row(name, shown, "", 0.0, "", "invalid", "no notebooks in this submission")]
    if item.problem:
        return [Row(name, shown, "", 0.0, "", "invalid", item.problem)]
    if item.key is None:
        return [Row(name, shown, "", 0.0, "", "invalid",
                    "matches no notebook of this course, by name or by grade_id")]
    if winner is not None:
        return [Row(name, _shown(item.path, submission), "", 0.0, "", "duplicate",
                    f"another notebook of this submission answers {item.key}: {winner} is "
                    f"graded, this one is not")]
    try:
        return grade_notebook(item.notebook, item.key, name, course, limits, sandboxed)
    except Exception as error:  # a malformed message, anything else: this notebook only
        failure = f"grading failed: {type(error).__name__}: {error}"[:300]
        return _failed_rows(course.notebooks[item.key], name, item.key, failure)


def _failed_rows(instructor: NotebookNode, name: str, key: str, failure: str) -> list[Row]:
    rows = [Row(name, key, grade_id(cell), 0.0, _number(cell), "error", failure)
            for cell in instructor.cells if is_autograded(cell)]
    return rows + [_manual_row(cell, None, name, key) for cell in instructor.cells
                   if is_manual(cell)]


def grade_notebook(student: NotebookNode, key: str, name: str, course: _Course, limits: Limits,
                   sandboxed: bool) -> list[Row]:
    """Grade one read submitted notebook answering the instructor's ``key``."""
    instructor = course.notebooks[key]
    merged = restore_locked_cells(student, instructor)
    with tempfile.TemporaryDirectory(prefix="calibkit-grade-", ignore_cleanup_errors=True) as tmp:
        workdir, rundir = Path(tmp) / "work", Path(tmp) / "run"
        workdir.mkdir()
        rundir.mkdir()
        nbformat.write(student, str(workdir / f"{key}.ipynb"))
        for data in course.support:
            data_copy = workdir / data.name
            data_copy.write_bytes(data.read_bytes())
        client = _GradingClient(merged, limits, workdir, rundir, course.calls[key], sandboxed,
                                course.hidden)
        try:
            asyncio.run(client.run(time.monotonic() + limits.notebook_timeout))
        except Exception as error:  # a kernel that cannot start, a malformed message
            failure = f"grading failed: {type(error).__name__}: {error}"[:300]
            return _failed_rows(instructor, name, key, failure)
    return score_cells(instructor, merged, client, name, key, limits)


def score_cells(instructor: NotebookNode, merged: NotebookNode, client: _GradingClient,
                submission: str, notebook: str, limits: Limits) -> list[Row]:
    """One row per graded cell of ``instructor``, from the grader's scores and the outputs."""
    rows, notes, timed_out = [], [], []
    positions = {grade_id(cell): index for index, cell in enumerate(merged.cells)}
    for index, cell in enumerate(merged.cells):
        key = grade_id(cell)
        outcome = client.outcomes.get(index, "not run")
        if key in client.calls:
            if index in client.scores and outcome == "ok":
                points, status, message = client.scores[index]
            else:
                points, status, message = 0.0, _STATUS.get(outcome, "error"), _outcome_text(
                    outcome, limits)
            maximum = _number(cell)
            points = round(min(max(points, 0.0), maximum), 2) + 0.0  # never -0.0
            if points == 0 and timed_out and (status == "error" or "NameError" in message):
                # what it needed was not defined: the cell that would have defined it ran out
                # of time (README: a cell that ran too long is "timeout")
                status = "timeout"
                message = f"{timed_out[-1]}, so this exercise could not run: {message}"
            elif notes:
                message = "; ".join([*filter(None, [message]), "before it: " + "; ".join(notes)])
            notes = []
            rows.append(Row(submission, notebook, key, points, maximum, status, message[:1000]))
        elif outcome in {"cut", "not run"}:
            continue  # the grading cells after it say so
        elif cell.cell_type == "code" and (problem := _problem(cell, outcome, limits)):
            notes.append(f"cell {index} {problem}")
            if outcome in {"timeout", "deadline"}:
                timed_out.append(f"cell {index} ({_first_line(cell)}) {problem}")
    for cell in instructor.cells:
        if is_manual(cell):
            answer = (
                merged.cells[positions[grade_id(cell)]] if grade_id(cell) in positions else None
            )
            rows.append(_manual_row(cell, answer, submission, notebook))
    modules = {getattr(call.check, "__module__", "") for calls in client.calls.values()
               for call in calls}
    restored = {grade_id(cell) for cell in instructor.cells if is_protected(cell)}
    released = {_text(cell.get("source", "")) for cell in instructor.cells}
    if found := review(merged, restored, sorted(m.rpartition(".")[2] for m in modules if m),
                       released):
        rows.append(Row(submission, notebook, "", "", "", "review",
                        f"cells that touch the grading: {found}"[:1000]))
    return rows


def _first_line(cell: dict) -> str:
    lines = _text(cell.get("source", "")).strip().splitlines()
    return repr(lines[0][:60]) if lines else "empty"


# What an instructor may want to look at: student cells that touch the grading's machinery.
TOUCHES = (
    ("sys.setprofile", re.compile(r"\b(set|get)(profile|trace)\b")),
    ("sys.modules", re.compile(r"\bmodules\b")),
    ("the grading modules", re.compile(
        r"\b(_kernel|_core|_references|grading|exercises|calibkit\.tooling|addaudithook|"
        r"publish_display_data|input_transformers\w*|ast_transformers|display_formatter|"
        r"events\.register)\b")),
    ("threads or processes", re.compile(
        r"\b(_?thread(ing)?|multiprocessing|concurrent|subprocess|fork\w*|posix_spawn\w*|"
        r"os\s*\.\s*(system|exec\w*|spawn\w*))\b")),
)


def review(merged: NotebookNode, restored: set, check_modules: Sequence[str] = (),
           released: set = frozenset()) -> str:
    """``"cell 3 (sys.modules, threading); ..."``: the student's code cells (not the restored
    ones, whose ``grade_id`` is in ``restored``, nor those whose source is one of the
    instructor's, ``released``) that touch ``sys.setprofile``, ``sys.modules``,
    the grading modules (and the modules of the checks, ``check_modules``) or threads and
    processes; empty if none."""
    checks = [re.compile(rf"\b{re.escape(name)}\b") for name in check_modules]
    found = []
    for index, cell in enumerate(merged.cells):
        source = _text(cell.get("source", ""))
        if cell.cell_type != "code" or grade_id(cell) in restored or source in released:
            continue
        labels = [label for label, pattern in TOUCHES if pattern.search(source)]
        if "the grading modules" not in labels and any(p.search(source) for p in checks):
            labels.insert(2 if len(labels) >= 2 else len(labels), "the grading modules")
        if labels:
            found.append(f"cell {index} ({', '.join(labels)})")
    return "; ".join(found)


def _number(cell: dict) -> float:
    value = nbgrader(cell).get("points", 0)
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    return float(value) if ok else 0.0


def _outcome_text(outcome: str, limits: Limits) -> str:
    return {
        "timeout": f"took longer than {limits.cell_timeout:g} s and was interrupted",
        "deadline": f"was interrupted: notebook time limit of {limits.notebook_timeout:g} s",
        "not run": f"was not run: notebook time limit of {limits.notebook_timeout:g} s",
        "cut": (f"the notebook sent more than {limits.max_output_kb} KB of output in total "
                f"(or one message over {MAX_FRAME_MB} MB) and was stopped"),
        "dead": f"killed the kernel (memory limit {limits.memory_mb} MB?); kernel restarted",
    }.get(outcome, f"ended with {outcome}")


def _text(value: Any) -> str:
    """An output's text, which nbformat allows as a string or a list of strings."""
    if isinstance(value, list):
        return "".join(item for item in value if isinstance(item, str))
    return value if isinstance(value, str) else ""


def _problem(cell: NotebookNode, outcome: str, limits: Limits) -> str | None:
    """What went wrong when the cell ran, if anything (``None`` for a clean run)."""
    if outcome != "ok":
        return _outcome_text(outcome, limits)
    for output in cell.get("outputs", []):
        if isinstance(output, dict) and output.get("output_type") == "error":
            name, value = _text(output.get("ename")) or "an error", _text(output.get("evalue"))
            text = f"raised {name}: {value}" if value else f"raised {name}"
            if "MemoryError" in name:
                text += f" (the memory limit is {limits.memory_mb} MB)"
            return text[:300]
    for output in cell.get("outputs", []):
        if isinstance(output, dict) and output.get("name") == "stderr":
            return f"wrote to stderr: {_text(output.get('text')).strip()[:200]}"
    return None


def _manual_row(cell: dict, answer: dict | None, submission: str, notebook: str) -> Row:
    text = _text((answer or {}).get("source", "")).strip()
    points = _number(cell)
    if not text or text == ANSWER_STUB:
        return Row(submission, notebook, grade_id(cell), 0.0, points, "manual", "no answer written")
    return Row(submission, notebook, grade_id(cell), "", points, "manual", "grade by hand")


def _csv_safe(value: Any) -> Any:
    """A CSV cell a spreadsheet shows as text: a leading = + - @ tab or CR, after any
    whitespace, gets a quote (OWASP)."""
    if isinstance(value, str) and value.lstrip().startswith(CSV_FORMULA):
        return "'" + value
    return value


def _printable_row(row: Row) -> Row:
    """``row`` with every text made :func:`printable` (one line, nothing a terminal or an
    encoder chokes on): names, messages, all of it may come from the student."""
    return Row(*(printable(value) if isinstance(value, str) else value
                 for value in astuple(row)))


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
    lines += [(printable(sub), printable(nb), _totals(group))
              for (sub, nb), group in groups.items()]
    widths = [max(len(line[i]) for line in lines) for i in range(2)]
    return "\n".join(
        f"{line[0].ljust(widths[0])}  {line[1].ljust(widths[1])}  {line[2]}" for line in lines
    )

