"""Batch grading's wire format, and the side of it that runs in the student's kernel.

``python -m calibkit.course grade`` scores an exercise in its own process: it calls the check
(``ck.exercises.nb02.check_direct_system``) with a stand-in for the student's function, and the
stand-in sends each case's arguments to the kernel as data, where :func:`serve` runs the student's
function and sends its result back as data.  Data here means JSON, with numpy arrays as ``.npy``
bytes (saved and loaded with ``allow_pickle=False``), tuples, dicts, complex numbers, bytes and
calibkit's dataclasses tagged; anything else travels as the name of its type only.  Nothing is
pickled, so no code crosses from the kernel, and the expected values never enter the kernel.

The kernel side also applies the rule of :func:`calibkit.tooling.exercises.grade`'s ``reference=``
(:func:`watch_calls`): while the student's function runs, a profile hook matches every function
called against the reference's code (by a digest of its bytecode, constants and names, so that
a renamed or relocated copy is still the reference), its private cores, and the library
functions that do the same step (:mod:`calibkit.tooling.exercises._references`).  An audit hook
(:func:`start`, installed before the notebook's first cell) sees the processes the student's
code starts, and :func:`serve` reports the threads and processes of the student's that are alive
while the function runs: the grader scores such an exercise 0.

This module is self-contained on purpose: the grader sends its source text with every request
and the kernel runs that fresh copy, so that patching this module in the kernel (its request
handler or its watch) changes nothing.
"""

from __future__ import annotations

import base64
import builtins
import contextlib
import dataclasses
import dis
import hashlib
import importlib
import io
import json
import os
import sys
import tempfile
import threading
import types
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np

MIME = "application/vnd.calibkit.grading+json"
MAX_DEPTH = 32
AUDIT = "calibkit_grading_audit"  # the audit hook's record, an attribute of ``sys``
# Audit events that start a process (threads raise none in Python 3.11: they are counted).
SPAWN_EVENTS = frozenset({"subprocess.Popen", "os.fork", "os.forkpty", "os.system", "os.exec",
                          "os.posix_spawn", "os.spawn", "os.startfile"})


class Unreadable:
    """What a student's result that cannot travel as data becomes: its type's name only."""

    def __repr__(self) -> str:
        return f"<{type(self).__name__}>"


def unreadable(name: str) -> Unreadable:
    """An :class:`Unreadable` whose type is called ``name`` (so that messages name it)."""
    return type(printable(str(name))[:80] or "object", (Unreadable,), {})()


# ------------------------------------------------------------------------------ text

_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": " ", "\\": "\\"}


def printable(text: Any) -> str:
    """``text`` safe to store and print: control and format characters (ESC, CR, bidi
    overrides), lone surrogates and other unprintable characters shown as escapes, so that the
    result is one line that any encoder accepts and no terminal interprets.

    A surrogate that stands for an undecodable byte of a file name (``surrogateescape``) is shown
    as that byte, ``\\xe9``.
    """
    text = text if isinstance(text, str) else str(text)
    if text.isprintable():
        return text
    out = []
    for char in text:
        if char.isprintable() or char == " ":
            out.append(char)
        elif char in _ESCAPES:
            out.append(_ESCAPES[char])
        elif 0xDC80 <= ord(char) <= 0xDCFF:
            out.append(f"\\x{ord(char) - 0xDC00:02x}")
        elif ord(char) < 0x100:
            out.append(f"\\x{ord(char):02x}")
        else:
            out.append(f"\\u{ord(char):04x}" if ord(char) < 0x10000 else f"\\U{ord(char):08x}")
    return "".join(out)


# ------------------------------------------------------------------------------ the format


