"""The statistics of a campaign's columns in memory bounded by a batch, whatever its size.

The rows are read in batches (:class:`FileSource`: each Parquet file in pieces of at most
:data:`BATCH_ROWS` rows, only the columns asked for) a few times; nothing of a batch is
kept after it is counted but these sums:

First pass, per floating-point column
    The count, NaN count, min and max; each batch's mean and sum of squared deviations M2
    (numpy's pairwise sums about the batch's own mean) of the values less the column's
    first value K, merged in row order by the update of Chan, Golub & LeVeque ("Algorithms
    for computing the sample variance", Am. Stat. 37 (1983) 242-247): the two-pass
    accuracy, with no loss to cancellation or to an offset large against the spread
    (the shift by K; batch means of x itself would carry |mean| eps each); the exceedance
    counts k = #{X > v} of the asked thresholds, per block of
    :data:`bladestrike.scene.sampling.BLOCK` rows too under a quasi-random sampler; the
    :data:`TAIL` largest values; and a histogram of the leading :data:`KEY_BITS` bits of
    each value's order-preserving integer key (:func:`sortable_keys`): 2^20 bins of relative
    width 2^-8, whose cumulative counts place every order statistic in one bin. Boolean
    columns: the count of true values, per block likewise.
Later passes
    Order statistics exactly: the values of the bins that hold the asked ranks are gathered
    and the rank selected among them; a bin of more than :data:`GATHER_BIN` values is
    histogrammed on its next KEY_BITS bits instead and gathered in the next pass (64-bit
    keys: at most four levels, the last a single value). Quantiles are numpy's ``"linear"``
    interpolation between the two order statistics around (N - 1) q
    (:func:`linear_quantiles`): the floats :func:`numpy.quantile` gives over the whole
    column. The figures' histogram (:data:`bladestrike.risk.figures.BINS` equal bins over
    [min, max], as ``numpy.histogram`` counts them) and, under a quasi-random sampler, the
    blocks' counts at the exceedance curve's points come from the second pass.

The exceedance curve is evaluated at the lower edges of the key histogram's bins holding the
ranks :func:`bladestrike.risk.figures.curve_ranks` spreads (k = #{X >= edge}, exact) and at
the largest values themselves (the TAIL largest are kept), so its tail is exact to the
last strike.

NaN values (a flock realization without a strike has no particle velocity) exceed no
threshold; a column holding any has NaN moments and quantiles, as numpy gives.

Memory: one batch of the columns read, per floating-point column 2^20 counts (8 MiB),
TAIL values and at most 12 GATHER_BIN gathered values (48 MiB), and under a quasi-random
sampler one count per block of BLOCK rows per threshold and per curve point (for
200,000,000 rows and 600 points: 24,415 blocks, 117 MiB a column). The passes run per
group of files and merge in file order (:func:`scan`), so a Dask cluster
(:mod:`bladestrike.risk.cluster`) computes the same floats as one process.
"""

import dataclasses
import functools
import math

import numpy as np

from ..kernels.column_sums import (
    CLASSIFY,
    GATHER,
    OUT_COUNT,
    OUT_HIGH,
    OUT_LOW,
    OUT_M2,
    OUT_MEAN,
    OUT_NAN,
    OUT_SIZE,
    bin_and_gather,
    column_sums,
)
from ..scene.sampling import BLOCK

#: Rows of one batch read.
BATCH_ROWS = 1 << 16
#: Leading key bits histogrammed per level (2^20 bins).
KEY_BITS = 20
#: Largest values of each column kept exactly (the exceedance curve's tail).
TAIL = 2000
#: Most values of one histogram bin gathered at once to select an order statistic.
GATHER_BIN = 1 << 19
#: The key bits below each level's bins, and the width of the levels' bins.
_SHIFTS = (44, 24, 4, 0)
_WIDTHS = (20, 20, 20, 4)
_SIGN = np.uint64(1 << 63)
#: The edges handed to the pass kernel when no figure histogram is asked for.
_NO_EDGES = np.zeros(2)


def sortable_keys(x):
    """uint64 keys of float64 values in their order: the sign bit set for positive values,
    every bit flipped for negative ones."""
    bits = np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)
    return np.where(bits & _SIGN, ~bits, bits | _SIGN)


def key_values(keys):
    """The float64 values of sortable keys (the inverse of :func:`sortable_keys`)."""
    keys = np.asarray(keys, dtype=np.uint64)
    return np.where(keys & _SIGN, keys ^ _SIGN, ~keys).view(np.float64)


