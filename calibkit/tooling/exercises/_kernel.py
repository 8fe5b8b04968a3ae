"""Batch grading's wire format, and the side of it that runs in the student's kernel.

``python -m calibkit.course grade`` scores an exercise in its own process: it calls the check
(``ck.exercises.nb02.check_direct_system``) with a stand-in for the student's function, and the
stand-in sends each case's arguments to the kernel as data, where :func:`serve` runs the student's
function and sends its result back as data.  Data here means JSON, with numpy arrays as ``.npy``
bytes (saved and loaded with ``allow_pickle=False``), tuples, dicts, complex numbers, bytes and
calibkit's dataclasses tagged; anything else travels as the name of its type only.  Nothing is
pickled, so no code crosses in either direction, and the expected values never enter the kernel.

The kernel side also applies the rule of :func:`calibkit.exercises.grade`'s ``reference=``: it
watches, while the student's function runs, the calibkit functions the exercise asks for, and
reports a call.
"""

from __future__ import annotations

import base64
import builtins
import contextlib
import dataclasses
import importlib
import io
import json
import os
import sys
from collections.abc import Iterator
from typing import Any

import numpy as np

MIME = "application/vnd.calibkit.grading+json"
MAX_DEPTH = 32


class Unreadable:
    """What a student's result that cannot travel as data becomes: its type's name only."""

    def __repr__(self) -> str:
        return f"<{type(self).__name__}>"


def unreadable(name: str) -> Unreadable:
    """An :class:`Unreadable` whose type is called ``name`` (so that messages name it)."""
    return type(str(name)[:80] or "object", (Unreadable,), {})()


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
    MRO, renamed after the student's class when that is not a builtin one."""
    names = [str(name) for name in data.get("classes", [])][:50] or ["Exception"]
    base = next((k for k in map(_builtin_exception, names) if k is not None), Exception)
    kind = base if names[0] == base.__name__ else type(names[0][:80], (base,), {})
    return kind(str(data.get("message", ""))[:2000])


def _builtin_exception(name: str) -> type | None:
    kind = getattr(builtins, name, None)
    ok = isinstance(kind, type) and issubclass(kind, Exception | SystemExit)
    return kind if ok else None


def rebuild_warning(data: dict) -> tuple[type[Warning], str]:
    """The category (a builtin warning class, renamed like :func:`rebuild_error`) and text."""
    names = [str(name) for name in data.get("classes", [])][:50] or ["UserWarning"]
    base = next((k for k in (getattr(builtins, n, None) for n in names)
                 if isinstance(k, type) and issubclass(k, Warning)), UserWarning)
    kind = base if names[0] == base.__name__ else type(names[0][:80], (base,), {})
    return kind, str(data.get("message", ""))[:2000]


# --------------------------------------------------------------------------- kernel side


def serve(request: str) -> None:
    """Run one request of the grader in this kernel and publish the outcome as data.

    ``request`` is JSON: ``{"probe": name}`` asks whether ``name`` is defined and callable;
    ``{"call": name, "args": ..., "kwargs": ..., "watch": [[module, qualname], ...],
    "limit": bytes}`` calls it.
    """
    from IPython import get_ipython
    from IPython.display import publish_display_data

    from ._core import _isolated, _reference_codes, watch_calls

    request = json.loads(request)
    namespace = get_ipython().user_ns
    if "probe" in request:
        missing = request["probe"] not in namespace
        value = namespace.get(request["probe"])
        outcome = {"defined": not missing, "callable": callable(value),
                   "type": type(value).__name__}
        publish_display_data({MIME: json.dumps(outcome)})
        return
    function = namespace.get(request["call"])
    args = decode(request["args"])
    kwargs = decode(request["kwargs"])
    references = tuple(filter(None, (_find(*item) for item in request["watch"])))
    watched = _reference_codes(references or None)
    outcome: dict = {}
    with _isolated() as caught, _silenced_stdout():
        try:
            with watch_calls(watched) as called:
                value = function(*args, **kwargs)
            outcome["value"] = encode(value)
        except (Exception, SystemExit) as error:
            outcome["raised"] = describe_error(error)
    outcome["called"] = called
    outcome["warnings"] = [
        {"classes": [k.__name__ for k in w.category.__mro__], "message": str(w.message)[:500]}
        for w in caught[:20]
    ]
    text = json.dumps(outcome)
    if len(text) > request["limit"]:
        too_big = f"result over {request['limit'] // 2**20} MB"
        text = json.dumps({**outcome, "value": {"$opaque": too_big}})
    publish_display_data({MIME: text})


@contextlib.contextmanager
def _silenced_stdout() -> Iterator[None]:
    """What the student's function prints while graded goes nowhere (not to the grader)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:
        saved = None
    with open(os.devnull, "w") as sink, contextlib.redirect_stdout(sink):
        if saved is not None:
            os.dup2(sink.fileno(), 1)
        try:
            yield
        finally:
            if saved is not None:
                os.dup2(saved, 1)
                os.close(saved)


def _find(module: str, qualname: str) -> Any:
    try:
        target = importlib.import_module(module)
        for part in qualname.split("."):
            target = getattr(target, part)
    except Exception:  # not importable here: cannot be watched (and cannot be called either)
        return None
    return target if callable(target) or isinstance(target, property) else None


def reference_names(reference: Any) -> list[list[str]]:
    """``[[module, qualname], ...]`` of the references, for :func:`serve`'s ``watch`` (those
    that cannot be found by name, local functions, are left out)."""
    if reference is None:
        return []
    names = []
    for item in reference if isinstance(reference, tuple) else (reference,):
        target = getattr(item, "fget", None) or getattr(item, "__func__", item)
        module = getattr(target, "__module__", None)
        qualname = getattr(target, "__qualname__", None)
        if isinstance(module, str) and isinstance(qualname, str) and "<locals>" not in qualname:
            names.append([module, qualname])
    return names
