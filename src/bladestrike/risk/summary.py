"""Statistics of a campaign: moments, quantiles and exceedance probabilities, read in
bounded memory (:mod:`bladestrike.risk.scan`), from the estimators of
:mod:`bladestrike.risk.statistics`."""

import math

import numpy as np

from ..campaign import (
    campaign_exposure,
    campaign_files,
    campaign_mode_count,
    campaign_sampler,
    is_complete,
    is_sequence,
)
from ..outputs import COLUMNS
from ..scene.sampling import BLOCK
from .scan import FileSource, FrameSource, ScanSpec, block_count, scan
from .statistics import output_columns, parse_threshold, proportion

QUANTILES = (0.01, 0.05, 0.50, 0.95, 0.99, 0.999)


def summary_spec(dtypes, thresholds=(), sampler="random", strikes=0, figure=False):
    """The :class:`~bladestrike.risk.scan.ScanSpec` of a summary: every output column of
    ``dtypes`` (name -> numpy dtype), the (column, value) ``thresholds``, the blocks of a
    quasi-random ``sampler`` over ``strikes`` rows, and with ``figure`` the figures' data."""
    from .figures import BINS, curve_ranks

    kinds = {c: "b" if np.dtype(dtypes[c]) == bool else "f" for c in output_columns(dtypes)}
    values = {c: (0.5,) if k == "b" else () for c, k in kinds.items()}
    for name, value in thresholds:
        values[name] = (*values[name], value)
    return ScanSpec(kinds=kinds, thresholds=values,
                    blocks=None if sampler == "random" else block_count(strikes),
                    quantiles=QUANTILES, curve_ranks=curve_ranks if figure else None,
                    plotted=tuple(c for c in kinds if np.dtype(dtypes[c]).kind == "f"),
                    bins=BINS)


def summarize(df, thresholds=(), sampler="random", exposure=None):
    """Statistics of every output column of the rows ``df`` (a pandas DataFrame) and the
    exceedance of each threshold: :func:`summary_of` their scan."""
    spec = summary_spec(dict(df.dtypes), thresholds, sampler,
                        int(df["strike_id"].max()) + 1 if len(df) else 0)
    return summary_of(scan(FrameSource(df), spec), thresholds, sampler, exposure)


def summary_of(stats, thresholds=(), sampler="random", exposure=None):
    """The summary of a scan (:func:`bladestrike.risk.scan.scan` of :func:`summary_spec`).

    ``sampler`` is the campaign's (:data:`bladestrike.validation.SAMPLERS`): for a
    quasi-random one the probabilities, standard errors and intervals come from the
    complete blocks (:mod:`bladestrike.risk.statistics`), and the result says how many
    (``"replicates"``). With an ``exposure`` (:class:`bladestrike.scene.exposure.Exposure`)
    each threshold also gets its exceedance frequency per hour and, with hours, the
    probability of at least one exceedance over them, with intervals
    (:meth:`Exposure.rates`).

    Returns
    -------
    dict
        ``{"strikes": N, "sampler": ..., "interval": "wilson" or "rqmc-t", "quantiles":
        "exact", "columns": {name: {unit, count, mean, std, q1, q5, q50, q95, q99,
        q99.9}}, "thresholds": [{column, value, exceedances, probability, std_error,
        ci95_low, ci95_high}]}``. A boolean column (``linear_validity_exceeded``) has
        ``{unit, count, true, fraction, ci95_low, ci95_high}`` instead. Counts,
        exceedances and intervals are exact; means and standard deviations merge the
        batches' (Chan et al.; :mod:`bladestrike.risk.scan`), within a few N eps of a
        two-pass evaluation; quantiles are exact order statistics interpolated as
        :func:`numpy.quantile` does.
    """
    blocks = stats.complete
    used = dict.fromkeys(stats.columns, 0)
    stats_out = {}
    for c, st in stats.columns.items():
        block_k = st.get("block_exceed")
        if stats.spec.kinds[c] == "b":
            k, p, _, lo, hi = proportion(st["exceed"][0], st["count"],
                                         None if block_k is None else block_k[0])
            used[c] = 1
            stats_out[c] = {"unit": COLUMNS[c].unit, "count": stats.rows, "true": k,
                            "fraction": p, "ci95_low": lo, "ci95_high": hi}
            continue
        n = st["count"] + st["nan"]
        nan = bool(st["nan"])
        stats_out[c] = {"unit": COLUMNS[c].unit, "count": int(n),
                        "mean": math.nan if nan else float(st["mean"]),
                        "std": math.nan if nan or n < 2 else float(st["std"]),
                        **{f"q{100 * p:g}": float(v) for p, v in zip(QUANTILES,
                                                                     st["quantiles"])}}
    out = []
    for name, value in thresholds:
        st = stats.columns[name]
        j = used[name]
        used[name] += 1
        block_k = st.get("block_exceed")
        k, p, se, lo, hi = proportion(st["exceed"][j], stats.rows,
                                      None if block_k is None else block_k[j])
        out.append({"column": name, "value": value, "exceedances": k, "probability": p,
                    "std_error": se, "ci95_low": lo, "ci95_high": hi,
                    **({} if exposure is None else exposure.rates(p, lo, hi))})
    s = {"strikes": stats.rows, "sampler": sampler,
         "interval": "wilson" if blocks is None else "rqmc-t", "quantiles": "exact",
         "columns": stats_out, "thresholds": out}
    if blocks is not None:
        s["replicates"] = len(blocks)
    if exposure is not None:
        s["exposure"] = exposure.describe()
    return s


