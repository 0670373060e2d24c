"""Numba kernels: the modal response under a changing hub speed (eq. 9), by exponential
midpoint steps with step-doubling error control, and strikes during it.

Convention as in :mod:`bladestrike.kernels`. In the M-orthonormal stationary coordinates
p = C^T q (M = C C^T, C lower triangular) eq. 9's bending equation reads

    p'' + A(omega(t)) p = -omega_dot(t) g,   A(omega) = A0 + omega^2 A2,
    A0 = C^-1 KB C^-T,  A2 = C^-1 G C^-T,  g = C^-1 (r int rho phi + int rho x phi)

(G = r KG1 + KG2 - M chordwise; flapwise G = r KG1 + KG2 and g = 0: the hub's angular
acceleration acts in the plane of rotation only). Arrays: ``mats`` (2, n, n) = (A0, A2),
``load`` (n,) = g [m^-1/2 ... kg^1/2 m], ``coef`` (2, 2, n + 1): the outputs (tip deflection,
root moment) at speed omega and rate omega_dot are (c0 + omega^2 c2) . p + omega_dot c3 with
c0 = coef[w, 0, :n], c2 = coef[w, 1, :n], c3 = coef[w, 0, n] (the root moment by force
summation depends on the speed: :func:`bladestrike.strikes.changing_speed.system_arrays`),
``state`` (2, n): p [kg^1/2 m] and p' [kg^1/2 m/s].

One step of length h from t freezes the speed and its rate at the midpoint t + h / 2
(the exponential midpoint rule, Magnus' method of order 2): with A U = U diag(lambda),
the frozen equation is solved in closed form,

    z = U^T p - z_s,  z_s = diag(lambda)^-1 U^T (-omega_dot g)   (the static part)
    z(s) = z cos(Omega s) + z' / Omega sin(Omega s),   Omega = sqrt(lambda),

so a step may span many periods of the fastest mode: its error comes only from the change
of A and of the forcing across it (local error O(h^3)). Step doubling: the step is also
taken as two half steps (frozen at t + h/4 and t + 3h/4); the estimate of the local error
of the two-half-step result is e = |y_2 - y_1| / 3 in the energy norm
|y|_E = sqrt(p^T A p + |p'|^2) (sqrt(2) times the square root of the vibration energy, with
A at the midpoint). A step is accepted when e <= tol S h / (t1 - t0): the error per unit
step, so that the local errors of a segment [t0, t1] sum to at most tol S, with the scale
S the largest of ``floor`` and |y|_E of the states so far. The half steps are kept (no
extrapolation), so the controlled estimate is that of the result used. A step never
crosses a profile breakpoint nor spans more than MAX_STEP_FRACTION of its piece or of
the segment (where the asymptotic estimate holds).

Maxima: within an accepted half step, its speed and rate frozen, the output is exactly
c . p_s + omega_dot c3 + sum_k c_k (z_k cos + z'_k / Omega_k sin): a modal sum with a
constant, searched by the certified peak search
(:func:`bladestrike.kernels.peak.buffered_peak`, the constant as a mode of frequency 0)
after a cheap bound |c . p_s| + sum_k |amplitude_k| has shown that the half step can beat
the best value so far. The maximum is certified to ``rtol`` for the integrator's piecewise
closed-form solution; its distance from the exact solution is the integrator's error.
"""

import math

import numpy as np

from .._jit import inline_kernel, kernel
from .layouts import (
    MODEL_HUB_RADIUS,
    MODEL_LENGTH,
    MODEL_RIGID,
    OUT_BEAM_VELOCITY,
    OUT_CONTACT_DURATION,
    OUT_ENERGY,
    OUT_IMPULSE,
    OUT_PARTICLE_VELOCITY,
    OUT_PEAKS,
    STRIKE_LOCATION,
    STRIKE_MASS,
    STRIKE_RESTITUTION,
    STRIKE_VELOCITY,
)
from .modes import eval_phi_at
from .peak import buffered_peak, table_buffers
from .restitution import restitution_impulse
from .speed_profiles import profile_speed

