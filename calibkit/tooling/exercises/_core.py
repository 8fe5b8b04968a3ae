"""The exercise-grading core: run a student's function on test cases and report.

A notebook exercise is a solution cell, where the student writes a function, followed by a locked
grading cell whose last expression is a call such as ``check_direct_system(direct_system)``.
That call is built on :func:`grade`, which

- runs the student's function on each :class:`Case` (on copies of the arguments),
- prints a short report to stdout: a header, one ``✓ label`` or ``✗ label: message`` line per
  case, and ``Score: x / points``,
- returns the points earned as a float, which nbgrader and ``python -m calibkit.course grade``
  record.

It never raises for a wrong, unfinished or misbehaving answer, and it keeps the grading cell's
stderr empty (nbgrader scores a grade cell 0 when it writes to stderr): warnings raised while the
student's function runs are recorded and named in the feedback, and whatever the function writes to
stderr is swallowed.

The ``check_*`` helpers compare a result with the expected one and return ``None`` when it is
right, else a message that says what is wrong (shape, transposition, NaN, sign, reciprocal, the
worst entry). Exercise modules build a case's ``check=`` from them, for example
``check=functools.partial(check_array, name="image points", meaning="one row (x, y) per point")``.
"""

from __future__ import annotations

import copy
import threading
import warnings
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass, field
from typing import Any

import numpy as np

from ._kernel import PROFILER, Seen, isolated, printable, watch_calls
from ._references import PACKAGE, watch_for

__all__ = ["Case", "ReferenceCalled", "grade", "check_array", "check_scalar", "check_up_to_scale"]


@dataclass(frozen=True)
class Case:
    """One test case of an exercise.

    Parameters
    ----------
    label : str
        What the case tests, shown in the report ("16 + 16 cube points").
    args : tuple
        Positional arguments for the student's function (each call gets a deep copy).
    expected : Any
        The right result (keyword-only, like the fields below).
    check : callable
        ``check(actual, expected) -> str | None``: ``None`` when ``actual`` is right, else a
        specific message.
    kwargs : dict, optional
        Keyword arguments for the student's function.
    hidden : bool, optional
        Hidden cases run only in ``grade(..., hidden=True)``, the call inside nbgrader's
        ``### BEGIN HIDDEN TESTS`` region.
    """

    label: str
    args: tuple
    _: KW_ONLY
    expected: Any
    check: Callable[[Any, Any], str | None]
    kwargs: dict = field(default_factory=dict)
    hidden: bool = False


# ----------------------------------------------------------------------------------- grading


def grade(
    title: str,
    student: Any,
    cases: Sequence[Case],
    points: float,
    *,
    hidden: bool = False,
    reference: Callable | tuple[Callable, ...] | None = None,
) -> float:
    """Run ``student`` on ``cases``, print a report and return the points earned.

    Parameters
    ----------
    title : str
        Name of the exercise, printed as the report's header.
    student : callable
        The student's function.
    cases : sequence of Case
        All cases of the exercise, visible and hidden.
    points : float
        Points of the whole exercise.
    hidden : bool, optional
        ``False`` (the visible call): run and count only the visible cases. ``True`` (the call in
        the hidden-tests region): run all cases, list only the hidden ones (the visible call in
        the same cell already listed the others) and score over all cases.
    reference : callable or tuple of callables, optional
        The calibkit function(s) the exercise asks the student to write. A case in which the
        student's function runs one of them (called directly, bound to another name, through a
        wrapper, or as a renamed copy of its code: functions are matched by a digest of their
        code while the student's function runs), or one of their private cores, or a library
        function that does the same step (``cv2.decomposeProjectionMatrix``; the table of
        :mod:`calibkit.tooling.exercises._references`), fails with a message saying which, and the
        whole
        exercise then scores 0.  So does, in batch grading, a function that runs alongside
        threads or processes it started.

    Returns
    -------
    float
        ``points * passed / total``, rounded to 2 decimals; 0.0 when the function is not
        callable, raises ``NotImplementedError`` (not attempted yet) or calls a reference.

    Raises
    ------
    TypeError
        If ``reference`` holds something that is not a Python function or class (an error in
        the exercise module, not in the student's answer).
    """
    header = f"{title} (hidden tests)" if hidden else title
    watched = watch_for(reference)
    if not callable(student):
        print(f"{header}: expected a function, got {type(student).__name__}")
        print(f"Score: 0 / {points:g}")
        return 0.0
    run = [case for case in cases if hidden or not case.hidden]
    if not run:
        print(f"{header}: no tests to run")
        return 0.0
    _active.reference = reference
    try:
        messages = [_run_case(student, case, watched) for case in run]
    finally:
        _active.reference = None
    if all(message == _NOT_ATTEMPTED for message in messages):
        print(f"{header}: not attempted yet")
        return 0.0
    called = next((m for m in messages if _scores_nothing(m)), None)
    passed = sum(message is None for message in messages)
    earned = 0.0 if called else round(points * passed / len(run), 2)
    print(header)
    for case, message in zip(run, messages, strict=True):
        if case.hidden or not hidden or (called and message == called):
            print(_report_line(case.label, message))
    if called:
        print(f"  0 points for the whole exercise: {called}")
    print(f"Score: {earned:g} / {points:g}")
    return float(earned)


