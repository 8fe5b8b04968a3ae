"""Speed of rendering the cube and of finding its corners (not collected by pytest).

Run: ``python tests/benchmarks/bench_render.py [--repeat 7]``.  Prints medians (wall time and
process CPU time; on a busy machine the CPU time is the fairer number) of

- ``render_target`` of the chapter camera's 512 x 512 image (8 x 8 supersampling), clean and with
  1 px of blur and noise 2; budget 1 s ("well under a second");
- ``detect_corners`` + ``refine_corners`` of all candidates on that image;
- ``corner_error_experiment`` (degrade + refine + calibrate), the pure function behind notebook
  09's widget, and the widget's whole redraw (that function plus its figure drawn to a PNG with
  matplotlib's Agg backend, as the inline backend does); budget 0.2 s.
"""

from __future__ import annotations

import argparse
import io
import statistics
import time

import calibkit as ck
from calibkit.beyond.features import corner_error_experiment, detect_corners, refine_corners
from calibkit.beyond.render import render_target


def median_times(fn, repeat):
    """Median wall and CPU time of ``fn()`` in seconds over ``repeat`` calls (after one warm-up)."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def widget_redraw(image, camera, cube):
    """Notebook 09's widget callback, drawn to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = corner_error_experiment(image, camera, cube.points, 1.5, 5.0, seed=1)
    fig = ck.plotting.plot_corner_errors(run)
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    ck.plotting.use_style()
    camera, cube = ck.chapter_camera(), ck.calibration_cube()
    clean = render_target(camera, cube)
    noisy = render_target(camera, cube, blur=1.0, noise=2.0, seed=1)
    cases = [
        ("render_target 512 x 512, clean", 1.0, lambda: render_target(camera, cube)),
        ("render_target 512 x 512, blur 1, noise 2", 1.0,
         lambda: render_target(camera, cube, blur=1.0, noise=2.0, seed=1)),
        ("detect_corners + refine_corners, clean", None,
         lambda: refine_corners(clean, detect_corners(clean))),
        ("detect_corners + refine_corners, noisy", None,
         lambda: refine_corners(noisy, detect_corners(noisy))),
        ("corner_error_experiment (widget's function)", None,
         lambda: corner_error_experiment(clean, camera, cube.points, 1.5, 5.0, seed=1)),
        ("widget redraw: function + figure to PNG", 0.2,
         lambda: widget_redraw(clean, camera, cube)),
    ]
    print(f"{'case':<46}{'wall':>10}{'cpu':>10}{'budget':>9}")
    for name, budget, fn in cases:
        wall, cpu = median_times(fn, args.repeat)
        limit = f"{budget:>7.2f} s" if budget else f"{'':>9}"
        print(f"{name:<46}{wall:>8.3f} s{cpu:>8.3f} s{limit}")


if __name__ == "__main__":
    main()
