"""Numba kernel: one batch of a campaign column into the first-pass sums of
:mod:`bladestrike.risk.scan`, in two sweeps over the values.

First sweep, per value x (NaN counted and skipped): min and max; the sum of y = x - K
(the column's shift) by Neumaier's compensated summation (A. Neumaier, ZAMM 54 (1974)
39-51: the rounding error of each addition carried in a second sum, so the batch sum is
within about 2 eps of exact whatever its length); the count of x > v for each threshold v;
and the bin of the value's leading KEY_BITS sortable-key bits (the sign bit set for x >= 0,
every bit flipped for x < 0) counted in ``hist``. Second sweep: M2 = sum (y - mean)^2 about
the batch's mean, compensated the same way.
"""

import numpy as np

from .._jit import kernel

#: Slots of ``out`` (float64 array of OUT_SIZE).
OUT_COUNT, OUT_NAN, OUT_LOW, OUT_HIGH, OUT_MEAN, OUT_M2 = range(6)
OUT_SIZE = 6
_SIGN = np.uint64(1 << 63)


@kernel
def column_sums(x, bits, shift, key_shift, thresholds, exceed, hist, out):
    """Add one batch of a column to its sums.

    Parameters
    ----------
    x : float64 array (N,)
        The values.
    bits : uint64 array (N,)
        The same values' bits (``x.view(np.uint64)``).
    shift : float
        K, the value the moments are taken about.
    key_shift : int
        Key bits below the histogram's bins (64 - KEY_BITS).
    thresholds : float64 array (M,)
        The thresholds v.
    exceed : int64 array (M,)
        Counts of x > v, added to.
    hist : int64 array (2^KEY_BITS,)
        Counts of the key bins, added to.
    out : float64 array (OUT_SIZE,)
        Written: count, NaN count, min, max, mean and M2 of the batch's y = x - K (mean
        and M2 0 without a value).
    """
    n = 0
    nan = 0
    low = np.inf
    high = -np.inf
    total = 0.0
    carry = 0.0
    key_shift = np.uint64(key_shift)
    for i in range(x.shape[0]):
        v = x[i]
        if v != v:
            nan += 1
            continue
        n += 1
        low = min(low, v)
        high = max(high, v)
        y = v - shift
        t = total + y
        if abs(total) >= abs(y):
            carry += (total - t) + y
        else:
            carry += (y - t) + total
        total = t
        for j in range(thresholds.shape[0]):
            if v > thresholds[j]:
                exceed[j] += 1
        b = bits[i]
        key = (~b) if b & _SIGN else (b | _SIGN)
        hist[key >> key_shift] += 1
    mean = (total + carry) / n if n else 0.0
    total = 0.0
    carry = 0.0
    for i in range(x.shape[0]):
        v = x[i]
        if v != v:
            continue
        d = (v - shift) - mean
        y = d * d
        t = total + y
        if total >= y:
            carry += (total - t) + y
        else:
            carry += (y - t) + total
        total = t
    out[OUT_COUNT] = n
    out[OUT_NAN] = nan
    out[OUT_LOW] = low
    out[OUT_HIGH] = high
    out[OUT_MEAN] = mean
    out[OUT_M2] = total + carry


#: Flags of a key bin in a later pass's table (:func:`bin_and_gather`).
GATHER, CLASSIFY = 1, 2


@kernel
def bin_and_gather(x, bits, key_shift, todo, gathered, hist, edges):
    """One batch of a column into a later pass of :mod:`bladestrike.risk.scan`, in one sweep.

    Each value x (NaN skipped) whose key bin ``todo`` flags GATHER is copied to
    ``gathered``; one whose key bin it flags CLASSIFY is counted in the equal bins of
    ``edges`` that hold it, as ``numpy.histogram`` assigns it (its index from
    (x - first) / (last - first) times the bin count, moved one bin down or up where that
    lands across an edge, the last bin closed). (The key bins inside one figure bin are
    counted from the first pass's histogram: only those across an edge are classified
    value by value.)

    Parameters
    ----------
    x, bits : float64 array (N,), uint64 array (N,)
        The values and their bits.
    key_shift : int
        Key bits below the bins of ``todo``.
    todo : uint8 array (2^KEY_BITS,) or (0,)
        GATHER and CLASSIFY flags of each key bin (an empty array: nothing to do).
    gathered : float64 array (N,)
        Receives the gathered values, in order.
    hist : int64 array (B,)
        Counts of the B bins of ``edges`` (B + 1 edges), added to.
    edges : float64 array (B + 1,)
        Equal bins' edges (``numpy.histogram_bin_edges`` over the column's [min, max]).

    Returns
    -------
    int
        The number of values gathered.
    """
    if todo.shape[0] == 0:
        return 0
    bins = hist.shape[0]
    first = edges[0]
    last = edges[edges.shape[0] - 1]
    width = last - first
    key_shift = np.uint64(key_shift)
    m = 0
    for i in range(x.shape[0]):
        v = x[i]
        if v != v:
            continue
        b = bits[i]
        key = (~b) if b & _SIGN else (b | _SIGN)
        flags = todo[key >> key_shift]
        if flags == 0:
            continue
        if flags & GATHER:
            gathered[m] = v
            m += 1
        if flags & CLASSIFY and first <= v <= last:
            j = int(((v - first) / width) * bins)
            if j == bins:
                j -= 1
            if v < edges[j]:
                j -= 1
            elif j != bins - 1 and v >= edges[j + 1]:
                j += 1
            hist[j] += 1
    return m
