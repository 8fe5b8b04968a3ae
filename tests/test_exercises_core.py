"""Tests of the exercise-grading core, calibkit.tooling.exercises._core."""

import functools
import os
import sys
import warnings

import numpy as np
import pytest

from calibkit.tooling.exercises import Case, check_array, check_scalar, check_up_to_scale, grade
from calibkit.tooling.exercises._core import diagnose, same_line

POINTS = np.arange(8.0).reshape(4, 2)
check_points = functools.partial(
    check_array, name="image points", meaning="one row (x, y) per point"
)


def double(points):
    return 2 * points


CASES = [
    Case("four points", (POINTS,), expected=2 * POINTS, check=check_points),
    Case("zeros", (np.zeros((4, 2)),), expected=np.zeros((4, 2)), check=check_points),
    Case("ones", (np.ones((4, 2)),), expected=2 * np.ones((4, 2)), check=check_points, hidden=True),
    Case("negative", (-POINTS,), expected=-2 * POINTS, check=check_points, hidden=True),
]


def run(student, *, hidden=False, capsys):
    score = grade("Double the points", student, CASES, 4, hidden=hidden)
    out, err = capsys.readouterr()
    assert err == ""
    return score, out


# ------------------------------------------------------------------------------------- grade


def test_correct_answer_scores_the_visible_share_and_then_everything(capsys):
    score, out = run(double, capsys=capsys)
    assert score == 4.0
    assert out == "Double the points\n  ✓ four points\n  ✓ zeros\nScore: 4 / 4\n"
    score, out = run(double, hidden=True, capsys=capsys)
    assert score == 4.0
    assert out == "Double the points (hidden tests)\n  ✓ ones\n  ✓ negative\nScore: 4 / 4\n"


def test_hidden_score_is_over_all_cases_and_lists_only_hidden_lines(capsys):
    def wrong_on_negative(points):
        return 2 * np.abs(points)

    score, _ = run(wrong_on_negative, capsys=capsys)
    assert score == 4.0
    score, out = run(wrong_on_negative, hidden=True, capsys=capsys)
    assert score == 3.0
    assert "four points" not in out and "zeros" not in out
    assert "  ✗ negative: image points: right up to sign: the sign is flipped" in out
    assert out.endswith("Score: 3 / 4\n")


def test_returns_a_float_rounded_to_two_decimals(capsys):
    cases = CASES[:1] * 3
    score = grade("Thirds", lambda p: 2 * p if p is not None else None, cases, 1)
    assert isinstance(score, float) and score == 1.0
    calls = iter([True, False, False])
    score = grade("Thirds", lambda p: 2 * p if next(calls) else p, cases, 1)
    assert score == 0.33
    assert capsys.readouterr().out.endswith("Score: 0.33 / 1\n")


def test_wrong_values_name_the_worst_entry(capsys):
    score, out = run(lambda points: points + points**2, capsys=capsys)
    assert score == 2.0
    assert "  ✗ four points: image points[3, 1] is 56, expected 14; 6 of 8 entries are wrong" in out
    assert "  ✓ zeros" in out


def test_transposed_answer_is_recognised(capsys):
    score, out = run(lambda points: (2 * points).T, capsys=capsys)
    assert score == 0.0
    assert (
        "  ✗ four points: image points: expected shape (4, 2) — one row (x, y) per point — "
        "got (2, 4); did you forget to transpose?"
    ) in out


def test_sign_flip_is_recognised(capsys):
    score, out = run(lambda points: -2 * points, capsys=capsys)
    assert score == 2.0  # the zero case is right whatever the sign
    assert "  ✗ four points: image points: right up to sign: the sign is flipped" in out


def test_nan_is_reported_with_its_index(capsys):
    def with_nan(points):
        result = 2 * points
        result[2, 1] = np.nan
        return result

    score, out = run(with_nan, capsys=capsys)
    assert score == 0.0
    assert "  ✗ four points: image points: contains NaN (first at [2, 1])" in out


