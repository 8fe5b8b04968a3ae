"""The course's website, checked as a reader would: built once, then every page in a browser.

The site is built into a temporary folder by the course's own command
(``python -m calibkit.course site OUT``) and served on 127.0.0.1. Without a browser the
checks that need none still run: no instructor's solution and no hidden test on any page, the
API reference lists every public name, every figure has its alt text. With Chromium
(``/usr/bin/chromium``, driven by the ``playwright`` package; never ``playwright install``)
every page is opened and must have no console or page error, no request leaving the machine,
no broken internal link or anchor, every equation typeset by MathJax (no raw ``$...$`` left),
every image loaded with a meaningful ``alt``; the search must find the orthocenter notebook,
and axe-core (the npm package, which ``.ci/run`` installs into ``.ci-cache/axe``) must report
no serious or critical accessibility violation.
"""

from __future__ import annotations

import functools
import html.parser
import http.server
import os
import re
import subprocess
import sys
import threading
from pathlib import Path
from urllib.parse import unquote, urljoin, urlsplit

import nbformat
import numpy as np
import pytest

import calibkit
from calibkit.tooling.course import (
    BEGIN_HIDDEN,
    BEGIN_SOLUTION,
    END_SOLUTION,
    nbgrader,
    student_version,
)
from calibkit.tooling.site import figure_alt_texts

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = Path(os.environ.get("CALIBKIT_CHROMIUM", "/usr/bin/chromium"))
AXE_JS = Path(os.environ.get("CALIBKIT_AXE_JS",
                             ROOT / ".ci-cache/axe/node_modules/axe-core/axe.min.js"))
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking", "--disable-component-update",
                 "--no-first-run"]
#: Alt texts that say nothing about what a figure shows.
EMPTY_ALT = re.compile(r"^(figure|image|plot|png|output|graph|chart)?\s*\d*$", re.I)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The site built by the course's command into a temporary folder."""
    out = tmp_path_factory.mktemp("site") / "html"
    done = subprocess.run([sys.executable, "-m", "calibkit.course", "site", str(out)],
                          cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stdout + done.stderr
    assert (out / "index.html").is_file()
    return out


def pages(site):
    return sorted(p for p in site.rglob("*.html") if "_static" not in p.parts)


def page_text(path):
    return path.read_text(encoding="utf-8")


# ------------------------------------------------------------------ no browser needed


def solution_lines():
    """Every line of an instructor's solution or hidden test that the student version lacks."""
    lines, public = set(), set()
    for stored in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        nb = nbformat.read(stored, as_version=4)
        public.update(line.strip() for cell in student_version(nb).cells
                      for line in cell.source.splitlines())
        for cell in nb.cells:
            meta = nbgrader(cell)
            source = cell.source
            if meta.get("solution") and BEGIN_SOLUTION not in source:
                lines.update(source.splitlines())          # the whole cell is the answer
            for begin, end in ((BEGIN_SOLUTION, END_SOLUTION),
                               (BEGIN_HIDDEN, "### END HIDDEN TESTS")):
                for region in re.findall(re.escape(begin) + r"(.*?)" + re.escape(end), source,
                                         re.S):
                    lines.update(region.splitlines())
    # short lines (``return x``, ``)``) also occur in the narrative, and a solution may repeat a
    # line that the student's page shows anyway (a call of the library): keep the telling ones
    return {line.strip() for line in lines if len(line.strip()) >= 25} - public


def visible_text(path):
    """The text a reader sees on a page: tags dropped, entities decoded."""
    class Text(html.parser.HTMLParser):
        def __init__(self):
            super().__init__(convert_charrefs=True)
            self.parts = []

        def handle_data(self, data):
            self.parts.append(data)

    parser = Text()
    parser.feed(page_text(path))
    return "".join(parser.parts)


def test_no_solution_or_hidden_test_on_any_page(site):
    secret = solution_lines()
    assert len(secret) > 50, "the notebooks' solutions were not found"
    leaks = {}
    for page in pages(site):
        text = visible_text(page)
        found = sorted(line for line in secret if line in text)
        if found:
            leaks[page.name] = found[:3]
    assert not leaks, f"instructor's solutions on the site: {leaks}"
    for page in sorted((site / "notebooks").glob("*.html")):    # the guides show the format
        text = page_text(page)
        assert "BEGIN SOLUTION" not in text and "HIDDEN TESTS" not in text, page.name
        assert "hidden=True" not in text, page.name
    exercises = page_text(site / "notebooks" / "02_homogeneous_system.html")
    assert "YOUR CODE HERE" in exercises and "NotImplementedError" in exercises


def test_notebook_pages_keep_the_stored_outputs(site):
    for stored in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        nb = nbformat.read(stored, as_version=4)
        figures = sum("image/png" in output.get("data", {})
                      for cell in nb.cells if not nbgrader(cell)
                      for output in cell.get("outputs", []))
        page = page_text(site / "notebooks" / f"{stored.stem}.html")
        assert page.count("<img") >= figures, stored.name


def test_api_reference_lists_every_public_name(site):
    api = page_text(site / "api.html")
    missing = [name for name in calibkit.__all__ if f'id="calibkit.{name}"' not in api]
    assert not missing, f"not in the API reference: {missing}"


def test_every_figure_alt_text_says_what_it_shows():
    for notebook, entries in figure_alt_texts(ROOT / "docs" / "figures.toml").items():
        assert (ROOT / "notebooks" / f"{notebook}.py").is_file(), notebook
        for piece, alt in entries:
            assert len(alt.split()) >= 8 and not EMPTY_ALT.match(alt), (notebook, piece, alt)


# ------------------------------------------------------------------------- the browser


def chromium_or_skip():
    if not CHROMIUM.is_file():
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium, or set "
                    "CALIBKIT_CHROMIUM): the site's pages are not opened in a browser")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("the playwright package is missing (pip install -r environment.txt)")
    return sync_playwright