_active = threading.local()


def active_reference() -> Any:
    """The ``reference=`` of the :func:`grade` call running in this thread (``None`` outside).

    Batch grading's stand-in for the student's function reads it to have the kernel watch the
    same functions.
    """
    return getattr(_active, "reference", None)


_NOT_ATTEMPTED = "not attempted yet (your function raised NotImplementedError)"
_CALLS = "your function calls "
_ALONE = "your function ran alongside "
_PROFILER = PROFILER


class ReferenceCalled(BaseException):
    """Raised by a stand-in for the student's function when the real one broke the reference
    rule: called a reference or one of its private cores (``names``), a library function that
    does the exercise's step (``used``), or ran alongside threads or processes it started
    (``alongside``).

    Batch grading runs the student's function in its kernel, which watches the references and
    reports what it saw; the stand-in raises this, and :func:`grade` fails the case as it does
    for a call seen in its own process.  A ``BaseException``, so that a check's wrapper catching
    ``Exception`` does not swallow it.
    """

    def __init__(self, names: Sequence[str] = (), used: Sequence[str] = (),
                 alongside: Sequence[str] = ()) -> None:
        self.names, self.used, self.alongside = tuple(names), tuple(used), tuple(alongside)
        super().__init__(", ".join(self.names + self.used + self.alongside))


def _scores_nothing(message: str | None) -> bool:
    return message is not None and (message.startswith((_CALLS, _ALONE)) or message == _PROFILER)


def _called_message(seen: Seen) -> str:
    """The message of a case that broke the reference rule (see :class:`ReferenceCalled`)."""
    if _PROFILER in seen.called:
        return _PROFILER
    parts = []
    if seen.called:
        parts.append(f"calibkit's own {' and '.join(seen.called)}: write it yourself")
    if seen.used:
        parts.append(f"{' and '.join(seen.used)}: write this step yourself")
    text = _CALLS + "; it calls ".join(parts) if parts else ""
    if seen.alongside:
        alone = f"{', '.join(seen.alongside)}: an exercise is graded alone, so this scores 0"
        text = f"{text}; it also ran alongside {alone}" if text else _ALONE + alone
    return printable(text)


def _report_line(label: str, message: str | None) -> str:
    if message is None:
        return f"  ✓ {printable(label)}"
    return f"  ✗ {printable(label)}: {printable(message)}"


