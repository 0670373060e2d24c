"""Numba kernels of the soft-body (bird) impact: a prescribed force pulse, Duhamel in closed form.

Model. A soft projectile does not bounce off the blade like a rigid particle: it flows
against it ("squash-up") for about the time its own length takes to pass the contact
point at the relative velocity, T = l / v (Wilbeck, "Impact behavior of low strength
projectiles", AFML-TR-77-134, 1977; Barber, Taylor & Wilbeck, AFFDL-TR-77-60, 1978; the
review of Heimbs, Computers & Structures 89 (2011) 2093-2112). The force on the beam at x = a
is prescribed:

    rect:       F(t) = J / T                         0 <= t <= T
    half-sine:  F(t) = (pi J / (2 T)) sin(pi t / T)  0 <= t <= T

with the total impulse J = m (1 + e) v of the projectile's momentum change against a rigid
target (v = v_b - v_m, the approach speed; e = 0 for a bird that does not rebound). Each
rotating mode obeys eta'' + 2 sigma eta' + Omega^2 eta = -p F(t) (p = V^T phi(a), sigma the
modal damping, 0 in the paper), solved by Duhamel's integral in closed form. With
s = -sigma + i omega (omega the damped frequency), the impulse response is Im(exp(s t)) /
omega, and with E(z) = (exp(z) - 1) / z (a series near 0, so nothing cancels):

    rect:       eta_F = -p F0 Im(t E(s t)) / omega,                      F0 = J / T
    half-sine:  eta_F = -p F0 Im(I) / omega,                             F0 = pi J / (2 T)
                I = t exp(s t) [E((i w - s) t) - E((-i w - s) t)] / (2 i),   w = pi / T

(the integral of exp(s (t - tau)) sin(w tau) over [0, t]); at resonance, w = omega and
sigma = 0, E's argument vanishes and the series holds. The velocities are F0 Im(exp(s t)) /
omega and F0 Im(s I) / omega. This is added to the free response of the pre-impact state.
After T the beam vibrates freely.
The projectile's length, unless a duration is given, is that of the usual substitute bird:
a cylinder of length twice its diameter and density 950 kg/m^3 (gelatine with 10 %
porosity, as reviewed by Heimbs 2011), l = 2 (2 m / (pi rho_b))^(1/3).

The maxima of the outputs during the pulse are searched by the certified peak search of
:mod:`bladestrike.kernels.peak`, as the free phase's are. The half-sine's Duhamel integral
has the closed form

    int_0^t exp(s (t - tau)) sin(w tau) dtau = alpha (exp(s t) - cos(w t) - (s / w) sin(w t)),
    alpha = w / (s^2 + w^2)

(the rect's: (exp(s t) - 1) / s), so an output c . eta - share F is, over the pulse, a sum
of the n damped modes with amplitudes changed by the forcing and one more term: an undamped
mode of the pulse's frequency w = pi / T (half-sine) or a constant (rect), each mode's
share in it from its alpha. The search takes this sum of n + 1 terms (:func:`_decompose`) at
rtol / 2 with tables of its own for the window [0, T]. Where a mode is close to resonance
(|s^2 + w^2| small), or a slow mode barely turns over a short pulse, the terms are large and
cancel, and the search's rounding allowance, ROUNDOFF_FACTOR (n + 1) eps sum_k R_k, grows
with them; the result is kept when that allowance is within rtol / 2 of the larger of the
maximum found and a value the output takes later in the window (the floor below), so that
the window's maximum keeps its certificate. Otherwise (at exact resonance always) the
maximum is taken on a grid of SAMPLES_PER_PERIOD steps per period of the fastest of the
modes and the pulse and refined by golden-section search around the best sample, which is
not certified: that grid missed one root moment in 300 random strikes by 0.36 % (two
peaks, tests/test_pulse.py), which is why it is no longer the rule.

A strike's window maximum is the larger of the pulse's and the free phase's, so in a batch
the pulse's is not searched where a bound shows the free phase's is larger
(:func:`pulse_phase`'s ``free_end``; the result is the same):

* during the pulse, |c . eta(t)| <= sum_k |c_k| (R0_k + |p_k| J min(T / 2, 1 / omega_k)),
  with R0_k the envelope of mode k's free response from the state before it, since the
  impulse response exp(-sigma u) sin(omega u) / omega is at most min(u, 1 / omega), the
  force is positive and integrates to J, and int_0^t F(s) (t - s) ds grows with t up to
  J T / 2 at the pulse's end (both shapes are symmetric about T / 2); and, by parts
  against the step response H(u) = int_0^u h, |H| <= (1 + sqrt(1 + sigma^2 / omega^2)) /
  Omega^2, at most (F(0) + int |F'|) times that (F_max for the rect, 2 F_max for the
  half-sine): the quasi-static bound of the fast modes. The static share adds |share| F_max;
* after it, within half a period pi / omega_k of mode k (inside the window), its term
  reaches its envelope A_k exp(-sigma_k pi / omega_k) while the others' sum is at most
  S - A_k: the free phase's maximum is at least max_k (A_k exp(-sigma_k pi / omega_k) -
  (S - A_k)); and at least every value the free response takes, of which FLOOR_SAMPLES
  over the first period of the slowest mode are taken (where several modes share the
  response, as at a blade's tip, only these give a floor).

Where the first is below PRUNE_SHARE of the second, the certified free maximum (within
rtol <= 0.1 of the true one) is above every value during the pulse, and the pulse's maximum
is left at 0.
"""