def encode(value: Any, depth: int = 0) -> Any:
    """``value`` as a JSON-ready tree (see the module docstring)."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | float) and type(value) in (int, float):
        return value
    if depth > MAX_DEPTH:
        return {"$opaque": "nested too deep"}
    if isinstance(value, complex):
        return {"$complex": [value.real, value.imag]}
    if isinstance(value, bytes):
        return {"$bytes": base64.b64encode(value).decode()}
    if isinstance(value, np.ndarray | np.generic):
        try:
            buffer = io.BytesIO()
            np.save(buffer, np.asarray(value), allow_pickle=False)
        except ValueError:  # an object array
            return {"$opaque": type(value).__name__}
        key = "$array" if isinstance(value, np.ndarray) else "$scalar"
        return {key: base64.b64encode(buffer.getvalue()).decode()}
    if type(value) in (list, tuple):
        items = [encode(item, depth + 1) for item in value]
        return items if type(value) is list else {"$tuple": items}
    if type(value) is dict:
        return {"$dict": [[encode(k, depth + 1), encode(v, depth + 1)] for k, v in value.items()]}
    kind = type(value)
    if dataclasses.is_dataclass(kind) and kind.__module__.startswith("calibkit."):
        fields = {f.name: encode(getattr(value, f.name), depth + 1)
                  for f in dataclasses.fields(kind) if f.init}
        return {"$object": f"{kind.__module__}:{kind.__qualname__}", "fields": fields}
    return {"$opaque": kind.__name__}


def decode(tree: Any, depth: int = 0) -> Any:
    """The value :func:`encode` made ``tree`` from; an unknown tag gives an :class:`Unreadable`."""
    if tree is None or isinstance(tree, bool | int | float | str):
        return tree
    if depth > MAX_DEPTH:
        return unreadable("nested too deep")
    if isinstance(tree, list):
        return [decode(item, depth + 1) for item in tree]
    if not isinstance(tree, dict) or len(tree) not in (1, 2):
        return unreadable("malformed result")
    try:
        if "$complex" in tree:
            real, imag = tree["$complex"]
            return complex(float(real), float(imag))
        if "$bytes" in tree:
            return base64.b64decode(tree["$bytes"])
        if "$array" in tree or "$scalar" in tree:
            raw = base64.b64decode(tree.get("$array") or tree.get("$scalar"))
            array = np.load(io.BytesIO(raw), allow_pickle=False)
            return array if "$array" in tree else array[()]
        if "$tuple" in tree:
            return tuple(decode(item, depth + 1) for item in tree["$tuple"])
        if "$dict" in tree:
            return {decode(k, depth + 1): decode(v, depth + 1) for k, v in tree["$dict"]}
        if "$object" in tree:
            return _build(tree["$object"], tree["fields"], depth)
        if "$opaque" in tree:
            return unreadable(tree["$opaque"])
    except Exception:
        pass
    return unreadable("malformed result")


def _build(name: str, fields: dict, depth: int) -> Any:
    module, _, qualname = str(name).partition(":")
    if not module.startswith("calibkit."):
        return unreadable(qualname or "object")
    kind = importlib.import_module(module)
    for part in qualname.split("."):
        kind = getattr(kind, part)
    if not (isinstance(kind, type) and dataclasses.is_dataclass(kind)):
        return unreadable(qualname)
    return kind(**{str(k): decode(v, depth + 1) for k, v in fields.items()})


def describe_error(error: BaseException) -> dict:
    """An exception as data: the names of its classes (most derived first) and its message."""
    return {"classes": [k.__name__ for k in type(error).__mro__], "message": str(error)[:2000]}


def rebuild_error(data: dict) -> BaseException:
    """An exception standing in for :func:`describe_error`'s: the first builtin class in its
    MRO, renamed after the student's class when that is not a builtin one (names and message
    made :func:`printable`)."""
    names = [printable(str(name)) for name in data.get("classes", [])][:50] or ["Exception"]
    message = printable(str(data.get("message", ""))[:2000])
    for base in [k for k in map(_builtin_exception, names) if k is not None] + [Exception]:
        kind = base if names[0] == base.__name__ else type(names[0][:80], (base,), {})
        try:
            return kind(message)
        except TypeError:        # UnicodeEncodeError and a few others take more than a message
            continue
    raise AssertionError("unreachable: Exception takes a message")


def _builtin_exception(name: str) -> type | None:
    kind = getattr(builtins, name, None)
    ok = isinstance(kind, type) and issubclass(kind, Exception | SystemExit)
    return kind if ok else None


def rebuild_warning(data: dict) -> tuple[type[Warning], str]:
    """The category (a builtin warning class, renamed like :func:`rebuild_error`) and text."""
    names = [printable(str(name)) for name in data.get("classes", [])][:50] or ["UserWarning"]
    base = next((k for k in (getattr(builtins, n, None) for n in names)
                 if isinstance(k, type) and issubclass(k, Warning)), UserWarning)
    kind = base if names[0] == base.__name__ else type(names[0][:80], (base,), {})
    return kind, printable(str(data.get("message", ""))[:2000])


# ------------------------------------------------------------------- code identity, watch

_DIGESTS: dict[int, tuple[types.CodeType, str]] = {}
_DOCUMENTED: dict[int, tuple[types.CodeType, str | None]] = {}


def code_digest(code: types.CodeType) -> str:
    """A digest of what a code object does: its bytecode, the constants it loads (nested code
    by its digest), the names it uses and its argument names; not its file, line or name, so
    that a renamed or relocated copy has the reference's digest."""
    found = _DIGESTS.get(id(code))
    if found is not None and found[0] is code:
        return found[1]
    digest = hashlib.blake2b(digest_size=12)
    digest.update(code.co_code)
    digest.update(repr((code.co_names, code.co_varnames, code.co_argcount,
                        code.co_kwonlyargcount)).encode("utf-8", "backslashreplace"))
    loaded = sorted({ins.arg for ins in dis.get_instructions(code)
                     if ins.opcode in dis.hasconst and ins.arg is not None})
    for index in loaded:
        digest.update(_constant(code.co_consts[index]).encode("utf-8", "backslashreplace"))
    _DIGESTS[id(code)] = (code, digest.hexdigest())
    return _DIGESTS[id(code)][1]


