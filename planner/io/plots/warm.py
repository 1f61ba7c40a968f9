"""A first small drawing in 2-D and in 3-D, so that the real plots start warm.

The first figure of a process pays once for what every later one reuses: matplotlib's fonts and
glyph caches, the 3-D toolkit, the PNG encoder.  A plot worker forked before planning
(:class:`planner.io.plot_worker.PlotWorkers`) imports the plots and calls :func:`warm_up` while
the planner runs, so that the plots drawn after it pay neither the import (about 0.5 s) nor the
first figure.  Nothing is written: the figures are tiny and saved to memory.
"""

from __future__ import annotations

import io

from planner.io.plots.common import _PNG_OPTIONS, plt

# assumption: 2 x 2 in at 20 dpi: a drawing of 40 x 40 px loads what a plot uses, at little cost.
_SIZE_IN, _DPI = 2.0, 20


def warm_up() -> None:
    """Draw and save (to memory) a small 2-D figure with a title, labels and a legend, and a
    3-D one."""
    for projection in (None, "3d"):
        fig = plt.figure(figsize=(_SIZE_IN, _SIZE_IN))
        try:
            ax = fig.add_subplot(projection=projection)
            ax.plot(*([[0.0, 1.0]] * (3 if projection else 2)), label="warm")
            ax.set_title("warm")
            ax.set_xlabel("time [s]")
            ax.legend(fontsize=8)
            fig.savefig(io.BytesIO(), format="png", dpi=_DPI, pil_kwargs=_PNG_OPTIONS)
        finally:
            plt.close(fig)
