"""What counts as calling an exercise's reference: the grading rule of ``grade(reference=)``.

An exercise names the calibkit function(s) the student writes (``reference=``).  The rule
covers, by code identity (:func:`calibkit.tooling.exercises._kernel.code_digest`):

- the reference's own code (a renamed or relocated copy of it included);
- its private cores: every private (``_name``) calibkit function it reaches, directly or through
  other private ones, when the student's code calls it (a public calibkit function the student
  may use, which calls the same core, does not count);
- the library functions that do the same step, listed below by the reference's name with the
  ones that are allowed, so that the message can say which was used and what is allowed.

Everything here runs in the grader (or in the notebook's own ``grade`` call); the kernel gets
the result of :func:`watch_for` as data.
"""

from __future__ import annotations

import dis
import functools
import importlib
import inspect
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._kernel import builtin_key, code_digest, documented_digest

PACKAGE = str(Path(__file__).resolve().parents[2])  # calibkit/
# A code object is matched by its digest when a student could not have written the same
# bytecode independently: it is long, or it uses calibkit's private names.  Any other (the
# obvious one-line formula of an exercise) is matched by its place (file, line, name), and a
# copy of it by its digest together with its docstring (:func:`documented_digest`).
MIN_INSTRUCTIONS = 40


def _entries(code: types.CodeType) -> list[tuple[str, Any]]:
    """Where :func:`watch_for` files a code object: ``("codes", digest)`` when its digest
    means "a copy", else ``("places", "file:line:qualname")``."""
    private = any(name.startswith("_") and not name.startswith("__") for name in code.co_names)
    if private or len(list(dis.get_instructions(code))) >= MIN_INSTRUCTIONS:
        return [("codes", code_digest(code))]
    documented = documented_digest(code)
    return [("places", place(code))] + ([("documented", documented)] if documented else [])


def place(code: types.CodeType) -> str:
    """``"file:line:qualname"`` of a code object."""
    return f"{code.co_filename}:{code.co_firstlineno}:{code.co_qualname}"


@dataclass(frozen=True)
class Rule:
    """Library functions that do the step of a reference (``disallowed``), and those the
    exercise lets the student use for it (``allowed``), as importable dotted names."""

    disallowed: tuple[str, ...]
    allowed: tuple[str, ...] = ()


_ROTATION = "scipy.spatial.transform.Rotation"
# calibrate_projection decomposes M through the library's private core, not through the
# reference: points made from M and calibrated would otherwise escape the rule.
_PROJECTION_DECOMPOSITION = Rule(
    ("cv2.decomposeProjectionMatrix", "cv2.RQDecomp3x3", "scipy.linalg.rq",
     "calibkit.chapter.projection.calibrate_projection"),
    ("numpy.linalg.qr", "numpy.linalg.svd"))
_CALIBRATION = Rule(("cv2.calibrateCamera", "cv2.calibrateCameraExtended"),
                    ("numpy.linalg.svd", "numpy.linalg.lstsq"))

# The reference's "module:qualname" -> its rule.
RULES: dict[str, Rule] = {
    "calibkit.chapter.camera:Camera.project": Rule(("cv2.projectPoints",)),
    "calibkit.chapter.camera:rotation_from_angles": Rule(
        ("cv2.Rodrigues",), (f"{_ROTATION}.from_euler", f"{_ROTATION}.as_matrix")),
    # as_euler finds the angles, gimbal lock included: the whole of exercise 4 (notebook 00)
    "calibkit.chapter.camera:angles_from_rotation": Rule(
        ("cv2.RQDecomp3x3", "cv2.decomposeProjectionMatrix", f"{_ROTATION}.as_euler"),
        ("numpy.arctan2",)),
    # solve_least_squares: numpy's lstsq and pinv are "another stable method" (notebook 01)
    "calibkit.chapter.svd:solve_homogeneous": Rule(
        ("scipy.linalg.null_space", "cv2.SVDecomp"), ("numpy.linalg.svd", "numpy.linalg.eigh")),
    "calibkit.chapter.svd:nearest_orthogonal": Rule(
        ("scipy.linalg.polar", "scipy.linalg.orthogonal_procrustes", f"{_ROTATION}.from_matrix",
         "cv2.Rodrigues"), ("numpy.linalg.svd",)),
    "calibkit.chapter.direct:calibrate_direct": _CALIBRATION,
    "calibkit.chapter.projection:decompose_projection_matrix": _PROJECTION_DECOMPOSITION,
    "calibkit.chapter.vanishing:vanishing_point": Rule(("cv2.solve",), ("numpy.linalg.svd",)),
    "calibkit.beyond.planar:estimate_homography": Rule(
        ("cv2.findHomography", "cv2.getPerspectiveTransform"), ("numpy.linalg.svd",)),
    "calibkit.beyond.planar:intrinsics_from_b": _CALIBRATION,
}


