"""A sphinx-gallery image scraper for figures made without pyplot.

:func:`lmicons.plot_simulation` builds a :class:`matplotlib.figure.Figure` directly (no
global pyplot state), so sphinx-gallery's matplotlib scraper, which walks pyplot's figure
list, does not see it. This scraper saves every such figure that a code block left in the
example's namespace, once, in the order they appear. Configured in docs/conf.py as
``"image_scrapers": ("lmicons_gallery", "matplotlib")``: it runs first, so it can tell
pyplot's figures (still open, the matplotlib scraper saves and closes them) from its own.
"""

from __future__ import annotations

import re
from pathlib import PurePosixPath
from typing import Any


class NumberSortKey:
    """Gallery order by the number in ``plot_N_*.py`` (``plot_10`` after ``plot_9``), then the
    name; named in docs/conf.py as ``"lmicons_gallery.NumberSortKey"`` (a string, so the
    configuration stays picklable)."""

    def __init__(self, src_dir: Any) -> None:
        self.src_dir = src_dir

    def __repr__(self) -> str:
        return f"<{self.__class__.__name__}>"

    def __call__(self, filename: Any) -> tuple[int, str]:
        m = re.match(r"plot_(\d+)", str(filename))
        return (int(m.group(1)) if m else 10 ** 6, str(filename))


def figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any],
                   **kwargs: Any) -> str:
    """Save the new pyplot-less figures of this code block; return their reST."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = block_vars.setdefault("_lmicons_figures_seen", set())
    figures = []
    for v in block_vars["example_globals"].values():
        if not isinstance(v, Figure) or id(v) in seen:
            continue
        if v.canvas.manager is not None:  # a pyplot figure: the matplotlib scraper's
            seen.add(id(v))
        else:
            figures.append(v)
    rst = []
    for fig, image_path in zip(figures, block_vars["image_path_iterator"], strict=False):
        seen.add(id(fig))
        path = PurePosixPath(image_path)
        fig.savefig(str(path), dpi=150)
        title = " ".join(getattr(fig, "get_suptitle", lambda: "")().split())
        rst.append(figure_rst([path], gallery_conf["src_dir"], title))
    return "".join(rst)


def _get_sg_image_scraper() -> Any:
    """The hook sphinx-gallery looks up for a scraper given by module name."""
    return figure_scraper
