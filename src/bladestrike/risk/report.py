"""A campaign as one self-contained HTML page: ``bladestrike report DIR --out report.html``.

The page holds the campaign's provenance (directory, rows, complete or not, the version
that wrote it, seed, sampler, chunk size, scene digest, the UTC times it started and
finished as its manifest records them, the modal model, the exposure) and its scene text;
the summary table of :func:`bladestrike.risk.summary.summarize` (moments, quantiles, the
thresholds' exceedance probabilities with their intervals and rates, the flagged fractions
of boolean columns); the figure of :func:`bladestrike.risk.figures.campaign_figure`
(histograms, exceedance curves on log axes with their 95 % bands); and, for each
sensitivity result given (the JSON of ``bladestrike sensitivity --json``), its table and
bars; and for each rare-exceedance result given (the JSON of ``bladestrike probability
--json``, or the ``_result.json`` of its ``--out`` directory), its estimate, interval, the
interval's kind and the independent replicates behind it. Pictures are inline PNGs
(``data:`` URIs) and the style is inline: the page loads nothing from anywhere. Every number
of a table is also in its cell's ``data-value`` attribute at full precision (Python's repr of
the float), so that a program reads back exactly what the summary computed.
"""

import html
import json
import math
import time
from pathlib import Path

from .._version import __version__
from ..outputs import COLUMNS, OUTPUT_COLUMNS

_STYLE = """
body { font-family: sans-serif; max-width: 1120px; margin: 1.5em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.15em; margin-top: 1.6em;
     border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }
th { background: #f2f2f2; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
table.kv td.num { text-align: left; } table.kv th { font-weight: normal; white-space: nowrap; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.6em; font-size: 0.85em;
      overflow-x: auto; }
img { max-width: 100%; } .warning { background: #fff3cd; border: 1px solid #e0c060;
      padding: 0.5em 0.8em; } .note { color: #555; font-size: 0.9em; }
"""

#: Keys of a sensitivity result (``bladestrike sensitivity --json``) the page reads.
SENSITIVITY_INDEX_KEYS = ("first_order", "first_order_ci", "total", "total_ci")


def _read_json(what, path):
    # The JSON object in a file; ValueError naming ``what`` where it cannot be read.
    try:
        return json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"{what} {path}: cannot read it: {exc.strerror}") from None
    except ValueError as exc:
        raise ValueError(f"{what} {path}: not JSON ({exc})") from None


def load_sensitivity(path):
    """A sensitivity result (the JSON of ``bladestrike sensitivity --json``) from a file,
    checked for the keys the report reads; ValueError naming ``sensitivity`` otherwise."""
    s = _read_json("sensitivity", path)
    ok = (isinstance(s, dict) and s.get("output") in OUTPUT_COLUMNS
          and isinstance(s.get("evaluations"), int) and isinstance(s.get("inputs"), dict)
          and s["inputs"] and all(isinstance(v, dict) and all(k in v for k in
                                                             SENSITIVITY_INDEX_KEYS)
                                  for v in s["inputs"].values()))
    if not ok:
        raise ValueError(f"sensitivity {path}: not the JSON of `bladestrike sensitivity "
                         f"--json` (keys output, evaluations, inputs with "
                         f"{', '.join(SENSITIVITY_INDEX_KEYS)})")
    return s


#: Keys of a probability result (``bladestrike probability --json``) the page reads.
PROBABILITY_KEYS = ("event", "method", "probability", "cov", "ci95_low", "ci95_high",
                    "interval", "replicates", "evaluations", "target_reached")


def load_probability(path):
    """A rare-exceedance result (the JSON of ``bladestrike probability --json``) from a file,
    checked for the keys the report reads; ValueError naming ``probability`` otherwise."""
    from .probability import INTERVALS

    r = _read_json("probability", path)
    if not (isinstance(r, dict) and all(k in r for k in PROBABILITY_KEYS)
            and r["interval"] in INTERVALS):
        raise ValueError(f"probability {path}: not the JSON of `bladestrike probability "
                         f"--json` (keys {', '.join(PROBABILITY_KEYS)}; written by this "
                         f"version)")
    return r


def _check_paths(directory, out):
    from ..campaign.parquet import MANIFEST
    from ..campaign.store import Store

    store = Store(directory)
    kind = store.kind()
    if kind == "missing":
        raise ValueError(f"dir {directory} does not exist")
    if kind != "directory" or MANIFEST not in store.names():
        raise ValueError(f"dir {directory} is not a campaign directory (no {MANIFEST}; "
                         f"write one with `bladestrike run`)")
    from ..atomic import writable

    return writable("out", out)


