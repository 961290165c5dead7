"""Sphinx configuration of the lessons' website; tools/build_site.py runs it.

The build assembles its sources in a scratch folder (the README as the front page, the docs, the
notebooks, the generated equation and API pages) and points Sphinx there with this file, so
nothing here is read from the network: the theme, its fonts and MathJax are installed packages,
and MathJax is copied into the site so that its pages render their mathematics offline.
"""

import importlib.util
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

project = "hrl_from_scratch"
author = "hrl_from_scratch contributors"
copyright = "hrl_from_scratch contributors"
root_doc = "index"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "hrl_docstrings",
]

exclude_patterns = ["_build", "**.ipynb_checkpoints", "jupyter_execute"]
# The notebooks are the sources, not the plain-text lessons of notebooks/src (not copied).
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb", ".rst": "restructuredtext"}

# MyST: $...$ and $$...$$ as mathematics, heading anchors for the README's links
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3
myst_dmath_double_inline = True

# Notebook execution: tools/build_site.py sets the mode and the cache folder; HRL_FAST travels to
# the kernels through the environment.
nb_execution_mode = os.environ.get("HRL_SITE_EXECUTION", "cache")
nb_execution_cache_path = os.environ.get("HRL_SITE_CACHE", str(HERE / "_build" / ".jupyter_cache"))
nb_execution_timeout = int(os.environ.get("HRL_SITE_TIMEOUT", "1800"))
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
nb_output_stderr = "remove"       # tqdm's progress bars; every result is printed to stdout

# MathJax 3 from the site's own _static (tools/build_site.py copies it there): SVG output needs no
# web fonts, so the one script is all a page loads.
mathjax_path = "mathjax/tex-svg-full.js"
mathjax3_config = {"tex": {"inlineMath": [["\\(", "\\)"]], "displayMath": [["\\[", "\\]"]]},
                   "options": {"enableMenu": False}}

# every object documented once, under the module that defines it (a package's __all__ would
# document its re-exports a second time, under the package's name)
autodoc_default_options = {"members": True, "undoc-members": True, "member-order": "bysource",
                           "special-members": "__init__", "ignore-module-all": True,
                           "no-value": True}
autodoc_typehints = "none"
autodoc_preserve_defaults = True
autodoc_mock_imports = [m for m in ("torch", "sklearn", "gymnasium")
                        if importlib.util.find_spec(m) is None]
add_module_names = False

html_theme = "sphinx_book_theme"
html_title = "hrl_from_scratch"
html_static_path = ["_static"]
html_css_files = ["site.css"]
html_favicon = "_static/favicon.svg"
html_last_updated_fmt = None
html_show_sourcelink = False
html_copy_source = False
# a first visit (nothing stored yet) starts in the reader's system colours, without the theme's
# console error about an empty mode
html_context = {"default_mode": "auto"}
html_theme_options = {
    "show_navbar_depth": 1,
    "show_toc_level": 2,
    "use_download_button": False,
    "use_fullscreen_button": False,
    "use_repository_button": False,
    "search_bar_text": "Search the lessons",
}
pygments_style = "default"
suppress_warnings = ["myst.header"]
