"""The course as a static website: ``python -m calibkit.course site OUTDIR``.

The site is built by Sphinx with ``sphinx-book-theme`` and ``myst-nb`` from a staging folder
that this module fills:

* ``index.md``: the repository's ``README.md`` (the start page lives once, there), its links
  rewritten for the site (:func:`site_links`), and the site's table of contents;
  ``changelog.md``: ``CHANGELOG.md``;
* ``docs/*.md`` and ``docs/conf.py``: the instructor's and maintainer's guides and the Sphinx
  configuration;
* ``notebooks/NN_topic.ipynb``: each notebook as a student sees it (:func:`site_notebook`: the
  release's version of every cell, so no solution and no hidden test, with the instructor's
  stored outputs of the narrative cells; nothing is executed) and an ``alt`` text for every
  figure, from ``docs/figures.toml``;
* ``api.rst``: every public name of :mod:`calibkit`, by module, from the numpydoc docstrings.

Everything the pages load is served from the site itself (MathJax from the
``sphinx-mathjax-offline`` package, Sphinx's own search): the site works without a network.
"""

from __future__ import annotations

import copy
import importlib
import inspect
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import nbformat
from nbformat import NotebookNode

from .course import NOTEBOOKS, nbgrader, notebook_sources, student_version

__all__ = ["SiteError", "build_site", "figure_alt_texts", "site_notebook", "api_reference"]

DOCS = Path("docs")
WIDGET = "application/vnd.jupyter.widget-view+json"
#: What a page shows in place of a live widget (its state is not stored, nor could it run).
WIDGET_NOTE = ("[An interactive widget: its sliders run in Jupyter. Launch the course "
               "(see the start page) or run this notebook in your own copy to use it.]")
#: Image types that the site shows (matplotlib's PNG; the others are not produced).
IMAGE_TYPES = ("image/png", "image/jpeg", "image/svg+xml")


class SiteError(RuntimeError):
    """The site cannot be built: the message names the cause and the fix."""


# --------------------------------------------------------------------------- the notebooks


def figure_alt_texts(path: Path) -> dict[str, list[tuple[str, str]]]:
    """The figures' alt texts of ``docs/figures.toml``: notebook -> [(piece of source, alt)].

    Each ``[[figure]]`` table names a ``notebook`` (its stem), a ``cell`` (a piece of the figure
    cell's source, enough to tell it from the others) and the ``alt`` text (what the figure
    shows).
    """
    try:
        table = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise SiteError(f"cannot read the figures' alt texts {path}: {error}") from error
    out: dict[str, list[tuple[str, str]]] = {}
    for number, entry in enumerate(table.get("figure", []), 1):
        if not {"notebook", "cell", "alt"} <= set(entry):
            raise SiteError(f"{path}: figure entry {number} needs notebook, cell and alt")
        out.setdefault(entry["notebook"], []).append((entry["cell"], entry["alt"].strip()))
    return out


def _alt_text(name: str, cell: dict, alts: list[tuple[str, str]]) -> str:
    found = [alt for piece, alt in alts if piece in cell.source]
    if len(found) == 1:
        return found[0]
    first = cell.source.strip().splitlines()[0][:70] if cell.source.strip() else "(empty)"
    if not found:
        raise SiteError(
            f"{name}: the figure of the cell starting {first!r} has no alt text: add a "
            f"[[figure]] entry (notebook = {name!r}, cell = a piece of its source, alt = what "
            f"the figure shows) to docs/figures.toml")
    raise SiteError(f"{name}: {len(found)} alt texts of docs/figures.toml match the cell "
                    f"starting {first!r}: make their 'cell' pieces tell the figures apart")


def site_notebook(nb: NotebookNode, name: str, alts: list[tuple[str, str]]) -> NotebookNode:
    """The notebook as the site shows it: the student's cells, the instructor's narrative outputs.

    Every cell is the release's (:func:`calibkit.course.student_version`): solutions are stubs,
    written answers say ``YOUR ANSWER HERE``, hidden tests are gone. Cells that are not part of
    an exercise (neither a solution nor a grading cell) keep the instructor's stored outputs;
    exercise cells show none (their outputs come from the instructor's solution). A live
    widget's output is replaced by a note, every figure gets its alt text from ``alts``, and
    the ``$...$`` of HTML ``<details>`` blocks is marked for MathJax.

    Raises
    ------
    SiteError
        If a figure has no alt text, or more than one matches its cell.
    """
    student = student_version(nb)
    if len(student.cells) != len(nb.cells):
        raise SiteError(f"{name}: the student version has other cells than the notebook")
    for cell, original in zip(student.cells, nb.cells, strict=True):
        if cell.cell_type == "markdown":
            # MyST leaves HTML as it is, and myst-nb has MathJax skip a notebook's text outside
            # its maths: the self-check answers' $...$ are typeset in the browser
            cell.source = cell.source.replace("<details>", '<details class="tex2jax_process">')
        if cell.cell_type != "code" or nbgrader(original):        # an exercise's cell
            continue
        outputs = copy.deepcopy(original.get("outputs", []))
        for output in outputs:
            if WIDGET in output.get("data", {}):
                output["data"] = {"text/plain": WIDGET_NOTE}
        if any(kind in output.get("data", {}) for output in outputs for kind in IMAGE_TYPES):
            cell.metadata["mystnb"] = {"image": {"alt": _alt_text(name, original, alts)}}
        cell.outputs, cell.execution_count = outputs, original.get("execution_count")
    return student


# ------------------------------------------------------------------------- the API reference


