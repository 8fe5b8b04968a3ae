"""Tests of batch grading's pieces that need no kernel: the wire format and the grading cells."""

import json

import nbformat
import numpy as np
import pytest

import calibkit as ck
from calibkit.tooling.exercises import _kernel
from calibkit.tooling.exercises._kernel import (
    Unreadable,
    decode,
    encode,
    rebuild_error,
    rebuild_warning,
)
from calibkit.tooling.grading import GradingError, _imports, grading_calls


def travel(value):
    return decode(json.loads(json.dumps(encode(value))))


@pytest.mark.parametrize("value", [
    None, True, 3, -2.5, "text", [1, 2.0, "a"], (1, (2, 3)), {"a": 1, 2: [3]}, 1 + 2j, b"\x00\xff",
    float("inf"),
])
def test_plain_values_travel_unchanged(value):
    assert travel(value) == value
    assert type(travel(value)) is type(value)


def test_arrays_and_numpy_scalars_keep_dtype_and_shape():
    for array in (np.arange(12.0).reshape(3, 4), np.array([True, False]), np.zeros((0, 3), int),
                  np.array(["ab", "c"])):
        back = travel(array)
        assert back.dtype == array.dtype and back.shape == array.shape
        assert np.array_equal(back, array)
    scalar = travel(np.float32(1.5))
    assert isinstance(scalar, np.float32) and scalar == 1.5
    assert np.isnan(travel(float("nan")))


def test_calibkit_dataclasses_travel_by_their_fields():
    cam = ck.chapter_camera()
    back = travel(cam)
    assert isinstance(back, ck.Camera) and back is not cam
    assert np.array_equal(back.R, cam.R) and back.fx == cam.fx


def test_anything_else_travels_as_its_type_name_only():
    class Secret:
        def __reduce__(self):  # would run code if it were pickled
            raise AssertionError("pickled")

    for value in (Secret(), np.array([Secret()], dtype=object), lambda: 1):
        back = travel(value)
        assert isinstance(back, Unreadable)
    assert type(travel(Secret())).__name__ == "Secret"


@pytest.mark.parametrize("tree", [
    {"$object": "os:system", "fields": {}},  # only calibkit classes are built
    {"$object": "calibkit.chapter.camera:look_at", "fields": {}},  # and only dataclasses
    {"$array": "bm90IG5weQ=="},  # not .npy bytes
    {"$x": 1, "$y": 2, "$z": 3},
    {"$tuple": 5},
])
def test_malformed_or_foreign_trees_become_unreadable(tree):
    assert isinstance(decode(tree), Unreadable)


def test_pickled_arrays_are_refused():
    import base64
    import io

    buffer = io.BytesIO()
    np.save(buffer, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    tree = {"$array": base64.b64encode(buffer.getvalue()).decode()}
    assert isinstance(decode(tree), Unreadable)


def test_exceptions_are_rebuilt_as_builtins_under_the_students_name():
    class Coplanar(ValueError):
        pass

    error = rebuild_error(_kernel.describe_error(Coplanar("rank 5")))
    assert isinstance(error, ValueError) and type(error).__name__ == "Coplanar"
    assert str(error) == "rank 5"
    assert type(rebuild_error(_kernel.describe_error(NotImplementedError()))) is NotImplementedError
    assert isinstance(rebuild_error({"classes": ["Weird", "BaseException"]}), Exception)
    kind, text = rebuild_warning({"classes": ["RuntimeWarning", "Warning"], "message": "overflow"})
    assert kind is RuntimeWarning and text == "overflow"


def cell(source, **meta):
    nbgrader = {"grade": True, "grade_id": "g", "locked": True, "points": 1, "solution": False}
    return nbformat.v4.new_code_cell(source, metadata={"nbgrader": {**nbgrader, **meta}})


IMPORTS = {"ck": "calibkit", "nb02": "calibkit.tooling.exercises.nb02"}


def test_grading_calls_import_the_checks_in_this_process():
    source = ("ck.exercises.nb02.check_direct_system(f)\n### BEGIN HIDDEN TESTS\n"
              "nb02.check_direct_system(f, hidden=True)\n### END HIDDEN TESTS")
    first, second = grading_calls(cell(source), IMPORTS)
    from calibkit.tooling.exercises import nb02

    assert first.check is second.check is nb02.check_direct_system
    assert first.args == (("name", "f"),) and second.kwargs == {"hidden": True}


@pytest.mark.parametrize("source, message", [
    ("x = 1", "batch grading understands only calls such as"),
    ("ck.exercises.nb02.check_direct_system(f[0])", "argument 'f[0]' is not a name"),
    ("ck.exercises.nb02.check_direct_system(f, hidden=h)", "keyword 'hidden=h' is not a constant"),
    ("np.exercises.check(f)", "cannot import np.exercises.check: 'np' is not imported"),
    ("ck.exercises.nb99.check(f)", "cannot import ck.exercises.nb99.check"),
    ("ck.exercises.nb02.SEED(f)", "ck.exercises.nb02.SEED is not callable"),
    ("# nothing", "has no call"),
    ("ck.(", "is not valid Python"),
])
def test_grading_cells_of_another_form_are_refused_naming_the_cell(source, message):
    with pytest.raises(GradingError, match="grading cell 'g'") as error:
        grading_calls(cell(source), IMPORTS)
    assert message in str(error.value)


def test_imports_are_read_from_every_cell_with_magics():
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("%matplotlib inline\nimport calibkit as ck\nimport numpy"),
        nbformat.v4.new_code_cell("from calibkit.tooling.exercises import nb02 as n"),
    ])
    assert _imports(nb) == {"ck": "calibkit", "numpy": "numpy",
                            "n": "calibkit.tooling.exercises.nb02"}