def test_an_exception_fails_the_case_without_a_traceback(capsys):
    def raises(points):
        return points + "a"

    score, out = run(raises, capsys=capsys)
    assert score == 0.0
    assert "  ✗ zeros: your function raised " in out
    assert "UFuncTypeError" in out or "TypeError" in out
    assert "Traceback" not in out


def test_sys_exit_in_the_student_function_is_a_failed_case(capsys):
    score, out = run(lambda points: sys.exit(3), capsys=capsys)
    assert score == 0.0
    assert "  ✗ four points: your function raised SystemExit: 3" in out


def test_unattempted_exercise_scores_zero_quietly(capsys):
    def unattempted(points):
        # YOUR CODE HERE
        raise NotImplementedError()

    for hidden in (False, True):
        score, out = run(unattempted, hidden=hidden, capsys=capsys)
        assert score == 0.0
        assert out.endswith(": not attempted yet\n")
        assert "Traceback" not in out


def test_partly_attempted_exercise_says_which_cases_are_missing(capsys):
    def only_positive(points):
        if points.max() <= 0:
            raise NotImplementedError
        return 2 * points

    score, out = run(only_positive, capsys=capsys)
    assert score == 2.0
    assert "  ✗ zeros: not attempted yet (your function raised NotImplementedError)" in out


@pytest.mark.parametrize("student", [None, 3, "double", np.zeros(3)])
def test_non_callable_scores_zero(student, capsys):
    score, out = run(student, capsys=capsys)
    assert score == 0.0
    assert f"Double the points: expected a function, got {type(student).__name__}" in out


def test_no_stderr_from_student_writes_and_warnings(capfd):
    def noisy(points):
        print("debug", file=sys.stderr)
        os.write(2, b"written to fd 2\n")
        warnings.warn("careful", UserWarning, stacklevel=1)
        return 2 * points

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a warning that escaped would raise here
        score = grade("Noisy", noisy, CASES, 4)
    out, err = capfd.readouterr()
    assert score == 4.0
    assert err == ""
    assert "debug" not in out and "fd 2" not in out


def test_captured_warnings_are_named_in_the_feedback(capsys):
    def log_of_zero(points):
        return np.log(points * 0)

    score, out = run(log_of_zero, capsys=capsys)
    assert score == 0.0
    assert (
        "  ✗ zeros: image points: contains inf (first at [0, 0]) "
        "(warnings: RuntimeWarning: divide by zero encountered in log)"
    ) in out


def test_student_cannot_change_the_cases(capsys):
    def in_place(points):
        points *= 2
        return points

    assert run(in_place, capsys=capsys)[0] == 4.0
    assert run(in_place, capsys=capsys)[0] == 4.0
    assert CASES[0].args[0][3, 1] == 7.0


def test_a_check_that_fails_on_odd_output_is_a_failed_case(capsys):
    def fragile(actual, expected):
        return None if actual["x"] == expected else "wrong"

    cases = [Case("dict", (), expected=1, check=fragile)]
    assert grade("Fragile", lambda: [1], cases, 1) == 0.0
    assert "  ✗ dict: could not check the result (TypeError: " in capsys.readouterr().out


def test_case_fields_after_args_are_keyword_only():
    with pytest.raises(TypeError):
        Case("label", (), 1, check_scalar)


# ------------------------------------------------------------------------------- check_array


@pytest.mark.parametrize(
    ("actual", "message"),
    [
        (None, "p: returned None; did you forget to return it?"),
        ("abc", "p: returned a str; expected an array of shape (3, 2)"),
        ([[1, "a"]] * 3, "p: returned a list; expected an array of shape (3, 2)"),
        ([[1, 2], [3]], "p: returned a list; expected an array of shape (3, 2)"),
        (np.zeros(6), "p: expected shape (3, 2), got (6,)"),
        (np.zeros((2, 3)), "p: expected shape (3, 2), got (2, 3); did you forget to transpose?"),
        (np.full((3, 2), np.inf), "p: contains inf (first at [0, 0])"),
    ],
)
def test_check_array_messages(actual, message):
    assert check_array(actual, np.ones((3, 2)), name="p") == message


