"""Sphinx configuration of the sanddemon documentation.

Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html`` (needs the ``docs``
extra). Everything is generated offline: the API pages by autosummary from the
docstrings, the scene-file reference from ``analysis.scene.SCHEMA``, the gallery by
running ``docs/examples/*.py``.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
# The examples run numba kernels and write flux tables: keep the cache out of the home
# directory unless the caller chose one.
os.environ.setdefault("SANDDEMON_CACHE", str(HERE / "_build" / "cache"))
os.environ.setdefault("MPLBACKEND", "agg")
# The gallery captures what an example prints: a progress bar (tqdm writes to stderr,
# which sphinx-gallery records) would land in the page. The examples pass
# progress=False; tqdm's own switch keeps any bar they miss out of the pages.
os.environ["TQDM_DISABLE"] = "1"

project = "sanddemon"
author = "sanddemon developers"
copyright = "sanddemon developers, GPL-3.0-or-later"
try:
    from importlib.metadata import version as _version
    release = _version("sanddemon")
except Exception:  # a checkout that is not installed
    release = "0.1.0"
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "scene_reference",
    "plain_bars",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "examples", "**.ipynb_checkpoints", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip"]
templates_path = ["_templates"]

# API reference: one page per public module, found recursively (private _modules are
# skipped by autosummary), members documented where they are defined.
autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# physics.md: $...$ and $$...$$ math, \begin{align} environments.
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": True,
    "abort_on_example_error": True,   # a failing example fails the build
    "only_warn_on_example_error": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "image_scrapers": ("matplotlib",),
    "matplotlib_animations": False,
    "reset_modules": ("matplotlib",),
}

html_theme = "pydata_sphinx_theme"
html_title = "sanddemon"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "use_edit_page_button": False,
}
html_static_path = []
html_show_sourcelink = False
