"""Redraw time of every notebook widget in an IPython shell (not collected by pytest).

Run: ``python tests/benchmarks/bench_widgets.py [--moves 9] [NN ...]``.  Each notebook with a
widget (00-06, 09) is run cell by cell in an IPython shell with the inline backend, as a kernel
runs it, except that ``widgets.interact`` is not called; then its widget callback is called
once per slider move, with a new value each time (repeated values would find matplotlib's text
caches warm, and a :class:`calibkit.tooling.plotting.LiveFigure` its frame), and the PNG goes
through
IPython's display machinery.  Prints the median wall and CPU time per move against the 0.2 s
budget, and how many of the moves drew the figure's frame anew.

In JupyterLab the kernel and the browser add to these numbers (1.3-2 times on this 2-core
machine): ``bench_widgets_browser.py`` measures the whole round trip.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import statistics
import sys
import time
from pathlib import Path

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"

#: notebook prefix -> (widget callback, keyword arguments of slider move k = 1, 2, ...)
MOVES = {
    "00": ("pose_widget", lambda k: {"tilt": 30.0 + k}),
    "01": ("spectrum_widget", lambda k: {"log10_eps": -6.0 + 0.5 * k}),
    "02": ("spectrum_widget", lambda k: {"noise": 0.5 + 0.1 * k}),
    "03": ("show_center_shift", lambda k: {"dx": 20.0 + k}),
    "04": ("show_tilt", lambda k: {"tilt": 2.0 + 0.5 * k}),
    "05": ("show_condition",
           lambda k: {"unit": ["cm", "dm", "m", "km", "µm", "mm"][(k - 1) % 6]}),
    "06": ("show_study", lambda k: {"pixel_noise": 0.5 + 0.1 * k}),
    "09": ("show_corner_error", lambda k: {"blur": 1.5 + 0.1 * k}),
}


def shell():
    """An IPython shell with the inline backend, as in a kernel (no event loop needed)."""
    from IPython.core.interactiveshell import InteractiveShell

    InteractiveShell.enable_gui = lambda self, gui=None: None
    ip = InteractiveShell.instance()
    ip.run_line_magic("matplotlib", "inline")
    return ip


def load(ip, path):
    """Run a notebook's code cells in ``ip``'s namespace, without calling ``interact``."""
    import jupytext
    import matplotlib.pyplot as plt

    os.chdir(path.parent)
    for cell in jupytext.read(path).cells:
        if cell.cell_type != "code":
            continue
        source = "\n".join(line for line in cell.source.splitlines()
                           if not line.startswith("%"))
        # ipywidgets' interact and calibkit's (ck.widgets.interact) alike
        source = re.sub(r"\b(?:ck\.)?widgets\.interact\(", "(lambda *args, **kwargs: None)(",
                        source)
        with contextlib.redirect_stdout(io.StringIO()):
            try:
                exec(compile(source, str(path), "exec"), ip.user_ns)
            except NotImplementedError:       # an exercise left for the student
                pass
        plt.close("all")


def time_moves(ip, name, moves):
    """Median wall and CPU seconds per slider move, and the frames drawn during the moves."""
    from calibkit.tooling.plotting import LiveFigure

    callback, values = MOVES[name]
    fn = ip.user_ns[callback]
    live = [v for v in ip.user_ns.values() if isinstance(v, LiveFigure)]
    wall, cpu = [], []
    with contextlib.redirect_stdout(io.StringIO()):
        fn(**values(moves + 1))                       # warm-up, a value not timed
        before = sum(f.frames_drawn for f in live)
        for k in range(1, moves + 1):
            w0, c0 = time.perf_counter(), time.process_time()
            fn(**values(k))
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
    frames = sum(f.frames_drawn for f in live) - before
    return statistics.median(wall), statistics.median(cpu), frames


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=9)
    parser.add_argument("notebooks", nargs="*", default=sorted(MOVES),
                        help="notebook prefixes, e.g. 03 06 (default: all with a widget)")
    args = parser.parse_args(argv)
    ip = shell()
    print(f"{'notebook':<28}{'wall':>9}{'cpu':>9}{'budget':>9}{'new frames':>12}")
    for name in args.notebooks:
        path = next(NOTEBOOKS.glob(f"{name}_*.py"))
        load(ip, path)
        wall, cpu, frames = time_moves(ip, name, args.moves)
        print(f"{path.stem:<28}{wall:>7.3f} s{cpu:>7.3f} s{'0.20 s':>9}{frames:>7} / {args.moves}",
              flush=True)


if __name__ == "__main__":
    sys.exit(main())
