"""Sphinx configuration of the lmicons documentation.

Build (warnings are errors; the gallery and every executed page run at build time)::

    sphinx-build -W -b html docs docs/_build/html

The site documents the lmicons of *this* source tree (the repository root goes first on
``sys.path``), not whatever version happens to be installed.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

from lmicons_apigen import write_api_index  # noqa: E402

import lmicons  # noqa: E402

project = "lmicons"
author = "lmicons developers"
copyright = "lmicons developers"
release = lmicons.__version__
version = lmicons.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    # MathJax 3 bundled into _static/mathjax (no CDN: formulas render offline; the tests
    # fail if a built page loads anything from the network)
    "sphinx-mathjax-offline",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinxarg.ext",
    "sphinx_gallery.gen_gallery",
    "lmicons_exec",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
# examples/ holds the gallery's sources: sphinx-gallery turns them into auto_examples/.
# sg_execution_times: sphinx-gallery's timing pages load jQuery and DataTables from CDNs (and
# their times are not reproducible); not written, and a stale copy is not built
exclude_patterns = ["_build", "examples", "sg_execution_times.rst",
                    "auto_examples/sg_execution_times.rst"]

# -- MyST (Markdown pages, docs/DESIGN.md included as it is) ------------------------------
myst_enable_extensions = ["colon_fence", "dollarmath", "amsmath", "deflist"]
myst_heading_anchors = 3

# -- API reference: one page per name in lmicons.__all__ -----------------------------------
# docs/api/index.rst is written here, from lmicons.__all__, at every build: a new public name
# gets its page with no edit to the docs (docs/_ext/lmicons_apigen.py).
write_api_index(DOCS / "api" / "index.rst")
autosummary_generate = True
autosummary_imported_members = False
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True}
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

# -- the gallery: executed at every build ---------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "lmicons_gallery.NumberSortKey",
    "doc_module": ("lmicons",),
    "backreferences_dir": "api/backreferences",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "show_memory": False,
    "min_reported_time": 1,
    "matplotlib_animations": False,
    "write_computation_times": False,
    # lmicons.plot_simulation draws without pyplot: docs/_ext/lmicons_gallery.py saves those
    "image_scrapers": ("lmicons_gallery", "matplotlib"),
}

# -- HTML ------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"lmicons {release}"
html_static_path = ["_static"]
html_css_files = ["lmicons.css"]
html_show_sourcelink = False
pygments_style = "sphinx"
