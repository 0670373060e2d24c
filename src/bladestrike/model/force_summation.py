"""Bending moments and shear forces by force summation (the mode-acceleration form).

The bending equation of the rotating beam (primes d/dx, T the outboard centrifugal load of
:mod:`bladestrike.model.quadrature`, s = 1 chordwise and 0 flapwise),

    rho u_tt - s omega^2 rho u + (EI u'')'' - (T u')' = f - d,

with f the applied load and d the modal damping's distributed force (d = M V diag(2
sigma) eta' in the Ritz coordinates), integrated twice from the free tip where the moment and
the shear vanish, gives the moment and the shear at x,

    M(x) = EI u''(x) = int_x^L (y - x) g(y) dy - int_x^L T u' dy,
    Q(x) = (EI u'')'(x) = -int_x^L g(y) dy + T(x) u'(x),
    g = f - d - rho (u_tt - s omega^2 u).

With u = phi . V eta, the modal equations eta_k'' + 2 sigma_k eta_k' + Omega_k^2 eta_k =
-p_k F for a force -F at x = a (p = V^T phi(a)) give the accelerations; the damping terms
cancel against d, and integrating T u' by parts leaves integrals of rho phi_i alone:

    M(x) = sum_k m_k(x) eta_k - F R(x, a),   Q(x) = sum_k q_k(x) eta_k + F S(x, a),

    m(x) = V^T [(Omega_k^2 + s omega^2) (P1 - x P0) - omega^2 (r P0 + P1 - (r A + B)(x) phi(x))]
    q(x) = V^T [-(Omega_k^2 + s omega^2) P0 + omega^2 (r A + B)(x) phi'(x)]
    R(x, a) = (a - x)+ - p . V^T (P1 - x P0),   S(x, a) = H(a - x) - p . V^T P0

with the tails P0_i(x) = int_x^L rho phi_i, P1_i(x) = int_x^L y rho phi_i and A(x), B(x)
the outboard mass integrals (T = omega^2 (r A + B)), the k-th entry of a bracket taken
with mode k's Omega_k. The modal weights are integrals of phi_i, not its curvature, so the
moment converges at the rate of the deflection; R and S are the static share of the modes
left out (by completeness sum_k p_k V^T P0 -> H(a - x)), which vanishes as n grows and
acts only while a force does (the pulse and the contact phases).

The moment is the elastic one, EI u'': the modal damping is a distributed force d, as its
matrix M V diag(2 sigma) V^T M is. For the exact eigenfunctions of a beam, m_k(x) is
EI phi_k''(x) mode by mode: the non-rotating uniform beam, whose Ritz functions are its
modes, holds the two forms to round-off (tests/test_force_summation.py); elsewhere the
curvature form (:func:`curvature_coefficients`) converges to the same numbers, slowly.

The tails are Gauss-Legendre sums on panels that do not straddle a station of the output
or of the blade's table (:func:`bladestrike.model.quadrature.span_nodes`, exact to
round-off as the modal matrices are).
"""

import numpy as np

from .beam import Beam
from .modes import mode_shapes
from .quadrature import outboard_loads, span_nodes


def density_table(beam):
    """(stations [m], rho [kg/m] there) of a blade, rho linear between them; a uniform
    Beam's two ends."""
    if isinstance(beam, Beam):
        span = np.array([0.0, beam.length])
        return span, np.full(2, beam.rho)
    return beam.stations("span"), beam.stations("rho")