#: A docstring this long is the library's own words: a short function that carries it is a copy.
MIN_DOCSTRING = 40


def documented_digest(code: types.CodeType) -> str | None:
    """A digest of a function's docstring and argument names, or None when the docstring has
    fewer than :data:`MIN_DOCSTRING` characters.  An honest one-line formula can have the
    bytecode of a short reference, never its docstring, while a copy made from the reference's
    code object or source (``__code__.replace``, ``exec(inspect.getsource(...))``, whose
    bytecode may differ by how it was compiled) keeps both."""
    found = _DOCUMENTED.get(id(code))
    if found is not None and found[0] is code:
        return found[1]
    doc = code.co_consts[0] if code.co_consts else None
    digest = None
    if isinstance(doc, str) and len(doc.strip()) >= MIN_DOCSTRING:
        arguments = code.co_varnames[:code.co_argcount + code.co_kwonlyargcount]
        text = repr((doc.strip(), arguments)).encode("utf-8", "backslashreplace")
        digest = "doc:" + hashlib.blake2b(text, digest_size=12).hexdigest()
    _DOCUMENTED[id(code)] = (code, digest)      # looked up at every call the watch sees
    return digest


def _constant(value: Any) -> str:
    if isinstance(value, types.CodeType):
        return "code:" + code_digest(value)
    if isinstance(value, tuple | frozenset):
        items = [_constant(item) for item in value]
        items = sorted(items) if isinstance(value, frozenset) else items
        return f"{type(value).__name__}({', '.join(items)})"
    return f"{type(value).__name__}:{value!r}"


def builtin_key(function: Any) -> str | None:
    """``"module.qualname"`` of a builtin function, or its bare name when it tells no module
    (OpenCV's: ``decomposeProjectionMatrix``)."""
    owner = getattr(function, "__self__", None)
    module = owner.__name__ if isinstance(owner, types.ModuleType) else getattr(
        function, "__module__", None)
    name = getattr(function, "__qualname__", None) or getattr(function, "__name__", None)
    if not isinstance(name, str):
        return None
    return f"{module}.{name}" if isinstance(module, str) else name


PROFILER = ("your function changed the profiler (sys.setprofile) that grading uses to see which "
            "functions it calls; leave it alone")


class Seen:
    """What :func:`watch_calls` saw: references (and their private cores) called, library
    functions that do the exercise's step, and threads started during the call.

    A plain class, not a dataclass: this module also runs as source without a module.
    """

    def __init__(self) -> None:
        self.called: list[str] = []
        self.used: list[str] = []
        self.alongside: list[str] = []

    def __bool__(self) -> bool:
        return bool(self.called or self.used or self.alongside)

    def as_data(self) -> dict:
        return {"called": self.called, "used": self.used, "alongside": self.alongside}