def campaign_report(directory, out, thresholds=(), sensitivity=(), scheduler=None,
                    probability=()):
    """Write the report of a campaign directory as one self-contained HTML file.

    Parameters
    ----------
    directory : path or URL
        A campaign directory (``bladestrike run``).
    out : path
        The HTML file (local), written atomically: whole, or not at all.
    thresholds : sequence of str
        ``COLUMN=VALUE`` exceedances for the table and the figure, as ``summary``'s.
    sensitivity : sequence of path
        Files holding sensitivity results (``bladestrike sensitivity --json``).
    scheduler : str, optional
        A Dask scheduler address whose workers read the campaign
        (:mod:`bladestrike.risk.cluster`); the same page.
    probability : sequence of path
        Files holding rare-exceedance results (``bladestrike probability --json``).

    Returns
    -------
    dict
        ``path``, ``bytes`` (size of the page), ``seconds`` (time to build and write it).
    """
    from ..atomic import atomic_path
    from ..campaign import campaign_provenance
    from .cluster import mapper_for
    from .summary import load_summary

    t0 = time.perf_counter()
    out = _check_paths(directory, out)
    results = [load_sensitivity(p) for p in sensitivity]
    rare = [load_probability(p) for p in probability]
    with mapper_for(scheduler) as mapper:
        stats, parsed, summary = load_summary(directory, thresholds, figure=True,
                                              mapper=mapper)
    page = render(directory, summary, campaign_provenance(directory), stats, parsed, results,
                  rare)
    with atomic_path(out) as tmp:
        tmp.write_text(page, encoding="utf-8")
    return {"path": str(out), "bytes": len(page.encode()),
            "seconds": time.perf_counter() - t0}


def _cell(value, fmt=".6g"):
    # A table cell: the number as read, and at full precision in data-value.
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return f"<td>{html.escape(str(value))}</td>"
    if isinstance(value, int):
        return f'<td class="num" data-value="{value}">{value:,}</td>'
    v = float(value)
    shown = "nan" if math.isnan(v) else format(v, fmt)
    return f'<td class="num" data-value="{v!r}">{shown}</td>'


def _table(table_id, head, rows):
    # rows: lists of ready cells (<td>...</td>) or plain values; no head: a key-value table.
    cells = "".join(f"<th>{html.escape(h)}</th>" for h in head or ())
    thead = f"<thead><tr>{cells}</tr></thead>" if head else ""
    body = "".join("<tr>" + "".join(c if isinstance(c, str) and c.startswith(("<td", "<th"))
                                    else _cell(c) for c in row) + "</tr>\n" for row in rows)
    kind = "" if head else ' class="kv"'
    return f'<table id="{table_id}"{kind}>{thead}<tbody>\n{body}</tbody></table>'


def _compact(value):
    # A list of one value repeated (the damping of every mode) as that value once.
    if isinstance(value, list) and value and all(v == value[0] for v in value):
        return f"{value[0]} (every mode)"
    return value


def _provenance(directory, s, prov):
    m, meta = prov["manifest"], prov["metadata"]
    modal = json.loads(meta.get("modal_model", "{}"))
    exposure = json.loads(meta.get("exposure", "null"))
    recorded = "not recorded (written before runs recorded their times)"
    rows = [("directory", str(directory)),
            (s["rows"], s["strikes"]),
            ("complete", "yes" if s["complete"] else "no: rows written so far"),
            ("written by bladestrike", meta.get("version", m.get("version", ""))),
            ("seed", m.get("seed")), ("sampler", s["sampler"]),
            ("chunk size", m.get("chunk_size")), ("scene SHA-256", m.get("scene_sha256")),
            ("started (UTC)", m.get("started", recorded)),
            ("finished (UTC)", m.get("finished", recorded if s["complete"] else "not yet")),
            ("modal model", ", ".join(f"{k} {_compact(v)}" for k, v in modal.items()
                                      if k != "frequencies_hz")),
            ("frequencies [Hz]", ", ".join(f"{f:.6g}" for f in modal.get("frequencies_hz",
                                                                         [])) or "per speed"),
            ("exposure", "none" if exposure is None else
             ", ".join(f"{k} {v:g}" for k, v in exposure.items())),
            ("report made", f"{time.strftime('%Y-%m-%dT%H:%M:%S+00:00', time.gmtime())} "
                            f"by bladestrike {__version__}")]
    return _table("provenance", None, [[f"<th>{html.escape(k)}</th>", v] for k, v in rows])