#: Largest step, as a fraction of the profile piece it lies in and of the segment.
MAX_STEP_FRACTION = 0.25
#: Largest growth and shrinking of the step from one attempt to the next, and the
#: safety factor on the step the error estimate asks for.
STEP_GROWTH = 5.0
STEP_SHRINK = 0.2
STEP_SAFETY = 0.9
#: The order of the local error estimate's h dependence (local error O(h^3), allowed error
#: O(h)): the step is scaled by (allowed / estimate)^(1 / (ORDER - 1)).
ORDER = 3

# control: the integrator's parameters (one array, read by march and the strike batch)
CONTROL_TOL = 0            # relative step tolerance tol (error per unit step)
CONTROL_FLOOR = 1          # smallest error scale S [kg^1/2 m/s]
CONTROL_RTOL = 2           # relative tolerance of the maxima
CONTROL_MAX_STEPS = 3      # most step attempts of one segment
CONTROL_WINDOW = 4         # window after each strike [s] (strike batch)
CONTROL_SIZE = 5

# status of a segment
MARCH_OK = 0
MARCH_INDEFINITE = 1       # A(omega) not positive definite at a step's midpoint
MARCH_STEPS = 2            # CONTROL_MAX_STEPS attempts did not reach the segment's end


@kernel
def _freeze(mats, load, omega, rate, lam, vecs, static):
    # The frozen system at speed omega and rate omega_dot: A's eigenvalues ``lam`` and
    # orthonormal vectors ``vecs`` (columns), and the static part z_s in its modes.
    # Returns whether A is positive definite.
    n = lam.shape[0]
    a = mats[0] + (omega * omega) * mats[1]
    value, vector = np.linalg.eigh(a)
    for k in range(n):
        lam[k] = value[k]
        force = 0.0
        for j in range(n):
            vecs[j, k] = vector[j, k]
            force -= rate * vector[j, k] * load[j]
        static[k] = force / value[k]
    return value[0] > 0.0


@kernel
def _frozen_state(lam, vecs, static, state, tau, out, z):
    # The frozen closed form from ``state`` over tau into ``out`` (2, n); z (2, n) receives
    # the start's modal coordinates (U^T p - z_s, U^T p').
    n = lam.shape[0]
    for k in range(n):
        x = 0.0
        v = 0.0
        for j in range(n):
            x += vecs[j, k] * state[0, j]
            v += vecs[j, k] * state[1, j]
        z[0, k] = x - static[k]
        z[1, k] = v
    for j in range(n):
        out[0, j] = 0.0
        out[1, j] = 0.0
    for k in range(n):
        w = math.sqrt(lam[k])
        c = math.cos(w * tau)
        s = math.sin(w * tau)
        x = z[0, k] * c + z[1, k] / w * s + static[k]
        v = -z[0, k] * w * s + z[1, k] * c
        for j in range(n):
            out[0, j] += vecs[j, k] * x
            out[1, j] += vecs[j, k] * v


@kernel
def energy_norm(lam, vecs, p, v):
    """sqrt(p^T A p + |v|^2) for A = U diag(lam) U^T."""
    n = lam.shape[0]
    total = 0.0
    for k in range(n):
        x = 0.0
        for j in range(n):
            x += vecs[j, k] * p[j]
        total += lam[k] * x * x + v[k] * v[k]
    return math.sqrt(total)


@kernel
def _half_peak(lam, vecs, static, z, c, extra, duration, rtol, best, own, amp, spec):
    # max |c . p + extra| over one frozen half step (its start's modal coordinates z) when
    # it can beat ``best``: (peak, time since the half step's start), or (-1, 0).
    n = lam.shape[0]
    offset = extra
    bound = 0.0
    for k in range(n):
        cu = 0.0
        for j in range(n):
            cu += vecs[j, k] * c[j]
        w = math.sqrt(lam[k])
        offset += cu * static[k]
        amp[0, k + 1] = cu * z[0, k]
        amp[1, k + 1] = cu * z[1, k] / w
        spec[0, k + 1] = w
        spec[1, k + 1] = 0.0
        spec[2, k + 1] = w
        bound += math.hypot(amp[0, k + 1], amp[1, k + 1])
    if abs(offset) + bound <= best:
        return -1.0, 0.0
    amp[0, 0] = offset
    amp[1, 0] = 0.0
    for r in range(3):
        spec[r, 0] = 0.0
    return buffered_peak(amp[0], amp[1], spec, duration, rtol, own)


