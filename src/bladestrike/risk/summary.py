"""Statistics of a campaign: moments, quantiles and exceedance probabilities (pandas),
from the estimators of :mod:`bladestrike.risk.statistics`."""

import math

import numpy as np

from ..campaign import campaign_exposure, campaign_sampler, is_complete, is_sequence, read_campaign
from ..outputs import COLUMNS
from ..scene.sampling import BLOCK
from .statistics import output_columns, parse_threshold, proportion, sampler_blocks

QUANTILES = (0.01, 0.05, 0.50, 0.95, 0.99, 0.999)


def summarize(df, thresholds=(), sampler="random", exposure=None):
    """Statistics of every output column and the exceedance of each threshold.

    ``sampler`` is the campaign's (:data:`bladestrike.validation.SAMPLERS`): for a
    quasi-random one the probabilities, standard errors and intervals come from the
    complete blocks (module docstring), and the result says how many (``"replicates"``).
    With an ``exposure`` (:class:`bladestrike.scene.exposure.Exposure`) each threshold also gets
    its exceedance frequency per hour and, with hours, the probability of at least one
    exceedance over them, with intervals (:meth:`Exposure.rates`).

    Returns
    -------
    dict
        ``{"strikes": N, "sampler": ..., "interval": "wilson" or "rqmc-t", "columns": {name:
        {unit, count, mean, std, q1, q5, q50, q95, q99, q99.9}}, "thresholds": [{column,
        value, exceedances, probability, std_error, ci95_low, ci95_high}]}``. A boolean
        column (``linear_validity_exceeded``) has ``{unit, count, true, fraction, ci95_low,
        ci95_high}`` instead.
    """
    blocks = sampler_blocks(df, sampler)
    stats = {}
    for c in output_columns(df):
        if df[c].dtype == bool:
            k, p, _, lo, hi = proportion(df[c].to_numpy(), 0.5, blocks)
            stats[c] = {"unit": COLUMNS[c].unit, "count": len(df), "true": k, "fraction": p,
                        "ci95_low": lo, "ci95_high": hi}
            continue
        x = df[c].to_numpy(dtype=float)
        q = np.quantile(x, QUANTILES) if x.size else [math.nan] * len(QUANTILES)
        stats[c] = {"unit": COLUMNS[c].unit, "count": int(x.size), "mean": float(np.mean(x)),
                    "std": float(np.std(x, ddof=1)) if x.size > 1 else math.nan,
                    **{f"q{100 * p:g}": float(v) for p, v in zip(QUANTILES, q)}}
    out = []
    for name, value in thresholds:
        k, p, se, lo, hi = proportion(df[name].to_numpy(), value, blocks)
        out.append({"column": name, "value": value, "exceedances": k, "probability": p,
                    "std_error": se, "ci95_low": lo, "ci95_high": hi,
                    **({} if exposure is None else exposure.rates(p, lo, hi))})
    s = {"strikes": len(df), "sampler": sampler,
         "interval": "wilson" if blocks is None else "rqmc-t", "columns": stats,
         "thresholds": out}
    if blocks is not None:
        s["replicates"] = len(blocks)
    if exposure is not None:
        s["exposure"] = exposure.describe()
    return s


def format_summary(s):
    """The summary as a readable text table."""
    keys = ["mean", "std"] + [f"q{100 * p:g}" for p in QUANTILES]
    rows = s.get("rows", "strikes")
    lines = [f"{s['strikes']:,} {rows}" + ("" if s.get("complete", True) else
             "  (WARNING: the campaign is incomplete; these are the rows written so far — "
             "finish it with `bladestrike run ... --resume`)"),
             f"{'column':26s}{'unit':>7s}" + "".join(f"{k:>13s}" for k in keys)]
    rqmc = s.get("interval") == "rqmc-t"
    kind = "randomised-QMC t" if rqmc else "Wilson"
    flags = []
    for c, st in s["columns"].items():
        if "fraction" in st:
            flags.append(f"{c}: {st['true']:,} of {st['count']:,} {rows} "
                         f"({st['fraction']:.6g}; 95 % {kind} interval "
                         f"[{st['ci95_low']:.6g}, {st['ci95_high']:.6g}])")
            continue
        lines.append(f"{c:26s}{st['unit']:>7s}" + "".join(f"{st[k]:13.5g}" for k in keys))
    lines += flags
    for t in s["thresholds"]:
        lines.append(f"P({t['column']} > {t['value']:g}) = {t['probability']:.6g} "
                     f"+- {t['std_error']:.2g} (standard error; {t['exceedances']:,} of "
                     f"{s['strikes']:,}); 95 % {kind} interval [{t['ci95_low']:.6g}, "
                     f"{t['ci95_high']:.6g}]")
        if "rate_per_hour" in t:
            lines.append(f"  {t['rate_per_hour']:.6g} exceedances per hour at "
                         f"{s['exposure']['strike_rate']:g} strikes per hour; 95 % interval "
                         f"[{t['rate_ci95_low']:.6g}, {t['rate_ci95_high']:.6g}]")
        if "probability_over_exposure" in t:
            lines.append(f"  P(at least one in {s['exposure']['hours']:g} h) = "
                         f"{t['probability_over_exposure']:.6g}; 95 % interval "
                         f"[{t['probability_over_exposure_ci95_low']:.6g}, "
                         f"{t['probability_over_exposure_ci95_high']:.6g}]")
    if rqmc:
        lines.append(f"sampler {s['sampler']}: probabilities and intervals from "
                     f"{s['replicates']} independent scrambles (complete blocks of {BLOCK:,} "
                     f"{rows}; Student t)" + ("" if s["replicates"] >= 2 else
                                              " - at least 2 are needed for an interval"))
    return "\n".join(lines)


def plot_summary(df, path, thresholds=(), sampler="random"):
    """Histogram and exceedance curve P(X > x) with its 95 % band of every output column,
    as a grid of panels (:func:`bladestrike.risk.figures.campaign_figure`), into a PNG."""
    from .figures import campaign_figure, save_png

    save_png(campaign_figure(df, thresholds, sampler_blocks(df, sampler),
                             f"campaign summary: {len(df):,} rows, sampler {sampler}"), path)


def load_summary(out, thresholds=()):
    """The rows of a campaign directory, its parsed thresholds and its summary
    (:func:`campaign_summary`)."""
    df = read_campaign(out)
    parsed = [parse_threshold(t, output_columns(df)) for t in thresholds]
    s = summarize(df, parsed, campaign_sampler(out), campaign_exposure(out))
    s["complete"] = is_complete(out)
    s["rows"] = "realizations" if is_sequence(out) else "strikes"
    return df, parsed, s


def campaign_summary(out, thresholds=(), plot=None):
    """Read a campaign directory and summarise it (see :func:`summarize`).

    The result also says whether the campaign is complete (``"complete"``); an
    interrupted one is summarised from the rows it has, and says so. ``"rows"`` is
    ``"strikes"``, or ``"realizations"`` for a sequence campaign (re-contact or flock),
    whose ``"strikes"`` count is then its number of rows. ``plot``: a PNG path for
    :func:`plot_summary`.
    """
    df, parsed, s = load_summary(out, thresholds)
    if plot is not None:
        plot_summary(df, plot, parsed, s["sampler"])
    return s
