"""Numba kernels: certified window maxima of impacts on a beam at rest, from a location table.

An instantaneous impact on a beam at rest leaves the modal state (0, eta') with eta' a
multiple of p(a) = V^T phi(a) (:mod:`.restitution`: eta' = -J p), so a linear output with
coefficients c_k is, with tau the time since impact (:mod:`.peak`'s convention, a_k = 0),

    y(tau) = sum_k b_k g_k(tau),   g_k(tau) = exp(-sigma_k tau) sin(omega_k tau),
    b_k = c_k eta'_k / omega_k = lambda beta_k(a),   beta_k(a) = c_k p_k(a) / omega_k:

the impulse scales a vector beta(a) of the location alone. The window maximum
F(b) = max over [0, duration] of |sum_k b_k g_k| is the largest of the absolute values of
linear functions of b, hence a seminorm: F(lambda b) = |lambda| F(b), F(b + r) <= F(b) +
F(r), and F(r) <= sum_k |r_k| since |g_k| <= 1.

The location table holds, at the nodes x_j = j / K of the span (a = x L, j = 0..K), beta_j =
beta(x_j L), an upper bound U_j >= F(beta_j) (the certified search of :mod:`.peak` at the
tolerance ``node_rtol``: U_j = M_j (1 + node_rtol) + its noise) and the time tau_j of M_j.
For a strike at x in [x_j, x_(j+1)], t = K x - j, with v = (1 - t) beta_j + t beta_(j+1),
lambda = b . v / v . v and r = b - lambda v (computed from the strike's own b, so whatever
b is, the bound below holds):

    F(b) <= |lambda| F(v) + F(r) <= |lambda| ((1 - t) U_j + t U_(j+1)) + sum_k |r_k| = B.

Newton's method on y' = 0 from tau_j and from tau_(j+1) (from the cubic through the peak
times of the four nodes around x when they are one peak, where it has usually converged
already; the table holds the phasors exp(s_k tau_j), so that no sine or cosine is taken)
gives values M that |y| takes. When B <= M (1 + rtol) + noise (noise of
:mod:`.peak`, less the rounding of B itself), M is certified exactly as the full search
certifies its maximum: :func:`table_peak` returns it; otherwise the caller runs the full
search. The remainder r is of order h^2 beta'' (h = 1 / K), so the bound is tight where
F(a) is smooth; it fails near a location where the window's maximum passes from one peak
to another (F has a kink there) and near the root, where F vanishes like a^2 while r does
not: those strikes take the full search.
"""

import numpy as np

from .._jit import inline_kernel, kernel
from .free_response import exp_phase
from .modes import modal_point
from .peak import (
    _EPS,
    _WORK_A,
    _WORK_B,
    ROUNDOFF_FACTOR,
    _derivatives,
    _peak_search,
    _rotate,
    _shift_amplitudes,
    workspace,
)
from .peak import _polish_inline as _polish

#: Node columns of the table's peaks: the upper bound U_j, the time tau_j [s], then the
#: phasors exp(s_k tau_j) of its modes (real parts from NODE_PHASOR, imaginary parts n
#: columns on): Newton starts from them without a sine or cosine.
NODE_BOUND = 0
NODE_TIME = 1
NODE_PHASOR = 2


def node_columns(n):
    """Columns of the table's peaks for n modes."""
    return NODE_PHASOR + 2 * n


@inline_kernel
def _nodes(u, intervals):
    # For u = x K: the interval j of x, [x_j, x_(j+1)], and the middle m of the four nodes
    # m - 1 .. m + 2 around it (m = j kept in 1..K - 2): the nodes table_peak reads.
    j = min(intervals - 1, max(0, int(u)))
    return j, min(intervals - 2, max(1, j))


@kernel
def used_nodes(xi, used):
    """Mark in ``used`` (bool, shape (K + 1,)) the nodes that :func:`table_peak` reads for
    strikes at the locations ``xi`` (a / L in [0, 1]): j, j + 1 of each one's interval
    [x_j, x_(j+1)] and m - 1 .. m + 2, m = j kept in 1..K - 2."""
    intervals = used.shape[0] - 1
    for i in range(xi.shape[0]):
        j, m = _nodes(xi[i] * intervals, intervals)
        used[j] = True
        used[j + 1] = True
        for shift in range(-1, 3):
            used[m + shift] = True


