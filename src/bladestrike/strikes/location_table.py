"""Location tables of the window maxima of strikes on a beam at rest.

A batch of at least :data:`MIN_STRIKES` rigid (restitution) strikes on a beam at rest
takes each strike's window maxima from a table over the impact location wherever the
table certifies them, and from the full peak search elsewhere
(:mod:`bladestrike.kernels.location_table` gives the bound and why it holds). A table belongs to one
beam at one speed, damping, window and tolerance. Its nodes are filled as batches need
them, at :data:`NODE_RTOL` times the tolerance, and kept for the next batch: a campaign
fills them in its first chunk. The last :data:`KEPT` tables are kept.

Each strike's maximum is certified to the same tolerance on either path; the two paths can
differ in the last bits of the maximum, so the rule that picks them depends only on the
batch (its impact model, its state and its size), never on what was computed before.
"""

import threading
from collections import OrderedDict

import numpy as np

from ..kernels.location_table import fill_table_nodes, node_columns, used_nodes
from ..model.modes import mode_table

#: Intervals K of a location table over the span: nodes at a / L = j / K.
INTERVALS = 8192
#: Tolerance of the nodes' searches, relative to the batch's peak tolerance.
NODE_RTOL = 1.0 / 64.0
#: Fewest strikes of a batch that uses a location table (filling all its nodes costs about
#: as much as 2 K strikes by the full search).
MIN_STRIKES = 2 * INTERVALS
#: Tables kept between batches.
KEPT = 4

_tables = OrderedDict()
_lock = threading.Lock()


def no_table(n):
    """The kernels' argument for a batch without a location table."""
    return np.empty(0), np.empty((2, 0, n)), np.empty((2, 0, node_columns(n)))


def location_table(solution, spec, coef, window, rtol, want, xi, peak_tables, on_threads):
    """The location tables of a batch, filled at the nodes its strikes need.

    Parameters
    ----------
    solution : RotatingSolution
        The beam at its speed.
    spec : ndarray, shape (3, n)
        Modal spectrum (with the batch's damping).
    coef : ndarray, shape (2, n)
        Output coefficients: tip deflection, root moment.
    window : float
        Window after impact [s].
    rtol : float
        The batch's peak tolerance.
    want : ndarray of bool, shape (2,)
        The maxima the batch searches.
    xi : ndarray, shape (N,)
        The strikes' locations a / L, in [0, 1].
    peak_tables : tuple
        The window's peak tables (:func:`bladestrike.kernels.peak.peak_tables`).
    on_threads : callable
        Runs a range kernel on threads (:func:`bladestrike.strikes.threads.on_threads`).

    Returns
    -------
    tuple
        (xi, beta, peaks) as :func:`bladestrike.kernels.batch.finish_strikes` takes them.
    """
    n = spec.shape[1]
    key = (spec.tobytes(), coef.tobytes(), solution.vectors.tobytes(), solution.beam.length,
           float(window), float(rtol))
    with _lock:
        entry = _tables.get(key)
        if entry is None:
            entry = (np.zeros((2, INTERVALS + 1, n)),
                     np.zeros((2, INTERVALS + 1, node_columns(n))),
                     np.zeros((2, INTERVALS + 1), dtype=bool))
            _tables[key] = entry
            while len(_tables) > KEPT:
                _tables.popitem(last=False)
        _tables.move_to_end(key)
        beta, peaks, filled = entry
        used = np.zeros(INTERVALS + 1, dtype=bool)
        used_nodes(xi, used)
        for w in range(2):
            if not want[w]:
                continue
            todo = np.flatnonzero(used & ~filled[w])
            if todo.size:
                only = np.zeros(2, dtype=bool)
                only[w] = True
                on_threads(todo.size, fill_table_nodes, todo, spec, coef,
                           np.ascontiguousarray(solution.vectors), mode_table(n), window,
                           rtol * NODE_RTOL, only, beta, peaks, peak_tables)
                filled[w, todo] = True
    return np.ascontiguousarray(xi), beta, peaks