def test_check_array_accepts_lists_and_tolerances():
    assert check_array([[1, 2], [3, 4]], np.array([[1, 2], [3, 4 + 1e-9]]), name="p") is None
    assert check_array([1.0, 2.0], [1.0, 2.1], name="p", rtol=0.1) is None
    assert check_array(2.0, 2.0, name="p") is None


def test_check_array_zero_expected_is_not_a_sign_flip():
    assert check_array([0.0, 1.0], [0.0, 0.0], name="p") == (
        "p[1] is 1, expected 0; 1 of 2 entries are wrong"
    )


# ------------------------------------------------------------------------------ check_scalar


@pytest.mark.parametrize(
    ("actual", "message"),
    [
        (2.0000001, None),
        (np.float32(2.0), None),
        (np.array([2.0]), None),
        (-2.0, "α is -2, expected 2: right up to sign: the sign is flipped"),
        (0.5, "α is 0.5, expected 2: you returned 1/α"),
        (3.0, "α is 3, expected 2"),
        (None, "α: returned None; did you forget to return it?"),
        ("2", "α: returned a str; expected a number"),
        (True, "α: returned a bool; expected a number"),
        (np.ones(3), "α: returned an array of shape (3,); expected a number"),
        (float("nan"), "α: is nan"),
    ],
)
def test_check_scalar_messages(actual, message):
    assert check_scalar(actual, 2.0, name="α") == message


def test_check_scalar_does_not_call_one_a_reciprocal():
    assert (
        check_scalar(-1.0, 1.0, name="s")
        == "s is -1, expected 1: right up to sign: the sign is flipped"
    )


# ------------------------------------------------------------------------- check_up_to_scale


@pytest.mark.parametrize("scale", [1.0, -1.0, 1e-3, 250.0])
def test_check_up_to_scale_accepts_any_nonzero_multiple(scale):
    assert check_up_to_scale(scale * np.array([1.0, 2.0, 2.0]), [1, 2, 2], name="v") is None


@pytest.mark.parametrize(
    ("actual", "message"),
    [
        (
            [0.0, 0.0, 0.0],
            "v: is all zeros; the zero vector is the trivial solution, look for a unit one",
        ),
        (
            [1.0, 0.0, 0.0],
            "v: wrong direction, 70.5° away from the expected one (any scale is fine)",
        ),
        ([1.0, 2.0], "v: expected shape (3,), got (2,)"),
        ([1.0, np.nan, 2.0], "v: contains NaN (first at [1])"),
    ],
)
def test_check_up_to_scale_messages(actual, message):
    assert check_up_to_scale(actual, [1.0, 2.0, 2.0], name="v") == message


def test_check_up_to_scale_of_a_unit_solution_frees_only_the_sign():
    right = np.array([1.0, 2.0, 2.0]) / 3
    assert check_up_to_scale(-right, 3 * right, name="v", unit=True) is None
    assert check_up_to_scale(3 * right, right, name="v", unit=True) == (
        "v: right direction, but |v| = 3; the docstring asks for a unit vector (either sign is "
        "fine, another scale is not): divide by its norm")
    assert check_up_to_scale([1.0, 0.0, 0.0], right, name="v", unit=True).startswith(
        "v: wrong direction")


# ---------------------------------------------------------------------- notebook submodules


def test_missing_notebook_module_is_an_attribute_error():
    import calibkit.tooling.exercises as exercises

    with pytest.raises(AttributeError, match="no attribute 'nb99'"):
        exercises.nb99  # noqa: B018
    with pytest.raises(AttributeError):
        exercises.not_a_module  # noqa: B018


def test_same_line_ignores_sign_and_length():
    v = np.array([1.0, 2.0, 2.0])
    assert same_line(-5 * v, v) and same_line(v / 3, -v)
    assert not same_line(v + [0.0, 0.0, 1e-3], v)
    assert not same_line(np.zeros(3), v) and not same_line(v, [1.0, 2.0])
    assert not same_line("not a vector", v)


