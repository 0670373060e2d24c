"""Numba kernel of the spanwise outputs: the largest certified window maximum over stations.

Arrays: ``coef`` (S, n) output coefficients of S stations (:mod:`bladestrike.strikes.spanwise`),
``modal`` (N, 2, n) each strike's free response (eta, eta') at tau = 0, ``start`` (N,)
the time since impact from which it holds [s] (the contact or pulse duration), ``out``
(3, N) rows: the maximum, its station's index and its time since impact [s].
"""

import numpy as np

from .._jit import kernel
from .free_response import amplitudes, free_state
from .peak import table_buffers, window_peak, workspace


@kernel
def station_peaks(lo, hi, coef, modal, spec, start, window, rtol, tables, out):
    """max over stations j and tau in [start_s, window] of |coef_j . eta_s(tau)|.

    Each station's maximum is the certified peak search of the free response from
    ``start[s]`` (:func:`bladestrike.kernels.peak.window_peak`, with the window's shared
    ``tables``), so it is certified to ``rtol`` as that search is. A station whose sum of
    modal amplitudes, a bound of its |output| over all time, is at most the best maximum
    so far cannot beat it and is not searched; the first station of the largest wins a tie.

    Parameters
    ----------
    lo, hi : int
        The strikes s = lo .. hi - 1.
    coef : ndarray, shape (S, n)
    modal : ndarray, shape (N, 2, n)
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`).
    start : ndarray, shape (N,)
        [s], >= 0.
    window : float
        End of the window since impact [s].
    rtol : float
        Relative tolerance of each station's maximum.
    tables : tuple
        The window's peak tables (:func:`bladestrike.kernels.peak.peak_tables` of
        ``spec`` and ``window``).
    out : ndarray, shape (3, N)
        Written: maximum [output unit], station index, time since impact [s].
    """
    n = spec.shape[1]
    work = workspace(n, tables[0])
    own = table_buffers(n)
    buf = np.empty((4, n))
    eta, etadot, a, b = buf[0], buf[1], buf[2], buf[3]
    back = np.empty((2, n))
    # Rounding allowance of the amplitude-sum bound (a sum of n hypot values).
    slack = 1.0 + 4.0 * (n + 2) * np.finfo(np.float64).eps
    for s in range(lo, hi):
        free_state(spec, modal[s, 0], modal[s, 1], start[s], eta, etadot)
        out[0, s] = np.nan        # stays NaN when every station's maximum is NaN
        out[1, s] = np.nan
        out[2, s] = np.nan
        best = -1.0
        for j in range(coef.shape[0]):
            amplitudes(spec, coef[j], modal[s, 0], modal[s, 1], a, b)
            radius = 0.0
            for k in range(n):
                radius += np.hypot(a[k], b[k])
            if radius * slack <= best:
                continue
            peak, tau = window_peak(spec, coef[j], eta, etadot, start[s], window, rtol,
                                    tables, work, a, b, back, own)
            if peak > best:
                best = peak
                out[0, s] = peak
                out[1, s] = j
                out[2, s] = tau