def _interpolation(n, q):
    # The ranks a quantile interpolates between, and its weight t (linear_quantiles).
    q = np.asarray(q, dtype=float)
    virtual = (n - 1) * q
    below = np.floor(virtual)
    lo = below.astype(np.int64)
    hi = lo + 1
    top, neg = virtual >= n - 1, virtual < 0
    lo[top] = hi[top] = n - 1
    lo[neg] = hi[neg] = 0
    return lo, hi, virtual - below


def quantile_ranks(n, q):
    """The 0-based ranks whose order statistics the quantiles ``q`` of ``n`` values need."""
    lo, hi, _ = _interpolation(n, q)
    return np.unique(np.concatenate([lo, hi]))


def linear_quantiles(n, q, order_statistics):
    """numpy's ``"linear"`` quantiles (Hyndman & Fan's definition 7) of ``n`` values.

    ``order_statistics(ranks)`` returns the values at the given 0-based ranks (sorted, no
    repeats). The virtual index (n - 1) q, its clipping to [0, n - 1] and the
    interpolation a + (b - a) t, taken as b - (b - a) (1 - t) for t >= 0.5 (monotone in t),
    are evaluated as numpy >= 1.22 evaluates them, so the floats are those of
    :func:`numpy.quantile` over the whole column (tests/test_scan.py holds them).
    """
    lo, hi, t = _interpolation(n, q)
    ranks = quantile_ranks(n, q)
    at = dict(zip(ranks.tolist(), np.asarray(order_statistics(ranks), dtype=float).tolist()))
    a = np.array([at[r] for r in lo.tolist()])
    b = np.array([at[r] for r in hi.tolist()])
    diff = b - a
    return np.where(t >= 0.5, b - diff * (1.0 - t), a + diff * t)


@dataclasses.dataclass(frozen=True)
class ScanSpec:
    """What a scan computes.

    Attributes
    ----------
    kinds : dict
        Column name -> ``"f"`` (floating point) or ``"b"`` (boolean).
    thresholds : dict
        Column name -> tuple of thresholds v (exceedance counts #{X > v}).
    blocks : int or None
        Number of blocks of BLOCK rows to count per block (quasi-random sampler), or None.
    quantiles : tuple of float
        Probabilities q of the quantiles of every floating-point column.
    curve_ranks : callable or None
        ``curve_ranks(n)`` -> ranks of the exceedance curve's points; None: no figure data.
    plotted : tuple of str
        The floating-point columns whose figure data (histogram, curve) is computed.
    bins : int
        Bins of the figure's histogram.
    shifts : dict
        Column name -> a value K of the column that moments are accumulated about
        (x - K), so that an offset large against the spread costs no accuracy; set by
        :func:`scan` from the first rows.
    """

    kinds: dict
    thresholds: dict
    blocks: int = None
    quantiles: tuple = ()
    curve_ranks: object = None
    plotted: tuple = ()
    bins: int = 60
    shifts: dict = dataclasses.field(default_factory=dict)


class _Moments:
    # Count, mean and M2 of batches, merged in row order (module docstring).
    __slots__ = ("n", "mean", "m2")

    def __init__(self, n=0, mean=0.0, m2=0.0):
        self.n, self.mean, self.m2 = n, mean, m2

    def merge(self, n, mean, m2):
        if not n:
            return
        if not self.n:
            self.n, self.mean, self.m2 = n, mean, m2
            return
        total = self.n + n
        delta = mean - self.mean
        self.mean += delta * (n / total)
        self.m2 += m2 + delta * delta * (self.n * (n / total))
        self.n = total


def _top(values, extra):
    # The TAIL largest of ``values`` (the TAIL largest so far) and ``extra``: only the
    # values above the least kept can enter once TAIL are kept.
    if values.size >= TAIL:
        extra = extra[extra > values.min()]
    keep = np.concatenate([values, extra])
    return keep if keep.size <= TAIL else np.partition(keep, keep.size - TAIL)[-TAIL:]


