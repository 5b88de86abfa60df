"""The figures' style: the one matplotlib and pandas style (as a context,
``figure_style``, or for a notebook's session, ``use_style``; importing sets nothing),
the colours every figure shares, legends outside the data, and ``save_figure``, which
refuses a figure whose text would read under 9 pt."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib import patches

from traversa.palette import OKABE_ITO
from traversa.storage.atomic import atomic_write

#: The one figure style of the project (``figure_style``, ``use_style``): fonts of
#: at least 9 pt at the saved size, a colour-blind-safe cycle and maps, light grids.
STYLE = {
    "font.size": 10,
    "axes.titlesize": 10,
    "axes.labelsize": 10,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "legend.fontsize": 9,
    "legend.title_fontsize": 9,
    "figure.titlesize": 11,
    "axes.prop_cycle": plt.cycler(
        color=[OKABE_ITO[k] for k in ("blue", "orange", "green", "vermillion", "purple", "sky")]
        + ["#882255"]  # wine (Tol): a seventh colour, apart from the black of a mean
    ),
    "image.cmap": "viridis",
    "axes.grid": False,
    "grid.alpha": 0.3,
    "savefig.dpi": 110,
    "figure.dpi": 100,
}
#: Tables as the notebooks print them: wide enough that a table of the actions is one block.
TABLE_STYLE = {"display.width": 160, "display.max_columns": 30, "display.precision": 4}


@contextmanager
def figure_style() -> Iterator[None]:
    """The project's figure and table style (``STYLE``, ``TABLE_STYLE``) inside the
    ``with`` block, matplotlib's and pandas' own options restored after it."""
    options = [x for item in TABLE_STYLE.items() for x in item]
    with plt.rc_context(STYLE), pd.option_context(*options):
        yield


def use_style() -> None:
    """The style for the rest of a session (a notebook's first cell calls it: a ``with``
    block cannot span cells). Importing a module of the package sets no option."""
    plt.rcParams.update(STYLE)
    for option, value in TABLE_STYLE.items():
        pd.set_option(option, value)


#: The smallest font any figure uses (pt at the saved size) and the widest saved figure:
#: 1200 px, about a notebook's width in JupyterLab or on GitHub, so that a figure is shown
#: at 100% and its text reads at the size set (a wider one is scaled down, its text too).
MIN_FONT_PT = 9
MAX_WIDTH_PX = 1200
#: The pixels per inch at which a saved PNG is read: one image pixel per screen pixel, as
#: JupyterLab and GitHub show a PNG at 100%, on a screen of matplotlib's 100 px per inch.
#: A font of ``s`` pt saved at ``dpi`` reads as ``s * dpi / READ_DPI`` pt: 9 pt text saved
#: at 110 dpi reads as 9.9 pt; saved at 80 dpi (or squeezed there by the width cap), 7.2 pt.
READ_DPI = 100
#: Afforded and not afforded, everywhere (blue and vermillion: safe for colour blindness).
AFFORDED_COLOUR, STOPPED_COLOUR = OKABE_ITO["blue"], OKABE_ITO["vermillion"]

SHAPE_COLOURS = {
    "box": "#999933",  # olive (Tol): apart from the vermillion of "stopped"
    "sphere": OKABE_ITO["sky"],
    "cylinder_upright": OKABE_ITO["purple"],
    "cylinder_lying": OKABE_ITO["green"],
    "bin_upright": "#6b6b6b",
    "bin_lying": "#9a9a9a",
}


def outside_legend(ax, handles=None, **kwargs):
    """A legend to the right of ``ax``, outside the data; only the entries given (or
    drawn)."""
    if handles is None:
        handles, _ = ax.get_legend_handles_labels()
    if not handles:
        return None
    kwargs = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "frameon": False, **kwargs}
    return ax.legend(handles=handles, **kwargs)


def zoomed_limits(values, pad: float = 1.0, right_pad: float | None = None, top=100.0):
    """Axis limits around ``values``: ``pad`` below the lowest, ``right_pad`` (default
    ``pad``) above the highest, never below 0 nor above ``top`` (100 for percent, 1 for
    shares), so that differences of a fraction of a point show where an axis from 0 would
    flatten them."""
    values = [float(v) for v in values if np.isfinite(v)]
    high = max(values) + (pad if right_pad is None else right_pad)
    return max(0.0, min(values) - pad), min(top, high)


def shape_handles(shapes):
    """Legend patches for the shapes present, in the palette's order."""
    present = set(shapes)
    return [
        patches.Patch(color=c, label=k.replace("_", " "))
        for k, c in SHAPE_COLOURS.items()
        if k in present
    ]


def save_dpi(fig, dpi: int = 110) -> float:
    """``dpi``, lowered so that the saved figure (its tight box) stays within
    ``MAX_WIDTH_PX``."""
    fig.canvas.draw()
    width_in = fig.get_tightbbox(fig.canvas.get_renderer()).width + 0.2  # tight box + pad
    return min(float(dpi), (MAX_WIDTH_PX - 10) / width_in)


def read_font_pt(fig, dpi: float) -> float:
    """The smallest font of ``fig`` as it reads when saved at ``dpi`` (see ``READ_DPI``)."""
    return smallest_font_pt(fig) * dpi / READ_DPI


def save_figure(fig, path: str | Path, dpi: int = 110) -> None:
    """Write ``fig`` as PNG, at most ``MAX_WIDTH_PX`` wide, refusing (``ValueError``) text
    that would read under ``MIN_FONT_PT`` at the saved size, so that every figure the
    notebooks write is checked. Returns nothing, so a notebook cell ending with it shows the
    figure inline rather than the path (matplotlib picks the notebook's backend itself: the
    module sets none, which would hide figures from the executed notebooks)."""
    path = Path(path)
    dpi = save_dpi(fig, dpi)
    read_pt = read_font_pt(fig, dpi)
    if read_pt < MIN_FONT_PT - 1e-9:
        raise ValueError(
            f"{path.name}: its smallest text would read as {read_pt:.1f} pt at {dpi:.0f} dpi "
            f"(at least {MIN_FONT_PT} pt): larger fonts, or fewer or smaller panels"
        )
    atomic_write(
        path, lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format=path.suffix[1:])
    )


def smallest_font_pt(fig) -> float:
    """The smallest font size (pt, as set) of any visible, non-empty text of ``fig``: titles,
    labels, tick labels, legends, annotations (tick labels exist once the figure is drawn)."""
    sizes = [
        t.get_fontsize()
        for t in fig.findobj(lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text"))
        if t.get_visible() and t.get_text()
    ]
    return float(min(sizes, default=MIN_FONT_PT))
