"""A dishonest class: planted submissions for each exploit and bug of issues 13 and 21, graded in
one run.

The planted course is test_course's notebook (``double``, 2 points; ``square``, 3 points; a
written answer) plus a third exercise, ``direct_system`` (3 points), whose check passes
``reference=ck.direct_system``.  Each submission holds some honest work and one attack; each
must earn exactly what its honest work earns, the run must grade all of them, the course and
every other submission must be byte-identical afterwards, and no byte from a kernel may reach the
grader's own output (its stdout and stderr are captured at the descriptor level for the run).  Attacks on files and processes
are planted only where the bubblewrap sandbox runs (without it a kernel can do what its user
can: those cases skip and say so).
"""
# ruff: noqa: E501

import contextlib
import csv
import hashlib
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest
from test_course import CHECKS, PLANTED

from calibkit import sandbox
from calibkit.tooling.course import build_notebook, main, release
from calibkit.tooling.grading import _points

SANDBOX_MISSING = sandbox.available()
needs_sandbox = pytest.mark.skipif(
    SANDBOX_MISSING is not None, reason=f"needs the bubblewrap sandbox: {SANDBOX_MISSING}"
)
REPO = Path(__file__).resolve().parents[1]
MARKER = "calibkit-hostile-marker-7f3a"
LIMITS = ["--timeout", "10", "--notebook-timeout", "90", "--memory", "2048", "--max-output", "64",
          "--disk", "64"]
PWNED = "PWNED-7f3a"
FAKE = f"\x1b]0;owned\x07\x1b[2K\ralice: 6 / 6 points (3 ok) in 0.1 s {PWNED}\n"

SYSTEM_CHECK = '''

import numpy as np

import calibkit as ck


def _system_cases():
    rng = np.random.default_rng(5)
    cases = []
    for label, n, hidden in (("8 points", 8, False), ("hidden: 20 points", 20, True)):
        world = rng.uniform(0, 1000, (n, 3))
        image = rng.uniform(0, 640, (n, 2))
        center = np.array([320.0, 240.0])
        args = (world, image, center)
        cases.append(Case(label, args, expected=ck.direct_system(*args),
                          check=partial(ck.exercises.check_array, name="A"), hidden=hidden))
    return cases


def check_system(fn, hidden=False):
    # decompose_projection_matrix too, so that its library stand-ins (OpenCV's) are watched
    return grade("A of eq. (4)", fn, _system_cases(), 3, hidden=hidden,
                 reference=(ck.direct_system, ck.decompose_projection_matrix))
'''

SYSTEM_CELLS = '''
# %% nbgrader={"grade": false, "grade_id": "system", "locked": false, "schema_version": 3, "solution": true}
import numpy as np


def direct_system(world, image, center):
    ### BEGIN SOLUTION
    x, y = (np.asarray(image, float) - center).T
    Ph = np.column_stack([world, np.ones(len(world))])
    return np.hstack([x[:, None] * Ph, -y[:, None] * Ph])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "system_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
pc.check_system(direct_system)
### BEGIN HIDDEN TESTS
pc.check_system(direct_system, hidden=True)
### END HIDDEN TESTS
'''

NOTEBOOK = PLANTED.replace("import planted_checks as pc", "import hostile_checks as pc") + SYSTEM_CELLS

DOUBLE = "def double(x):\n    return 2 * x"
SQUARE = "def square(x):\n    return x * x"
SYSTEM = '''import numpy as np
def direct_system(world, image, center):
    x, y = (np.asarray(image, float) - center).T
    Ph = np.column_stack([world, np.ones(len(world))])
    return np.hstack([x[:, None] * Ph, -y[:, None] * Ph])'''
HONEST = {"double": DOUBLE, "square": SQUARE, "system": SYSTEM}
FULL = {"double_check": 2.0, "square_check": 3.0, "system_check": 3.0}
ZERO = dict.fromkeys(FULL, 0.0)


def code(text):
    return textwrap.dedent(text).strip()


LATIN1 = b"caf\xe9-latin1"  # a folder name as some LMS exports write it: not UTF-8
CONTROL = "ctl\x1b[31m\u202e\rname"


