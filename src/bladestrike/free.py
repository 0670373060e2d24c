"""Numba kernels: the free response of modally damped modes, one closed form for all callers.

Mode k (undamped frequency Omega_k, decay sigma_k = zeta_k Omega_k, damped frequency
omega_k = Omega_k sqrt(1 - zeta_k^2); the rows of the spectrum array ``spec``, see
:func:`bladestrike.kernel.spectrum`) moves freely from (eta, eta') as

    eta(t) = exp(-sigma t) (eta cos omega t + (eta' + sigma eta) / omega sin omega t),

for t of either sign; sigma = 0 is the paper's undamped beam.
"""

import math

from ._jit import inline_kernel, kernel


@inline_kernel
def phasor(spec, k, t):
    """exp(s_k t) = exp(-sigma_k t) (cos, sin)(omega_k t) as (real, imaginary) (no exponential
    for an undamped mode)."""
    x = spec[2, k] * t
    if spec[1, k] == 0.0:
        return math.cos(x), math.sin(x)
    g = math.exp(-spec[1, k] * t)
    return g * math.cos(x), g * math.sin(x)


@inline_kernel
def free_mode(spec, k, eta, etadot, t):
    """Displacement and velocity of mode k at t from (eta, etadot) at 0."""
    c, sn = phasor(spec, k, t)
    sg = spec[1, k]
    w = spec[2, k]
    b = (etadot + sg * eta) / w
    return eta * c + b * sn, etadot * c - (w * eta + sg * b) * sn


@kernel
def advance(spec, eta, etadot, tau, eta_out, etadot_out):
    """Free response of every mode from (eta, eta') over tau [s] (any sign) into the outputs."""
    if tau == 0.0:
        eta_out[:] = eta
        etadot_out[:] = etadot
        return
    for k in range(spec.shape[1]):
        eta_out[k], etadot_out[k] = free_mode(spec, k, eta[k], etadot[k], tau)


@kernel
def amplitudes(spec, c, eta, etadot, a, b):
    """Amplitudes (a, b) of the output c . eta of the free response from (eta, eta'):
    sum_k exp(-sigma_k t) (a_k cos omega_k t + b_k sin omega_k t)."""
    for k in range(spec.shape[1]):
        a[k] = c[k] * eta[k]
        b[k] = c[k] * (etadot[k] + spec[1, k] * eta[k]) / spec[2, k]


@kernel
def dot(p, x):
    """p . x with an explicit loop (a point's deflection or velocity p . eta)."""
    total = 0.0
    for k in range(p.shape[0]):
        total += p[k] * x[k]
    return total


@kernel
def vibration_energy(spec, eta, etadot):
    """1/2 sum_k (eta'_k^2 + Omega_k^2 eta_k^2) [J] of the modal state."""
    energy = 0.0
    for k in range(spec.shape[1]):
        energy += 0.5 * (etadot[k] ** 2 + (spec[0, k] * eta[k]) ** 2)
    return energy