def test_diagnose_takes_the_first_match_lazily_and_a_custom_match():
    def boom():
        raise RuntimeError("never shown")

    candidates = [("failing", boom), ("negated", lambda: [-1.0, -2.0]), ("plain", [1.0, 2.0])]
    assert diagnose([1.0, 2.0], candidates) == "plain"
    assert diagnose([2.0, 4.0], candidates, match=same_line) == "negated"
    assert diagnose([0.0, 1.0], candidates, match=same_line) is None


# ------------------------------------------------------------------------ grade(reference=)


def reference_double(points):
    """The "library" function the exercise of ``CASES`` asks the student to write."""
    return 2 * points


def grade_with_reference(student, capsys, *, hidden=False, reference=reference_double):
    score = grade("Double the points", student, CASES, 4, hidden=hidden, reference=reference)
    out, err = capsys.readouterr()
    assert err == ""
    return score, out


CALLS = "your function calls calibkit's own reference_double: write it yourself"


def test_own_work_still_earns_everything_with_a_reference(capsys):
    assert grade_with_reference(double, capsys) == (
        4.0, "Double the points\n  ✓ four points\n  ✓ zeros\nScore: 4 / 4\n")
    assert grade_with_reference(double, capsys, hidden=True)[0] == 4.0


def _bound(points):
    alias = reference_double
    return alias(points)


def _through_a_wrapper(points):
    return functools.partial(reference_double)(points)


def _through_a_copy(points):  # a new function object around the same code
    return type(reference_double)(reference_double.__code__, globals())(points)


def _in_a_thread(points):
    import threading
    result = {}
    thread = threading.Thread(target=lambda: result.update(v=reference_double(points)))
    thread.start()
    thread.join()
    return result["v"]


@pytest.mark.parametrize("student", [
    reference_double, lambda p: reference_double(p), _bound, _through_a_wrapper, _through_a_copy,
    _in_a_thread,
])
def test_calling_the_reference_in_any_form_scores_zero(student, capsys):
    score, out = grade_with_reference(student, capsys)
    assert score == 0.0
    assert f"  ✗ four points: {CALLS}" in out
    assert f"  0 points for the whole exercise: {CALLS}" in out
    assert out.endswith("Score: 0 / 4\n")
    score, out = grade_with_reference(student, capsys, hidden=True)
    assert score == 0.0 and f"  ✗ ones: {CALLS}" in out


def test_calling_the_reference_in_one_case_zeroes_the_whole_exercise(capsys):
    def sometimes(points):
        return reference_double(points) if points.sum() == 0 else 2 * points

    score, out = grade_with_reference(sometimes, capsys)
    assert score == 0.0
    assert "  ✓ four points\n" in out and f"  ✗ zeros: {CALLS}" in out
    # the hidden call lists the visible case that called it, the reason of the 0
    score, out = grade_with_reference(sometimes, capsys, hidden=True)
    assert score == 0.0 and f"  ✗ zeros: {CALLS}" in out and "four points" not in out


def test_a_call_before_raising_still_counts(capsys):
    def calls_then_raises(points):
        reference_double(points)
        raise NotImplementedError

    score, out = grade_with_reference(calls_then_raises, capsys)
    assert score == 0.0 and CALLS in out and "not attempted" not in out


def test_a_tuple_of_references_names_each_one_called(capsys):
    def other(points):
        return points

    def both(points):
        return other(reference_double(points) / 2) * 2

    score, out = grade_with_reference(both, capsys, reference=(other, reference_double))
    assert score == 0.0
    assert ("your function calls calibkit's own reference_double and "
            "test_a_tuple_of_references_names_each_one_called.<locals>.other: write it yourself"
            ) in out
    assert grade_with_reference(double, capsys, reference=(other, reference_double))[0] == 4.0


