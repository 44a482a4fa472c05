"""Figure helpers shared by the studies (matplotlib; each returns the figure it drew).

Importing this module changes nothing in matplotlib. The studies' look is :data:`STYLE`; a
notebook opts in once with ``plots.use_style()``, or a script draws and saves inside
``with plots.style():`` (some rcParams, e.g. the grid's, are read when the figure is drawn, so
saving must happen inside the context too).
"""

from __future__ import annotations

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

STYLE = {"figure.dpi": 100, "axes.grid": True, "grid.alpha": 0.3, "font.size": 10,
         "axes.spines.top": False, "axes.spines.right": False}


def use_style() -> None:
    """Apply :data:`STYLE` to matplotlib's rcParams for the rest of the session (a notebook's call)."""
    mpl.rcParams.update(STYLE)


def style():
    """A context manager applying :data:`STYLE` only inside it (``matplotlib.rc_context``)."""
    return mpl.rc_context(STYLE)


def plant_figure(plant, title: str, figsize=(4.5, 3.4), **view):
    """The plant's picture (``plant.snapshot(**view)``, the plants' one protocol) under ``title``."""
    fig, ax = plt.subplots(figsize=figsize)
    ax.imshow(plant.snapshot(**view))
    ax.axis("off")
    ax.set_title(title)
    return fig


def grouped_bars(groups, series: dict[str, list[float]], ylabel: str, title: str = "",
                 errors: dict[str, list[float]] | None = None, ax=None):
    """Bars for each group (x) and series (colour), with optional error bars and value labels."""
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(6.4, 3.8))
    width = 0.8 / len(series)
    x = np.arange(len(groups))
    for k, (name, values) in enumerate(series.items()):
        err = None if errors is None else errors.get(name)
        bars = ax.bar(x + (k - (len(series) - 1) / 2) * width, values, width, yerr=err,
                      capsize=3, label=name)
        ax.bar_label(bars, fmt="%.3g", fontsize=8, padding=2)
    ax.set_xticks(x, groups)
    ax.set_ylabel(ylabel)
    ax.set_ylim(0, 1.18 * max(max(v) for v in series.values()))
    if title:
        ax.set_title(title)
    ax.legend(frameon=False)
    ax.grid(axis="x", visible=False)
    return fig


def network_diagram(layers: list[tuple[str, int]], title: str = "", ax=None, max_drawn: int = 9):
    """A fully connected network drawn as columns of neurons (``layers``: (label, size) pairs)."""
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(4.2, 3.2))
    cols = []
    for i, (_label, n) in enumerate(layers):
        shown = min(n, max_drawn)
        cols.append((i, np.linspace(-1, 1, shown) * (shown - 1) / max(max_drawn - 1, 1)))
    for (x0, ys0), (x1, ys1) in zip(cols, cols[1:]):
        for y0 in ys0:
            for y1 in ys1:
                ax.plot([x0, x1], [y0, y1], color="0.75", lw=0.4, zorder=1)
    for (x, ys), (label, n) in zip(cols, layers):
        ax.scatter(np.full(len(ys), x), ys, s=110, color="C0", edgecolor="k", zorder=2)
        if n > len(ys):
            ax.text(x + 0.08, 0, "⋮", fontsize=14, va="center")
        ax.text(x, -1.25, f"{label}\n({n})", ha="center", va="top", fontsize=9)
    ax.set_xlim(-0.5, len(layers) - 0.5)
    ax.set_ylim(-1.7, 1.2)
    ax.axis("off")
    if title:
        ax.set_title(title, fontsize=10)
    return fig
