"""Sphinx configuration of the course's website (``python -m calibkit.course site OUTDIR``).

The builder (``calibkit/tooling/site.py``) copies this folder into a staging folder beside the
start page, the notebooks as a student sees them and the API page, and runs Sphinx there.
Nothing is executed and nothing is loaded from the network: MathJax comes from the
``sphinx-mathjax-offline`` package, the search is Sphinx's own.
"""

project = "calibkit: camera calibration, a Jupyter course"
author = "the calibkit course"
copyright = "the calibkit course authors"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",          # the numpydoc docstrings
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",       # MathJax 3 served from the site itself, not a CDN
]

# Notebooks: the stored outputs, never executed.
nb_execution_mode = "off"
nb_ipywidgets_js = {}               # no widget state is stored; never load the widgets' CDN
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header", "mystnb.unknown_mime_type"]

# API reference
autodoc_member_order = "bysource"
autodoc_typehints = "none"
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
add_module_names = False

templates_path = ["_templates"]
exclude_patterns = ["_build", "_templates", "figures.toml", "**.ipynb_checkpoints"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}

html_theme = "sphinx_book_theme"
html_title = "calibkit course"
html_favicon = "_static/favicon.svg"
html_static_path = ["_static"]
html_last_updated_fmt = None
html_copy_source = False
html_show_sourcelink = False
html_theme_options = {
    "show_toc_level": 2,
    "use_download_button": False,
    "use_fullscreen_button": False,
    "navigation_with_keys": False,
}
html_context = {"default_mode": "light"}   # the theme's switch starts in light mode, no error

# MathJax 3 from the site; $...$ also where MyST leaves the text as HTML (the notebooks'
# <details> answers), as Jupyter itself typesets it.
mathjax3_config = {
    "tex": {"inlineMath": [["\\(", "\\)"], ["$", "$"]], "processEscapes": True},
    "options": {"processHtmlClass": "tex2jax_process|mathjax_process|math|output_area"},
}


def setup(app):
    # MathJax on every page, not only on those with MyST maths: the notebooks' <details>
    # answers hold $...$ that only MathJax in the browser typesets.
    app.set_html_assets_policy("always")