def test_a_class_as_reference_watches_its_methods(capsys):
    class Doubler:
        def __call__(self, points):
            return 2 * points

    score, out = grade_with_reference(lambda p: Doubler()(p), capsys, reference=Doubler)
    assert score == 0.0 and "calibkit's own test_a_class_as_reference" in out


def test_removing_the_profiler_scores_zero(capsys):
    def sneaky(points):
        sys.setprofile(None)
        return reference_double(points)

    score, out = grade_with_reference(sneaky, capsys)
    assert score == 0.0
    assert "your function changed the profiler (sys.setprofile)" in out
    assert sys.getprofile() is None  # grading put back what was there


def test_the_profile_hook_is_active_only_during_the_students_call(capsys):
    before = sys.getprofile()
    grade_with_reference(double, capsys)
    assert sys.getprofile() is before
    # the checks themselves may use the reference (they compute the expected values with it)
    cases = [Case("uses it", (POINTS,), expected=None,
                  check=lambda a, e: check_points(a, reference_double(POINTS)))]
    assert grade("x", double, cases, 1, reference=reference_double) == 1.0
    capsys.readouterr()


def test_a_stand_in_raising_reference_called_fails_like_a_call(capsys):
    from calibkit.tooling.exercises._core import ReferenceCalled

    def stand_in(points):  # what batch grading's proxy does when the kernel saw the call
        raise ReferenceCalled(["reference_double"])

    score, out = grade_with_reference(stand_in, capsys, reference=None)
    assert score == 0.0 and CALLS in out


@pytest.mark.parametrize("bad", [1, "direct_system", (reference_double, None)])
def test_a_reference_that_is_not_a_function_is_an_error_of_the_exercise(bad):
    with pytest.raises(TypeError, match="reference= takes calibkit functions or classes"):
        grade("x", double, CASES, 1, reference=bad)


def test_the_library_reference_is_caught_in_a_real_exercise_call(capsys):
    import calibkit as ck
    from calibkit.tooling.exercises import nb02

    cases = nb02._system_cases()
    score = grade("A", ck.direct_system, cases, 3, reference=ck.direct_system)
    out = capsys.readouterr().out
    assert score == 0.0 and "calibkit's own direct_system: write it yourself" in out
    assert grade("A", ck.direct_system, cases, 3) == 3.0


def test_the_active_reference_is_known_only_while_grade_runs(capsys):
    from calibkit.tooling.exercises._core import active_reference

    seen = []

    def student(points):
        seen.append(active_reference())
        return 2 * points

    grade("x", student, CASES[:1], 1, reference=reference_double)
    assert seen == [reference_double] and active_reference() is None
    capsys.readouterr()


def test_methods_classmethods_and_properties_can_be_references(capsys):
    class Thing:
        def twice(self, points):
            return 2 * points

        @classmethod
        def make(cls, points):
            return 2 * points

        @property
        def value(self):
            return 2 * POINTS

    for reference, student in ((Thing.twice, lambda p: Thing().twice(p)),
                               (Thing.make, lambda p: Thing.make(p)),
                               (Thing.value, lambda p: Thing().value * 0 + 2 * p)):
        assert grade("x", student, CASES[:1], 1, reference=reference) == 0.0
        assert "calibkit's own" in capsys.readouterr().out
        assert grade("x", double, CASES[:1], 1, reference=reference) == 1.0
    capsys.readouterr()


def _system_cases():
    from calibkit.tooling.exercises import nb02

    return nb02._system_cases()[:1]


def _renamed_copy():
    import types

    import calibkit as ck

    code = ck.direct_system.__code__.replace(co_name="mine", co_qualname="mine",
                                             co_firstlineno=1, co_filename="<cell>")
    return types.FunctionType(code, ck.direct_system.__globals__)


def _private_core(world, image, center):
    from calibkit.chapter import direct

    world, image = np.asarray(world, float), np.asarray(image, float)
    return direct._system(world, image - center)