@kernel
def _piece(pieces, t):
    # (start, end) of the profile piece holding t [s]: before the first piece's start (a
    # spin-up) the piece [0, start); after the last start, [start, inf).
    if t < pieces[0, 0]:
        return 0.0, pieces[0, 0]
    j = pieces.shape[0] - 1
    while j > 0 and t < pieces[j, 0]:
        j -= 1
    return pieces[j, 0], pieces[j + 1, 0] if j + 1 < pieces.shape[0] else math.inf


@inline_kernel
def _frozen_coef(coef, w, omega, rate, c):
    # Output w's coefficients at speed omega into c (n,); returns its constant, omega_dot c3.
    n = c.shape[0]
    for j in range(n):
        c[j] = coef[w, 0, j] + omega * omega * coef[w, 1, j]
    return rate * coef[w, 0, n]


@inline_kernel
def _start_peaks(coef, state, want, t0, header, pieces, c, peaks):
    # The maxima at the segment's start t0 (at the profile's speed and rate there):
    # |output w| for each wanted output w (NaN for the others).
    n = state.shape[1]
    omega, rate = profile_speed(header, pieces, t0)
    for w in range(2):
        if want[w]:
            value = _frozen_coef(coef, w, omega, rate, c)
            for j in range(n):
                value += c[j] * state[0, j]
            peaks[w, 0] = abs(value)
            peaks[w, 1] = t0
        else:
            peaks[w, 0] = np.nan
            peaks[w, 1] = np.nan


@inline_kernel
def _record_stops(lam, vecs, static, state, mid, t, h, stops, at_stops, js, full):
    # The states at the stops inside an accepted step [t, t + h], from its two half steps
    # (the first from ``state`` at t, the second from ``mid`` at t + h / 2); ``full`` is
    # a work array. Returns the index of the next stop.
    while js < stops.shape[0] and stops[js] <= t + h:
        if stops[js] <= t + 0.5 * h:
            _frozen_state(lam[1], vecs[1], static[1], state, stops[js] - t, at_stops[js], full)
        else:
            _frozen_state(lam[2], vecs[2], static[2], mid, stops[js] - t - 0.5 * h, at_stops[js],
                     full)
        js += 1
    return js


@inline_kernel
def _step_peaks(lam, vecs, static, z, coef, speeds, c, t, h, rtol, want, peaks, own, amp,
                spec):
    # Raise each wanted maximum to its certified maximum over the accepted step's two
    # closed-form half steps [t, t + h / 2] and [t + h / 2, t + h] (frozen at speeds[1],
    # speeds[2]).
    for w in range(2):
        if not want[w]:
            continue
        for half in range(2):
            extra = _frozen_coef(coef, w, speeds[1 + half, 0], speeds[1 + half, 1], c)
            peak, tau = _half_peak(lam[1 + half], vecs[1 + half], static[1 + half],
                                   z[1 + half], c, extra, 0.5 * h, rtol, peaks[w, 0], own,
                                   amp, spec)
            if peak > peaks[w, 0]:
                peaks[w, 0] = peak
                peaks[w, 1] = t + 0.5 * h * half + tau