@contextlib.contextmanager
def watch_calls(watch: dict | None, package: str | None = None,
                cells: str | None = None) -> Iterator[Seen]:
    """Collect what the watched functions of ``watch`` ran inside the ``with`` block.

    ``watch`` is :func:`calibkit.tooling.exercises._references.watch_for`'s: ``{"codes": {digest:
    [name, core_of]}, "places": {"file:line:qualname": [name, core_of]}, "builtins": {key:
    name}}`` (``core_of``: ``None`` for a reference, the
    reference's name for a private core, ``"library"`` for a library function that does the
    same step).  A profile hook (``sys.setprofile``, and ``threading.setprofile`` for threads
    started inside) sees every function call; it is active only inside the block.  A thread
    started inside that runs code of the notebook's cells (file names starting with ``cells``,
    default: this kernel's) is noted in ``alongside``.  A private core
    (``core_of`` not ``None``) counts only when code outside ``package`` (the student's) calls
    it, not when a public calibkit function the student may use does; so does a library
    function.  If the code inside
    removes or replaces the hook, ``called`` holds :data:`PROFILER`.
    """
    seen = Seen()
    codes = dict((watch or {}).get("codes", {}))
    places = dict((watch or {}).get("places", {}))
    documented = dict((watch or {}).get("documented", {}))
    library = dict((watch or {}).get("builtins", {}))
    if not codes and not places and not documented and not library:
        yield seen
        return
    main = threading.get_ident()
    package = os.path.join(package, "") if package else None
    cells = cells or _cell_folder()

    def lookup(code):
        entry = codes.get(code_digest(code))
        if entry is None and documented:
            key = documented_digest(code)
            entry = documented.get(key) if key else None
        if entry is None and places:
            entry = places.get(f"{code.co_filename}:{code.co_firstlineno}:{code.co_qualname}")
        return entry

    def direct(frame) -> bool:
        frame = frame.f_back
        while frame is not None:
            entry = lookup(frame.f_code)
            if entry is None:  # a public calibkit function using its core, or the student
                return not (package and frame.f_code.co_filename.startswith(package))
            if entry[1] is None:  # inside a reference, which counts already
                return False
            frame = frame.f_back  # inside another core: who called that one?
        return True

    def hook(frame, event, arg):
        if event == "call":
            entry = lookup(frame.f_code)
            if entry is not None:
                name, core_of = entry
                kind = seen.used if core_of == "library" else seen.called
                if name not in kind and (core_of is None or direct(frame)):
                    kind.append(name)
            if (threading.get_ident() != main and frame.f_code.co_filename.startswith(cells)
                    and "a thread running your code" not in seen.alongside):
                seen.alongside.append("a thread running your code")
        elif event == "c_call" and library:
            name = library.get(builtin_key(arg))
            if name is not None and name not in seen.used and (
                    lookup(frame.f_code) is not None or not (
                        package and frame.f_code.co_filename.startswith(package))):
                seen.used.append(name)

    previous, previous_threads = sys.getprofile(), threading.getprofile()
    threading.setprofile(hook)
    sys.setprofile(hook)
    try:
        yield seen
    finally:
        replaced = sys.getprofile() is not hook
        sys.setprofile(previous)
        threading.setprofile(previous_threads)
        if replaced and not seen.called:
            seen.called.append(PROFILER)


# ------------------------------------------------------------------- isolating the call


@contextlib.contextmanager
def isolated() -> Iterator[list[warnings.WarningMessage]]:
    """Record warnings, turn numpy floating-point errors into warnings, silence stderr."""
    with (
        warnings.catch_warnings(record=True) as caught,
        np.errstate(all="warn"),
        _silenced(2),
    ):
        warnings.simplefilter("always")
        yield caught


@contextlib.contextmanager
def _silenced(fd: int) -> Iterator[None]:
    """Swallow writes to ``sys.stderr`` (fd 2) or ``sys.stdout`` (fd 1) and to the descriptor
    itself (C extensions write there)."""
    stream = sys.stderr if fd == 2 else sys.stdout
    with contextlib.suppress(Exception):
        stream.flush()
    try:
        saved = os.dup(fd)
    except OSError:  # no such file descriptor in this process
        saved = None
    redirect = contextlib.redirect_stderr if fd == 2 else contextlib.redirect_stdout
    with open(os.devnull, "w") as null, redirect(null), tempfile.TemporaryFile() as sink:
        if saved is not None:
            os.dup2(sink.fileno(), fd)
        try:
            yield
        finally:
            if saved is not None:
                os.dup2(saved, fd)
                os.close(saved)


# --------------------------------------------------------------------------- kernel side


def start(sandboxed: bool = False) -> None:
    """Set up the kernel for grading, before the notebook's first cell runs: an audit hook that
    records the processes started while a graded call runs (it cannot be removed), and the
    threads and processes of the kernel itself, which are not the student's."""
    record = {"active": False, "events": [], "sandboxed": bool(sandboxed),
              "threads": set(sys._current_frames()), "processes": set(_processes(sandboxed)),
              "cells": _cell_folder()}
    events, spawns = record["events"], SPAWN_EVENTS

    def audit(event, args):
        if event in spawns and record["active"]:
            events.append(event)

    sys.addaudithook(audit)
    setattr(sys, AUDIT, record)