import math

import numpy as np

from .._jit import inline_kernel, kernel
from .batch import approach_speed, clear_maxima, copy_state, finish_impact, static_shares
from .free_response import free_mode, phasor
from .layouts import (
    PULSE_ASPECT,
    PULSE_DENSITY,
    PULSE_DURATION,
    PULSE_RECT,
    PULSE_SHAPE,
    STRIKE_LOCATION,
    STRIKE_MASS,
    STRIKE_RESTITUTION,
    STRIKE_VELOCITY,
)
from .peak import _EPS, ROUNDOFF_FACTOR, _rotate, buffered_peak, table_buffers

#: Grid steps per period of the fastest of the modes and the pulse.
SAMPLES_PER_PERIOD = 16
#: Golden-section steps refining a maximum within one grid step either side.
GOLDEN_STEPS = 60
#: The pulse's maximum is skipped where its bound is below this share of the free phase's
#: least maximum: below 1 / (1 + 0.1), the largest peak tolerance (module docstring).
PRUNE_SHARE = 0.8
#: Values of the free response after the pulse taken for that least maximum.
FLOOR_SAMPLES = 32


@kernel
def projectile_length(mass, density, aspect):
    """Length [m] of a cylinder of the given mass [kg], density [kg/m^3] and length/diameter."""
    diameter = (4.0 * mass / (math.pi * density * aspect)) ** (1.0 / 3.0)
    return aspect * diameter


@kernel
def pulse_width(duration, mass, density, aspect, relative):
    """Pulse duration [s]: ``duration`` when > 0, else the projectile's length over the
    approach speed ``relative`` [m/s] (a cylinder of the given mass, density, aspect)."""
    if duration > 0.0:
        return duration
    return projectile_length(mass, density, aspect) / relative


@kernel
def _peak_force(shape, impulse, width):
    # The pulse's largest force [N]: J / T (rect) or pi J / (2 T) (half-sine).
    if shape == PULSE_RECT:
        return impulse / width
    return 0.5 * math.pi * impulse / width


@kernel
def _expm1_over(z):
    # E(z) = (exp(z) - 1) / z for complex z: Taylor series below |z| = 1e-2 (truncation
    # |z|^7 / 40320 < 3e-18), the quotient above (relative error ~ eps / |z| < 3e-14).
    if abs(z) < 1e-2:
        return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z * (
            1.0 / 720.0 + z / 5040.0)))))
    return (np.exp(z) - 1.0) / z