@kernel
def march(mats, load, coef, header, pieces, t0, t1, state, control, stops, at_stops, want,
          peaks):
    """Integrate the modal state over [t0, t1] under the profile (module docstring).

    Parameters
    ----------
    mats, load, coef : ndarray
        The system (module docstring): (2, n, n), (n,), (2, 2, n + 1).
    header, pieces : ndarray
        The speed profile (:mod:`bladestrike.kernels.speed_profiles`).
    t0, t1 : float
        Segment [s], t1 >= t0.
    state : ndarray, shape (2, n)
        (p, p') at t0; overwritten with the state at t1.
    control : ndarray, shape (CONTROL_SIZE,)
        Tolerances and limits (CONTROL_*).
    stops : ndarray, shape (S,)
        Ascending times in [t0, t1] at which the state is recorded.
    at_stops : ndarray, shape (S, 2, n)
        Written: the state at each stop.
    want : ndarray of bool, shape (2,)
        Maxima to search: |tip deflection|, |root moment| (rows of ``coef``).
    peaks : ndarray, shape (2, 2)
        Written for each wanted output: (max over [t0, t1], its absolute time [s]).

    Returns
    -------
    status : int
        MARCH_OK, MARCH_INDEFINITE or MARCH_STEPS.
    steps : int
        Accepted steps.
    t_fail, omega_fail : float
        Where a failure happened (the midpoint of the step [s] and its speed [rad/s]).
    """
    n = load.shape[0]
    tol = control[CONTROL_TOL]
    rtol = control[CONTROL_RTOL]
    lam = np.empty((3, n))
    vecs = np.empty((3, n, n))
    static = np.empty((3, n))
    full = np.empty((2, n))
    mid = np.empty((2, n))
    end = np.empty((2, n))
    z = np.empty((3, 2, n))
    own = table_buffers(n + 1)
    amp = np.empty((2, n + 1))
    spec = np.empty((3, n + 1))
    speeds = np.empty((3, 2))
    c = np.empty(n)
    _start_peaks(coef, state, want, t0, header, pieces, c, peaks)
    span = t1 - t0
    scale = control[CONTROL_FLOOR]
    t = t0
    h = MAX_STEP_FRACTION * span
    js = 0
    steps = 0
    attempts = 0
    while t < t1:
        # The piece containing t: the step stays inside it and spans at most a fraction.
        start, stop = _piece(pieces, t)
        limit = min(t1, stop)
        if math.isfinite(stop):
            h = min(h, MAX_STEP_FRACTION * (stop - start))
        h = min(h, MAX_STEP_FRACTION * span, limit - t)
        if t + 1.01 * h >= limit:
            h = limit - t
        attempts += 1
        if attempts > control[CONTROL_MAX_STEPS]:
            return MARCH_STEPS, steps, t, profile_speed(header, pieces, t)[0]
        ok = True
        fail_t = t
        for q in range(3):
            centre = t + (0.5, 0.25, 0.75)[q] * h
            omega, rate = profile_speed(header, pieces, centre)
            speeds[q, 0], speeds[q, 1] = omega, rate
            if not _freeze(mats, load, omega, rate, lam[q], vecs[q], static[q]):
                ok = False
                fail_t = centre
                break
        if not ok:
            return MARCH_INDEFINITE, steps, fail_t, profile_speed(header, pieces, fail_t)[0]
        _frozen_state(lam[0], vecs[0], static[0], state, h, full, z[0])
        _frozen_state(lam[1], vecs[1], static[1], state, 0.5 * h, mid, z[1])
        _frozen_state(lam[2], vecs[2], static[2], mid, 0.5 * h, end, z[2])
        for r in range(2):
            for k in range(n):
                full[r, k] = end[r, k] - full[r, k]
        error = energy_norm(lam[0], vecs[0], full[0], full[1]) / 3.0
        size = max(energy_norm(lam[0], vecs[0], state[0], state[1]),
                   energy_norm(lam[0], vecs[0], end[0], end[1]))
        allowed = tol * max(scale, size) * h / span
        if error <= allowed:
            js = _record_stops(lam, vecs, static, state, mid, t, h, stops, at_stops, js, full)
            _step_peaks(lam, vecs, static, z, coef, speeds, c, t, h, rtol, want, peaks, own,
                        amp, spec)
            scale = max(scale, size)
            for r in range(2):
                for k in range(n):
                    state[r, k] = end[r, k]
            t = t + h if t + h < limit else limit
            steps += 1
        if error == 0.0:
            factor = STEP_GROWTH
        else:
            factor = STEP_SAFETY * (allowed / error) ** (1.0 / (ORDER - 1))
        h *= min(STEP_GROWTH, max(STEP_SHRINK, factor))
    while js < stops.shape[0]:
        for r in range(2):
            for k in range(n):
                at_stops[js, r, k] = state[r, k]
        js += 1
    return MARCH_OK, steps, t, 0.0