def _run_case(student: Callable, case: Case, watch: dict | None = None) -> str | None:
    """Call ``student`` on one case and return the failure message, or ``None`` if right."""
    args, kwargs = copy.deepcopy(case.args), copy.deepcopy(case.kwargs)
    failure = None
    with isolated() as caught:
        try:
            with watch_calls(watch, PACKAGE) as seen:
                actual = student(*args, **kwargs)
        except ReferenceCalled as error:
            seen.called.extend(n for n in error.names if n not in seen.called)
            seen.used.extend(n for n in error.used if n not in seen.used)
            seen.alongside.extend(n for n in error.alongside if n not in seen.alongside)
        except NotImplementedError:
            failure = _NOT_ATTEMPTED
        except (Exception, SystemExit) as error:
            failure = f"your function raised {_describe(error, case.hidden)}" + _warning_note(
                caught, case.hidden)
    if seen:
        return _called_message(seen)
    if failure:
        return failure
    try:
        message = case.check(actual, case.expected)
    except Exception as error:
        message = f"could not check the result ({_describe(error)})"
    if message is None:
        return None
    return message + _warning_note(caught, case.hidden)


_SECRET = "its message is not shown for a hidden test"


def _describe(error: BaseException, hidden: bool = False) -> str:
    """``"Kind: message"``, printable; for a hidden case the student's own message is left out
    (it may repeat the hidden inputs)."""
    text = str(error)
    name = printable(type(error).__name__)
    if text and hidden:
        return f"{name} ({_SECRET})"
    return f"{name}: {printable(text)}" if text else name


def _warning_note(caught: list[warnings.WarningMessage], hidden: bool = False) -> str:
    if not caught:
        return ""
    if hidden:
        kinds = sorted({printable(w.category.__name__) for w in caught})
    else:
        kinds = sorted({printable(f"{w.category.__name__}: {w.message}") for w in caught})
    return " (warnings: " + "; ".join(kinds) + ")"


# ------------------------------------------------------------------------------ comparisons


def check_array(
    actual: Any,
    expected: Any,
    *,
    name: str,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    meaning: str | None = None,
) -> str | None:
    """Compare an array result with the expected one.

    Parameters
    ----------
    actual, expected : array_like
        The student's result and the right one.
    name : str
        What the result is, used in the messages ("image points").
    rtol, atol : float, optional
        Tolerances of :func:`numpy.isclose`.
    meaning : str, optional
        What a row holds ("one row (x, y) per point"), added to shape messages.

    Returns
    -------
    str or None
        ``None`` when the values match; otherwise a message naming the problem: not an array,
        wrong shape (a transposed result is recognised), NaN or infinite entries, a flipped
        sign, or the worst entry with its index.
    """
    expected = np.asarray(expected, dtype=float)
    values, message = _as_array(actual, expected, name, meaning)
    if message:
        return message
    close = np.isclose(values, expected, rtol=rtol, atol=atol)
    if close.all():
        return None
    if _flipped(values, expected, rtol, atol):
        return f"{name}: right up to sign: the sign is flipped"
    errors = np.abs(values - expected)
    worst = np.unravel_index(np.argmax(errors), errors.shape)
    where = f"[{', '.join(str(int(i)) for i in worst)}]" if worst else ""
    got, want = shown_pair(values[worst], expected[worst])
    return (
        f"{name}{where} is {got}, expected {want}; "
        f"{np.count_nonzero(~close)} of {close.size} entries are wrong"
    )


def check_scalar(
    actual: Any,
    expected: float,
    *,
    name: str,
    rtol: float = 1e-6,
    atol: float = 1e-9,
) -> str | None:
    """Compare a number with the expected one.

    Parameters
    ----------
    actual : Any
        The student's result.
    expected : float
        The right value.
    name : str
        What the number is ("α"), used in the messages.
    rtol, atol : float, optional
        Tolerances of :func:`numpy.isclose`.

    Returns
    -------
    str or None
        ``None`` when it matches; otherwise a message: not a number, NaN or infinite, a flipped
        sign, the reciprocal ("you returned 1/α"), or the two values.
    """
    value, message = _as_number(actual, name)
    if message:
        return message
    if np.isclose(value, expected, rtol=rtol, atol=atol):
        return None
    got, want = shown_pair(value, expected)
    found = f"{name} is {got}, expected {want}"
    if _flipped(np.array(value), np.array(expected), rtol, atol):
        return f"{found}: right up to sign: the sign is flipped"
    if value != 0 and not np.isclose(abs(expected), 1.0, rtol=rtol, atol=atol):
        if np.isclose(1.0 / value, expected, rtol=rtol, atol=atol):
            return f"{found}: you returned 1/{name}"
    return found