class _First:
    """First-pass sums of one group of rows (module docstring); :meth:`merge` adds a later
    group's."""

    def __init__(self, spec):
        self.spec = spec
        self.rows = 0
        self.block_rows = None if spec.blocks is None else np.zeros(spec.blocks)
        self.cols = {}
        for c, kind in spec.kinds.items():
            thresholds = np.asarray(spec.thresholds.get(c, ()), dtype=float)
            col = {"count": 0, "nan": 0, "low": math.inf, "high": -math.inf, "batches": [],
                   "exceed": np.zeros(thresholds.size, dtype=np.int64), "v": thresholds,
                   "block_exceed": None if spec.blocks is None
                   else np.zeros((thresholds.size, spec.blocks))}
            if kind == "f":
                col.update(hist=np.zeros(1 << KEY_BITS, dtype=np.int64), tail=np.empty(0))
            self.cols[c] = col

    def add(self, batch):
        block = None if self.spec.blocks is None else batch["strike_id"] // BLOCK
        n = len(next(iter(batch.values())))
        self.rows += n
        if block is not None:
            self.block_rows += np.bincount(block, minlength=self.spec.blocks)
        for c, col in self.cols.items():
            if self.spec.kinds[c] == "f":
                self._add_floats(col, np.ascontiguousarray(batch[c], dtype=float),
                                 self.spec.shifts.get(c, 0.0), block)
                continue
            x = np.asarray(batch[c], dtype=float)
            col["count"] += x.size
            for j, v in enumerate(col["v"]):
                over = x > v
                col["exceed"][j] += int(np.count_nonzero(over))
                if block is not None:
                    col["block_exceed"][j] += np.bincount(block, weights=over,
                                                          minlength=self.spec.blocks)

    def _add_floats(self, col, x, shift, block):
        # One compiled sweep for the counts, extremes, moments and key bins
        # (kernels/column_sums.py); the moments are about the column's shift K
        # (ScanSpec.shifts), so batch means of x - K are of the spread's size and merging
        # them loses nothing to an offset.
        out = np.empty(OUT_SIZE)
        column_sums(x, x.view(np.uint64), shift, _SHIFTS[0], col["v"], col["exceed"],
                    col["hist"], out)
        n = int(out[OUT_COUNT])
        col["count"] += n
        col["nan"] += int(out[OUT_NAN])
        if not n:
            return
        col["low"], col["high"] = min(col["low"], out[OUT_LOW]), max(col["high"], out[OUT_HIGH])
        col["batches"].append((n, float(out[OUT_MEAN]), float(out[OUT_M2])))
        finite = x if n == x.size else x[~np.isnan(x)]
        if block is not None:
            block = block if n == x.size else block[~np.isnan(x)]
            for j, v in enumerate(col["v"]):
                col["block_exceed"][j] += np.bincount(block, weights=finite > v,
                                                      minlength=self.spec.blocks)
        col["tail"] = _top(col["tail"], finite)

    def merge(self, other):
        self.rows += other.rows
        if self.block_rows is not None:
            self.block_rows += other.block_rows
        for c, col in self.cols.items():
            o = other.cols[c]
            for key in ("count", "nan", "exceed"):
                col[key] = col[key] + o[key]
            if col["block_exceed"] is not None:
                col["block_exceed"] += o["block_exceed"]
            if "hist" in col:
                col["low"], col["high"] = min(col["low"], o["low"]), max(col["high"], o["high"])
                col["batches"] += o["batches"]
                col["hist"] += o["hist"]
                col["tail"] = _top(col["tail"], o["tail"])
        return self


