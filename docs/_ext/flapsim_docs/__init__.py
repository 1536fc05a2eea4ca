"""flapsim's Sphinx extension: the API reference's pages from each module's ``__all__``
(:mod:`.api`), the tables and outputs the pages include (:mod:`.snippets`), and the gallery's
figure scraper (:mod:`.scraper`).

``setup`` writes the pages and snippets when the builder starts, before sphinx-gallery runs
the examples; the modules themselves import no Sphinx, so that the tests can call them.
"""

from __future__ import annotations

import inspect
from pathlib import Path

__all__ = ["API_DIR", "SNIPPET_DIR", "setup"]

#: Where the API pages are written, relative to the documentation's source.
API_DIR = "api"
#: Where the snippets are written (excluded from the pages Sphinx reads).
SNIPPET_DIR = "_generated"


def _generate(app) -> None:
    from .api import write_api_pages
    from .snippets import write_snippets

    source = Path(app.srcdir)
    write_api_pages(source / API_DIR)
    write_snippets(source / SNIPPET_DIR)


def _no_type_docstring(app, what, name, obj, options, lines) -> None:
    """A constant without a doc comment (``#:``) gets no description, rather than its
    type's docstring (a dict's, a tuple's), which autodoc would otherwise show."""
    if what not in ("data", "attribute") or not lines:
        return
    own = type(obj).__doc__
    if own and "\n".join(lines).strip() == inspect.cleandoc(own).strip():
        lines.clear()


def setup(app):
    """Register the page generation with Sphinx (run before sphinx-gallery's own
    ``builder-inited`` handler).

    Parameters
    ----------
    app : sphinx.application.Sphinx
        The application.

    Returns
    -------
    dict
        The extension's metadata.
    """
    app.setup_extension("sphinx.ext.autodoc")
    app.connect("builder-inited", _generate, priority=400)
    app.connect("autodoc-process-docstring", _no_type_docstring, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