@kernel
def fill_table_nodes(lo, hi, nodes, spec, coef, vectors, table, duration, node_rtol, want,
                    beta, peaks, tables):
    """The location table's nodes ``nodes[lo:hi]`` for the outputs in ``want``.

    Parameters
    ----------
    lo, hi : int
        The entries of ``nodes`` filled.
    nodes : ndarray of int, shape (m,)
        Node indices j in 0..K.
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`).
    coef : ndarray, shape (2, n)
        Output coefficients: tip deflection, root moment.
    vectors : ndarray, shape (n, n)
        M-orthonormal rotating modes V.
    table : ndarray, shape (5, n)
        Eigenfunction table (:func:`bladestrike.model.modes.mode_table`).
    duration : float
        Window after impact [s].
    node_rtol : float
        Relative tolerance of the nodes' certified searches.
    want : ndarray of bool, shape (2,)
        Outputs filled.
    beta, peaks : ndarray, shapes (2, K + 1, n) and (2, K + 1, node_columns(n))
        Written at the nodes: beta_j and (U_j, tau_j, phasors at tau_j) per output.
    tables : tuple
        The window's peak tables (:func:`bladestrike.kernels.peak.peak_tables`).
    """
    n = spec.shape[1]
    intervals = beta.shape[1] - 1
    work = workspace(n, tables[0])
    floats = work[0]
    phi = np.empty(n)
    p = np.empty(n)
    zero = np.zeros(n)
    for i in range(lo, hi):
        j = nodes[i]
        modal_point(table, vectors, j / intervals, phi, p)
        for w in range(2):
            if not want[w]:
                continue
            total = 0.0
            for k in range(n):
                beta[w, j, k] = coef[w, k] * p[k] / spec[2, k]
                total += abs(beta[w, j, k])
            peak, tau, _ = _peak_search(zero, beta[w, j], spec, duration, node_rtol, tables,
                                        work)
            noise = ROUNDOFF_FACTOR * n * _EPS * total
            peaks[w, j, NODE_BOUND] = peak * (1.0 + node_rtol) + noise
            # One more Newton step puts an interior peak's time within round-off of the
            # critical point (the search stops within sqrt(4 eps |y / y''|) of it), so
            # that the times of the nodes interpolate the peak's time between them. Only
            # a step that short: at a maximum on the window's end y' is not 0. (The time
            # is only Newton's start for the strikes; the bound does not depend on it.)
            for k in range(n):
                c, sn = exp_phase(spec[1, k], spec[2, k], tau)
                floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(0.0, beta[w, j, k], c, sn)
            y, yp, ypp = _derivatives(spec, floats, _WORK_A)
            if y * ypp < 0.0 and abs(yp) * spec[0, n - 1] <= 1e-3 * abs(ypp):
                tau = min(duration, max(0.0, tau - yp / ypp))
            peaks[w, j, NODE_TIME] = tau
            for k in range(n):
                c, sn = exp_phase(spec[1, k], spec[2, k], tau)
                peaks[w, j, NODE_PHASOR + k] = c
                peaks[w, j, NODE_PHASOR + n + k] = sn


@inline_kernel
def _polished(spec, b, peaks, node, shift, duration, floats):
    # |y| and its time after Newton on y' = 0 from ``shift`` [s] after the time of the
    # table's node ``node``, for y = sum_k b_k g_k; ``peaks``: the table's peaks. The
    # node's phasors, moved on by the shift without a sine or cosine where it is short,
    # give the amplitudes at the start.
    n = spec.shape[1]
    start = peaks[node, NODE_TIME] + shift
    for k in range(n):
        floats[_WORK_A, k], floats[_WORK_B, k] = _rotate(
            0.0, b[k], peaks[node, NODE_PHASOR + k], peaks[node, NODE_PHASOR + n + k])
    _shift_amplitudes(spec, floats, shift, spec[0, n - 1])
    y, _, _, t, _ = _polish(spec, floats, 0.0, -start, duration - start, spec[0, n - 1])
    return abs(y), start + t