def matches(values, candidate, rtol=1e-6, atol=1e-9):
    """Whether ``values`` equals ``candidate`` (same shape, all close); False on any error."""
    try:
        candidate = np.asarray(candidate, dtype=float)
        values = np.asarray(values, dtype=float)
        return values.shape == candidate.shape and bool(
            np.allclose(values, candidate, rtol=rtol, atol=atol))
    except Exception:
        return False


def same_line(values, candidate, tol=1e-6):
    """Whether two nonzero vectors span the same line (either sign, any length); False on error."""
    try:
        values = np.asarray(values, dtype=float)
        candidate = np.asarray(candidate, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            unit = values / (np.linalg.norm(values) or 1.0)
            other = candidate / np.linalg.norm(candidate)
    except Exception:
        return False
    return matches(unit, other, tol, tol) or matches(unit, -other, tol, tol)


def diagnose(actual, candidates, rtol=1e-6, atol=1e-9, match=None):
    """The message of the first ``(message, value)`` in ``candidates`` that ``actual`` equals.

    ``value`` may be a callable (evaluated lazily) so that costly or failing alternatives cost
    nothing unless reached.  ``match(actual, value)`` decides what "equals" means; by default
    :func:`matches` with ``rtol`` and ``atol``.  Returns None when nothing matches.
    """
    if match is None:
        def match(a, v):
            return matches(a, v, rtol, atol)
    for message, value in candidates:
        try:
            value = value() if callable(value) else value
        except Exception:
            continue
        if match(actual, value):
            return message
    return None


def check_up_to_scale(
    actual: Any,
    expected: Any,
    *,
    name: str,
    tol: float = 1e-6,
    unit: bool = False,
) -> str | None:
    """Compare a homogeneous solution with the expected one, up to a nonzero scale and sign.

    Parameters
    ----------
    actual, expected : array_like
        The student's solution and a right one (any nonzero multiple of it is right too).
    name : str
        What the solution is, used in the messages ("v").
    tol : float, optional
        Largest allowed entry of the difference of the two unit-norm directions.
    unit : bool, optional
        The exercise asks for the unit solution: then only the sign is free, and a right
        direction of another length gets a message that says so.

    Returns
    -------
    str or None
        ``None`` when the directions agree; otherwise a message: the zero vector (the trivial
        solution), not an array, wrong shape, NaN, the angle between the directions, or (with
        ``unit``) the length.
    """
    expected = np.asarray(expected, dtype=float)
    values, message = _as_array(actual, expected, name, None)
    if message:
        return message
    norm = np.linalg.norm(values)
    if norm == 0:
        return f"{name}: is all zeros; the zero vector is the trivial solution, look for a unit one"
    mine, right = values.ravel() / norm, expected.ravel() / np.linalg.norm(expected)
    cosine = float(mine @ right)
    if np.max(np.abs(np.sign(cosine or 1.0) * mine - right)) <= tol:
        if unit and abs(norm - 1.0) > tol:
            return (f"{name}: right direction, but |{name}| = {norm:.4g}; the docstring asks for "
                    f"a unit vector (either sign is fine, another scale is not): divide by its "
                    f"norm")
        return None
    angle = np.degrees(np.arccos(min(1.0, abs(cosine))))
    return f"{name}: wrong direction, {angle:.3g}° away from the expected one (any scale is fine)"


def _as_array(
    actual: Any, expected: np.ndarray, name: str, meaning: str | None
) -> tuple[np.ndarray, str | None]:
    """Convert ``actual`` to a float array of ``expected``'s shape, or say why it cannot be."""
    shape = _shape_text(expected.shape)
    described = f"{shape} — {meaning} —" if meaning else f"{shape},"
    if actual is None:
        return expected, f"{name}: returned None; did you forget to return it?"
    try:
        values = np.asarray(actual)
    except Exception:  # a ragged list, say
        values = np.asarray(None)
    if values.dtype.kind not in "biuf":
        kind = type(actual).__name__
        return expected, f"{name}: returned a {kind}; expected an array of shape {shape}"
    if values.shape != expected.shape:
        got = _shape_text(values.shape)
        if values.ndim == 2 and values.shape == expected.shape[::-1]:
            hint = "; did you forget to transpose?"
        else:
            hint = ""
        return expected, f"{name}: expected shape {described} got {got}{hint}"
    values = values.astype(float)
    for bad, test in (("NaN", np.isnan), ("inf", np.isinf)):
        where = np.argwhere(test(values))
        if where.size:
            index = ", ".join(str(int(i)) for i in where[0])
            return expected, f"{name}: contains {bad} (first at [{index}])"
    return values, None


def _as_number(actual: Any, name: str) -> tuple[float, str | None]:
    """Convert ``actual`` to a finite float, or say why it cannot be."""
    if actual is None:
        return 0.0, f"{name}: returned None; did you forget to return it?"
    values = None if isinstance(actual, bool | str | bytes) else _try_array(actual)
    if values is None or values.dtype.kind not in "iuf" or values.size != 1:
        kind = f"a {type(actual).__name__}"
        if values is not None and values.dtype.kind in "iuf":
            kind = f"an array of shape {_shape_text(values.shape)}"
        return 0.0, f"{name}: returned {kind}; expected a number"
    value = float(values.reshape(()))
    if not np.isfinite(value):
        return 0.0, f"{name}: is {value}"
    return value, None


def _as_items(actual: Any, n: int, want: str, count_hint: str = "") -> tuple[Any, str | None]:
    """``actual`` if it is a sequence of ``n`` items, or a message saying why not (None, a dict,
    a string or a single value, another count).  ``want`` tells what to return, e.g. "return
    the pair (T_z, f_x)"; ``count_hint`` follows it in the message of a wrong count."""
    if actual is None:
        return None, f"returned None; {want}"
    if isinstance(actual, dict | str | bytes) or not hasattr(actual, "__len__"):
        return None, f"returned a {type(actual).__name__}; {want}"
    if len(actual) != n:
        return None, f"returned {len(actual)} values; {want}{count_hint}"
    return actual, None


def _as_numbers(values: Any, names: tuple[str, ...]) -> tuple[list[float] | None, str | None]:
    """Each of ``values`` as a finite float (:func:`_as_number`, named by ``names``), or the
    message of the first that is not one."""
    out = []
    for name, value in zip(names, values, strict=True):
        number, message = _as_number(value, name)
        if message:
            return None, message
        out.append(number)
    return out, None


def _try_array(actual: Any) -> np.ndarray | None:
    try:
        return np.asarray(actual)
    except Exception:
        return None


def _flipped(values: np.ndarray, expected: np.ndarray, rtol: float, atol: float) -> bool:
    """Whether ``values`` is ``-expected`` (and ``expected`` is not zero)."""
    nonzero = not np.allclose(expected, 0.0, rtol=rtol, atol=atol)
    return nonzero and bool(np.allclose(-values, expected, rtol=rtol, atol=atol))


def _shape_text(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join(str(n) for n in shape) + ("," if len(shape) == 1 else "") + ")"


# ------------------------------------------------------------------- numbers in messages


def shown(value: float, other: float, digits: int = 6) -> str:
    """``value`` with at least ``digits`` significant digits and as many more as it takes to
    tell it apart from ``other`` (up to 17): so that a message never reads "α is 0.750000,
    expected 0.750000"."""
    value, other = float(value), float(other)
    for n in range(digits, 18):
        text, rival = f"{value:.{n}g}", f"{other:.{n}g}"
        if text != rival or value == other:
            return text
    return repr(value)


def shown_pair(value: float, expected: float, digits: int = 6) -> tuple[str, str]:
    """``(value, expected)`` as texts with enough digits to see that they differ (:func:`shown`)."""
    return shown(value, expected, digits), shown(expected, value, digits)