class _Later:
    """Sums of a later pass of one group of rows: the values of the bins to gather, the
    histograms of the bins to refine, the figure's histogram and the blocks' curve counts."""

    def __init__(self, spec, requests):
        self.spec = spec
        self.requests = requests
        self.cols = {}
        for c, r in requests.items():
            todo = np.zeros(1 << KEY_BITS, dtype=np.uint8)
            todo[[p for lvl, p in r["gather"] if lvl == 0]] |= GATHER
            if r.get("edges") is not None:
                todo[r["classify"]] |= CLASSIFY
            self.cols[c] = {
                "gathered": {b: [] for b in r["gather"]},
                "refined": {b: np.zeros(1 << _WIDTHS[b[0] + 1], dtype=np.int64)
                            for b in r["refine"]},
                "todo": todo if todo.any() else todo[:0],
                "hist": np.zeros(0 if r.get("edges") is None else spec.bins, dtype=np.int64),
                "curve": None if r.get("curve") is None
                else np.zeros((spec.blocks, r["curve"].size + 1))}

    def add(self, batch):
        block = None if self.spec.blocks is None else batch["strike_id"] // BLOCK
        for c, r in self.requests.items():
            col = self.cols[c]
            x = np.ascontiguousarray(batch[c], dtype=float)
            # The figure's bins across an edge and the first level's gathering in one
            # compiled sweep.
            buffer = np.empty(x.size if col["todo"].size else 0)
            m = bin_and_gather(x, x.view(np.uint64), _SHIFTS[0], col["todo"], buffer,
                               col["hist"], r.get("edges", _NO_EDGES))
            if m:
                bins = sortable_keys(buffer[:m]) >> np.uint64(_SHIFTS[0])
                for level, prefix in col["gathered"]:
                    if level == 0:
                        col["gathered"][level, prefix].append(buffer[:m][bins == prefix])
            deeper = [b for b in col["gathered"] if b[0]] + list(col["refined"])
            if col["curve"] is None and not deeper:
                continue
            keep = ~np.isnan(x)
            x = x[keep]
            if col["curve"] is not None:
                at = np.searchsorted(r["curve"], x, side="left")
                width = r["curve"].size + 1
                col["curve"] += np.bincount(block[keep] * width + at,
                                            minlength=col["curve"].size).reshape(
                                                col["curve"].shape)
            if not deeper:
                continue
            keys = sortable_keys(x)
            for level, prefix in col["gathered"]:
                if level:
                    col["gathered"][level, prefix].append(
                        x[(keys >> np.uint64(_SHIFTS[level])) == np.uint64(prefix)])
            for level, prefix in col["refined"]:
                inside = keys[(keys >> np.uint64(_SHIFTS[level])) == np.uint64(prefix)]
                sub = (inside >> np.uint64(_SHIFTS[level + 1])) & np.uint64(
                    (1 << _WIDTHS[level + 1]) - 1)
                col["refined"][level, prefix] += np.bincount(
                    sub.astype(np.int64), minlength=1 << _WIDTHS[level + 1])

    def merge(self, other):
        for c, col in self.cols.items():
            o = other.cols[c]
            for b in col["gathered"]:
                col["gathered"][b] += o["gathered"][b]
            for b in col["refined"]:
                col["refined"][b] += o["refined"][b]
            col["hist"] += o["hist"]
            if col["curve"] is not None:
                col["curve"] += o["curve"]
        return self


def _read(spec, names):
    # The columns a pass reads: ``names``, and strike_id for the blocks of a quasi-random
    # sampler (or to count rows without another column).
    return (["strike_id"] if spec.blocks is not None or not names else []) + names


def _first_pass(source, spec, columns):
    out = _First(spec)
    for batch in source.batches(columns):
        out.add(batch)
    return out


def _later_pass(source, spec, columns, requests):
    out = _Later(spec, requests)
    for batch in source.batches(columns):
        out.add(batch)
    return out


def _locate(hist, ranks):
    # The bin of each rank (0-based, within the histogram's values) and its rank inside it.
    cum = np.cumsum(hist)
    bins = np.searchsorted(cum, ranks, side="right")
    return bins, ranks - (cum[bins] - hist[bins])


class _Ranks:
    # The order statistics of one column being narrowed down: rank -> (level, prefix, rank
    # inside the bin) until gathered, then rank -> value.
    def __init__(self, hist, ranks):
        bins, inside = _locate(hist, np.asarray(ranks, dtype=np.int64))
        self.hist = {(0, int(b)): int(hist[b]) for b in set(bins.tolist())}
        self.open = {int(r): (0, int(b), int(i)) for r, b, i in zip(ranks, bins, inside)}
        self.values = {}

    def requests(self):
        bins = {(lvl, p) for lvl, p, _ in self.open.values()}
        gather = {b for b in bins if self.hist[b] <= GATHER_BIN or b[0] == len(_SHIFTS) - 1}
        return {"gather": sorted(gather), "refine": sorted(bins - gather)}

    def update(self, col):
        for (level, prefix), parts in col["gathered"].items():
            values = np.concatenate(parts) if parts else np.empty(0)
            for r, (lvl, p, i) in list(self.open.items()):
                if (lvl, p) == (level, prefix):
                    self.values[r] = float(np.partition(values, i)[i])
                    del self.open[r]
        for (level, prefix), sub in col["refined"].items():
            for r, (lvl, p, i) in list(self.open.items()):
                if (lvl, p) != (level, prefix):
                    continue
                b, inside = _locate(sub, np.array([i]))
                child = (level + 1, (prefix << _WIDTHS[level + 1]) | int(b[0]))
                self.hist[child] = int(sub[b[0]])
                self.open[r] = (*child, int(inside[0]))