@kernel
def _mode_response(shape, sigma, omega, width, force, t):
    # Forced displacement and velocity per unit -p of one mode at time t in [0, T].
    s = complex(-sigma, omega)
    est = np.exp(s * t)
    if shape == PULSE_RECT:
        return force * (t * _expm1_over(s * t)).imag / omega, force * est.imag / omega
    w = math.pi / width
    integral = t * est * (_expm1_over(complex(sigma, w - omega) * t)
                          - _expm1_over(complex(sigma, -w - omega) * t)) / 2j
    return force * integral.imag / omega, force * (s * integral).imag / omega


@kernel
def _output(spec, p, eta0, etadot0, shape, width, force, coef, share, t):
    # A linear output (coef . eta) at time t within the pulse, less the static share of the
    # modes left out times the force (module docstring).
    y = 0.0
    for k in range(spec.shape[1]):
        free, _ = free_mode(spec, k, eta0[k], etadot0[k], t)
        forced, _ = _mode_response(shape, spec[1, k], spec[2, k], width, force, t)
        y += coef[k] * (free - p[k] * forced)
    if shape == PULSE_RECT:
        return y - share * force
    return y - share * force * math.sin(math.pi * t / width)


@inline_kernel
def _envelope(spec, k, eta, etadot):
    # The envelope of mode k's free response from (eta, eta'): hypot(eta, (eta' + sigma
    # eta) / omega), which the response's magnitude never exceeds for t >= 0.
    return math.hypot(eta, (etadot + spec[1, k] * eta) / spec[2, k])


@kernel
def _phase_bound(spec, p, c, share, force, impulse, reach, quasi, eta0, etadot0):
    # At most |c . eta(t) - share F(t)| over the pulse (module docstring); ``reach`` =
    # min(end, T / 2) [s], ``quasi`` the force's variation F(0) + int |F'| [N].
    total = abs(share) * force
    for k in range(spec.shape[1]):
        omega = spec[2, k]
        static = quasi * (1.0 + math.sqrt(1.0 + (spec[1, k] / omega) ** 2)) / spec[0, k] ** 2
        total += abs(c[k]) * (_envelope(spec, k, eta0[k], etadot0[k])
                              + abs(p[k]) * min(impulse * min(reach, 1.0 / omega), static))
    return total


@kernel
def _free_floor(spec, c, state, span, samples):
    # At least max |c . eta| over the free response of length ``span`` [s] from ``state``
    # (module docstring): the larger of the one-mode floor (0 where no mode's half period
    # fits) and the largest of FLOOR_SAMPLES values the response takes over the first
    # period of its slowest mode (or the span, if shorter), summed in ``samples``
    # (FLOOR_SAMPLES,) mode by mode, each mode's phasor turned by one step at a time.
    n = spec.shape[1]
    total = 0.0
    for k in range(n):
        total += abs(c[k]) * _envelope(spec, k, state[0, k], state[1, k])
    floor = 0.0
    for k in range(n):
        half = math.pi / spec[2, k]
        if half <= span:
            a = abs(c[k]) * _envelope(spec, k, state[0, k], state[1, k])
            floor = max(floor, a * math.exp(-spec[1, k] * half) - (total - a))
    step = min(span, 2.0 * math.pi / spec[2, 0]) / FLOOR_SAMPLES
    for j in range(FLOOR_SAMPLES):
        samples[j] = 0.0
    for k in range(n):
        er, ei = phasor(spec, k, step)
        a = c[k] * state[0, k]
        b = c[k] * (state[1, k] + spec[1, k] * state[0, k]) / spec[2, k]
        for j in range(FLOOR_SAMPLES):
            a, b = _rotate(a, b, er, ei)          # mode k at (j + 1) steps
            samples[j] += a
    for j in range(FLOOR_SAMPLES):
        floor = max(floor, abs(samples[j]))
    return floor


