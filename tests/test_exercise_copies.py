"""No exercise is a copy of code shown earlier in its notebook (issue 14, "No copies").

For every exercise (an nbgrader solution cell with ``### BEGIN SOLUTION``), the solution's code is
turned into tokens with names, numbers and strings made anonymous (``x``, ``0``, ``''``; Python's
keywords, operators and attribute names such as ``np.linalg.svd`` or ``.T`` stay: they are the
substance of the code, where the names a writer picks are not) and comments dropped. Then
each earlier code cell of the notebook, as the student release shows it (earlier solutions are
stubs there), is tokenised the same way, and
the share of the solution's tokens that stand in that cell is measured: the tokens of the runs of
at least ``RUN`` (7) consecutive tokens that the solution and the cell have in common, found by
:class:`difflib.SequenceMatcher`, over the solution's length. A run shorter than ``RUN`` tokens
(``x = x . svd ( x )``) is common to any two pieces of numpy code and says nothing about copying.
Less than half (``LIMIT``) must stand in any one earlier cell.
"""

import difflib
import io
import keyword
import tokenize
from pathlib import Path

import pytest

from calibkit.tooling.course import (
    BEGIN_SOLUTION,
    END_SOLUTION,
    nbgrader,
    read_source,
    student_version,
)

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("[01][0-9]_*.py"))
LIMIT = 0.5
RUN = 7

# Notebooks of the other notebook helper (nbB) that hold a copy exercise today; nbB removes the
# mark when the notebook's exercises are rewritten (strict: a fixed notebook fails the mark).
XFAIL = {
}
# Notebooks of nbA (00-04), marked until their exercises are rewritten, one commit each.
XFAIL |= {
}

SKIP = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
        tokenize.ENDMARKER, tokenize.ENCODING}


def tokens(code: str) -> list[str]:
    """Anonymised tokens of ``code``: names -> x, numbers -> 0, strings -> ''; no comments."""
    lines = [line for line in code.splitlines() if not line.lstrip().startswith(("%", "!"))]
    out, depth = [], 0                       # depth > 0: inside an f-string (Python >= 3.12)
    fstring_start = getattr(tokenize, "FSTRING_START", None)
    fstring_end = getattr(tokenize, "FSTRING_END", None)
    stream = io.StringIO("\n".join(lines) + "\n").readline
    for token in tokenize.generate_tokens(stream):
        if token.type == fstring_start:
            depth += 1
        elif token.type == fstring_end:
            depth -= 1
            if depth == 0:
                out.append("''")
        elif depth or token.type in SKIP:
            continue
        elif token.type == tokenize.NAME:
            attribute = bool(out) and out[-1] == "."     # np.linalg.svd, Vt.T: the API stays
            kept = keyword.iskeyword(token.string) or attribute
            out.append(token.string if kept else "x")
        elif token.type == tokenize.NUMBER:
            out.append("0")
        elif token.type == tokenize.STRING:
            out.append("''")
        else:
            out.append(token.string)
    return out


def solution_code(source: str) -> str:
    """The code between the solution markers of a cell."""
    kept, inside = [], False
    for line in source.splitlines():
        marker = line.strip()
        if marker.startswith(BEGIN_SOLUTION):
            inside = True
        elif marker.startswith(END_SOLUTION):
            inside = False
        elif inside:
            kept.append(line)
    # dedent to the first line's indentation so that a body inside a def tokenises alone
    indent = min((len(line) - len(line.lstrip()) for line in kept if line.strip()), default=0)
    return "\n".join(line[indent:] for line in kept)


def shared_share(solution: list[str], cell: list[str]) -> float:
    """Share of ``solution``'s tokens in runs of >= RUN tokens also found in ``cell``."""
    if not solution:
        return 0.0
    matcher = difflib.SequenceMatcher(None, solution, cell, autojunk=False)
    shared = sum(block.size for block in matcher.get_matching_blocks() if block.size >= RUN)
    return shared / len(solution)


def exercises(path: Path):
    """``(grade_id, solution tokens, [(index, tokens) of each earlier code cell])``."""
    nb = read_source(path)
    student = student_version(nb)
    earlier = []
    for index, (cell, shown) in enumerate(zip(nb.cells, student.cells, strict=True)):
        if cell.cell_type != "code":
            continue
        if nbgrader(cell).get("solution") and BEGIN_SOLUTION in cell.source:
            yield nbgrader(cell)["grade_id"], tokens(solution_code(cell.source)), list(earlier)
        earlier.append((index, tokens(shown.source)))


def copies(path: Path) -> list[str]:
    """One line per exercise whose solution stands half or more in one earlier cell."""
    found = []
    for grade_id, solution, earlier in exercises(path):
        for index, cell in earlier:
            share = shared_share(solution, cell)
            if share >= LIMIT:
                found.append(f"{grade_id}: {share:.0%} of its {len(solution)} tokens stand in "
                             f"cell {index + 1} (count from 1)")
                break
    return found


def _param(path):
    reason = XFAIL.get(path.stem)
    marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
    return pytest.param(path, id=path.stem, marks=marks)


@pytest.mark.parametrize("path", [_param(p) for p in SOURCES])
def test_no_exercise_copies_an_earlier_cell(path):
    found = copies(path)
    assert not found, "exercises repeating earlier code:\n" + "\n".join(found)


def test_tokens_are_anonymous():
    assert tokens("y = np.sum(a[:, 0], 2.5)  # note") == \
        ["x", "=", "x", ".", "sum", "(", "x", "[", ":", ",", "0", "]", ",", "0", ")"]
    assert tokens("return 'a' if b else f'{c}'") == ["return", "''", "if", "x", "else", "''"]


def test_a_copy_is_found_and_a_fresh_solution_is_not():
    shown = tokens("P = world @ R.T + T\nout = np.column_stack([ox - fx * P[:, 0] / P[:, 2]])")
    same = tokens("Q = pts @ M.T + t\nres = np.column_stack([cx - f * Q[:, 0] / Q[:, 2]])")
    fresh = tokens("for i in range(n):\n    total += weights[i] ** 2\nreturn total")
    assert shared_share(same, shown) == 1.0
    assert shared_share(fresh, shown) < LIMIT


def test_every_notebook_has_exercises_to_check():
    for path in SOURCES:
        assert any(True for _ in exercises(path)), f"{path.name} has no solution cell"
