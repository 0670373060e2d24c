"""Numba kernels: the free response of modally damped modes, one closed form for all callers.

Mode k (undamped frequency Omega_k, decay sigma_k = zeta_k Omega_k, damped frequency
omega_k = Omega_k sqrt(1 - zeta_k^2); the rows of the spectrum array ``spec``, see
:func:`spectrum`) moves freely from (eta, eta') as

    eta(t) = exp(-sigma t) (eta cos omega t + (eta' + sigma eta) / omega sin omega t),

for t of either sign; sigma = 0 is the paper's undamped beam.
"""

import math

import numpy as np

from .._jit import inline_kernel, kernel


@inline_kernel
def exp_phase(sigma, omega, t):
    """exp((-sigma + i omega) t) as (real, imaginary) (no exponential for sigma = 0); scalars
    only, for loops over modes (an inlined helper that takes an array costs a reference
    count per call)."""
    x = omega * t
    if sigma == 0.0:
        return math.cos(x), math.sin(x)
    g = math.exp(-sigma * t)
    return g * math.cos(x), g * math.sin(x)


@inline_kernel
def phasor(spec, k, t):
    """exp(s_k t) = exp(-sigma_k t) (cos, sin)(omega_k t) as (real, imaginary) (no exponential
    for an undamped mode)."""
    return exp_phase(spec[1, k], spec[2, k], t)


@inline_kernel
def free_mode(spec, k, eta, etadot, t):
    """Displacement and velocity of mode k at t from (eta, etadot) at 0."""
    c, sn = phasor(spec, k, t)
    sg = spec[1, k]
    w = spec[2, k]
    b = (etadot + sg * eta) / w
    return eta * c + b * sn, etadot * c - (w * eta + sg * b) * sn


@inline_kernel
def free_state(spec, eta, etadot, tau, eta_out, etadot_out):
    """Free response of every mode from (eta, eta') over tau [s] (any sign) into the outputs."""
    if tau == 0.0:
        # Element by element: an array assignment compiles numba's shape-checking code.
        for k in range(spec.shape[1]):
            eta_out[k] = eta[k]
            etadot_out[k] = etadot[k]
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


@inline_kernel
def vibration_energy(spec, eta, etadot):
    """1/2 sum_k (eta'_k^2 + Omega_k^2 eta_k^2) [J] of the modal state."""
    energy = 0.0
    for k in range(spec.shape[1]):
        energy += 0.5 * (etadot[k] ** 2 + (spec[0, k] * eta[k]) ** 2)
    return energy


@kernel
def spectrum(freq, zeta):
    """Modal spectrum of the kernels: undamped and damped frequencies, decay rates.

    Parameters
    ----------
    freq : ndarray, shape (n,)
        Undamped angular frequencies Omega_k [rad/s], > 0, ascending.
    zeta : ndarray, shape (n,)
        Modal damping ratios, in [0, 1).

    Returns
    -------
    ndarray, shape (3, n)
        Rows: Omega_k, sigma_k = zeta_k Omega_k [1/s], omega_k = Omega_k sqrt(1 - zeta_k^2)
        [rad/s]. Mode k's free response is exp(-sigma_k t) (A cos omega_k t + B sin
        omega_k t); |s_k| = Omega_k for s_k = -sigma_k + i omega_k, so every bound of the
        undamped search holds with Omega_k.
    """
    n = freq.shape[0]
    spec = np.empty((3, n))
    for k in range(n):
        spec[0, k] = freq[k]
        spec[1, k] = zeta[k] * freq[k]
        spec[2, k] = freq[k] * math.sqrt((1.0 - zeta[k]) * (1.0 + zeta[k]))
    return spec


@kernel
def evaluate_series(lo, hi, coef, modal, spec, tau, out):
    """Linear outputs of the free responses of strikes lo .. hi - 1 at given times.

    Parameters
    ----------
    lo, hi : int
        The strikes evaluated.
    coef : ndarray, shape (p, n)
        Output coefficients per modal coordinate (rows: outputs such as the tip
        deflection, the root moment, or the deflection at p positions).
    modal : ndarray, shape (N, 2, n)
        Modal displacement eta0 and velocity etadot0 of each strike just after impact.
    spec : ndarray, shape (3, n)
        Modal spectrum (:func:`spectrum`).
    tau : ndarray, shape (m,)
        Times since impact [s].
    out : ndarray, shape (N, p, m)
        Written with the outputs.
    """
    n = spec.shape[1]
    for s in range(lo, hi):
        for j in range(tau.shape[0]):
            for p in range(coef.shape[0]):
                out[s, p, j] = 0.0
            for k in range(n):
                c, sn = phasor(spec, k, tau[j])
                eta = modal[s, 0, k]
                mode = eta * c + (modal[s, 1, k] + spec[1, k] * eta) / spec[2, k] * sn
                for p in range(coef.shape[0]):
                    out[s, p, j] += coef[p, k] * mode