def mode_count_line(record):
    """One line on a mode count chosen by ``modes = "auto"`` (its record)."""
    n = record["chosen"]
    return (f'modes = "auto": {n} modes (outputs changed by {record["reached"]:.2g} of their '
            f"scale from {n} to {2 * n} modes, tolerance {record['tolerance']:g}; pilot of "
            f"{record['pilot_rows']} rows)")


def format_summary(s):
    """The summary as a readable text table."""
    keys = ["mean", "std"] + [f"q{100 * p:g}" for p in QUANTILES]
    rows = s.get("rows", "strikes")
    lines = [f"{s['strikes']:,} {rows}" + ("" if s.get("complete", True) else
             "  (WARNING: the campaign is incomplete; these are the rows written so far — "
             "finish it with `bladestrike run ... --resume`)"),
             f"{'column':26s}{'unit':>7s}" + "".join(f"{k:>13s}" for k in keys)]
    if "mode_count" in s:
        lines.insert(1, mode_count_line(s["mode_count"]))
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


def plot_summary(stats, path, thresholds=()):
    """Histogram and exceedance curve P(X > x) with its 95 % band of every output column,
    as a grid of panels (:func:`bladestrike.risk.figures.campaign_figure`), into a PNG."""
    from .figures import campaign_figure, save_png

    sampler = "random" if stats.complete is None else "quasi-random"
    save_png(campaign_figure(stats, thresholds,
                             f"campaign summary: {stats.rows:,} rows, sampler {sampler}"), path)


def load_summary(out, thresholds=(), figure=False, mapper=map):
    """The scan of a campaign directory (:func:`bladestrike.risk.scan.scan`; with
    ``figure`` the figures' data too), its parsed thresholds and its summary
    (:func:`campaign_summary`). ``mapper``: see :func:`bladestrike.risk.scan.scan`."""
    names, schema, manifest = campaign_files(out)
    dtypes = {f.name: f.type.to_pandas_dtype() for f in schema}
    parsed = [parse_threshold(t, output_columns(dtypes)) for t in thresholds]
    sampler = campaign_sampler(out)
    spec = summary_spec(dtypes, parsed, sampler, manifest["strikes"], figure)
    source = FileSource(out, names, groups=getattr(mapper, "groups", 1))
    stats = scan(source, spec, mapper)
    s = summary_of(stats, parsed, sampler, campaign_exposure(out))
    s["complete"] = is_complete(out)
    s["rows"] = "realizations" if is_sequence(out) else "strikes"
    mode_count = campaign_mode_count(out)
    if mode_count is not None:
        s["mode_count"] = mode_count
    return stats, parsed, s


def campaign_summary(out, thresholds=(), plot=None, scheduler=None):
    """Read a campaign directory and summarise it (see :func:`summary_of`), in memory
    bounded whatever its size (:mod:`bladestrike.risk.scan`).

    The result also says whether the campaign is complete (``"complete"``); an
    interrupted one is summarised from the rows it has, and says so. ``"rows"`` is
    ``"strikes"``, or ``"realizations"`` for a sequence campaign (re-contact or flock),
    whose ``"strikes"`` count is then its number of rows. ``plot``: a PNG path for
    :func:`plot_summary`. ``scheduler``: a Dask scheduler address, whose workers read the
    files (:mod:`bladestrike.risk.cluster`; the same numbers).
    """
    from .cluster import mapper_for

    with mapper_for(scheduler) as mapper:
        stats, parsed, s = load_summary(out, thresholds, figure=plot is not None,
                                        mapper=mapper)
    if plot is not None:
        plot_summary(stats, plot, parsed)
    return s