@kernel
def phase_search(n, rtol):
    """What :func:`pulse_phase` searches a pulse with, for n modes at the peak tolerance
    ``rtol``: (rtol, tables and workspace for n + 1 modes (:func:`bladestrike.kernels.peak.
    table_buffers`), the spectrum (3, n + 1) and amplitudes (2, n + 1) of the phase's sum,
    the free floor's samples (FLOOR_SAMPLES,)), allocated once and reused from strike to
    strike."""
    return (rtol, table_buffers(n + 1), np.empty((3, n + 1)), np.empty((2, n + 1)),
            np.empty(FLOOR_SAMPLES))


@kernel
def _decompose(spec, p, shape, width, force, eta0, etadot0, c, share, xspec, amp):
    # The output c . eta - share F over the pulse as the modal sum of n + 1 terms of
    # kernels/peak.py (module docstring) into xspec (3, n + 1), amp (2, n + 1), ascending
    # in frequency: the n modes and the pulse's term (frequency w, or 0 for the rect).
    n = spec.shape[1]
    w = 0.0 if shape == PULSE_RECT else math.pi / width
    ins = 0
    while ins < n and spec[0, ins] < w:
        ins += 1
    const = -share * force if shape == PULSE_RECT else 0.0
    sine = 0.0 if shape == PULSE_RECT else -share * force
    for k in range(n):
        j = k if k < ins else k + 1
        sigma = spec[1, k]
        omega = spec[2, k]
        g = c[k] * p[k] * force / omega
        # alpha = 1 / s (rect) or w / (s^2 + w^2) (half-sine), s = -sigma + i omega, in real
        # arithmetic: at exact resonance (s^2 + w^2 = 0) it is inf and the caller does not
        # search the sum (a complex division by zero would raise).
        if shape == PULSE_RECT:
            re, im = -sigma / spec[0, k] ** 2, -omega / spec[0, k] ** 2
        else:
            dr = sigma * sigma - omega * omega + w * w
            di = -2.0 * sigma * omega
            scale = w / (dr * dr + di * di)
            re, im = dr * scale, -di * scale
            sine += g * (omega * re - sigma * im) / w        # Im(s alpha) / w
        const += g * im
        amp[0, j] = c[k] * eta0[k] - g * im
        amp[1, j] = c[k] * (etadot0[k] + sigma * eta0[k]) / omega - g * re
        for r in range(3):
            xspec[r, j] = spec[r, k]
    amp[0, ins] = const
    amp[1, ins] = sine
    xspec[0, ins] = w
    xspec[1, ins] = 0.0
    xspec[2, ins] = w


@kernel
def _sampled_peak(spec, p, eta0, etadot0, shape, width, force, c, share, end):
    # max |output| over [0, end] on a grid of SAMPLES_PER_PERIOD steps per period of the
    # fastest of the modes and the pulse, refined by golden section around the best sample
    # (for the ill-conditioned sums that _phase_peak does not search): (value, time).
    fastest = max(spec[0].max(), math.pi / width)
    steps = max(4, int(math.ceil(end * fastest * SAMPLES_PER_PERIOD / (2.0 * math.pi))))
    h = end / steps
    golden = 0.5 * (math.sqrt(5.0) - 1.0)
    best = -1.0
    tbest = 0.0
    for j in range(steps + 1):
        v = abs(_output(spec, p, eta0, etadot0, shape, width, force, c, share, j * h))
        if v > best:
            best = v
            tbest = j * h
    lo = max(0.0, tbest - h)
    hi = min(end, tbest + h)
    x1 = hi - golden * (hi - lo)
    x2 = lo + golden * (hi - lo)
    f1 = abs(_output(spec, p, eta0, etadot0, shape, width, force, c, share, x1))
    f2 = abs(_output(spec, p, eta0, etadot0, shape, width, force, c, share, x2))
    for _ in range(GOLDEN_STEPS):
        if f1 > f2:
            hi = x2
            x2, f2 = x1, f1
            x1 = hi - golden * (hi - lo)
            f1 = abs(_output(spec, p, eta0, etadot0, shape, width, force, c, share, x1))
        else:
            lo = x1
            x1, f1 = x2, f2
            x2 = lo + golden * (hi - lo)
            f2 = abs(_output(spec, p, eta0, etadot0, shape, width, force, c, share, x2))
    for x, f in ((x1, f1), (x2, f2)):
        if f > best:
            best = f
            tbest = x
    return best, tbest