def histogram_index(v, edges):
    """The bin of equal ``edges`` that ``numpy.histogram`` puts each value ``v`` in (values
    inside [edges[0], edges[-1]]; the kernel's rule, :func:`bin_and_gather`)."""
    v = np.asarray(v, dtype=float)
    bins = edges.size - 1
    j = (((v - edges[0]) / (edges[-1] - edges[0])) * bins).astype(np.int64)
    j[j == bins] -= 1
    j[v < edges[j]] -= 1
    up = (v >= edges[np.minimum(j + 1, bins)]) & (j != bins - 1)
    j[up] += 1
    return j


def _figure_bins(hist, edges):
    # The figure's counts from the key bins that lie inside one of its bins, and the key
    # bins across an edge (or past the ends), whose values the next pass classifies one by
    # one. numpy's bin is monotone in the value, so a key bin whose least and greatest
    # float share a figure bin puts all its values there.
    bins = np.flatnonzero(hist)
    shift = np.uint64(_SHIFTS[0])
    lo = key_values(bins.astype(np.uint64) << shift)
    hi = key_values((bins.astype(np.uint64) << shift) | np.uint64((1 << _SHIFTS[0]) - 1))
    inside = (lo >= edges[0]) & (hi <= edges[-1])
    same = np.zeros(bins.size, dtype=bool)
    same[inside] = histogram_index(lo[inside], edges) == histogram_index(hi[inside], edges)
    counts = np.zeros(edges.size - 1, dtype=np.int64)
    np.add.at(counts, histogram_index(lo[same], edges), hist[bins[same]])
    return counts, bins[~same]


def _curve(col, ranks):
    # The exceedance curve's points v of one column and the counts k = #{X > v}: the lower
    # edge of the bin of each body rank (just below it: k = #{X >= edge}) and the TAIL
    # largest values themselves (module docstring).
    n = col["count"]
    tail = np.sort(col["tail"])
    cut = n - tail.size
    body = ranks[ranks < cut]
    bins = np.unique(_locate(col["hist"], body)[0])
    cum_before = np.cumsum(col["hist"]) - col["hist"]
    edges = key_values(bins.astype(np.uint64) << np.uint64(_SHIFTS[0]))
    v_body = np.nextafter(edges, -np.inf)
    k_body = n - cum_before[bins]
    top = np.unique(tail[ranks[ranks >= cut] - cut])
    k_top = tail.size - np.searchsorted(tail, top, side="right")
    v = np.concatenate([v_body, top])
    k = np.concatenate([k_body, k_top])
    order = np.argsort(v, kind="stable")
    v, k = v[order], k[order]
    first = np.concatenate([[True], v[1:] != v[:-1]])
    return v[first], k[first]


class Statistics:
    """What a scan found (see :func:`scan`): per column, its count, NaN count, min, max,
    moments, quantiles, threshold counts and figure data; ``rows``; and, under a quasi-random
    sampler, the complete blocks' counts."""

    def __init__(self, first, spec):
        self.spec = spec
        self.rows = first.rows
        self.complete = None if spec.blocks is None else np.flatnonzero(
            first.block_rows == BLOCK)
        self.columns = {}
        for c, col in first.cols.items():
            out = {k: col[k] for k in ("count", "nan", "exceed", "v")}
            if col["block_exceed"] is not None:
                out["block_exceed"] = col["block_exceed"][:, self.complete]
            if "hist" in col:
                m = _Moments()
                for batch in col["batches"]:
                    m.merge(*batch)
                out.update(low=col["low"], high=col["high"],
                           mean=m.mean + spec.shifts.get(c, 0.0) if m.n else math.nan,
                           std=math.sqrt(m.m2 / (m.n - 1)) if m.n > 1 else math.nan,
                           hist=col["hist"], tail=col["tail"])
            self.columns[c] = out


