"""Numba kernels of a batch of strikes at one speed, in three stages.

1. :func:`setup_strikes` (every model): per strike, the modal impulse direction
   p = V^T phi(a), the point inverse mass G = |p|^2 (M^-1 = V V^T), the particle's velocity
   relative to the rigid motion of its point ydot = v_m - v_rigid, the pre-impact modal
   state (eta, eta') = V^T M (q, qdot), and the impact-point velocity v_b (row
   OUT_BEAM_VELOCITY).
2. The impact model's stage, one kernel per model in its own module
   (:func:`bladestrike.kernels.restitution.restitution_strikes`,
   :func:`bladestrike.kernels.contact.contact_strikes`,
   :func:`bladestrike.kernels.pulse.pulse_strikes`): the modal state after impact and the rows
   of the particle velocity, the impulse and the contact duration (:func:`finish_impact`);
   the contact and pulse models also the maxima during their phase. Only the stage of the
   model in use is ever compiled.
3. :func:`finish_strikes` (every model): the vibration energy, the modal initial conditions
   of the free response (extended back to the impact's start), and the certified maxima of
   the free response over the window (:func:`bladestrike.kernels.peak.window_peak`).

Arrays (layouts in :mod:`bladestrike.kernels.layouts`): strikes (STRIKE_ROWS, N); p (N, n);
inverse_mass, ydot (N,); before, after (N, 2, n) modal (eta, eta'); phase_max (N, 2, 2) or
(0, 2, 2) for an instantaneous impact: (max |output|, time since impact) of the tip
deflection and the root moment during the phase; out (OUT_STRIKE_ROWS or more, N).

Every stage is a serial kernel over a range lo .. hi - 1 of the strikes, compiled without
numba's parallel back end (its compilation cost several seconds a kernel): the Python layer
runs ranges of STRIKES_PER_BLOCK strikes or more on threads (the kernels release the GIL),
so a strike's values do not depend on the number of threads.
"""

import numpy as np

from .._jit import inline_kernel, kernel
from .free_response import free_state, vibration_energy
from .layouts import (
    MODEL_HUB_RADIUS,
    MODEL_LENGTH,
    MODEL_OMEGA,
    MODEL_RIGID,
    OUT_BEAM_VELOCITY,
    OUT_CONTACT_DURATION,
    OUT_ENERGY,
    OUT_IMPULSE,
    OUT_PARTICLE_VELOCITY,
    OUT_PEAKS,
    STRIKE_LOCATION,
    STRIKE_VELOCITY,
)
from .location_table import table_peak
from .modes import matvec, matvec_transposed, modal_point
from .peak import table_buffers, window_peak, workspace

#: Fewest strikes of a range run on one thread (its work buffers are allocated once per
#: range: allocation inside the strike loop would make the threads contend for the
#: allocator).
STRIKES_PER_BLOCK = 64


@inline_kernel
def approach_speed(p, etadot, ydot):
    """Approach speed p . eta' - ydot of the impact point towards the particle [m/s]."""
    relative = -ydot
    for k in range(p.shape[0]):
        relative += p[k] * etadot[k]
    return relative


@inline_kernel
def copy_state(eta, etadot, state):
    """state[0] = eta, state[1] = eta' (the state of an impact that has not happened yet)."""
    for k in range(eta.shape[0]):
        state[0, k] = eta[k]
        state[1, k] = etadot[k]


@inline_kernel
def clear_maxima(maxima):
    """maxima (2, 2) = 0: no maximum during an impact phase yet."""
    for w in range(2):
        maxima[w, 0] = 0.0
        maxima[w, 1] = 0.0


@inline_kernel
def static_shares(statics, p, location, shares):
    """shares[o] = statics[o, n] location - p . statics[o, :n] for every output o: the static
    share of the modes left out per unit force at ``location`` [m] with modal values p
    (:mod:`bladestrike.model.force_summation`: R(0, a) = a - p . w for the root moment),
    which the contact and pulse models add to an output while their force acts."""
    n = p.shape[0]
    for o in range(statics.shape[0]):
        share = statics[o, n] * location
        for k in range(n):
            share -= p[k] * statics[o, k]
        shares[o] = share


@inline_kernel
def finish_impact(out, i, particle_velocity, impulse, duration):
    """Rows of the impact stage for strike i: particle velocity after impact [m/s],
    impulse [N s], contact duration [s]."""
    out[OUT_PARTICLE_VELOCITY, i] = particle_velocity
    out[OUT_IMPULSE, i] = impulse
    out[OUT_CONTACT_DURATION, i] = duration