def _summary_tables(s):
    keys = ["mean", "std", "q1", "q5", "q50", "q95", "q99", "q99.9"]
    stats = [[f"<td>{html.escape(c)}</td>", st["unit"], st["count"], *(st[k] for k in keys)]
             for c, st in s["columns"].items() if "fraction" not in st]
    parts = ["<h2>Summary</h2>",
             _table("summary", ["column", "unit", "count", *keys], stats)]
    kind = "randomised-QMC t" if s["interval"] == "rqmc-t" else "Wilson"
    if s["thresholds"]:
        rated = "rate_per_hour" in s["thresholds"][0]
        over = "probability_over_exposure" in s["thresholds"][0]
        head = ["column", "value", "exceedances", "probability", "std error", "ci95 low",
                "ci95 high"] + (["per hour", "per hour low", "per hour high"] if rated else []) \
            + (["over exposure", "low", "high"] if over else [])
        rows = [[f"<td>{html.escape(t['column'])}</td>", t["value"], t["exceedances"],
                 t["probability"], t["std_error"], t["ci95_low"], t["ci95_high"],
                 *((t["rate_per_hour"], t["rate_ci95_low"], t["rate_ci95_high"])
                   if rated else ()),
                 *((t["probability_over_exposure"], t["probability_over_exposure_ci95_low"],
                    t["probability_over_exposure_ci95_high"]) if over else ())]
                for t in s["thresholds"]]
        parts += [f"<h2>Exceedance probabilities (95 % {kind} intervals)</h2>",
                  _table("thresholds", head, rows)]
    flags = [[f"<td>{html.escape(c)}</td>", st["true"], st["count"], st["fraction"],
              st["ci95_low"], st["ci95_high"]]
             for c, st in s["columns"].items() if "fraction" in st]
    if flags:
        parts += [f"<h2>Flagged fractions (95 % {kind} intervals)</h2>",
                  _table("flags", ["column", "true", "of", "fraction", "ci95 low",
                                   "ci95 high"], flags),
                  '<p class="note">' + "<br>".join(
                      f"{html.escape(c)}: {html.escape(COLUMNS[c].description)}"
                      for c, st in s["columns"].items() if "fraction" in st) + "</p>"]
    if s["interval"] == "rqmc-t":
        parts.append(f'<p class="note">Sampler {html.escape(s["sampler"])}: probabilities and '
                     f'intervals from {s["replicates"]} independent scrambles (complete '
                     f'blocks), Student t.</p>')
    return parts


def _sensitivity_section(i, r):
    from .figures import png_base64, sensitivity_figure

    rows = [[f"<td>{html.escape(name)}</td>", v["first_order"], *v["first_order_ci"],
             v["total"], *v["total_ci"]] for name, v in r["inputs"].items()]
    return [f"<h3>{html.escape(r['output'])} [{html.escape(COLUMNS[r['output']].unit)}]: "
            f"{r['evaluations']:,} evaluations</h3>",
            _table(f"sensitivity-{i}", ["input", "first order", "low", "high", "total",
                                        "low", "high"], rows),
            f'<img alt="Sobol\' indices of {html.escape(r["output"])}" '
            f'src="data:image/png;base64,{png_base64(sensitivity_figure(r))}">']


def _probability_section(rare):
    from .probability import INTERVALS

    rows = [[f"<td>{html.escape(r['event'])}</td>", r["method"], r["probability"], r["cov"],
             r["ci95_low"], r["ci95_high"], r["interval"], r["replicates"],
             r.get("pilot_replicates", "-"), r["evaluations"],
             "yes" if r["target_reached"] else "no"] for r in rare]
    kinds = sorted({r["interval"] for r in rare})
    return ["<h2>Rare exceedances (bladestrike probability)</h2>",
            _table("probability", ["event", "method", "probability", "cov", "ci95 low",
                                   "ci95 high", "interval", "replicates", "pilot",
                                   "strikes", "target cov reached"], rows),
            '<p class="note">' + "<br>".join(f"{html.escape(k)}: {html.escape(INTERVALS[k])}"
                                              for k in kinds)
            + "<br>replicates: independent subset runs, or the points of an importance or "
              "crude estimate.</p>"]


def render(directory, s, prov, stats, thresholds, sensitivity=(), probability=()):
    """The report page (HTML text) of a campaign: its summary ``s`` and scan ``stats``
    with the figures' data (:func:`bladestrike.risk.summary.load_summary`), provenance
    (:func:`bladestrike.campaign.campaign_provenance`), parsed ``thresholds``,
    sensitivity results and rare-exceedance results."""
    from .figures import campaign_figure, png_base64

    title = f"bladestrike campaign report: {directory}"
    parts = [f"<h1>{html.escape(title)}</h1>",
             f'<p class="note">{s["strikes"]:,} {s["rows"]}, sampler '
             f'{html.escape(s["sampler"])}</p>']
    if not s["complete"]:
        parts.append('<p class="warning">The campaign is incomplete: these are the rows '
                     'written so far (finish it with <code>bladestrike run ... --resume'
                     '</code>).</p>')
    parts += ["<h2>Provenance</h2>", _provenance(directory, s, prov), "<h2>Scene</h2>",
              f"<pre>{html.escape(prov['metadata'].get('scene', '(no chunk written yet)'))}"
              f"</pre>"]
    parts += _summary_tables(s)
    if any("figure_hist" in stats.columns[c] for c in stats.spec.plotted):
        fig = campaign_figure(stats, thresholds)
        parts += ["<h2>Histograms and exceedance curves</h2>",
                  '<p class="note">P(X &gt; x) on a logarithmic axis (x too where the column '
                  'is positive and spans more than three decades), with the 95 % band of the '
                  'same intervals as the tables; dashed lines and points: the thresholds '
                  'and their intervals.</p>',
                  f'<img alt="histograms and exceedance curves" '
                  f'src="data:image/png;base64,{png_base64(fig)}">']
    if sensitivity:
        parts.append("<h2>Sensitivity: Sobol' indices (95 % bootstrap intervals)</h2>")
        for i, r in enumerate(sensitivity):
            parts += _sensitivity_section(i, r)
    if probability:
        parts += _probability_section(probability)
    body = "\n".join(parts)
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head>"
            f"<body>\n{body}\n</body></html>\n")