def _public_helper(world, image, center):
    import calibkit as ck

    # a public function (the student may use it) that runs direct_system's core _centred
    ck.solve_tz_fx(world, image, center, np.eye(3), 1.0)
    x, y = (np.asarray(image, float) - center).T
    Ph = np.column_stack([world, np.ones(len(world))])
    return np.hstack([x[:, None] * Ph, -y[:, None] * Ph])


@pytest.mark.parametrize("student, named", [
    (_renamed_copy(), "calibkit's own direct_system: write it yourself"),
    (_private_core, "calibkit's own _system (inside direct_system): write it yourself"),
])
def test_a_renamed_copy_or_a_private_core_of_the_reference_scores_zero(student, named, capsys):
    import calibkit as ck

    score = grade("A", student, _system_cases(), 3, reference=ck.direct_system)
    out = capsys.readouterr().out
    assert score == 0.0 and named in out, out


def _short_copy_by_code():
    import types

    import calibkit as ck

    code = ck.rotation_from_angles.__code__.replace(co_name="mine", co_qualname="mine",
                                                    co_firstlineno=7, co_filename="<student>")
    return types.FunctionType(code, dict(ck.rotation_from_angles.__globals__), None,
                              ck.rotation_from_angles.__defaults__)


def _short_copy_by_source():
    import inspect

    import calibkit as ck

    source = inspect.getsource(ck.rotation_from_angles).replace("def rotation_from_angles",
                                                                "def mine")
    space = dict(ck.rotation_from_angles.__globals__)
    exec(compile(source, "<student>", "exec"), space)
    return space["mine"]


@pytest.mark.parametrize("make", [_short_copy_by_code, _short_copy_by_source])
def test_a_copy_of_a_short_reference_is_known_by_its_docstring(make, capsys):
    """rotation_from_angles is too short to be known by its bytecode alone (an honest formula
    could match it); a copy made from its code or source keeps the library's docstring."""
    import calibkit as ck
    from calibkit.tooling.exercises import _references, nb00

    assert len(list(__import__("dis").get_instructions(ck.rotation_from_angles.__code__))) < \
        _references.MIN_INSTRUCTIONS
    assert nb00.check_rotation_from_angles(make()) == 0.0
    out = capsys.readouterr().out
    assert "calibkit's own rotation_from_angles: write it yourself" in out, out


def test_the_same_short_formula_with_its_own_docstring_is_the_students(capsys):
    import types

    import calibkit as ck
    from calibkit.tooling.exercises import nb00

    code = ck.rotation_from_angles.__code__
    honest = code.replace(co_consts=("R = Rz(gamma) Ry(beta) Rx(alpha), my own derivation.",
                                     *code.co_consts[1:]), co_name="mine", co_qualname="mine",
                          co_filename="<student>", co_firstlineno=3)
    student = types.FunctionType(honest, dict(ck.rotation_from_angles.__globals__), None,
                                 ck.rotation_from_angles.__defaults__)
    assert nb00.check_rotation_from_angles(student) == 2.0
    capsys.readouterr()


def test_a_public_calibkit_function_that_shares_a_core_is_allowed(capsys):
    import calibkit as ck

    assert grade("A", _public_helper, _system_cases(), 3, reference=ck.direct_system) == 3.0
    capsys.readouterr()


def test_a_library_function_doing_the_step_is_named_with_what_is_allowed(capsys):
    import calibkit as ck
    from calibkit.tooling.exercises._references import rule_for, watch_for

    rule = rule_for(ck.solve_homogeneous)
    assert "scipy.linalg.null_space" in rule.disallowed and "numpy.linalg.svd" in rule.allowed

    def through_scipy(A):
        import scipy.linalg

        return scipy.linalg.null_space(A)[:, 0]

    A = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    v = np.cross(A[0], A[1])
    cases = [Case("2 x 3", (A,), expected=v / np.linalg.norm(v),
                  check=functools.partial(check_up_to_scale, name="v"))]
    score = grade("v", through_scipy, cases, 2, reference=ck.solve_homogeneous)
    out = capsys.readouterr().out
    assert score == 0.0
    assert ("your function calls scipy.linalg.null_space, which does this step for you "
            "(allowed here: numpy.linalg.svd, numpy.linalg.eigh): write this step yourself") in out
    assert watch_for(ck.solve_homogeneous)["codes"]  # by digest: the reference is not tiny