@kernel
def setup_strikes(lo, hi, model, vectors, mass_matrix, table, strikes, state, p, inverse_mass,
                  ydot, before, out):
    """Stage 1 of a strike batch for strikes lo .. hi - 1: what every impact model needs.

    Parameters
    ----------
    lo, hi : int
        The strikes set up.
    model : ndarray, shape (MODEL_SIZE,)
        The rotating beam (:mod:`bladestrike.kernels.layouts`).
    vectors : ndarray, shape (n, n)
        M-orthonormal rotating modes V.
    mass_matrix : ndarray, shape (n, n)
        Modal mass matrix M [kg].
    table : ndarray, shape (5, n)
        Eigenfunction table (:func:`bladestrike.model.modes.mode_table`).
    strikes : ndarray, shape (STRIKE_ROWS, N)
    state : ndarray, shape (S, 2, n)
        Pre-impact modal displacement and velocity (q, qdot) in the stationary modes;
        S = N, or S = 0 for a beam at rest before every strike.
    p, inverse_mass, ydot, before
        Written (shapes in the module docstring).
    out : ndarray, shape (R, N)
        Row OUT_BEAM_VELOCITY written: v_b = v_rigid + phi(a) . qdot [m/s].
    """
    n = vectors.shape[0]
    omega = model[MODEL_OMEGA]
    hub = model[MODEL_HUB_RADIUS]
    length = model[MODEL_LENGTH]
    rigid = model[MODEL_RIGID]
    phi = np.empty(n)
    mq = np.empty(n)
    for i in range(lo, hi):
        location = strikes[STRIKE_LOCATION, i]
        modal_point(table, vectors, location / length, phi, p[i])
        g = 0.0
        for k in range(n):
            g += p[i, k] * p[i, k]
        inverse_mass[i] = g
        v_rigid = rigid * omega * (hub + location)
        approach = v_rigid
        if state.shape[0] > 0:
            matvec(mass_matrix, state[i, 0], mq)
            matvec_transposed(vectors, mq, before[i, 0])
            matvec(mass_matrix, state[i, 1], mq)
            matvec_transposed(vectors, mq, before[i, 1])
            for k in range(n):
                approach += phi[k] * state[i, 1, k]
        else:
            for k in range(n):
                before[i, 0, k] = 0.0
                before[i, 1, k] = 0.0
        ydot[i] = strikes[STRIKE_VELOCITY, i] - v_rigid
        out[OUT_BEAM_VELOCITY, i] = approach


@kernel
def finish_strikes(lo, hi, spec, coef, duration, rtol, want, after, phase_max, out, modal,
                   tables, loc_table):
    """Stage 3 of a strike batch for strikes lo .. hi - 1: energy, modal initial conditions
    and window maxima.

    Parameters
    ----------
    lo, hi : int
        The strikes finished.
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`).
    coef : ndarray, shape (2, n)
        Output coefficients: tip deflection, root moment.
    duration : float
        Window after impact [s].
    rtol : float
        Peak-search relative tolerance.
    want : ndarray of bool, shape (2,)
        Peak searches to run: (tip deflection, root moment); the others are left NaN.
    after : ndarray, shape (N, 2, n)
        Modal state at the end of the impact, at time out[OUT_CONTACT_DURATION].
    phase_max : ndarray, shape (N, 2, 2) or (0, 2, 2)
        Maxima during the impact phase (none for an instantaneous impact).
    out : ndarray, shape (R, N)
        Rows written: OUT_ENERGY and the maxima with their times since impact.
    modal : ndarray, shape (K, 2, n)
        Written when K = N: the free response's (eta, eta') referred to the impact instant.
    tables : tuple
        The window's peak tables (:func:`bladestrike.kernels.peak.peak_tables`).
    loc_table : tuple
        (xi (N,), beta (2, K + 1, n), peaks (2, K + 1, node_columns(n))): the strikes'
        locations a / L and the location tables of :mod:`bladestrike.kernels.location_table`, filled
        at the nodes of every strike's interval (K = 0: none). A strike that leaves the beam
        at rest before an instantaneous impact takes its maximum from them when they
        certify it, and the full search otherwise.
    """
    xi, table_beta, table_peaks = loc_table
    n = spec.shape[1]
    work = workspace(n, tables[0])
    own = table_buffers(n)
    buf = np.empty((4, n))
    eta0, etadot0, a, b = buf[0], buf[1], buf[2], buf[3]
    back = np.empty((2, n))
    for i in range(lo, hi):
        t_end = out[OUT_CONTACT_DURATION, i]
        out[OUT_ENERGY, i] = vibration_energy(spec, after[i, 0], after[i, 1])
        if modal.shape[0] > 0:
            # The free response from t_end, extended back to the start of the impact.
            free_state(spec, after[i, 0], after[i, 1], -t_end, eta0, etadot0)
            for k in range(n):
                modal[i, 0, k] = eta0[k]
                modal[i, 1, k] = etadot0[k]
        at_rest = table_beta.shape[1] > 0 and t_end == 0.0
        for k in range(n):
            at_rest = at_rest and after[i, 0, k] == 0.0
        for w in range(2):
            row = OUT_PEAKS + 2 * w
            if not want[w]:
                out[row, i] = np.nan
                out[row + 1, i] = np.nan
                continue
            if at_rest:
                for k in range(n):
                    b[k] = coef[w, k] * after[i, 1, k] / spec[2, k]
                found, peak, tau = table_peak(spec, b, xi[i], duration, rtol, table_beta[w],
                                             table_peaks[w], work[0])
                if found:
                    out[row, i] = peak
                    out[row + 1, i] = tau
                    continue
            peak, tau = window_peak(spec, coef[w], after[i, 0], after[i, 1], t_end, duration,
                                    rtol, tables, work, a, b, back, own)
            if phase_max.shape[0] > 0 and phase_max[i, w, 0] > peak:
                peak = phase_max[i, w, 0]
                tau = phase_max[i, w, 1]
            out[row, i] = peak
            out[row + 1, i] = tau
