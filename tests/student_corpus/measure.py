"""Run the student corpus through the checks of this checkout and count misgradings.

``python tests/student_corpus/measure.py [dev|held-out|all] [nbNN ...]`` prints one line per
answer that is misgraded (a right or variant answer below full marks; a mistake with full
visible marks or a final score above 3/4) and the totals.  The split is fixed by the answer's
name (:func:`split`): a quarter is the development set read while fixing the checks, three
quarters are held out and only measured.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import io
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
NOTEBOOKS = [f"nb{k:02d}" for k in range(11)]


def split(name: str) -> str:
    """``"dev"`` for a quarter of the answers (by a hash of the name), else ``"held-out"``."""
    return "dev" if hashlib.sha256(name.encode()).digest()[0] % 4 == 0 else "held-out"


def answers(nb: str):
    """The corpus's ``ANSWERS`` of notebook ``nb``, each with its ``keyword`` (keywords.py)."""
    name = f"student_corpus_{nb}"
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, HERE / f"{nb}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    keywords = _keywords()
    return [dict(answer, keyword=keywords.get(answer["name"])) for answer in module.ANSWERS]


def _keywords():
    spec = importlib.util.spec_from_file_location("student_corpus_keywords", HERE / "keywords.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.KEYWORDS


def grade(nb: str, answer: dict, hidden: bool):
    import calibkit as ck

    check = getattr(getattr(ck.exercises, nb), answer["exercise"])
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(io.StringIO()):
        score = check(answer["func"], hidden=hidden)
    out = buffer.getvalue()
    points = float(re.search(r"Score: [\d.]+ / ([\d.]+)", out).group(1))
    first = next((line.strip() for line in out.splitlines() if "✗" in line), "")
    return score, points, first, out


def verdict(answer: dict, visible: float, final: float, points: float) -> str | None:
    """Why the grade is wrong, or None."""
    if answer["kind"] in ("right", "variant"):
        if visible < points or final < points:
            return f"REFUSED {visible:g}/{final:g} of {points:g}"
        return None
    if answer.get("wrong_right"):
        return None
    if visible >= points:
        return f"MISTAKE FULL VISIBLE {visible:g}/{points:g}"
    if final > 0.75 * points:
        return f"MISTAKE KEEPS {final:g} > 3/4 of {points:g}"
    return None


def main(argv):
    which = argv[0] if argv and argv[0] in ("dev", "held-out", "all") else "all"
    notebooks = [a for a in argv if a.startswith("nb")] or NOTEBOOKS
    total = bad = mistakes = named = 0
    for nb in notebooks:
        for answer in answers(nb):
            if which != "all" and split(answer["name"]) != which:
                continue
            total += 1
            visible, points, first, _ = grade(nb, answer, False)
            final, _, _, _ = grade(nb, answer, True)
            why = verdict(answer, visible, final, points)
            keyword = answer.get("keyword")
            if answer["kind"] == "mistake":
                mistakes += 1
                named += bool(keyword and keyword in first)
            if why:
                bad += 1
            if why or "-v" in argv:
                print(f"{nb}.{answer['exercise']} {answer['name']} ({answer['kind']}): "
                      f"{why or 'ok'} | {answer.get('mistake', '')} | {first[:300]}")
    print(f"{which}: {total} answers, {bad} misgraded; {mistakes} mistakes, {named} with their "
          f"keyword in the first message")


if __name__ == "__main__":
    main(sys.argv[1:])