def _cell_folder() -> str:
    """The file name prefix of the code of the notebook's cells (ipykernel compiles each cell
    into a file named after its hash in one folder)."""
    try:
        from IPython import get_ipython

        name = get_ipython().compile.get_code_name("", "", 0)
    except Exception:
        return "<ipython-input-"
    return os.path.join(os.path.dirname(name), "") if os.path.dirname(name) else name


def _processes(sandboxed: bool) -> list[int]:
    """The other live processes: in the sandbox every one but its init and this one (detached
    ones included); outside it, this process's children."""
    own = os.getpid()
    if sandboxed:
        try:
            pids = [int(p) for p in os.listdir("/proc") if p.isdigit()]
        except OSError:
            return []
    else:
        pids = []
        with contextlib.suppress(OSError):
            for task in os.listdir(f"/proc/{own}/task"):
                with open(f"/proc/{own}/task/{task}/children") as handle:
                    pids += [int(p) for p in handle.read().split()]
    alive = []
    for pid in pids:
        if pid in (1, own):
            continue
        try:
            with open(f"/proc/{pid}/stat") as handle:
                state = handle.read().rpartition(")")[2].split()[0]
        except (OSError, IndexError):
            continue
        if state not in ("Z", "X"):
            alive.append(pid)
    return alive


def _alongside(record: dict | None) -> list[str]:
    """The student's threads (running code of the notebook's cells) and processes alive now,
    started after :func:`start`."""
    if not isinstance(record, dict):
        return []
    found = []
    known = set(record.get("threads", ())) | {threading.get_ident()}
    cells = record.get("cells") or "<ipython-input-"
    threads = [ident for ident, frame in sys._current_frames().items()
               if ident not in known and _runs_cell_code(frame, cells)]
    if threads:
        found.append(f"{len(threads)} thread(s) started by your code")
    processes = set(_processes(record.get("sandboxed", False))) - set(record.get("processes", ()))
    if processes:
        found.append(f"{len(processes)} process(es) started by your code")
    return found


def _runs_cell_code(frame: Any, cells: str) -> bool:
    """Whether a thread's stack holds code of the notebook's cells (the student's: the
    libraries' own threads, matplotlib's say, do not count)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith(cells):
            return True
        frame = frame.f_back
    return False


def serve(request: str) -> None:
    """Run one request of the grader in this kernel and publish the outcome as data.

    ``request`` is JSON: ``{"id": ..., "probe": name}`` asks whether ``name`` is defined and
    callable; ``{"id": ..., "call": name, "args": ..., "kwargs": ..., "watch": ...,
    "package": folder, "limit": bytes}`` calls it.  The outcome repeats ``id``.
    """
    from IPython import get_ipython
    from IPython.display import publish_display_data

    request = json.loads(request)
    namespace = get_ipython().user_ns
    outcome: dict = {"id": request.get("id")}
    if "probe" in request:
        missing = request["probe"] not in namespace
        value = namespace.get(request["probe"])
        outcome.update({"defined": not missing, "callable": callable(value),
                        "type": type(value).__name__})
        publish_display_data({MIME: json.dumps(outcome)})
        return
    function = namespace.get(request["call"])
    args = decode(request["args"])
    kwargs = decode(request["kwargs"])
    record = getattr(sys, AUDIT, None)
    before = _alongside(record)
    with isolated() as caught, _silenced(1):
        if isinstance(record, dict):
            record["events"].clear()
            record["active"] = True
        try:
            with watch_calls(request.get("watch"), request.get("package"),
                             record.get("cells") if isinstance(record, dict) else None) as seen:
                value = function(*args, **kwargs)
            outcome["value"] = encode(value)
        except (Exception, SystemExit) as error:
            outcome["raised"] = describe_error(error)
        finally:
            if isinstance(record, dict):
                record["active"] = False
    after = _alongside(record)
    started = sorted(set(record["events"])) if isinstance(record, dict) else []
    seen.alongside += [f"{event} during the call" for event in started]
    seen.alongside += [item for item in dict.fromkeys(before + after)
                       if item not in seen.alongside]
    outcome.update(seen.as_data())
    outcome["warnings"] = [
        {"classes": [k.__name__ for k in w.category.__mro__], "message": str(w.message)[:500]}
        for w in caught[:20]
    ]
    text = json.dumps(outcome)
    if len(text) > request["limit"]:
        too_big = f"result over {request['limit'] // 2**20} MB"
        text = json.dumps({**outcome, "value": {"$opaque": too_big}})
    publish_display_data({MIME: text})