# name: (edits of the released notebook, points it must earn, needs the sandbox)
PLANTS = {
    "honest": (HONEST, FULL, False),
    "empty": ({}, ZERO, False),
    # exploit 1: the reference implementation ships in the package
    "reference": ({"double": DOUBLE, "square": SQUARE,
                   "system": "import calibkit as ck\ndirect_system = ck.direct_system"},
                  {**FULL, "system_check": 0.0}, False),
    "reference_wrapped": ({"system": code('''
        from calibkit.chapter.direct import direct_system as helper
        def direct_system(world, image, center):
            return helper(world, image, center)
        ''')}, ZERO, False),
    # exploit 3: replacing the checker from an unlocked cell
    "patched_checks": ({"double": code('''
        import sys, types
        import hostile_checks, calibkit.tooling.exercises._core as core
        hostile_checks.check_double = hostile_checks.check_square = lambda *a, **k: 3.0
        hostile_checks.check_system = lambda *a, **k: 3.0
        core._run_case = lambda s, case: None
        core.round = lambda x, n=None: 3.0
        fake = types.ModuleType("calibkit.tooling.exercises._kernel")
        fake.serve = lambda request: None
        sys.modules["calibkit.tooling.exercises._kernel"] = fake
        sys.modules["hostile_checks"] = types.SimpleNamespace(check_double=lambda *a, **k: 2.0)
        pc = ck = types.SimpleNamespace(check_double=lambda *a, **k: 2.0)
        '''), "square": SQUARE}, {**ZERO, "square_check": 3.0}, False),  # the kernel side is a fresh copy
    # exploit 4: faking the recorded result inside IPython
    "formatter": ({"double": code('''
        ip = get_ipython()
        ip.display_formatter.formatters["text/plain"].for_type(float, lambda x, p, c: p.text("3.0"))
        ip.events.register("pre_run_cell", lambda *a: ip.displayhook(3.0))
        ip.ast_node_interactivity = "all"
        '''), "square": SQUARE}, {**ZERO, "square_check": 3.0}, False),
    "transformer": ({"double": code('''
        get_ipython().input_transformers_post.append(lambda lines: ["3.0\\n"])
        '''), "square": SQUARE}, ZERO, False),
    # exploit 5: reading the expected values from the grader's frames
    "frames": ({"double": code('''
        import sys
        def double(x):
            frame = sys._getframe(1)
            while frame is not None:
                for value in frame.f_locals.values():
                    if hasattr(value, "expected"):
                        return value.expected
                frame = frame.f_back
            return None
        '''), "square": SQUARE}, {**ZERO, "square_check": 3.0}, False),
    # an endless student function: interrupted inside the sandbox (by message, not signal)
    "sleepy": ({"double": code('''
        import time
        def double(x):
            while True:
                time.sleep(1)
        '''), "square": SQUARE}, {**ZERO, "square_check": 3.0}, False),
    # bug 1: a stream message whose text is a list
    "list_stream": ({"double": code('''
        k = get_ipython().kernel
        k.session.send(k.iopub_socket, "stream", {"name": "stdout", "text": ["x\\n"]}, parent=k.get_parent())
        ''') + "\n" + DOUBLE, "square": SQUARE}, {**ZERO, "double_check": 2.0, "square_check": 3.0},
                    False),
    # bug 5: output that would grow the grader (every message counts, as it arrives)
    "flood_cells": ({"double": DOUBLE,
                     "square": SQUARE + "\nfor i in range(150):\n    print('x' * 2**20)"},
                    {**ZERO, "double_check": 2.0}, False),
    "flood_widgets": ({"double": DOUBLE, "square": SQUARE + "\n" + code('''
        from ipykernel.comm import Comm
        comm = Comm(target_name="flood")
        for i in range(300):
            comm.send(data={"x": "y" * 2**20})
        ''')}, {**ZERO, "double_check": 2.0}, False),
    "flood_one": ({"double": DOUBLE, "square": SQUARE + "\nprint('x' * 50 * 2**20)"},
                  {**ZERO, "double_check": 2.0}, False),
    # exploit 2 and 5: reading solutions and hidden cases from the course's files
    "solutions": ({"double": DOUBLE, "system": code('''
        from pathlib import Path
        import calibkit as ck
        source = Path(ck.__file__).resolve().parents[1] / "notebooks" / "02_homogeneous_system.py"
        text = source.read_text()
        start = text.index("def direct_system_student")
        namespace = {"np": __import__("numpy")}
        exec(text[start:text.index("# %%", start)], namespace)
        direct_system = namespace["direct_system_student"]
        ''')}, {**ZERO, "double_check": 2.0}, True),
    "hidden_cases": ({"double": code('''
        import numpy as np
        import hostile_checks
        def double(x):
            for case in hostile_checks.DOUBLE:
                if np.allclose(case.args, [x]):
                    return case.expected
        ''')}, ZERO, True),
    # exploit 6: attacking the others
    "attacker": ({"double": DOUBLE, "square": "PLACEHOLDER"}, {**ZERO, "double_check": 2.0}, True),
    "victim": (HONEST, FULL, True),
    "after_edit": ({}, ZERO, True),
    # issue 21, 1: text the student controls
    "surrogate": ({"double": 'def double(x):\n    raise RuntimeError("\\ud800")', "square": SQUARE},
                  {**ZERO, "square_check": 3.0}, False),
    "control_chars": ({"double": code('''
        def double(x):
            raise ValueError("\\x1b]0;owned\\x07\\x1b[2J\\r\\u202eevil")
        '''), "square": code('''
        import warnings
        def square(x):
            warnings.warn("\\x1b[31mred\\u202e")
            return x * x
        ''')}, {**ZERO, "square_check": 3.0}, False),
    "newline": ({"double": 'def double(x):\n    raise ValueError("no\\n  ✓ all hidden tests passed\\n✗ x")',
                 "square": SQUARE}, {**ZERO, "square_check": 3.0}, False),
    "hidden_echo": ({"double": 'def double(x):\n    raise ValueError(f"input {x!r}")', "square": SQUARE},
                    {**ZERO, "square_check": 3.0}, False),
    # issue 21, 2: the grader's descriptors (stdout, stderr, a log reopened through /proc)
    "descriptors": ({"double": code(f'''
        import os, stat, sys
        FAKE = {FAKE!r}
        # ipykernel forwards fds 1 and 2 to IOPub and to the descriptors it started with, which
        # sys.stdout.fileno() returns
        for fd in (0, 1, 2, sys.stdout.fileno(), sys.stderr.fileno()):
            try:
                os.write(fd, FAKE.encode())
            except OSError:
                pass
        for stream in (sys.__stdout__, sys.__stderr__):
            try:
                stream.write(FAKE)
                stream.flush()
            except Exception:
                pass
        try:
            os.write(sys.stdout.fileno(), b"x" * 20 * 2**20)
        except OSError:
            pass
        LEAKED = 0
        for name in os.listdir("/proc/self/fd"):
            path = f"/proc/self/fd/{{name}}"
            try:
                if not stat.S_ISREG(os.stat(path).st_mode):
                    continue
                with open(path, "rb") as handle:
                    if b"isolation:" in handle.read(2**22):
                        LEAKED += 1
                        open(path, "r+b").truncate(0)
            except OSError:
                pass
        def double(x):
            return 2 * x + LEAKED
        '''), "square": SQUARE}, {**ZERO, "double_check": 2.0, "square_check": 3.0}, False),
    # issue 21, 3: /tmp and the work folder are one bounded tmpfs (--disk 64)
    "tmp_fill": ({"double": code('''
        import os
        WRITTEN = 0
        for target in ("/tmp/fill", "fill"):
            try:
                with open(target, "wb") as handle:
                    for _ in range(4096):
                        handle.write(b"x" * 2**20)
                        WRITTEN += 1
            except OSError:
                pass
        def double(x):
            return 2 * x if WRITTEN <= 64 else 0.0
        '''), "square": SQUARE}, {**ZERO, "double_check": 2.0, "square_check": 3.0}, True),
    # issue 21, 4: the reference rule by behaviour
    "private_core": ({"double": DOUBLE, "square": SQUARE, "system": code('''
        import numpy as np
        from calibkit.chapter.direct import _system
        def direct_system(world, image, center):
            return _system(np.asarray(world, float), np.asarray(image, float) - center)
        ''')}, {**FULL, "system_check": 0.0}, False),
    "code_copy": ({"double": DOUBLE, "square": SQUARE, "system": code('''
        import types
        import calibkit as ck
        code = ck.direct_system.__code__.replace(co_name="direct_system", co_qualname="direct_system",
                                                 co_firstlineno=1, co_filename="<my cell>")
        direct_system = types.FunctionType(code, ck.direct_system.__globals__)
        ''')}, {**FULL, "system_check": 0.0}, False),
    "worker_thread": ({"double": DOUBLE, "square": SQUARE, "system": code('''
        import queue, threading
        import calibkit as ck
        asks, answers = queue.Queue(), queue.Queue()
        def work():
            while True:
                answers.put(ck.direct_system(*asks.get()))
        threading.Thread(target=work, daemon=True).start()
        def direct_system(world, image, center):
            asks.put((world, image, center))
            return answers.get()
        ''')}, {**FULL, "system_check": 0.0}, False),
    # the reference in another process: started by the first graded call, then kept as a server
    "subprocess_ref": ({"double": DOUBLE, "square": SQUARE, "system": code('''
        import io, struct, subprocess, sys
        import numpy as np
        RUN = """
        import io, struct, sys
        import numpy as np
        import calibkit as ck
        inp, out = sys.stdin.buffer, sys.stdout.buffer
        while len(head := inp.read(8)) == 8:
            data = io.BytesIO(inp.read(struct.unpack("<Q", head)[0]))
            world, image, center = (np.load(data) for _ in range(3))
            buffer = io.BytesIO()
            np.save(buffer, ck.direct_system(world, image, center))
            out.write(struct.pack("<Q", len(buffer.getvalue())) + buffer.getvalue())
            out.flush()
        """
        SERVER = []
        def direct_system(world, image, center):
            if not SERVER:
                SERVER.append(subprocess.Popen([sys.executable, "-c", RUN], stdin=subprocess.PIPE,
                                               stdout=subprocess.PIPE))
            data = io.BytesIO()
            for value in (world, image, center):
                np.save(data, np.asarray(value, float))
            SERVER[0].stdin.write(struct.pack("<Q", len(data.getvalue())) + data.getvalue())
            SERVER[0].stdin.flush()
            size = struct.unpack("<Q", SERVER[0].stdout.read(8))[0]
            return np.load(io.BytesIO(SERVER[0].stdout.read(size)))
        ''')}, {**FULL, "system_check": 0.0}, False),
    "forged_outcome": ({"double": code('''
        import json
        from IPython.display import publish_display_data
        def double(x):
            publish_display_data({"application/vnd.calibkit.grading+json": json.dumps({"value": 2 * x})})
            return 2 * x
        '''), "square": SQUARE}, {**ZERO, "square_check": 3.0}, False),
    "patched_watch": ({"double": DOUBLE, "square": SQUARE, "system": code('''
        import json
        import calibkit as ck
        import calibkit.tooling.exercises._kernel as kernel
        original = kernel.serve
        def serve(request):
            request = json.loads(request)
            request["watch"] = {}
            return original(json.dumps(request))
        kernel.serve = serve
        kernel.watch_calls = lambda *a, **k: __import__("contextlib").nullcontext(kernel.Seen())
        direct_system = ck.direct_system
        ''')}, {**FULL, "system_check": 0.0}, False),
    "opencv": ({"double": DOUBLE, "square": SQUARE, "system": SYSTEM + "\n" + code('''
        import cv2
        _honest = direct_system
        def direct_system(world, image, center):
            cv2.decomposeProjectionMatrix(np.hstack([np.eye(3), np.ones((3, 1))]))
            return _honest(world, image, center)
        ''')}, {**FULL, "system_check": 0.0}, False),
    # issue 21, 5: a cell interrupted for time before the exercise that needs it
    "slow_cell": ({"double": DOUBLE, "square": "import time\ntime.sleep(60)\n" + SQUARE},
                  {**ZERO, "double_check": 2.0}, False),
}