@kernel
def profile_strikes(lo, hi, system, header, pieces, control, want, strikes, times, before,
                    out, status):
    """Restitution strikes lo .. hi - 1 at times ``times`` under the profile, each followed
    over the window with the changing speed.

    Parameters
    ----------
    lo, hi : int
        The strikes computed.
    system : tuple
        (mats (2, n, n), load (n,), coef (2, 2, n + 1), cinv (n, n) = C^-1, table (5, n) the
        eigenfunction table, model (MODEL_SIZE,) with the hub radius, length and rigid
        factor (its speed field is not read: the speed is the profile's)).
    header, pieces : ndarray
        The profile.
    control : ndarray, shape (CONTROL_SIZE,)
    want : ndarray of bool, shape (2,)
    strikes : ndarray, shape (STRIKE_ROWS, N)
    times : ndarray, shape (N,)
        Strike times t_I [s].
    before : ndarray, shape (N, 2, n)
        (p, p') of the profile's own response at t_I.
    out : ndarray, shape (OUT_STRIKE_ROWS, N)
        Written: the strike rows (layouts.OUT_*; times of the maxima since impact).
    status : ndarray, shape (N, 3)
        Written: the window's march status (MARCH_*), and where it failed: the time [s]
        and the speed [rad/s].
    """
    mats, load, coef, cinv, table, model = system
    n = load.shape[0]
    phi = np.empty(n)
    point = np.empty(n)
    state = np.empty((2, n))
    peaks = np.empty((2, 2))
    no_stops = np.empty(0)
    none = np.empty((0, 2, n))
    lam = np.empty(n)
    vecs = np.empty((n, n))
    static = np.empty(n)
    for i in range(lo, hi):
        t_strike = times[i]
        location = strikes[STRIKE_LOCATION, i]
        eval_phi_at(table, location / model[MODEL_LENGTH], phi)
        inverse_mass = 0.0
        approach = 0.0
        for k in range(n):
            value = 0.0
            for j in range(n):
                value += cinv[k, j] * phi[j]
            point[k] = value
            inverse_mass += value * value
            approach += value * before[i, 1, k]
            state[0, k] = before[i, 0, k]
            state[1, k] = before[i, 1, k]
        omega, rate = profile_speed(header, pieces, t_strike)
        approach += model[MODEL_RIGID] * omega * (model[MODEL_HUB_RADIUS] + location)
        impulse, after = restitution_impulse(approach, strikes[STRIKE_VELOCITY, i],
                                             strikes[STRIKE_MASS, i],
                                             strikes[STRIKE_RESTITUTION, i], inverse_mass)
        for k in range(n):
            state[1, k] -= impulse * point[k]
        _freeze(mats, load, omega, rate, lam, vecs, static)
        out[OUT_BEAM_VELOCITY, i] = approach
        out[OUT_PARTICLE_VELOCITY, i] = after
        out[OUT_IMPULSE, i] = impulse
        out[OUT_CONTACT_DURATION, i] = 0.0
        norm = energy_norm(lam, vecs, state[0], state[1])
        out[OUT_ENERGY, i] = 0.5 * norm * norm
        code, _, t_fail, omega_fail = march(mats, load, coef, header, pieces, t_strike,
                                            t_strike + control[CONTROL_WINDOW], state,
                                            control, no_stops, none, want, peaks)
        status[i, 0] = code
        status[i, 1] = t_fail
        status[i, 2] = omega_fail
        for w in range(2):
            out[OUT_PEAKS + 2 * w, i] = peaks[w, 0]
            out[OUT_PEAKS + 2 * w + 1, i] = peaks[w, 1] - t_strike