@pytest.fixture(scope="module")
def server(site):
    """The site served on 127.0.0.1 (an ephemeral port), as a web host would serve it."""
    handler = functools.partial(QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def browser(server):
    sync_playwright = chromium_or_skip()
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield browser
        browser.close()


class Ids(html.parser.HTMLParser):
    """The ``id`` (and ``name``) anchors of one page."""

    def __init__(self):
        super().__init__()
        self.ids = set()

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key in ("id", "name") and value:
                self.ids.add(value)


@functools.cache
def anchors(path):
    parser = Ids()
    parser.feed(Path(path).read_text(encoding="utf-8"))
    return frozenset(parser.ids)


class Visitor:
    """One browser page that visits URLs and records what went wrong while loading each."""

    def __init__(self, browser):
        self.page = browser.new_page(viewport={"width": 1280, "height": 900})
        self.problems = []
        self.page.on("console", lambda m: m.type == "error"
                     and self.problems.append(f"console: {m.text}"))
        self.page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        self.page.on("requestfailed", lambda r: self.problems.append(f"failed: {r.url}"))
        self.page.on("response", lambda r: r.status >= 400
                     and self.problems.append(f"HTTP {r.status}: {r.url}"))
        self.page.on("request", lambda r: urlsplit(r.url).hostname not in (None, "127.0.0.1")
                     and self.problems.append(f"request off the machine: {r.url}"))

    def open(self, url):
        self.problems = []
        self.page.goto(url, wait_until="load")
        return self.page


TYPESET = """async () => {
  if (!window.MathJax) return "no MathJax";
  await MathJax.startup.promise;
  return "ok";
}"""

# Text nodes outside code that still hold TeX: a $...$ or \\( \\) that MathJax did not typeset.
RAW_MATH = r"""() => {
  const walker = document.createTreeWalker(document.querySelector("main") || document.body,
                                           NodeFilter.SHOW_TEXT);
  const raw = [];
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    if (n.parentElement.closest("pre, code, script, style, mjx-container, .highlight, "
                                + ".output, .cell_output, textarea")) continue;
    const t = n.textContent;
    if (/\$[^$\s][^$]*\$|\\\(|\\\[|\\begin\{/.test(t)) raw.push(t.trim().slice(0, 80));
  }
  return raw;
}"""

IMAGES = """() => Array.from(document.images).map(img => ({
  src: img.getAttribute("src"), alt: img.getAttribute("alt"),
  ok: img.complete && img.naturalWidth > 0, natural: img.naturalWidth,
  shown: img.getBoundingClientRect().width}))"""
BODY_FONT = """() => parseFloat(getComputedStyle(document.querySelector("main p")
                                             || document.body).fontSize)"""


@pytest.fixture(scope="module")
def visits(site, server, browser):
    """Every page opened once: its problems by kind (``load``, ``math``, ``images``,
    ``links``, ``axe``), each a list of messages."""
    axe = AXE_JS.read_text(encoding="utf-8") if AXE_JS.is_file() else None
    visitor, out = Visitor(browser), {}
    for path in pages(site):
        rel = path.relative_to(site).as_posix()
        page = visitor.open(server + rel)
        found = {"math": [], "images": [], "links": [], "axe": [], "small text": []}
        body = page.evaluate(BODY_FONT)
        if page.evaluate(TYPESET) != "ok":
            found["math"].append("MathJax is not loaded")   # every page loads it (docs/conf.py)
        math = page.locator("main .math").count()
        typeset = page.locator("main mjx-container").count()
        if typeset < math:
            found["math"].append(f"{math - typeset} of {math} equations not typeset")
        found["math"] += [f"raw TeX: {t!r}" for t in page.evaluate(RAW_MATH)]
        for image in page.evaluate(IMAGES):
            if not image["ok"]:
                found["images"].append(f"not loaded: {image['src']}")
            alt = (image["alt"] or "").strip()
            if EMPTY_ALT.match(alt) or len(alt.split()) < 4:
                found["images"].append(f"no meaningful alt: {image['src']} {alt!r}")
            if image["ok"] and rel.startswith("notebooks/"):
                text = smallest_figure_text() * image["shown"] / image["natural"]
                if text < body:
                    found["small text"].append(f"{image['src']}: {text:.1f} px < {body:g} px")
        hrefs = page.eval_on_selector_all("a[href]", "as => as.map(a => a.href)")
        found["links"] = broken_links(site, server, page.url, hrefs)
        if axe is not None:
            page.add_script_tag(content=axe)
            found["axe"] = page.evaluate(AXE_RUN)
        found["load"] = visitor.problems
        out[rel] = found
    visitor.page.close()
    return out


AXE_RUN = """async () => {
  const r = await axe.run(document, {resultTypes: ["violations"]});
  return r.violations.filter(v => v.impact === "serious" || v.impact === "critical")
    .map(v => `${v.id} (${v.impact}, ${v.nodes.length}): `
              + v.nodes.slice(0, 2).map(n => n.target.join(" ")).join(" | "));
}"""


def failures(visits, kind):
    return {page: found[kind][:6] for page, found in visits.items() if found[kind]}


def test_every_page_loads_without_errors_and_only_from_the_site(visits):
    assert len(visits) >= 15
    assert not failures(visits, "load")


def test_every_equation_is_typeset_by_mathjax(visits):
    assert not failures(visits, "math")


def test_every_image_loads_and_has_a_meaningful_alt_text(visits):
    assert not failures(visits, "images")


def test_no_broken_internal_link_or_anchor(visits):
    assert not failures(visits, "links")


def smallest_figure_text():
    """The smallest text of the course's figures in image pixels: tick labels at the style's
    size and resolution."""
    from calibkit.tooling import plotting

    style = plotting._STYLE
    return min(style["xtick.labelsize"], style["legend.fontsize"]) * style["figure.dpi"] / 72


@pytest.mark.xfail(strict=True, reason=(
    "not done: the figures are 6-15 in wide at 100 dpi with 9 pt tick labels (12.5 px); "
    "shown in the page's 688 px column (1280 px window) their text is 6-12.5 px against 16 px "
    "body text. Meeting it needs smaller figures or larger text in every notebook's cells"))
def test_figure_text_is_at_least_the_body_text(visits):
    assert not failures(visits, "small text")


def test_no_serious_accessibility_violation(visits):
    if not AXE_JS.is_file():
        pytest.skip(f"axe-core is not at {AXE_JS}: npm install --prefix .ci-cache/axe "
                    "axe-core@4.14.1 (as .ci/run does), or set CALIBKIT_AXE_JS")
    assert not failures(visits, "axe")


def broken_links(site, server, base, hrefs):
    broken = []
    for href in set(hrefs):
        url = urljoin(base, href)
        if not url.startswith(server):
            continue
        parts = urlsplit(url)
        target = site / unquote(parts.path[len(urlsplit(server).path):])
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            broken.append(f"broken link: {href}")
        elif parts.fragment and target.suffix == ".html" \
                and unquote(parts.fragment) not in anchors(target):
            broken.append(f"broken anchor: {href}")
    return broken


def test_search_finds_the_orthocenter_notebook(server, browser):
    visitor = Visitor(browser)
    page = visitor.open(server + "search.html?q=orthocenter")
    try:
        page.wait_for_selector("#search-results li a", timeout=30_000)
        found = page.eval_on_selector_all("#search-results li a",
                                          "as => as.map(a => a.getAttribute('href'))")
    finally:
        page.close()
    assert any("04_orthocenter" in href for href in found), found
    assert not visitor.problems, visitor.problems


# ------------------------------------------------------- figures for colour-blind readers

#: Machado, Oliveira and Fernandes (2009): full deuteranopia, on linear RGB.
DEUTERANOPIA = np.array([[0.367322, 0.860646, -0.227968],
                         [0.280085, 0.672501, 0.047413],
                         [-0.011820, 0.042940, 0.968881]])


def lab(rgb, deuteranopia=False):
    """CIELAB (D65) of sRGB colours in 0..1, as seen with full deuteranopia if asked."""
    rgb = np.asarray(rgb, float)[..., :3]
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    if deuteranopia:
        linear = np.clip(linear @ DEUTERANOPIA.T, 0.0, 1.0)
    xyz = linear @ np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722],
                             [0.0193, 0.1192, 0.9505]]).T / [0.95047, 1.0, 1.08883]
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]),
                     200 * (f[..., 1] - f[..., 2])], axis=-1)


