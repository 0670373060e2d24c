"""Statistics of a campaign: moments, quantiles and exceedance probabilities (pandas).

Exceedance of a threshold v by column X: p = k / N with k = #{X > v}; its Monte Carlo
standard error sqrt(p (1 - p) / N); and the 95 % Wilson score interval
(Wilson, J. Am. Stat. Assoc. 22 (1927) 209-212; scipy.stats.binomtest's ``"wilson"``
method, without continuity correction), which stays inside [0, 1] and is not degenerate
at k = 0 or k = N.
"""

import math

import numpy as np
from scipy.stats import binomtest

from .campaign import is_complete, is_sequence, read_campaign
from .outputs import COLUMNS, INPUT_COLUMNS

QUANTILES = (0.01, 0.05, 0.50, 0.95, 0.99, 0.999)


def wilson_interval(k, n, confidence_level=0.95):
    """Wilson score interval of a binomial proportion k / n (NaN for n = 0)."""
    if n == 0:
        return (math.nan, math.nan)
    ci = binomtest(k, n).proportion_ci(confidence_level=confidence_level, method="wilson")
    return (float(ci.low), float(ci.high))


def parse_threshold(text, columns):
    """``COLUMN=VALUE`` -> (column, value); the column must be an output of the campaign."""
    name, sep, value = text.partition("=")
    if not sep:
        raise ValueError(f"--threshold must be COLUMN=VALUE, got {text!r}")
    if name not in columns:
        raise ValueError(f"--threshold column must be one of {', '.join(columns)}; got {name!r}")
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"--threshold value must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"--threshold value must be finite, got {value!r}")
    return name, v


def output_columns(df):
    return [c for c in df.columns if c not in INPUT_COLUMNS]


def summarize(df, thresholds=()):
    """Statistics of every output column and the exceedance of each threshold.

    Returns
    -------
    dict
        ``{"strikes": N, "columns": {name: {unit, count, mean, std, q1, q5, q50, q95, q99,
        q99.9}}, "thresholds": [{column, value, exceedances, probability, std_error,
        ci95_low, ci95_high}]}``. A boolean column (``linear_validity_exceeded``) has
        ``{unit, count, true, fraction, ci95_low, ci95_high}`` instead.
    """
    stats = {}
    for c in output_columns(df):
        if df[c].dtype == bool:
            k, n = int(df[c].sum()), len(df)
            lo, hi = wilson_interval(k, n)
            stats[c] = {"unit": COLUMNS[c].unit, "count": n, "true": k,
                        "fraction": k / n if n else math.nan, "ci95_low": lo, "ci95_high": hi}
            continue
        x = df[c].to_numpy(dtype=float)
        q = np.quantile(x, QUANTILES) if x.size else [math.nan] * len(QUANTILES)
        stats[c] = {"unit": COLUMNS[c].unit, "count": int(x.size), "mean": float(np.mean(x)),
                    "std": float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                    **{f"q{100 * p:g}": float(v) for p, v in zip(QUANTILES, q)}}
    out = []
    n = len(df)
    for name, value in thresholds:
        k = int((df[name].to_numpy() > value).sum())
        p = k / n
        lo, hi = wilson_interval(k, n)
        out.append({"column": name, "value": value, "exceedances": k, "probability": p,
                    "std_error": math.sqrt(p * (1 - p) / n), "ci95_low": lo, "ci95_high": hi})
    return {"strikes": n, "columns": stats, "thresholds": out}


def format_summary(s):
    """The summary as a readable text table."""
    keys = ["mean", "std"] + [f"q{100 * p:g}" for p in QUANTILES]
    rows = s.get("rows", "strikes")
    lines = [f"{s['strikes']:,} {rows}" + ("" if s.get("complete", True) else
             "  (WARNING: the campaign is incomplete; these are the rows written so far — "
             "finish it with `bladestrike run ... --resume`)"),
             f"{'column':26s}{'unit':>7s}" + "".join(f"{k:>13s}" for k in keys)]
    flags = []
    for c, st in s["columns"].items():
        if "fraction" in st:
            flags.append(f"{c}: {st['true']:,} of {st['count']:,} {rows} "
                         f"({st['fraction']:.6g}; 95 % Wilson interval [{st['ci95_low']:.6g}, "
                         f"{st['ci95_high']:.6g}])")
            continue
        lines.append(f"{c:26s}{st['unit']:>7s}" + "".join(f"{st[k]:13.5g}" for k in keys))
    lines += flags
    for t in s["thresholds"]:
        lines.append(f"P({t['column']} > {t['value']:g}) = {t['probability']:.6g} "
                     f"+- {t['std_error']:.2g} (standard error; {t['exceedances']:,} of "
                     f"{s['strikes']:,}); 95 % Wilson interval [{t['ci95_low']:.6g}, "
                     f"{t['ci95_high']:.6g}]")
    return "\n".join(lines)


def plot_summary(df, path, thresholds=()):
    """Histogram and exceedance curve P(X > x) of every output column, into a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .atomic import atomic_path

    cols = [c for c in output_columns(df) if df[c].dtype.kind == "f"]
    fig, axes = plt.subplots(2, len(cols), figsize=(4.2 * len(cols), 6.4), squeeze=False)
    n = len(df)
    for j, c in enumerate(cols):
        x = np.sort(df[c].to_numpy(dtype=float))
        label = f"{c} [{COLUMNS[c].unit}]"
        axes[0, j].hist(x, bins=60, color="C0")
        axes[0, j].set_xlabel(label)
        axes[0, j].set_ylabel("strikes")
        exceed = 1.0 - np.arange(1, n + 1) / n
        axes[1, j].semilogy(x[:-1], exceed[:-1], color="C1")
        axes[1, j].set_xlabel(label)
        axes[1, j].set_ylabel("P(X > x)")
        for name, value in thresholds:
            if name == c:
                for ax in axes[:, j]:
                    ax.axvline(value, color="k", ls="--", lw=0.8)
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    fig.suptitle(f"campaign summary: {n:,} strikes", fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def campaign_summary(out, thresholds=(), plot=None):
    """Read a campaign directory and summarise it (see :func:`summarize`).

    The result also says whether the campaign is complete (``"complete"``); an
    interrupted one is summarised from the rows it has, and says so. ``"rows"`` is
    ``"strikes"``, or ``"realizations"`` for a sequence campaign (re-contact or flock),
    whose ``"strikes"`` count is then its number of rows.
    """
    df = read_campaign(out)
    parsed = [parse_threshold(t, output_columns(df)) for t in thresholds]
    s = summarize(df, parsed)
    s["complete"] = is_complete(out)
    s["rows"] = "realizations" if is_sequence(out) else "strikes"
    if plot is not None:
        plot_summary(df, plot, parsed)
    return s
