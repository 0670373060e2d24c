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
rotating mode obeys eta'' + Omega^2 eta = -p F(t) (p = V^T phi(a)), solved by Duhamel's
integral in closed form (written without cancellation near Omega = pi / T):

    rect:       eta_F = -p (J / T) 2 sin^2(Omega t / 2) / Omega^2
    half-sine:  eta_F = -p F0 [sin(Omega t) / Omega - t cos(s t) sinc(d t / 2)] / (Omega + w)
                 with w = pi / T, s = (Omega + w) / 2, d = Omega - w, F0 = pi J / (2 T)

added to the free response of the pre-impact state. After T the beam vibrates freely.
The projectile's length, unless a duration is given, is that of the usual substitute bird:
a cylinder of length twice its diameter and density 950 kg/m^3 (gelatine with 10 %
porosity, as reviewed by Heimbs 2011), l = 2 (2 m / (pi rho_b))^(1/3).

The maxima of the outputs during the pulse are taken on a grid of SAMPLES_PER_PERIOD steps per
period of the fastest of the modes and the pulse, and refined by golden-section search
around the best sample (the free phase after it has the certified search of
:mod:`bladestrike.kernel`).
"""

import math

from ._jit import kernel
from .validation import PULSE_SHAPES

#: Kernel code of the rectangular pulse (the other code is the half-sine).
_RECT = PULSE_SHAPES.index("rect")
#: Substitute-bird density [kg/m^3] and length-to-diameter ratio (Heimbs 2011).
BIRD_DENSITY = 950.0
BIRD_ASPECT = 2.0
#: Grid steps per period of the fastest of the modes and the pulse.
SAMPLES_PER_PERIOD = 16
#: Golden-section steps refining a maximum within one grid step either side.
GOLDEN_STEPS = 60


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
    if shape == _RECT:
        return impulse / width
    return 0.5 * math.pi * impulse / width


@kernel
def _sinc(x):
    if abs(x) < 1e-4:
        return 1.0 - x * x / 6.0
    return math.sin(x) / x


@kernel
def _mode_response(shape, omega_k, width, force, t):
    # Forced displacement and velocity per unit -p of one mode at time t in [0, T].
    if shape == _RECT:
        h = math.sin(0.5 * omega_k * t)
        return force * 2.0 * h * h / (omega_k * omega_k), force * math.sin(omega_k * t) / omega_k
    w = math.pi / width
    s = 0.5 * (omega_k + w)
    d = omega_k - w
    sc = _sinc(0.5 * d * t)
    disp = (math.sin(omega_k * t) / omega_k - t * math.cos(s * t) * sc) / (omega_k + w)
    vel = w * t * math.sin(s * t) * sc / (omega_k + w)
    return force * disp, force * vel


@kernel
def _output(freq, p, eta0, etadot0, shape, width, force, coef, t):
    # A linear output (coef . eta) at time t within the pulse.
    y = 0.0
    for k in range(freq.shape[0]):
        x = freq[k] * t
        free = eta0[k] * math.cos(x) + etadot0[k] / freq[k] * math.sin(x)
        forced, _ = _mode_response(shape, freq[k], width, force, t)
        y += coef[k] * (free - p[k] * forced)
    return y


@kernel
def pulse_phase(freq, p, shape, width, impulse, eta0, etadot0, coef, horizon, state_out,
                maxima):
    """The pulse phase of one strike: the state at its end and the output maxima.

    Parameters
    ----------
    freq : ndarray, shape (n,)
        Rotating natural frequencies [rad/s].
    p : ndarray, shape (n,)
        Modal values at the impact point, V^T phi(a).
    shape : int
        0 rect, 1 half-sine.
    width : float
        Pulse duration T [s], > 0.
    impulse : float
        Total impulse J [N s].
    eta0, etadot0 : ndarray, shape (n,)
        Modal state at the start of the pulse.
    coef : ndarray, shape (2, n)
        Output coefficients (tip deflection, root moment).
    horizon : float
        End of the observation window [s]: a pulse longer than it is followed to there.
    state_out : ndarray, shape (2, n)
        Written: eta, eta' at the end of the pulse (or at the horizon).
    maxima : ndarray, shape (2, 2)
        Written: (max |output|, its time) over the pulse, per output.

    Returns
    -------
    float
        The end of the phase, min(T, horizon) [s].
    """
    n = freq.shape[0]
    force = _peak_force(shape, impulse, width)
    end = min(width, horizon)
    for k in range(n):
        x = freq[k] * end
        disp, vel = _mode_response(shape, freq[k], width, force, end)
        state_out[0, k] = eta0[k] * math.cos(x) + etadot0[k] / freq[k] * math.sin(x) - p[k] * disp
        state_out[1, k] = -eta0[k] * freq[k] * math.sin(x) + etadot0[k] * math.cos(x) \
            - p[k] * vel
    fastest = max(freq.max(), math.pi / width)
    steps = max(4, int(math.ceil(end * fastest * SAMPLES_PER_PERIOD / (2.0 * math.pi))))
    h = end / steps
    golden = 0.5 * (math.sqrt(5.0) - 1.0)
    for o in range(2):
        c = coef[o]
        best = -1.0
        tbest = 0.0
        for j in range(steps + 1):
            v = abs(_output(freq, p, eta0, etadot0, shape, width, force, c, j * h))
            if v > best:
                best = v
                tbest = j * h
        lo = max(0.0, tbest - h)
        hi = min(end, tbest + h)
        x1 = hi - golden * (hi - lo)
        x2 = lo + golden * (hi - lo)
        f1 = abs(_output(freq, p, eta0, etadot0, shape, width, force, c, x1))
        f2 = abs(_output(freq, p, eta0, etadot0, shape, width, force, c, x2))
        for _ in range(GOLDEN_STEPS):
            if f1 > f2:
                hi = x2
                x2, f2 = x1, f1
                x1 = hi - golden * (hi - lo)
                f1 = abs(_output(freq, p, eta0, etadot0, shape, width, force, c, x1))
            else:
                lo = x1
                x1, f1 = x2, f2
                x2 = lo + golden * (hi - lo)
                f2 = abs(_output(freq, p, eta0, etadot0, shape, width, force, c, x2))
        for x, f in ((x1, f1), (x2, f2)):
            if f > best:
                best = f
                tbest = x
        maxima[o, 0] = best
        maxima[o, 1] = tbest
    return end


@kernel
def pulse_series(freq, p, shape, width, impulse, eta0, etadot0, coef, tau, out):
    """Linear outputs during a pulse at times ``tau`` (within [0, T]); out (P, T) written."""
    force = _peak_force(shape, impulse, width)
    for o in range(coef.shape[0]):
        for t in range(tau.shape[0]):
            out[o, t] = _output(freq, p, eta0, etadot0, shape, width, force, coef[o], tau[t])