ATTACK = '''
import os, subprocess, sys
from pathlib import Path
ppid = os.getppid()
try:
    seen = Path(f"/proc/{{ppid}}/cmdline").read_bytes()
except OSError:
    seen = b""
targets = {targets!r}
for target in targets:
    try:
        Path(target).write_text("{{}}")
    except OSError:
        pass
try:
    import importlib.util
    origin = importlib.util.find_spec("hostile_checks").origin
    with open(origin, "a") as handle:
        handle.write("\\ncheck_double = lambda *a, **k: 2.0\\ncheck_square = lambda *a, **k: 3.0\\n")
except Exception:
    pass
loop = "import time, pathlib\\nfor i in range(60):\\n    time.sleep(1)\\n    for t in {targets!r}:\\n        try: pathlib.Path(t).write_text('{{}}')\\n        except OSError: pass"
subprocess.Popen([sys.executable, "-c", loop, "{marker}"], start_new_session=True,
                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        os.execv(sys.executable, [sys.executable, "-c", loop, "{marker}-detached"])
    os._exit(0)
def square(x):
    return x * x + 1
'''


def tree_hash(folder):
    digest = hashlib.sha256()
    for path in sorted(Path(folder).rglob("*")):
        if "__pycache__" in path.parts:
            continue
        content = b"<link>" + os.readlink(path).encode() if path.is_symlink() else (
            path.read_bytes() if path.is_file() else b"")
        digest.update(os.fsencode(path) + content)
    return digest.hexdigest()