@inline_kernel
def table_peak(spec, b, x, duration, rtol, beta, peaks, floats):
    """The certified maximum of |y| for y = sum_k b_k g_k at location x from the table.

    Parameters
    ----------
    spec : ndarray, shape (3, n)
        Modal spectrum.
    b : ndarray, shape (n,)
        The strike's sine amplitudes (its cosine amplitudes are 0) [output unit].
    x : float
        Impact location a / L, in [0, 1].
    duration : float
        Window after impact [s].
    rtol : float
        Relative tolerance of the maximum (:mod:`.peak`).
    beta, peaks : ndarray, shapes (K + 1, n) and (K + 1, node_columns(n))
        One output's location table, filled at the nodes j, j + 1 of x's interval
        [x_j, x_(j+1)] and m - 1 .. m + 2, m = j kept in 1..K - 2.
    floats : ndarray
        The ``floats`` of a peak-search workspace (:func:`bladestrike.kernels.peak.workspace`).

    Returns
    -------
    certified : bool
        Whether the table's bound certifies the maximum found; if not, the other values are
        not to be used.
    peak : float
        max |y| [output unit].
    tau : float
        Its time since impact [s].
    """
    n = spec.shape[1]
    intervals = beta.shape[0] - 1
    u = x * intervals
    j, m = _nodes(u, intervals)
    t = u - j
    vb = 0.0
    vv = 0.0
    for k in range(n):
        v = (1.0 - t) * beta[j, k] + t * beta[j + 1, k]
        vb += v * b[k]
        vv += v * v
    if not vv > 0.0:
        return False, 0.0, 0.0
    lam = vb / vv
    residual = 0.0
    total = 0.0
    size = 0.0
    for k in range(n):
        v = (1.0 - t) * beta[j, k] + t * beta[j + 1, k]
        residual += abs(b[k] - lam * v)
        total += abs(b[k])
        size += abs(lam * v)
    bound = abs(lam) * ((1.0 - t) * peaks[j, NODE_BOUND] + t * peaks[j + 1, NODE_BOUND]) + residual
    # The rounding of the bound: each of its terms is a sum of at most 2 n + 6 rounded
    # operations on numbers no larger than ``size`` and the node bounds.
    bound += 4.0 * (2 * n + 6) * _EPS * (total + size + bound)
    noise = ROUNDOFF_FACTOR * n * _EPS * total
    t0 = peaks[j, NODE_TIME]
    t1 = peaks[j + 1, NODE_TIME]
    fastest = spec[0, n - 1]
    if abs(t1 - t0) * fastest <= 0.5:
        # One peak: Newton starts from the cubic through the peak times of the four nodes
        # around x (within round-off of the strike's peak time, where Newton has converged
        # at once) when they hold that peak too, else from the two nodes' times; it
        # reaches the start from the nearer node.
        u = u - m
        tm = peaks[m - 1, NODE_TIME]
        tp = peaks[m + 2, NODE_TIME]
        if max(abs(tm - t0), abs(tp - t0)) * fastest <= 0.5:
            start = ((u + 1.0) * (u - 1.0) * (u - 2.0) / 2.0 * peaks[m, NODE_TIME]
                     - (u + 1.0) * u * (u - 2.0) / 2.0 * peaks[m + 1, NODE_TIME]
                     - u * (u - 1.0) * (u - 2.0) / 6.0 * tm
                     + (u + 1.0) * u * (u - 1.0) / 6.0 * tp)
        else:
            start = (1.0 - t) * t0 + t * t1
        first = j + int(t > 0.5)
        last = first
        shift = start - peaks[first, NODE_TIME]
    else:
        # Two peaks: the strike's maximum is the larger of them, most likely, even where
        # the smaller one would be certified.
        first = j
        last = j + 1
        shift = 0.0
    best = -1.0
    when = 0.0
    for node in range(first, last + 1):   # one call site: _polished is inlined once
        value, at = _polished(spec, b, peaks, node, shift, duration, floats)
        if value > best:
            best = value
            when = at
    if bound > best * (1.0 + rtol) + noise:
        return False, 0.0, 0.0
    return True, best, when
