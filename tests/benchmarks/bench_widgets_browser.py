"""Widget redraw time end to end, in JupyterLab in headless Chromium (not collected by pytest).

Run: ``python tests/benchmarks/bench_widgets_browser.py [--presses 7] [NN ...]``.  Needs
Chromium and Playwright, which the course itself does not: ``apt-get install chromium`` and
``pip install playwright`` (the browser at ``/usr/bin/chromium`` is used, nothing is
downloaded).

Each notebook with a widget is copied to a temporary folder with one cell put in front that
logs how long the kernel spends on every widget update.  A JupyterLab server is started on that
folder; the notebook is opened, run ("Run All Cells"), scrolled to its first widget, and the
first slider of that widget is moved with the arrow keys, ``--presses`` times.  The redraw time
is taken in the page: from the keydown event to the decoded new image in the widget's output
area (a MutationObserver and ``img.decode()``).  Prints the medians of the redraw and of the
kernel's share, against the 0.2 s budget.  The page (with the moved widget) is saved as
``<out>/<notebook>.png`` when ``--out`` is given.

On a 2-core machine the browser is not a bystander: headless Chromium renders in software, on
the same two cores as the kernel.  The kernel's callback (run in a kernel subshell thread by
JupyterLab 4) takes 1.3-2 times as long as in ``bench_widgets.py``; a kernel driven without a
browser (``jupyter_client``) already took 1.0-1.6 times as long, from run to run, on this
virtual machine.  Compare runs, not single presses: the first press after "Run All" is often the
slowest (cold caches, and a frame that a :class:`calibkit.tooling.plotting.LiveFigure` has not drawn
yet).
"""

from __future__ import annotations

import argparse
import json
import secrets
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import nbformat

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
WIDGET_NOTEBOOKS = ("00", "01", "02", "03", "04", "05", "06", "09")

KERNEL_LOG_CELL = """\
import time as _time
import ipywidgets as _widgets
_update = _widgets.interactive.update
def _logged_update(self, *args):
    start = _time.perf_counter()
    _update(self, *args)
    with open({log!r}, "a") as log:
        log.write(f"{{_time.perf_counter() - start:.4f}}\\n")
_widgets.interactive.update = _logged_update"""

WATCH_WIDGET = """(index) => {
  const box = document.querySelectorAll('.widget-interact')[index];
  const out = box.querySelector('.widget-output');
  window.__redraw = null; window.__keydown = null;
  if (!window.__keyHook) {
    document.addEventListener('keydown', () => {
      window.__keydown = performance.now(); window.__redraw = null; }, true);
    window.__keyHook = true;
  }
  new MutationObserver(async (mutations) => {
    for (const m of mutations) for (const node of m.addedNodes) {
      const img = node.tagName === 'IMG' ? node
        : (node.querySelector ? node.querySelector('img') : null);
      if (img && window.__keydown !== null && window.__redraw === null) {
        try { await img.decode(); } catch (e) {}
        window.__redraw = (performance.now() - window.__keydown) / 1000;
      }
    }
  }).observe(out, {childList: true, subtree: true});
}"""

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