@kernel
def _phase_peak(spec, p, shape, width, force, eta0, etadot0, c, share, end, floor, search):
    # max |c . eta - share F| over the pulse [0, end] and its time (module docstring): the
    # certified search of the decomposed sum at rtol / 2, kept where its rounding
    # allowance is within rtol / 2 of the larger of the maximum and ``floor`` (a value the
    # output takes later in the window); the sampled search otherwise.
    rtol, own, xspec, amp, _ = search
    _decompose(spec, p, shape, width, force, eta0, etadot0, c, share, xspec, amp)
    total = 0.0
    for j in range(amp.shape[1]):
        total += math.hypot(amp[0, j], amp[1, j])
    if math.isfinite(total):
        peak, tau = buffered_peak(amp[0], amp[1], xspec, end, 0.5 * rtol, own)
        if ROUNDOFF_FACTOR * amp.shape[1] * _EPS * total <= 0.5 * rtol * max(peak, floor):
            return peak, tau
    return _sampled_peak(spec, p, eta0, etadot0, shape, width, force, c, share, end)


@kernel
def pulse_phase(spec, p, shape, width, impulse, eta0, etadot0, coef, shares, horizon, want,
                free_end, search, state_out, maxima):
    """The pulse phase of one strike: the state at its end and the output maxima.

    Parameters
    ----------
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`bladestrike.kernels.free_response.spectrum`).
    p : ndarray, shape (n,)
        Modal values at the impact point, V^T phi(a).
    shape : int
        PULSE_RECT or PULSE_HALF_SINE (:mod:`bladestrike.kernels.layouts`).
    width : float
        Pulse duration T [s], > 0.
    impulse : float
        Total impulse J [N s].
    eta0, etadot0 : ndarray, shape (n,)
        Modal state at the start of the pulse.
    coef : ndarray, shape (2, n)
        Output coefficients (tip deflection, root moment).
    shares : ndarray, shape (2,)
        Static share of the modes left out per unit force, per output
        (:func:`bladestrike.kernels.batch.static_shares`): an output is coef . eta - share F.
    horizon : float
        End of the observation window [s]: a pulse longer than it is followed to there.
    want : ndarray of bool, shape (2,)
        The outputs whose maxima are asked for (the others' are left 0).
    free_end : float
        Until when [s] the free response after the pulse runs undisturbed: a maximum it
        certainly exceeds there is left 0 (module docstring). The horizon for a strike of a
        batch; 0 (nothing pruned) for a sequence, whose next strike may come first. (A
        time, not a flag: a literal True or False would compile a second signature.)
    search : tuple
        The peak tolerance and work buffers (:func:`phase_search`).
    state_out : ndarray, shape (2, n)
        Written: eta, eta' at the end of the pulse (or at the horizon).
    maxima : ndarray, shape (2, 2)
        Written: (max |output|, its time) over the pulse, per output; (0, 0) for one not
        wanted or pruned.

    Returns
    -------
    float
        The end of the phase, min(T, horizon) [s].
    """
    n = spec.shape[1]
    force = _peak_force(shape, impulse, width)
    end = min(width, horizon)
    for k in range(n):
        disp, vel = _mode_response(shape, spec[1, k], spec[2, k], width, force, end)
        free, free_vel = free_mode(spec, k, eta0[k], etadot0[k], end)
        state_out[0, k] = free - p[k] * disp
        state_out[1, k] = free_vel - p[k] * vel
    # F(0) + int |F'| over the pulse: the rect's jump, or the half-sine's rise and fall.
    quasi = force if shape == PULSE_RECT else 2.0 * force
    for o in range(2):
        c = coef[o]
        maxima[o, 0] = 0.0
        maxima[o, 1] = 0.0
        share = shares[o]
        if not want[o]:
            continue
        floor = 0.0
        if free_end > end:
            floor = _free_floor(spec, c, state_out, free_end - end, search[4])
            if _phase_bound(spec, p, c, share, force, impulse, min(end, 0.5 * width), quasi,
                            eta0, etadot0) < PRUNE_SHARE * floor:
                continue
        maxima[o, 0], maxima[o, 1] = _phase_peak(spec, p, shape, width, force, eta0, etadot0,
                                                 c, share, end, floor, search)
    return end