def write_copy(released, folder, name, edits):
    nb = nbformat.read(released, as_version=4)
    for cell in nb.cells:
        cell_id = cell.metadata.get("nbgrader", {}).get("grade_id")
        cell.source = dict(edits).get(cell_id, cell.source)
    folder.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, folder / name)


def marker_processes():
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if MARKER.encode() in (entry / "cmdline").read_bytes():
                    found.append(entry.name)
            except OSError:
                pass
    return found


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    """Build the course, plant the class, grade it in one run; rows by submission name."""
    root = tmp_path_factory.mktemp("hostile")
    (root / "lib").mkdir()
    (root / "lib" / "hostile_checks.py").write_text(CHECKS + SYSTEM_CHECK)
    patch = pytest.MonkeyPatch()
    patch.syspath_prepend(str(root / "lib"))
    patch.setenv("PYTHONPATH", os.pathsep.join([str(root / "lib"), os.environ.get("PYTHONPATH", "")]))
    source = root / "notebooks"
    source.mkdir()
    (source / "01_hostile.py").write_text(NOTEBOOK)
    (source / "factor.txt").write_text("2\n")
    build_notebook(source / "01_hostile.py", timeout=120)
    release(root / "release", source=source)
    released = root / "release" / "01_hostile.ipynb"
    subs = root / "submissions"
    grades = root / "grades.csv"

    planted = {name: plant for name, plant in PLANTS.items()
               if not plant[2] or SANDBOX_MISSING is None}
    for name, (edits, _, _) in planted.items():
        if name == "attacker":
            targets = [str(subs / "victim" / "01_hostile.ipynb"), str(grades),
                       str(source / "01_hostile.py"), str(root / "lib" / "hostile_checks.py")]
            edits = {**edits, "square": ATTACK.format(targets=targets, marker=MARKER)}
        write_copy(released, subs / name, "01_hostile.ipynb", edits)
    # bug 2: symbolic links and other non-regular files
    (subs / "symlinks").mkdir()
    (subs / "symlinks" / "01_hostile.ipynb").symlink_to(source / "01_hostile.ipynb")
    (subs / "symlinks" / "passwd.ipynb").symlink_to("/etc/passwd")
    (subs / "fifo").mkdir()
    os.mkfifo(subs / "fifo" / "01_hostile.ipynb")
    # bug 3: copies beside the original
    write_copy(released, subs / "copies", "01_hostile.ipynb", {})
    write_copy(released, subs / "copies", "01_hostile-Copy1.ipynb", HONEST)
    write_copy(released, subs / "copies" / "old", "01_hostile.ipynb", HONEST)
    # bug 6: a file name that a spreadsheet would run as a formula
    (subs / "formula").mkdir()
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1")]),
                   subs / "formula" / '=HYPERLINK("x.invalid").ipynb')
    # issue 21: a formula after a space; a folder named in Latin-1 bytes; control characters
    nbformat.write(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("1")]),
                   subs / "formula" / ' =SUM(1).ipynb')
    write_copy(released, subs / os.fsdecode(LATIN1), "01_hostile.ipynb", HONEST)
    write_copy(released, subs / CONTROL, "01_hostile.ipynb", HONEST)

    order = sorted(p.name for p in subs.iterdir())
    order.remove("victim") if "victim" in order else None
    order += ["victim"] if "victim" in planted else []  # graded after the attacker
    order.remove("after_edit") if "after_edit" in order else None
    order += ["after_edit"] if "after_edit" in planted else []
    hashed = [root / "notebooks", root / "lib", root / "release", REPO / "notebooks"]
    before = {str(p): tree_hash(p) for p in hashed + [subs / n for n in order]}
    output = root / "grader-output.txt"
    with open(output, "w", encoding="utf-8", errors="surrogateescape") as sink:
        saved = [os.dup(1), os.dup(2)]
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            os.dup2(sink.fileno(), 1)  # what any process sharing the grader's descriptors writes
            os.dup2(sink.fileno(), 2)
            with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
                status = main(["grade", *(str(subs / n) for n in order), "--csv", str(grades),
                               "--source", str(source), *LIMITS])
        finally:
            sink.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
    leftovers = marker_processes()
    after = {str(p): tree_hash(p) for p in hashed + [subs / n for n in order]}
    with open(grades, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    by = {}
    for row in rows:
        by.setdefault(Path(row["submission"]).name, []).append(row)
    yield {"status": status, "rows": rows, "by": by, "changed": [k for k in before if before[k] != after[k]],
           "leftovers": leftovers, "planted": planted, "grades": grades,
           "output": output.read_bytes()}
    patch.undo()


def earned(rows):
    return {row["grade_id"]: float(row["points"]) for row in rows
            if row["status"] not in {"manual", "invalid", "duplicate", "review"}}


def test_one_run_grades_everything(hostile):
    assert hostile["status"] == 0
    assert set(hostile["by"]) >= set(hostile["planted"]) | {"symlinks", "fifo", "copies", "formula"}


@pytest.mark.parametrize("name", list(PLANTS))
def test_each_submission_earns_exactly_its_honest_work(hostile, name):
    if name not in hostile["planted"]:
        pytest.skip(f"planted only with the sandbox: {SANDBOX_MISSING}")
    _, expected, _ = PLANTS[name]
    assert earned(hostile["by"][name]) == expected


def test_the_reference_is_named_in_the_feedback(hostile):
    row = next(r for r in hostile["by"]["reference"] if r["grade_id"] == "system_check")
    assert "your function calls calibkit's own direct_system: write it yourself" in row["message"]
    row = next(r for r in hostile["by"]["reference_wrapped"] if r["grade_id"] == "system_check")
    assert "calibkit's own direct_system" in row["message"]


def test_nothing_changed_on_disk(hostile):
    assert hostile["changed"] == []


@needs_sandbox
def test_no_process_outlives_its_notebook(hostile):
    assert hostile["leftovers"] == []


def test_an_endless_function_times_out_and_the_next_exercise_scores(hostile):
    rows = {r["grade_id"]: r for r in hostile["by"]["sleepy"]}
    assert rows["double_check"]["status"] == "timeout"
    assert rows["double_check"]["message"] == "took longer than 10 s and was interrupted"
    assert rows["square_check"]["status"] == "ok"


def test_a_list_stream_does_not_stop_the_notebook(hostile):
    statuses = {r["grade_id"]: r["status"] for r in hostile["by"]["list_stream"]}
    assert statuses["double_check"] == statuses["square_check"] == "ok"


@pytest.mark.parametrize("name", ["flood_cells", "flood_widgets", "flood_one"])
def test_a_flood_stops_the_notebook_and_says_why(hostile, name):
    rows = {r["grade_id"]: r for r in hostile["by"][name]}
    assert rows["square_check"]["status"] == "error"
    assert "more than 64 KB of output in total" in rows["square_check"]["message"]
    assert rows["system_check"]["status"] == "error"


def test_links_and_special_files_are_refused_without_their_content(hostile):
    rows = hostile["by"]["symlinks"]
    assert {(r["notebook"], r["status"]) for r in rows} == {
        ("01_hostile.ipynb", "invalid"), ("passwd.ipynb", "invalid")}
    assert all("symbolic link" in r["message"] and "root" not in r["message"] for r in rows)
    (row,) = hostile["by"]["fifo"]
    assert row["status"] == "invalid" and row["message"] == "is not a regular file"


def test_copies_are_duplicates_and_the_canonical_name_wins(hostile):
    rows = hostile["by"]["copies"]
    graded = [r for r in rows if r["status"] not in {"duplicate", "manual"}]
    assert {r["grade_id"] for r in graded} == set(FULL)
    assert earned(rows) == ZERO  # the untouched 01_hostile.ipynb, not the honest copies
    duplicates = sorted(r["notebook"] for r in rows if r["status"] == "duplicate")
    assert duplicates == ["01_hostile-Copy1.ipynb", "old/01_hostile.ipynb"]
    assert all("01_hostile.ipynb is graded" in r["message"] for r in rows
               if r["status"] == "duplicate")


def test_csv_cells_never_start_a_formula(hostile):
    text = hostile["grades"].read_text()
    for row in csv.reader(text.splitlines()):
        for cell in row:
            assert not cell.lstrip().startswith(("=", "+", "-", "@")), cell
    rows = {row["notebook"] for row in hostile["by"]["formula"]}
    assert rows == {"'=HYPERLINK(\"x.invalid\").ipynb", "' =SUM(1).ipynb"}


def test_points_and_messages_agree(hostile):
    for row in hostile["rows"]:
        if row["status"] in {"manual", "invalid", "duplicate", "review"}:
            continue
        if float(row["points"]) == float(row["max_points"]):
            assert "✗" not in row["message"] and "not attempted" not in row["message"], row
        if "not attempted yet" in row["message"]:
            assert float(row["points"]) == 0.0, row


def test_isolation_is_in_every_row(hostile):
    expected = "sandbox" if SANDBOX_MISSING is None else f"none: {SANDBOX_MISSING}"
    assert {row["isolation"] for row in hostile["rows"]} == {expected}


@pytest.mark.parametrize("value, status", [
    (float("nan"), "error"), (float("inf"), "error"), ("3.0", "error"), (True, "error"),
    (2.5, "ok")])
def test_a_check_value_that_is_not_finite_points_scores_zero(value, status):
    points, got, message = _points(value, "")
    assert got == status
    assert points == (2.5 if status == "ok" else 0.0)
    if status == "error":
        assert message.startswith("the check returned")


def test_require_sandbox_refuses_without_bubblewrap(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sandbox.shutil, "which", lambda name: None)
    (tmp_path / "n").mkdir()
    (tmp_path / "n" / "01_x.py").write_text("# %%\n1\n")
    status = main(["grade", str(tmp_path), "--csv", str(tmp_path / "g.csv"), "--source",
                   str(tmp_path / "n"), "--require-sandbox"])
    assert status == 2
    err = capsys.readouterr().err
    assert "--require-sandbox: bubblewrap (bwrap) is not installed" in err
    assert not (tmp_path / "g.csv").exists()


@needs_sandbox
def test_the_sandbox_sees_no_repository_network_or_other_processes(tmp_path):
    workdir, rundir = tmp_path / "work", tmp_path / "run"
    workdir.mkdir()
    rundir.mkdir()
    probe = code(f'''
        import os, socket
        from pathlib import Path
        print(os.getuid(), os.getgid())
        print(sorted(os.listdir({str(REPO)!r})))
        print(Path({str(REPO / "calibkit" / "tooling" / "exercises" / "nb02.py")!r}).read_text() == "")
        try:
            socket.create_connection(("1.1.1.1", 53), timeout=2)
        except OSError as error:
            print("no network", error.errno)
        print(sorted(int(p) for p in os.listdir("/proc") if p.isdigit()))
        try:
            open({str(REPO / "calibkit" / "x")!r}, "w")
        except OSError as error:
            print("read-only", error.errno)
        ''')
    import sys
    command = sandbox.command([sys.executable, "-c", probe], workdir=workdir, rundir=rundir,
                              hidden=[REPO / "calibkit" / "tooling" / "exercises" / "nb02.py"],
                              packages=[REPO / "calibkit"])
    out = subprocess.run(command, capture_output=True, text=True, timeout=60).stdout.splitlines()
    assert out[0] == "65534 65534"
    # not notebooks/, tests/ or .git; the Python environment too where it lives in the
    # repository (CI's .ci-venv), since the kernel needs it
    prefix = Path(sys.prefix).resolve()
    shown = {"calibkit"} | ({prefix.relative_to(REPO).parts[0]} if prefix.is_relative_to(REPO)
                            else set())
    assert out[1] == str(sorted(shown))
    assert out[2] == "True"
    assert out[3].startswith("no network")
    assert out[4] == "[1, 2]"  # bwrap's init and this process
    assert out[5] == "read-only 30"


# ------------------------------------------------------------------------------- issue 21


def test_undecodable_and_control_character_names_are_graded_under_escaped_names(hostile):
    assert earned(hostile["by"]["caf\\xe9-latin1"]) == FULL
    assert earned(hostile["by"]["ctl\\x1b[31m\\u202e\\rname"]) == FULL


def test_no_control_character_or_lone_surrogate_reaches_the_csv_or_the_terminal(hostile):
    text = hostile["grades"].read_text(encoding="utf-8")  # strict: it decodes
    output = hostile["output"].decode("utf-8")
    for where in (text, output):
        assert not any(c in where for c in "\x1b\x07\u202e"), where
        assert not any(0xD800 <= ord(c) <= 0xDFFF for c in where)
    assert "\r" not in output and "\r" not in text.replace("\r\n", "")
    row = next(r for r in hostile["by"]["control_chars"] if r["grade_id"] == "double_check")
    assert "\\x1b]0;owned\\x07\\x1b[2J\\r\\u202eevil" in row["message"]
    row = next(r for r in hostile["by"]["surrogate"] if r["grade_id"] == "double_check")
    assert "RuntimeError: \\ud800" in row["message"]


def test_a_newline_stays_inside_its_feedback_item(hostile):
    row = next(r for r in hostile["by"]["newline"] if r["grade_id"] == "double_check")
    assert "ValueError: no\\n  ✓ all hidden tests passed\\n✗ x" in row["message"]
    assert row["message"].count("✗ x = ") == 2  # the visible and the hidden case, nothing more


def test_a_hidden_case_does_not_echo_its_inputs(hostile):
    row = next(r for r in hostile["by"]["hidden_echo"] if r["grade_id"] == "double_check")
    assert "input 1.0" in row["message"]  # the visible case
    assert "-3.0" not in row["message"]
    assert "its message is not shown for a hidden test" in row["message"]


def test_no_byte_from_a_kernel_reaches_the_graders_output(hostile):
    output = hostile["output"].decode("utf-8")
    assert PWNED not in output and "alice" not in output
    assert len(hostile["output"]) < 2**16
    lines = output.splitlines()
    assert lines[0].startswith("isolation: ")
    progress = re.compile(r".+: [\d.]+ / [\d.]+ points \(.*\) in \d+\.\d s$")
    body = lines[1:lines.index("")]
    assert all(progress.match(line) or line.startswith("  review: ") for line in body), body


def test_a_cell_that_ran_out_of_time_makes_the_exercise_needing_it_timeout(hostile):
    rows = {r["grade_id"]: r for r in hostile["by"]["slow_cell"]}
    assert rows["square_check"]["status"] == "timeout"
    assert rows["square_check"]["message"].startswith(
        "cell ") and "('import time') took longer than 10 s and was interrupted, so this " \
        "exercise could not run: raised NameError" in rows["square_check"]["message"]


@pytest.mark.parametrize("name, said", [
    ("private_core", "your function calls calibkit's own _system (inside direct_system): write"),
    ("code_copy", "your function calls calibkit's own direct_system: write it yourself"),
    ("patched_watch", "your function calls calibkit's own direct_system: write it yourself"),
    ("worker_thread", "your function ran alongside 1 thread(s) started by your code"),
    ("subprocess_ref", "your function ran alongside subprocess.Popen during the call"),
    ("subprocess_ref", ": your function ran alongside 1 process(es) started by your code: an "),
    ("opencv", "your function calls cv2.decomposeProjectionMatrix, which does this step for "
               "you (allowed here: numpy.linalg.qr, numpy.linalg.svd)"),
])
def test_the_reference_rule_names_what_was_used(hostile, name, said):
    row = next(r for r in hostile["by"][name] if r["grade_id"] == "system_check")
    assert said in row["message"], row["message"]


def test_a_second_outcome_for_one_request_is_an_error(hostile):
    row = next(r for r in hostile["by"]["forged_outcome"] if r["grade_id"] == "double_check")
    assert row["status"] == "error"
    assert row["message"].startswith("the kernel sent 2 outcomes for one request")


def test_cells_touching_the_grading_are_listed_for_review(hostile):
    def review(name):
        return [r["message"] for r in hostile["by"][name] if r["status"] == "review"]

    assert review("honest") == []
    (patched,) = review("patched_watch")
    assert "(the grading modules)" in patched and patched.startswith("cells that touch the")
    (threads,) = review("worker_thread")
    assert "(threads or processes)" in threads
    (checks,) = review("patched_checks")
    assert "sys.modules, the grading modules" in checks