def scan(source, spec, mapper=map):
    """The statistics of ``spec`` over the rows of ``source`` (:class:`FileSource` or
    :class:`FrameSource`), in bounded memory (module docstring).

    ``mapper(function, parts)`` runs a pass over each part of the source (the built-in
    :func:`map` in this process, or a Dask client's map: :mod:`bladestrike.risk.cluster`);
    the parts' sums are merged in the source's order.

    Returns
    -------
    Statistics
    """
    parts = source.parts()
    columns = _read(spec, list(spec.kinds))
    reader = parts[0].batches(columns)
    head = next(reader, None)
    reader.close()                        # its file closes now, not when collected
    shifts = {}
    for c, kind in spec.kinds.items():
        x = np.empty(0) if head is None else np.asarray(head[c], dtype=float)
        finite = x[np.isfinite(x)]
        shifts[c] = float(finite[0]) if kind == "f" and finite.size else 0.0
    spec = dataclasses.replace(spec, shifts=shifts)
    firsts = list(mapper(functools.partial(_first_pass, spec=spec, columns=columns), parts))
    first = firsts[0]
    for other in firsts[1:]:
        first.merge(other)
    stats = Statistics(first, spec)
    floats = [c for c, k in spec.kinds.items() if k == "f"]
    narrow = {}
    for c in floats:
        st = stats.columns[c]
        n = st["count"]
        ranks = quantile_ranks(n, spec.quantiles) if n and not st["nan"] and spec.quantiles \
            else np.empty(0, dtype=np.int64)
        narrow[c] = _Ranks(st["hist"], ranks)
        if spec.curve_ranks is not None and n and c in spec.plotted:
            st["curve_v"], st["curve_k"] = _curve(st, np.asarray(spec.curve_ranks(n)))
    first_later = True
    while True:
        requests = {}
        for c in floats:
            r = narrow[c].requests()
            st = stats.columns[c]
            if first_later and "curve_v" in st:
                r["edges"] = np.histogram_bin_edges([], bins=spec.bins,
                                                    range=(st["low"], st["high"]))
                st["figure_inside"], r["classify"] = _figure_bins(st["hist"], r["edges"])
                if spec.blocks is not None:
                    r["curve"] = st["curve_v"]
            if r["gather"] or r["refine"] or "edges" in r:
                requests[c] = r
        if not requests:
            break
        laters = list(mapper(functools.partial(_later_pass, spec=spec, requests=requests,
                                               columns=_read(spec, list(requests))), parts))
        later = laters[0]
        for other in laters[1:]:
            later.merge(other)
        for c, col in later.cols.items():
            narrow[c].update(col)
            st = stats.columns[c]
            if col["hist"].size:
                st["figure_hist"] = st.pop("figure_inside") + col["hist"]
                st["figure_edges"] = requests[c]["edges"]
            if col["curve"] is not None:
                # Blocks' counts of X > v_i: the rows past each point, summed from the top.
                counts = col["curve"][:, ::-1].cumsum(axis=1)[:, ::-1][:, 1:]
                st["curve_block_k"] = counts[stats.complete]
        first_later = False
    for c in floats:
        st = stats.columns[c]
        if st["count"] and not st["nan"] and spec.quantiles:
            st["quantiles"] = linear_quantiles(
                st["count"], spec.quantiles,
                lambda ranks, values=narrow[c].values: [values[int(r)] for r in ranks])
        else:
            st["quantiles"] = np.full(len(spec.quantiles), math.nan)
    return stats


class FrameSource:
    """Rows held in a pandas DataFrame, as batches of BATCH_ROWS rows."""

    def __init__(self, df):
        self.df = df

    def parts(self):
        return [self]

    def batches(self, columns):
        for lo in range(0, max(len(self.df), 1), BATCH_ROWS):
            yield {c: self.df[c].to_numpy()[lo:lo + BATCH_ROWS] for c in columns}


class FileSource:
    """The chunk files ``names`` of the campaign directory ``url``, read in batches of at
    most BATCH_ROWS rows of the columns asked for."""

    def __init__(self, url, names, groups=1):
        self.url, self.names, self.groups = str(url), list(names), groups

    def parts(self):
        k = max(1, min(self.groups, len(self.names)))
        cuts = np.linspace(0, len(self.names), k + 1).round().astype(int)
        return [FileSource(self.url, self.names[a:b]) for a, b in zip(cuts[:-1], cuts[1:])]

    def batches(self, columns):
        import pyarrow.parquet as pq

        from ..campaign.store import Store

        store = Store(self.url)
        for name in self.names:
            with store.fs.open_input_file(store.path(name)) as f:
                for rb in pq.ParquetFile(f).iter_batches(batch_size=BATCH_ROWS,
                                                         columns=columns):
                    yield {c: rb.column(c).to_numpy(zero_copy_only=False) for c in columns}


def block_count(strikes):
    """Blocks of BLOCK rows that ``strikes`` rows fill or start."""
    return -(-int(strikes) // BLOCK)