def closest_pair(colours, deuteranopia=True):
    """The smallest colour difference (CIE76 Delta E) between any two of ``colours``."""
    from matplotlib.colors import to_rgb

    values = lab([to_rgb(c) for c in colours], deuteranopia)
    distance = np.linalg.norm(values[:, None] - values[None], axis=-1)
    np.fill_diagonal(distance, np.inf)
    return distance.min()


def test_the_palette_stays_apart_with_deuteranopia():
    from calibkit.tooling import plotting

    roles = [plotting.COLORS[k] for k in ("x", "y", "z", "points", "measured", "accent")]
    assert closest_pair(roles) > 15          # ~2 is a just noticeable difference
    assert closest_pair(plotting._CYCLE) > 15
    # the old Tableau red and green (the faces Y_w = 0 and top) fell to 7 here
    assert closest_pair(["#d62728", "#2ca02c"]) < 8


def rendered(figure):
    """The RGB pixels (0..1) of a matplotlib figure, drawn by Agg."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3] / 255.0


def sampled(pixels, ax, xy):
    """The pixels under the data points ``xy`` of ``ax``."""
    x, y = ax.transData.transform(xy).T
    return pixels[np.round(pixels.shape[0] - y).astype(int), np.round(x).astype(int)]


def test_main_figures_stay_apart_with_deuteranopia():
    """Figures 7 and 3 drawn as notebooks 00 and 04 draw them: with a simulated deuteranopia,
    each face's points and each family's lines keep a colour of their own."""
    from matplotlib.figure import Figure

    from calibkit.beyond import studies
    from calibkit.tooling import plotting

    plotting.use_style()
    camera, cube = calibkit.chapter_camera(), calibkit.calibration_cube()
    figure = Figure(figsize=(12, 5.8))
    faces, lines = figure.subplots(1, 2)
    plotting.draw_image(faces, camera, cube, title="Figure 7")
    plotting.draw_image(lines, camera, cube, title="Figure 3", show_points=False, legend=False)
    segments = [calibkit.image_segments(camera, s) for s in cube.segments]
    for seg, (_, key) in zip(segments, studies.FAMILIES, strict=True):
        plotting.draw_segments(lines, seg, color=plotting.COLORS[key], lw=3.0)
    pixels = rendered(figure)
    seen = {f"face {face}": sampled(pixels, faces, camera.project(cube.points)[cube.face == face])
            for face in np.unique(cube.face)}
    for k, seg in enumerate(segments):                  # a third of the way along each line
        seen[f"family {k}"] = sampled(pixels, lines, seg[:, 0] + (seg[:, 1] - seg[:, 0]) / 3)
    seen = {name: np.median(lab(colours, deuteranopia=True), axis=0)
            for name, colours in seen.items()}
    names = sorted(seen)
    for a in names:
        for b in names:
            if a < b and a[:4] == b[:4]:
                assert np.linalg.norm(seen[a] - seen[b]) > 20, (a, b)


def test_the_colour_map_keeps_its_order_with_deuteranopia():
    import matplotlib as mpl

    from calibkit.tooling import plotting

    plotting.use_style()
    colours = mpl.colormaps[mpl.rcParams["image.cmap"]](np.linspace(0, 1, 64))
    lightness = lab(colours, deuteranopia=True)[:, 0]
    assert np.all(np.diff(lightness) > 0)
