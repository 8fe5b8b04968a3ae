"""Helpers shared by the tests of ``calibkit.tooling.exercises``: grade a student function."""


def run(check, student, capsys, hidden=False):
    """``(score, report)`` of ``check(student)``; a grading call never writes to stderr."""
    score = check(student, hidden=hidden)
    out, err = capsys.readouterr()
    assert err == ""
    return score, out


def both(check, student, capsys):
    """Scores of the visible and the hidden call, and both reports."""
    visible, out_v = run(check, student, capsys)
    hidden, out_h = run(check, student, capsys, hidden=True)
    return visible, hidden, out_v + out_h


def not_attempted(*args):
    """A student function as the student release hands it out."""
    raise NotImplementedError()


def assert_caught(check, student, capsys, points, keyword):
    """A mistake is caught: the visible score below full, the final score at most 3/4 of the
    points, and the first failure the student sees names it (``keyword`` in it)."""
    visible, out = run(check, student, capsys)
    final, out_h = run(check, student, capsys, hidden=True)
    assert visible < points, out
    assert final <= 0.75 * points, out_h
    first = next((line for line in out.splitlines() if "✗" in line), "")
    assert keyword in first, out
    return out + out_h