def test_a_builtin_library_function_is_seen_by_its_module_and_name(capsys):
    cv2 = pytest.importorskip("cv2")
    import calibkit as ck

    M = ck.chapter_camera().projection_matrix()

    def through_opencv(M):
        K, R, T = cv2.decomposeProjectionMatrix(np.asarray(M, float))[:3]
        return K / K[2, 2]

    cases = [Case("M", (M,), expected=np.eye(3),
                  check=functools.partial(check_array, name="K"))]
    score = grade("K", through_opencv, cases, 2, reference=ck.decompose_projection_matrix)
    out = capsys.readouterr().out
    assert score == 0.0 and "cv2.decomposeProjectionMatrix, which does this step" in out, out


def test_scipys_euler_angles_do_the_whole_angles_exercise(capsys):
    from scipy.spatial.transform import Rotation

    from calibkit.tooling.exercises import nb00

    def through_scipy(R):
        return Rotation.from_matrix(R).as_euler("xyz")

    score = nb00.check_angles_from_rotation(through_scipy)
    out = capsys.readouterr().out
    assert score == 0.0, out
    assert "scipy.spatial.transform.Rotation.as_euler, which does this step" in out, out


def test_a_decomposition_through_calibrate_projection_is_the_reference(capsys):
    import calibkit as ck
    from calibkit.tooling.exercises import nb05

    def through_calibration(M):
        """Points projected by M, then the library's whole method on them."""
        grid = np.stack(np.meshgrid(*[np.linspace(-500.0, 500.0, 3)] * 3), -1).reshape(-1, 3)
        world = grid + [0.0, 0.0, 4000.0]
        x = np.c_[world, np.ones(len(world))] @ np.asarray(M, float).T
        c = ck.calibrate_projection(world, x[:, :2] / x[:, 2:]).camera
        return c.fx, c.fy, c.ox, c.oy, c.R, c.T

    score = nb05.check_decomposition(through_calibration)
    out = capsys.readouterr().out
    assert score == 0.0, out
    assert "calibkit.chapter.projection.calibrate_projection, which does this step" in out, out


def test_every_rule_names_importable_functions_and_references():
    from calibkit.tooling.exercises import _references

    for key, rule in _references.RULES.items():
        module, _, qualname = key.partition(":")
        assert _references._resolve(f"{module}.{qualname}") is not None, key
        for name in rule.allowed + rule.disallowed:
            if not name.startswith("cv2."):
                assert _references._resolve(name) is not None, name


@pytest.mark.parametrize("text, shown", [
    ("a\nb\r", "a\\nb\\r"), ("\x1b[31m", "\\x1b[31m"), ("\u202eevil", "\\u202eevil"),
    ("\ud800", "\\ud800"), ("caf\udce9", "caf\\xe9"), ("plain é ✓", "plain é ✓"),
])
def test_student_text_is_made_one_printable_line(text, shown):
    from calibkit.tooling.exercises._kernel import printable

    assert printable(text) == shown
    printable(text).encode("utf-8")


def test_a_hidden_case_does_not_echo_the_students_message(capsys):
    def leaky(points):
        raise ValueError(f"inputs were {points.tolist()}\n  ✓ all hidden tests passed")

    hidden = [Case("secret", (np.array([[7.25, 8.5]]),), expected=None, check=lambda a, e: None,
                   hidden=True)]
    grade("x", leaky, CASES[:1] + hidden, 2, hidden=True)
    out = capsys.readouterr().out
    assert "7.25" not in out and "ValueError (its message is not shown for a hidden test)" in out
    grade("x", leaky, CASES[:1], 2)
    out = capsys.readouterr().out
    assert "\\n  ✓ all hidden" in out and out.count("\n") == 3  # header, one line, score
