"""Figures for sphinx-gallery: flapsim's figures are built on
:class:`matplotlib.figure.Figure` directly, not through ``pyplot``, so the gallery's own
matplotlib scraper (which asks ``pyplot`` for its figures) does not see them. This scraper
takes every figure an example's code block left in its namespace instead.
"""

from __future__ import annotations

__all__ = ["DPI", "figure_scraper", "new_figures"]

#: Resolution of the gallery's images (dots per inch).
DPI = 110
_SCRAPED = "_flapsim_docs_scraped"


def new_figures(namespace: dict) -> list:
    """The figures in ``namespace`` not taken before, in the namespace's order: values that
    are a :class:`matplotlib.figure.Figure`, or the figures held by a dict, list or tuple
    value (``flapsim.plots.drive_figures`` returns a dict).

    Parameters
    ----------
    namespace : dict
        An example's globals.

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    found, seen = [], set()
    for value in list(namespace.values()):
        if isinstance(value, dict):
            candidates = list(value.values())
        elif isinstance(value, (list, tuple)):
            candidates = list(value)
        else:
            candidates = [value]
        for candidate in candidates:
            if isinstance(candidate, Figure) and id(candidate) not in seen \
                    and not getattr(candidate, _SCRAPED, False):
                seen.add(id(candidate))
                found.append(candidate)
    return found


def figure_scraper(block, block_vars, gallery_conf) -> str:
    """A sphinx-gallery image scraper: save the figures a code block made (see
    :func:`new_figures`) and return their reST.

    Parameters
    ----------
    block : tuple
        The code block (sphinx-gallery's ``Block``; not used).
    block_vars : dict
        sphinx-gallery's block variables: ``example_globals`` and ``image_path_iterator``.
    gallery_conf : dict
        sphinx-gallery's configuration: ``src_dir``.

    Returns
    -------
    str
        The images' reST (empty when the block made no figure).
    """
    from sphinx_gallery.scrapers import figure_rst

    paths = []
    for figure, path in zip(new_figures(block_vars["example_globals"]),
                            block_vars["image_path_iterator"]):
        figure.savefig(path, dpi=DPI)
        setattr(figure, _SCRAPED, True)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"]) if paths else ""
