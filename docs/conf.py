"""Sphinx configuration of flapsim's documentation (``make docs``: docs/_build/html).

The pages are Markdown (MyST) and reST; the API reference is written from each module's
``__all__`` and the tables the pages show are computed from flapsim's data when the build
starts (``_ext/flapsim_docs``); the gallery's examples (``examples/``) run in the build
(sphinx-gallery), so every number and figure they show comes from that run.
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import flapsim  # noqa: E402
from flapsim_docs.snippets import substitutions  # noqa: E402

project = "flapsim"
author = "the flapsim authors"
copyright = "the flapsim authors"
version = release = flapsim.__version__

extensions = [
    "flapsim_docs",  # first: its pages exist before sphinx-gallery and autosummary look
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "_ext", "examples", "**.ipynb_checkpoints",
                    "auto_examples/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip"]
templates_path = []

# MyST: $…$ math, ::: fences, values from flapsim as {{ name }}, anchors for ## headings
myst_enable_extensions = ["dollarmath", "colon_fence", "substitution"]
myst_substitutions = substitutions()
myst_heading_anchors = 3

# autodoc and numpydoc: the docstrings' sections, types and units as they give them; a
# class's members are documented by autodoc (numpydoc lists none of its own), and its
# Attributes section is a list like Parameters, not a second description of each field
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "image_scrapers": ("flapsim_docs.scraper.figure_scraper",),
    "within_subsection_order": "FileNameSortKey",
    "capture_repr": (),
    "min_reported_time": 0,
    "remove_config_comments": True,
    "download_all_examples": False,
    "show_signature": False,
}

html_theme = "pydata_sphinx_theme"
html_title = f"flapsim {version}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {"index": [], "getting-started": [], "model": [], "paper-errata": [],
                 "cli": []}
html_static_path = []
html_show_sourcelink = False