def api_reference() -> str:
    """The API page (reStructuredText): every name of ``calibkit.__all__``, by module."""
    import calibkit

    by_module: dict[str, list[str]] = {}
    for name in calibkit.__all__:
        obj = getattr(calibkit, name)
        by_module.setdefault(getattr(obj, "__module__", "calibkit"), []).append(name)
    lines = ["API reference", "=============", "",
             "Every public name of :mod:`calibkit` (``import calibkit as ck``; ``ck.NAME``), "
             "grouped by the module that defines it, from its numpydoc docstring.", "",
             ".. module:: calibkit", ""]
    for module in sorted(by_module, key=_module_order):
        doc = inspect.getdoc(importlib.import_module(module)) or ""
        summary = doc.strip().split("\n\n")[0].replace("\n", " ")
        title = f"``{module}``"
        lines += [title, "-" * len(title), "", summary, ""]
        for name in sorted(by_module[module], key=str.lower):
            obj = getattr(calibkit, name)
            if inspect.isclass(obj):
                kind = "autoexception" if issubclass(obj, BaseException) else "autoclass"
                lines += [f".. {kind}:: calibkit.{name}", "   :members:", ""]
            else:
                lines += [f".. autofunction:: calibkit.{name}", ""]
    return "\n".join(lines)


def _module_order(module: str) -> tuple[int, str]:
    layers = ("calibkit.chapter", "calibkit.beyond", "calibkit.tooling")
    rank = next((k for k, layer in enumerate(layers) if module.startswith(layer)), len(layers))
    return rank, module


# ------------------------------------------------------------------------------ the build


#: Links between the repository's markdown files, as the site's pages are named.
SITE_LINKS = ((r"\]\((?:\.\./)?README\.md", "](index.md"),
              (r"\]\((?:\.\./)?CHANGELOG\.md", "](changelog.md"),
              (r"\]\(\.\./notebooks/", "](notebooks/"),
              (r"\]\(docs/", "]("))


def site_links(text: str) -> str:
    """A markdown page's links to other pages of the repository, as links between site pages."""
    for pattern, replacement in SITE_LINKS:
        text = re.sub(pattern, replacement, text)
    return text


def _start_page(readme: str, notebook_names: list[str]) -> str:
    """README.md as the site's start page: its links rewritten, the table of contents added."""
    page = site_links(readme)
    guides = re.findall(r"\]\(([a-z_-]+)\.md", page)
    toc = ["", "```{toctree}", ":hidden:", ":caption: Notebooks", ""]
    toc += [f"notebooks/{n}" for n in notebook_names]
    toc += ["```", "", "```{toctree}", ":hidden:", ":caption: Guides", ""]
    toc += [g for g in dict.fromkeys(guides) if g not in ("index", "changelog")]
    toc += ["api", "changelog", "```", ""]
    return page + "\n".join(toc)


def stage(root: Path, staging: Path) -> list[str]:
    """Fill ``staging`` with the site's sources from the repository at ``root``.

    Returns
    -------
    list of str
        The notebooks staged (their stems).
    """
    root, staging = Path(root), Path(staging)
    docs = root / DOCS
    if not (docs / "conf.py").is_file():
        raise SiteError(f"no {docs / 'conf.py'}: run the site command in the repository")
    shutil.copytree(docs, staging, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("_build", "__pycache__", ".*"))
    alts = figure_alt_texts(docs / "figures.toml")
    (staging / "notebooks").mkdir(exist_ok=True)
    names = []
    for source in notebook_sources(root / NOTEBOOKS):
        stored = source.with_suffix(".ipynb")
        if not stored.is_file():
            raise SiteError(f"{stored} is missing: run python -m calibkit.course build {source}")
        nb = nbformat.read(stored, as_version=4)
        page = site_notebook(nb, source.stem, alts.get(source.stem, []))
        nbformat.write(page, staging / "notebooks" / stored.name)
        names.append(source.stem)
    for page in staging.glob("*.md"):
        page.write_text(site_links(page.read_text(encoding="utf-8")), encoding="utf-8")
    readme = (root / "README.md").read_text(encoding="utf-8")
    (staging / "index.md").write_text(_start_page(readme, names), encoding="utf-8")
    changelog = (root / "CHANGELOG.md").read_text(encoding="utf-8")
    (staging / "changelog.md").write_text(site_links(changelog), encoding="utf-8")
    (staging / "api.rst").write_text(api_reference(), encoding="utf-8")
    return names


def build_site(outdir: Path, *, root: Path = Path("."), quiet: bool = True) -> float:
    """Build the site into ``outdir`` (``outdir/index.html``); return the seconds taken.

    Raises
    ------
    SiteError
        If the sources cannot be staged or Sphinx fails (its output is in the message).
    """
    start = time.perf_counter()
    outdir = Path(outdir).resolve()
    with tempfile.TemporaryDirectory(prefix="calibkit-site-") as tmp:
        staging = Path(tmp) / "src"
        stage(Path(root).resolve(), staging)
        command = [sys.executable, "-m", "sphinx", "-b", "html", "-E",
                   "-d", str(Path(tmp) / "doctrees"), str(staging), str(outdir)]
        if quiet:
            command.insert(3, "-q")
        done = subprocess.run(command, capture_output=True, text=True,
                              cwd=Path(root).resolve())
        if done.returncode:
            raise SiteError(f"sphinx failed ({done.returncode}):\n{done.stdout}\n{done.stderr}")
        if done.stderr.strip():
            print(done.stderr.strip(), file=sys.stderr)
    return time.perf_counter() - start