@kernel
def pulse_series(spec, p, shape, width, impulse, eta0, etadot0, coef, shares, tau, out):
    """Linear outputs during a pulse at times ``tau`` (within [0, T]); out (P, T) written
    (``shares`` (P,) as for :func:`pulse_phase`)."""
    force = _peak_force(shape, impulse, width)
    for o in range(coef.shape[0]):
        for t in range(tau.shape[0]):
            out[o, t] = _output(spec, p, eta0, etadot0, shape, width, force, coef[o],
                                shares[o], tau[t])


@kernel
def pulse_impact(pulse, spec, p, mass, restitution, relative, eta0, etadot0, coef, shares,
                 horizon, want, free_end, search, after, maxima):
    """One soft-body strike of approach speed ``relative`` > 0 [m/s] from (eta0, eta0').

    ``pulse`` is a pulse parameter array (:mod:`bladestrike.kernels.layouts`); ``shares``,
    ``want``, ``free_end``, ``search``, ``after`` and ``maxima`` as for :func:`pulse_phase`,
    which writes the last two. Returns (the end of the pulse [s], the change of the
    particle's velocity [m/s], the impulse [N s]).
    """
    impulse = mass * (1.0 + restitution) * relative
    width = pulse_width(pulse[PULSE_DURATION], mass, pulse[PULSE_DENSITY], pulse[PULSE_ASPECT],
                        relative)
    end = pulse_phase(spec, p, int(pulse[PULSE_SHAPE]), width, impulse, eta0, etadot0, coef,
                      shares, horizon, want, free_end, search, after, maxima)
    return end, (1.0 + restitution) * relative, impulse


@kernel
def pulse_strikes(lo, hi, pulse, spec, coef, statics, rtol, horizon, want, strikes, p,
                  inverse_mass, ydot, before, after, phase_max, out):
    """Impact stage of a strike batch with the pulse model.

    As :func:`bladestrike.kernels.restitution.restitution_strikes`, with the pulse parameters
    ``pulse``, the modal spectrum ``spec``, the output coefficients ``coef`` (2, n) and their
    static weights ``statics`` (2, n + 1) (:func:`bladestrike.kernels.batch.static_shares`),
    the peak tolerance ``rtol``, the horizon [s] to which a pulse is followed, and
    ``phase_max`` (N, 2, 2) written with the maxima during the pulse of the outputs in
    ``want`` that can beat the free phase's (pruned: :func:`pulse_phase`).
    """
    shares = np.empty(2)
    search = phase_search(spec.shape[1], rtol)
    for i in range(lo, hi):
        copy_state(before[i, 0], before[i, 1], after[i])
        clear_maxima(phase_max[i])
        relative = approach_speed(p[i], before[i, 1], ydot[i])
        end, dv, impulse = 0.0, 0.0, 0.0
        if relative > 0.0:
            static_shares(statics, p[i], strikes[STRIKE_LOCATION, i], shares)
            end, dv, impulse = pulse_impact(
                pulse, spec, p[i], strikes[STRIKE_MASS, i], strikes[STRIKE_RESTITUTION, i],
                relative, before[i, 0], before[i, 1], coef, shares, horizon, want, horizon,
                search, after[i], phase_max[i])
        finish_impact(out, i, strikes[STRIKE_VELOCITY, i] + dv, impulse, end)