def _resolve(dotted: str) -> Any:
    """The object ``dotted`` names (``scipy.spatial.transform.Rotation.from_euler``), or None."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            target = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for part in parts[cut:]:
                target = getattr(target, part)
        except AttributeError:
            return None
        return target
    return None


def _function_of(item: Any) -> Any:
    """The plain function behind a method, classmethod, staticmethod or property."""
    item = getattr(item, "__func__", item)
    return getattr(item, "fget", None) or item


def _codes(item: Any) -> list[types.CodeType]:
    """The code objects of a function, method, property or class (all its methods)."""
    target = inspect.unwrap(item) if callable(item) else item
    functions = vars(target).values() if isinstance(target, type) else [target]
    codes = []
    for function in functions:
        function = _function_of(function)
        function = inspect.unwrap(function) if callable(function) else function
        code = getattr(function, "__code__", None)
        if isinstance(code, types.CodeType):
            codes.append(code)
    return codes


def _name(item: Any) -> str:
    target = inspect.unwrap(item) if callable(item) else item
    return getattr(_function_of(target), "__qualname__", None) or repr(item)


def _key(item: Any) -> str:
    target = _function_of(inspect.unwrap(item) if callable(item) else item)
    return f"{getattr(target, '__module__', '')}:{getattr(target, '__qualname__', '')}"


def _globals_of(item: Any) -> dict:
    target = _function_of(inspect.unwrap(item) if callable(item) else item)
    return getattr(target, "__globals__", {})


def _names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names(const)
    return names


def private_cores(reference: Any) -> dict[Any, str]:
    """``{function: name of the reference it belongs to}``: the private calibkit functions the
    reference reaches, directly or through other private ones (public ones are not followed:
    they are the student's to use)."""
    found: dict[Any, str] = {}
    for item in reference if isinstance(reference, tuple) else (reference,):
        owner = _name(item)
        start = [item] if not isinstance(item, type) else list(vars(item).values())
        todo = [(_function_of(f), getattr(item, "__dict__", {})) for f in start]
        seen: set[int] = set()
        while todo:
            function, scope = todo.pop()
            if id(function) in seen:
                continue
            seen.add(id(function))
            module_globals = getattr(function, "__globals__", {})
            classes = [value for value in module_globals.values()
                       if isinstance(value, type) and value.__module__ == module_globals.get(
                           "__name__")]
            for code in [getattr(function, "__code__", None)]:
                if code is None:
                    continue
                names = _names(code)
                for name in names:
                    candidates = [module_globals.get(name)]
                    candidates += [vars(cls).get(name) for cls in classes]
                    for value in list(candidates):
                        if isinstance(value, types.ModuleType) and value.__name__.startswith(
                                "calibkit."):
                            candidates += [getattr(value, other, None) for other in names]
                    for value in candidates:
                        value = _function_of(value)
                        if not isinstance(value, types.FunctionType):
                            continue
                        if not value.__module__.startswith("calibkit."):
                            continue
                        if not value.__name__.startswith("_") or value.__name__.startswith("__"):
                            continue
                        if value not in found:
                            found[value] = owner
                        todo.append((value, scope))
    return found


@functools.lru_cache(maxsize=256)
def _watch_cached(reference: Any) -> dict:
    watch: dict[str, dict] = {"codes": {}, "places": {}, "documented": {}, "builtins": {}}

    def add(code: types.CodeType, entry: list) -> None:
        for table, key in _entries(code):
            watch[table].setdefault(key, entry)

    for item in reference if isinstance(reference, tuple) else (reference,):
        found = _codes(item)
        if not found:
            raise TypeError(
                f"reference= takes calibkit functions or classes (or a tuple of them), got "
                f"{item!r}: pass the function the exercise asks the student to write"
            )
        for code in found:
            add(code, [_name(item), None])
    for core, owner in private_cores(reference).items():
        for code in _codes(core):
            add(code, [f"{core.__name__} (inside {owner})", owner])
    rule = rule_for(reference)
    allowed = ", ".join(rule.allowed)
    for dotted in rule.disallowed:
        target = _resolve(dotted)
        if target is None:
            continue
        name = f"{dotted}, which does this step for you" + (
            f" (allowed here: {allowed})" if allowed else "")
        codes = _codes(target) if not isinstance(target, type) else []
        for code in codes:
            add(code, [name, "library"])
        key = builtin_key(target)
        if key and not codes:
            watch["builtins"][key] = name
    return watch


def watch_for(reference: Any) -> dict:
    """What :func:`calibkit.tooling.exercises._kernel.watch_calls` watches for ``reference`` (a
    function, method, property or class, or a tuple of them; ``None``: nothing), as data.

    Raises
    ------
    TypeError
        If ``reference`` holds something that is not a Python function or class.
    """
    if reference is None:
        return {"codes": {}, "places": {}, "documented": {}, "builtins": {}}
    try:
        return _watch_cached(reference)
    except TypeError as error:
        if "reference=" in str(error):
            raise
        return _watch_cached.__wrapped__(reference)  # an unhashable reference


def rule_for(reference: Any) -> Rule:
    """The union of the rules of the references in ``reference``."""
    disallowed: list[str] = []
    allowed: list[str] = []
    for item in reference if isinstance(reference, tuple) else (reference,):
        rule = RULES.get(_key(item))
        if rule is not None:
            disallowed += [name for name in rule.disallowed if name not in disallowed]
            allowed += [name for name in rule.allowed if name not in allowed]
    return Rule(tuple(disallowed), tuple(allowed))
