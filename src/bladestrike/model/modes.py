"""Clamped-free (cantilever) eigenfunctions in a form that stays accurate to any mode.

The i-th eigenfunction of a non-rotating cantilever, on xi = x / L in [0, 1], is usually
written ``cosh(b xi) - cos(b xi) - sigma (sinh(b xi) - sin(b xi))`` with ``b`` the i-th root
of ``cos(b) cosh(b) = -1``. That form subtracts numbers of size ``exp(b)`` and has lost
every digit by mode 12. Expanding the hyperbolic terms and collecting them gives

    phi(xi) = A (exp(b (xi - 1)) - exp(-b (1 + xi))) + (exp(-b xi) - cos(b xi)) + sigma sin(b xi)

with, for E = exp(-b), c = cos b, s = sin b,

    sigma = (1 + E^2 + 2 c E) / (1 - E^2 + 2 s E)
    A     = (s - c - E)       / (1 - E^2 + 2 s E)     ( = (1 - sigma) e^b / 2 )

where only decaying exponentials appear, and every bracket vanishes at the root, so
phi(0) = 0 exactly. Normalisation: integral_0^1 phi_i phi_j dxi = delta_ij, so
phi_i(1) = 2 (-1)^(i+1).

Arrays: a mode table is float64 of shape (5, n) holding rows (b, sigma, A, exp(-b), delta)
with delta = b - (2 i + 1) pi / 2 (0-based i) to the nearest double, which the values at
one point start from (:mod:`bladestrike.kernels.modes`).
Derivatives are with respect to xi; divide the k-th by L^k for d/dx.
"""

import functools
import math
from fractions import Fraction

import numpy as np

from ..kernels.modes import HALF_PI, eval_modes


def _frequency_equation(x):
    # cos(x) cosh(x) + 1 = 0 divided by cosh(x): bounded, same roots, no overflow.
    return math.cos(x) + 1.0 / math.cosh(x)


@functools.cache
def _roots(n):
    roots = np.empty(n)
    for i in range(n):
        # The i-th root (0-based) lies in (i pi, (i + 1) pi): the bounded equation changes
        # sign there because 1/cosh(x) < 1 for x > 0. Bisection to 1e-9 puts Newton's
        # method well inside its basin; three Newton steps and a choice among the
        # neighbouring doubles by the residual (cos is evaluated to < 1 ulp near its
        # zeros) give the root to the last bit.
        lo, hi = i * math.pi, (i + 1) * math.pi
        f_lo = _frequency_equation(lo)
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            f_mid = _frequency_equation(mid)
            if (f_mid > 0.0) == (f_lo > 0.0):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
        x = 0.5 * (lo + hi)
        for _ in range(3):
            x -= _frequency_equation(x) / (-math.sin(x) - math.tanh(x) / math.cosh(x))
        roots[i] = min((math.nextafter(x, 0.0), x, math.nextafter(x, math.inf)),
                       key=lambda z: abs(_frequency_equation(z)))
    roots.setflags(write=False)
    return roots


def cantilever_roots(n):
    """Roots b_i of cos(b) cosh(b) = -1, i = 1..n, to full double precision.

    Parameters
    ----------
    n : int
        Number of roots.

    Returns
    -------
    ndarray, shape (n,)
        Dimensionless roots b_i = beta_i L (read-only).
    """
    return _roots(int(n))


@functools.cache
def _mode_table(n):
    b = cantilever_roots(n)
    e = np.exp(-b)
    c = np.cos(b)
    s = np.sin(b)
    den = 1.0 - e * e + 2.0 * s * e
    sigma = (1.0 + e * e + 2.0 * c * e) / den
    table = np.empty((5, n))
    table[0] = b
    table[1] = sigma
    table[2] = (s - c - e) / den
    table[3] = e
    # b - (2 i + 1) HALF_PI in exact rational arithmetic, then rounded once.
    half = Fraction(HALF_PI)
    table[4] = [float(Fraction(float(x)) - (2 * i + 1) * half) for i, x in enumerate(b)]
    table.setflags(write=False)
    return table


def mode_table(n):
    """Coefficients (b, sigma, A, exp(-b), delta) of the stable eigenfunction form, shape
    (5, n)."""
    return _mode_table(int(n))


def mode_shapes(n, xi):
    """Eigenfunctions and derivatives at positions ``xi`` (dimensionless).

    Parameters
    ----------
    n : int
        Number of modes.
    xi : array_like, shape (m,)
        Positions x / L in [0, 1].

    Returns
    -------
    ndarray, shape (3, n, m)
        phi, dphi/dxi and d2phi/dxi2.
    """
    xi = np.ascontiguousarray(xi, dtype=float).ravel()
    out = np.empty((3, int(n), xi.size))
    eval_modes(mode_table(n), xi, out)
    return out