# ------------------------------------------------------------------ issue 21: text, protocol


def test_rows_are_made_printable_and_csv_cells_never_start_a_formula():
    from calibkit.tooling.grading import Row, _csv_safe, _printable_row

    row = _printable_row(Row("caf\udce9", "\x1b[2J.ipynb", "g", 0.0, 1.0, "ok", "a\nb\u202e"))
    assert (row.submission, row.notebook, row.message) == (
        "caf\\xe9", "\\x1b[2J.ipynb", "a\\nb\\u202e")
    for value in ("=1+1", " =1+1", "\t@x", "  -2", "+3"):
        assert _csv_safe(value).startswith("'")
    assert _csv_safe("ok =1") == "ok =1" and _csv_safe(2.0) == 2.0


def test_a_request_gets_exactly_one_outcome_that_answers_it():
    from calibkit.tooling.grading import _one_outcome, _Protocol

    assert _one_outcome([json.dumps({"id": "a", "value": 1})], "a") == {"id": "a", "value": 1}
    assert _one_outcome([], "a") == {}
    with pytest.raises(_Protocol, match="the kernel sent 2 outcomes for one request"):
        _one_outcome([json.dumps({"id": "a"})] * 2, "a")
    for forged in (json.dumps({"id": "b", "value": 1}), json.dumps({"value": 1}), "{", "[]"):
        with pytest.raises(_Protocol, match="does not answer the grader's request"):
            _one_outcome([forged], "a")


def test_the_review_lists_student_cells_touching_the_grading():
    from calibkit.tooling.grading import review

    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("import sys\nsys.setprofile(None)"),
        nbformat.v4.new_code_cell("x = 1  # honest"),
        nbformat.v4.new_code_cell("import threading, sys\nsys.modules['a'] = 1"),
        nbformat.v4.new_code_cell("import hostile_checks"),
        cell("import threading"),  # restored from the instructor's version: not listed
        nbformat.v4.new_code_cell("import os\nos.system('ls')\ndef direct_system(): pass"),
    ])
    assert review(nb, {"g"}, ["hostile_checks"]) == (
        "cell 0 (sys.setprofile); cell 2 (sys.modules, threads or processes); "
        "cell 3 (the grading modules); cell 5 (threads or processes)")


def test_the_sandbox_bounds_tmp_and_holds_the_work_folder_there(tmp_path):
    from calibkit import sandbox

    (tmp_path / "work").mkdir()
    (tmp_path / "run").mkdir()
    (tmp_path / "work" / "data.txt").write_text("1")
    args = sandbox.command(["python"], workdir=tmp_path / "work", rundir=tmp_path / "run",
                           tmp_bytes=5 * 2**20)
    at = args.index("--tmpfs")
    assert args[at - 2: at + 2] == ["--size", str(5 * 2**20), "--tmpfs", "/tmp"]
    assert args.count("--tmpfs") == 1
    bound = args.index(str(tmp_path / "work" / "data.txt"))
    assert args[bound - 1: bound + 2] == ["--ro-bind", str(tmp_path / "work" / "data.txt"),
                                          "/tmp/work/data.txt"]
    assert args[args.index("--chdir") + 1] == "/tmp/work"


def test_an_exception_that_takes_more_than_a_message_keeps_its_name():
    """A student's UnicodeEncodeError (five constructor arguments) comes back under its own
    name, not as the TypeError of rebuilding it from a message alone."""
    from calibkit.tooling.exercises._kernel import rebuild_error

    error = rebuild_error({"classes": ["UnicodeEncodeError", "UnicodeError", "ValueError",
                                       "Exception", "BaseException", "object"],
                           "message": "'utf-8' codec can't encode character '\\ud800'"})
    assert type(error).__name__ == "UnicodeEncodeError" and isinstance(error, UnicodeError)
    assert str(error) == "'utf-8' codec can't encode character '\\ud800'"
