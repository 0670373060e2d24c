"""Pictures of campaign results: one drawing for ``summary --plot`` and ``report``.

:func:`campaign_figure` draws, for every floating-point output of a campaign, a row of two
panels: its histogram (counts on a log axis), and its exceedance curve P(X > x) on a logarithmic
probability axis
(the x axis too for a positive column spanning more than three decades), with the 95 %
band of :func:`bladestrike.risk.statistics.exceedance` (Wilson, or randomised-QMC t
under a quasi-random sampler) and the summary's thresholds marked with their intervals.
:func:`sensitivity_figure` draws Sobol' indices as bars with their intervals. Figures are
written as PNG atomically (:func:`save_png`) or inlined in a page (:func:`png_base64`).
"""

import base64
import io

import numpy as np

from ..outputs import COLUMNS
from .statistics import exceedance

#: Points of an exceedance curve: ranks spread linearly and geometrically towards the
#: tail, so that the curve is drawn to its last strikes whatever the campaign's size.
CURVE_POINTS = 600
#: Least width of a sensitivity figure [in]: room for its title with few inputs.
SENSITIVITY_MIN_WIDTH = 6.0
#: Room above the panels for the figure's title [in].
TITLE_HEIGHT = 0.35
#: Histogram bins (counts on a logarithmic axis).
BINS = 60
#: An exceedance curve's x axis is logarithmic when the column is positive and its plotted
#: values span more than this ratio (three decades); else linear, where the tail, the
#: part a risk question reads, keeps its room.
LOG_X_SPAN = 1e3


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig, path, dpi=100):
    """Write ``fig`` to ``path`` as PNG atomically and close it; ValueError (naming
    ``plot``) when the file cannot be written."""
    from ..atomic import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    except OSError as exc:
        raise ValueError(f"plot: cannot write {path}: {exc.strerror}") from None
    finally:
        pyplot().close(fig)


def png_base64(fig, dpi=100):
    """``fig`` as base64 PNG text (for a data: URI), and close it."""
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        pyplot().close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def curve_ranks(n):
    """0-based ranks of the points of an exceedance curve of ``n`` values: spread linearly
    and, towards the largest, geometrically (:data:`CURVE_POINTS` in all)."""
    ranks = np.concatenate([np.linspace(0, n - 1, CURVE_POINTS // 2),
                            n - np.geomspace(1, n, CURVE_POINTS // 2)])
    return np.unique(np.clip(np.round(ranks).astype(np.int64), 0, n - 1))


def campaign_figure(stats, thresholds=(), title=""):
    """Histogram and exceedance curve with its band of every plotted column, in a grid.

    Parameters
    ----------
    stats : bladestrike.risk.scan.Statistics
        A campaign's scan with the figures' data (:func:`bladestrike.risk.summary.load_summary`
        with ``figure=True``): per floating-point column its histogram over [min, max] and
        the counts k = #{X > v} at the curve's points (module docstring of
        :mod:`bladestrike.risk.scan`).
    thresholds : sequence of (str, float)
        (column, value) pairs, in the column's unit: marked on its panels, with the
        summary's probability and interval.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        One row of two panels per plotted column (``stats.spec.plotted``).
    """

    plt = pyplot()
    cols = [c for c in stats.spec.plotted if "figure_hist" in stats.columns[c]]
    if not cols:
        raise ValueError("campaign: no floating-point output column to plot")
    fig, axes = plt.subplots(len(cols), 2, figsize=(11.0, 3.1 * len(cols) + 0.5),
                             squeeze=False)
    kind = "Wilson" if stats.complete is None else "randomised-QMC t"
    for row, c in zip(axes, cols):
        st = stats.columns[c]
        label = f"{c} [{COLUMNS[c].unit}]"
        hist, curve = row
        edges = st["figure_edges"]
        hist.hist(edges[:-1], bins=edges, weights=st["figure_hist"], color="C0")
        hist.set_yscale("log")              # the tail's few strikes stay visible
        hist.set_xlabel(label)
        hist.set_ylabel("strikes per bin")
        v = st["curve_v"]
        e = exceedance(st["curve_k"], stats.rows, st.get("curve_block_k"))
        shown = e["probability"] > 0
        curve.fill_between(v[shown], np.maximum(e["ci95_low"][shown], 1e-300),
                           e["ci95_high"][shown], color="C1", alpha=0.3, lw=0,
                           label=f"95 % {kind} band")
        curve.step(v[shown], e["probability"][shown], where="post", color="C1",
                   label="P(X > x)")
        curve.set_yscale("log")
        if v[shown].size and v[shown].min() > 0 and v[shown].max() > LOG_X_SPAN * v[shown].min():
            curve.set_xscale("log")
        curve.set_xlabel(label)
        curve.set_ylabel("P(X > x)")
        for j, value in enumerate(value for name, value in thresholds if name == c):
            t = exceedance(st["exceed"][j:j + 1], stats.rows,
                           None if "block_exceed" not in st else st["block_exceed"][j:j + 1].T)
            p = float(t["probability"][0])
            for ax in row:
                ax.axvline(value, color="k", ls="--", lw=0.8)
            if p > 0:
                curve.errorbar([value], [p], yerr=[[p - t["ci95_low"][0]],
                                                   [t["ci95_high"][0] - p]],
                               fmt="o", color="k", ms=3, capsize=3,
                               label=f"P(X > {value:g}) = {p:.3g}")
        curve.legend(fontsize=7, loc="lower left")
        hist.grid(alpha=0.3)
        curve.grid(alpha=0.4)
        curve.grid(alpha=0.15, which="minor", axis="y")
    if title:
        fig.suptitle(title, fontsize=10)
    # Fixed margins in inches, not tight_layout: measuring every tick label's box took 4 s
    # of a ten-panel figure (a report's fixed cost), and these panels' labels are alike.
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.8 / 11.0, right=1.0 - 0.25 / 11.0, wspace=0.25,
                        bottom=0.6 / height, hspace=0.9 / 3.1,
                        top=1.0 - (0.3 + bool(title) * TITLE_HEIGHT) / height)
    return fig


def sensitivity_figure(s):
    """Bars of the first-order and total Sobol' indices of ``s`` (the JSON of
    :func:`bladestrike.risk.sensitivity.scene_sensitivity`) with their 95 % intervals."""
    plt = pyplot()
    names = list(s["inputs"])
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(max(SENSITIVITY_MIN_WIDTH, 1.2 + 1.1 * len(names)), 3.6))
    for shift, key, label in ((-0.18, "first_order", "first order S_i"),
                              (0.18, "total", "total S_Ti")):
        v = np.array([s["inputs"][k][key] for k in names])
        ci = np.array([s["inputs"][k][key + "_ci"] for k in names])
        ax.bar(x + shift, v, width=0.36, label=label,
               yerr=np.abs(np.vstack([v - ci[:, 0], ci[:, 1] - v])), capsize=3)
    ax.set_xticks(x, names)
    ax.set_ylabel("Sobol' index")
    ax.set_title(f"{s['output']}: {s['evaluations']:,} evaluations, 95 % bootstrap intervals",
                 fontsize=9)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
