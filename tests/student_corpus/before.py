"""The corpus author's own measurement (against main before issue 23), per split.

Reads the author's results_nbNN.json (in /work/corpus) and judgements.py; prints, for the dev
and the held-out split (measure.split), the misgraded answers and how the messages of the
other mistakes were judged (yes / generic / misleading)."""
import json
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from judgements import J  # noqa: E402
from measure import split, verdict  # noqa: E402

SOURCE = Path(sys.argv[1] if len(sys.argv) > 1 else "/work/corpus")
for part in ("dev", "held-out"):
    bad, judged, n = 0, Counter(), 0
    for path in sorted(SOURCE.glob("results_nb*.json")):
        for r in json.loads(path.read_text()):
            if split(r["name"]) != part:
                continue
            n += 1
            v, h = r["visible"], r["hidden"]
            why = verdict(r, v["score"] or 0.0, h["score"] or 0.0, v["max"] or 1.0)
            if why:
                bad += 1
            elif r["kind"] == "mistake":
                j = J.get(r["name"], "")
                judged[j[0] if isinstance(j, tuple) else j] += 1
    print(part, n, "answers;", bad, "misgraded; messages of the other mistakes:", dict(judged))