def _tails(beam, n, x):
    # P0, P1 (each (S, n): int_x^L rho phi_i, int_x^L y rho phi_i) and A, B (each (S,)) at
    # the stations x [m], ascending in [0, L].
    span, rho = density_table(beam)
    L = beam.length
    breaks = np.union1d(span, x)
    nodes, weights, interval = span_nodes(breaks, n)
    density = np.interp(nodes, span, rho) * weights
    phi = mode_shapes(n, nodes / L)[0]
    starts = np.searchsorted(interval, np.arange(breaks.size - 1))
    per0 = np.add.reduceat(phi * density, starts, axis=1)
    per1 = np.add.reduceat(phi * (density * nodes), starts, axis=1)
    # Tails from break j: the sums of intervals j, j + 1, ... (0 at the tip).
    tail0 = np.concatenate([np.cumsum(per0[:, ::-1], axis=1)[:, ::-1], np.zeros((n, 1))], 1)
    tail1 = np.concatenate([np.cumsum(per1[:, ::-1], axis=1)[:, ::-1], np.zeros((n, 1))], 1)
    j = np.searchsorted(breaks, x)
    inside = np.clip(np.searchsorted(span, x, side="right") - 1, 0, span.size - 2)
    a, b = outboard_loads(span, rho, x, inside)
    return tail0[:, j].T, tail1[:, j].T, a, b


def _rates(frequencies, omega, direction):
    # Omega_k^2 + s omega^2 of every mode, shape (n,).
    s = 1.0 if direction == "chordwise" else 0.0
    return frequencies**2 + s * omega**2


def root_moment(quad, omega, direction, frequencies, vectors):
    """Root bending moment per unit rotating modal coordinate, m(0), shape (n,)
    [N m kg^-1/2], from a solution's parts (module docstring: P0(0), P1(0) are the load
    integrals ``quad.rho_phi``, ``quad.rho_x_phi``)."""
    r = quad.beam.hub_radius
    return ((quad.rho_x_phi @ vectors) * _rates(frequencies, omega, direction)
            - omega**2 * ((r * quad.rho_phi + quad.rho_x_phi) @ vectors))


def moment_coefficients(solution, x):
    """Bending moment per unit rotating modal coordinate at stations ``x``, m(x).

    Parameters
    ----------
    solution : RotatingSolution
    x : array_like, shape (S,)
        Stations [m] in [0, L].

    Returns
    -------
    ndarray, shape (S, n)
        [N m kg^-1/2] (module docstring).
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    beam, n, omega = solution.beam, solution.n, solution.omega
    p0, p1, a, b = _tails(beam, n, x)
    r = beam.hub_radius
    phi = mode_shapes(n, x / beam.length)[0].T
    centrifugal = r * p0 + p1 - (r * a + b)[:, None] * phi
    return np.ascontiguousarray(
        ((p1 - x[:, None] * p0) @ solution.vectors)
        * _rates(solution.frequencies, omega, solution.direction)
        - omega**2 * (centrifugal @ solution.vectors))


def root_shear_coefficients(solution):
    """Shear force (EI u'')' at the root per unit rotating modal coordinate, q(0), shape (n,)
    [N kg^-1/2] (module docstring; u'(0) = 0 leaves the inertial and applied loads)."""
    return -(solution.quad.rho_phi @ solution.vectors) * _rates(
        solution.frequencies, solution.omega, solution.direction)


def root_static_weights(solution):
    """w = V^T P1(0) [kg^1/2 m]: the static share of the modes left out of the root moment
    is R(0, a) = a - p . w for a force at a with modal values p (module docstring)."""
    return solution.quad.rho_x_phi @ solution.vectors


def curvature_coefficients(solution, x):
    """The curvature form EI(x) phi''(x)^T V at stations ``x`` [m], shape (S, n)
    [N m kg^-1/2]: the moment of the Ritz sum's second derivative, which converges more
    slowly than :func:`moment_coefficients`; kept to compare the two."""
    x = np.atleast_1d(np.asarray(x, dtype=float))
    beam = solution.beam
    if isinstance(beam, Beam):
        stiffness = np.full(x.shape, beam.EI)
    else:
        stiffness = np.interp(x, beam.stations("span"),
                              beam.bending_stiffness(solution.direction))
    curvature = mode_shapes(solution.n, x / beam.length)[2].T / beam.length**2
    return (stiffness[:, None] * curvature) @ solution.vectors