def start_lab(root, work):
    """A JupyterLab server on ``root``; returns (process, base URL, token)."""
    token = secrets.token_hex(8)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    lab = subprocess.Popen(
        [sys.executable, "-m", "jupyter", "lab", "--no-browser", f"--port={port}",
         "--ip=127.0.0.1", f"--ServerApp.token={token}", f"--ServerApp.root_dir={root}",
         "--allow-root", f"--LabApp.workspaces_dir={work}/workspaces"],
        stdout=open(work / "lab.log", "w"), stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    for _ in range(120):
        try:
            urllib.request.urlopen(f"{url}/api/status?token={token}")
            return lab, url, token
        except OSError:
            time.sleep(0.5)
    lab.terminate()
    raise RuntimeError(f"JupyterLab did not start; see {work / 'lab.log'}")


def measure(browser, url, token, name, presses, shot):
    """Open, run and time one notebook; returns the redraw times in seconds."""
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    try:
        page.goto(f"{url}/lab/workspaces/{Path(name).stem}/tree/{name}?reset&token={token}")
        idle = ".jp-Notebook-ExecutionIndicator[data-status='idle']"
        page.wait_for_selector(idle, timeout=120_000)
        time.sleep(2)                                       # let the kernel settle
        page.click(".jp-Notebook")
        page.keyboard.press("Escape")
        page.keyboard.press("Control+Shift+C")             # the command palette
        page.keyboard.type("Run All Cells")
        page.keyboard.press("Enter")
        time.sleep(3)
        page.wait_for_selector(idle, timeout=300_000)
        box = page.locator(".widget-interact").first
        box.wait_for(timeout=60_000)
        box.scroll_into_view_if_needed()
        time.sleep(2)
        page.evaluate(WATCH_WIDGET, 0)
        handle = box.locator(".noUi-handle").first
        times = []
        for k in range(presses):
            handle.focus()
            page.keyboard.press("ArrowRight" if k % 2 == 0 else "ArrowLeft")
            # no polling while the widget redraws: every call into the page costs the browser
            # time, and on a 2-core machine that slows the kernel (polling every 20 ms, as
            # browser_check.py does, adds about 0.05 s to the redraw it measures)
            deadline = time.time() + 10
            time.sleep(1.0)
            while (redraw := page.evaluate("window.__redraw")) is None and time.time() < deadline:
                time.sleep(0.5)
            if redraw is not None:
                times.append(redraw)
            time.sleep(0.5)
        if shot:
            page.screenshot(path=str(shot))
        errors = page.locator(".jp-OutputArea-output"
                              "[data-mime-type='application/vnd.jupyter.stderr']").count()
        return times, errors
    finally:
        page.close()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presses", type=int, default=7)
    parser.add_argument("--out", type=Path, help="folder for screenshots")
    parser.add_argument("notebooks", nargs="*", default=list(WIDGET_NOTEBOOKS),
                        help="notebook prefixes, e.g. 03 06 (default: all with a widget)")
    args = parser.parse_args(argv)
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sys.exit("needs Playwright: pip install playwright (and apt-get install chromium)")
    if not Path("/usr/bin/chromium").exists():
        sys.exit("needs Chromium at /usr/bin/chromium: apt-get install chromium")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="calibkit-widgets-"))
    try:
        for prefix in args.notebooks:
            source = next(NOTEBOOKS.glob(f"{prefix}_*.ipynb"))
            nb = nbformat.read(source, as_version=4)
            log = work / f"{source.stem}.kernel.txt"
            nb.cells.insert(0, nbformat.v4.new_code_cell(KERNEL_LOG_CELL.format(log=str(log))))
            nbformat.write(nb, work / source.name)
        lab, url, token = start_lab(work, work)
        print(f"{'notebook':<28}{'redraw':>9}{'kernel':>9}{'budget':>9}  all redraws (s)")
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path="/usr/bin/chromium",
                                            args=CHROMIUM_ARGS)
                for prefix in args.notebooks:
                    name = next(NOTEBOOKS.glob(f"{prefix}_*.ipynb")).name
                    shot = args.out / f"{Path(name).stem}.png" if args.out else None
                    times, errors = measure(browser, url, token, name, args.presses, shot)
                    log = work / f"{Path(name).stem}.kernel.txt"
                    kernel = [float(v) for v in log.read_text().split()] if log.exists() else []
                    kernel = kernel[-len(times):] if times else []
                    med = f"{statistics.median(times):>7.3f} s" if times else f"{'-':>9}"
                    kmed = f"{statistics.median(kernel):>7.3f} s" if kernel else f"{'-':>9}"
                    note = f"  {errors} error outputs" if errors else ""
                    print(f"{Path(name).stem:<28}{med}{kmed}{'0.20 s':>9}  "
                          f"{json.dumps([round(t, 3) for t in times])}{note}", flush=True)
                browser.close()
        finally:
            lab.terminate()
            lab.wait(10)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
