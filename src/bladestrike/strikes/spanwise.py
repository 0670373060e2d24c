"""Spanwise outputs: bending moment, strain and stress along the span, root shear force.

With u(x, t) = phi(x) . V eta(t) (:mod:`bladestrike.model.rotating`; primes d/dx), the outputs
of one strike's free response are linear in the rotating modal coordinates eta:

    bending moment   M(x, t) = EI(x) u''(x, t)                  [N m]
    bending strain   eps(x, t) = c(x) u''(x, t)                 [1]  (c: extreme fibre)
    bending stress   s(x, t) = E(x) c(x) u''(x, t)              [Pa] (E: the fibre's modulus)
    root shear       Q(0, t) = (EI u'')'(0, t)
                             = (EI'(0) phi''(0) + EI(0) phi'''(0)) . V eta(t)   [N]

so each is a row of output coefficients per station, shape (S, n), and its maximum over
the window is the certified peak search of :func:`bladestrike.kernels.peak.peak_abs` at
every station (:func:`bladestrike.kernels.spanwise.station_peaks`). The span is resolved
at :func:`span_stations`: the table's breakpoints (where EI and c have kinks) and a uniform
grid of max(64, 4 n) intervals. Between stations the maximum is not searched: the
spanwise resolution is stated and measured in docs/blades.md.

The stress M c / I = E c u'' needs E (or I) besides EI and c: a blade table or ElastoDyn
file does not hold it, so the stress is computed where the blade gives ``youngs_modulus``
(:class:`bladestrike.model.blade.Blade`). E c is linear times linear between stations; the
stations take it exactly.

The root shear is the direct form, the modal sum of (EI u'')' at the root (EI linear
between stations: EI'(0) is the first interval's slope). For the cantilever basis
phi_i''(0) = 2 b_i^2 / L^2 and phi_i'''(0) = -2 sigma_i b_i^3 / L^3 exactly (b_i, sigma_i
of :func:`bladestrike.model.modes.mode_table`); tests hold it to the inertial form
Q(0) = -int rho u_tt dx of the stationary uniform beam, where the two are equal mode by mode.
"""

import numpy as np

from ..model.beam import Beam
from ..model.blade import SECTION_PROPERTIES, section_check
from ..model.modes import mode_shapes, mode_table

#: Fewest uniform intervals of the spanwise grid, added to a table's breakpoints.
SPAN_INTERVALS = 64
#: Uniform intervals per mode: mode n has about n / 2 wavelengths along the span, so this
#: keeps 8 intervals per wavelength of the highest mode (docs/blades.md: measured error).
SPAN_INTERVALS_PER_MODE = 4


def span_stations(beam, n):
    """Stations x [m] of the spanwise outputs of ``n`` modes, ascending, shape (S,).

    The uniform grid of max(SPAN_INTERVALS, SPAN_INTERVALS_PER_MODE n) intervals on
    [0, L] joined with a blade's table stations (a uniform Beam: the grid alone).
    """
    intervals = max(SPAN_INTERVALS, SPAN_INTERVALS_PER_MODE * n)
    grid = np.linspace(0.0, beam.length, intervals + 1)
    if isinstance(beam, Beam):
        return grid
    return np.union1d(grid, beam.stations("span"))


def _property(beam, name, x):
    # A station property (a Blade field name) at positions x, linear between a blade's
    # stations; a uniform Beam has only its EI (section_check refuses it the others first).
    if isinstance(beam, Beam):
        return np.full(x.shape, beam.EI)
    return np.interp(x, beam.stations("span"), beam.stations(name))


def station_coefficients(solution, kind):
    """Output coefficients of one spanwise output at its stations.

    Parameters
    ----------
    solution : RotatingSolution
    kind : {"moment", "strain", "stress", "shear"}

    Returns
    -------
    x : ndarray, shape (S,)
        Stations [m] (:func:`span_stations`; the root alone for ``"shear"``).
    coef : ndarray, shape (S, n)
        Output per unit rotating modal coordinate: [N m kg^-1/2] (moment), [kg^-1/2]
        (strain), [Pa kg^-1/2] (stress), [N kg^-1/2] (shear).
    """
    beam = solution.beam
    L = beam.length
    direction = solution.direction
    if kind == "shear":
        table = mode_table(solution.n)
        b, sigma = table[0], table[1]
        x = np.array([0.0, beam.length]) if isinstance(beam, Beam) else \
            beam.stations("span")[:2]
        stiffness = _property(beam, f"EI_{direction}", x)
        slope = (stiffness[1] - stiffness[0]) / (x[1] - x[0])
        row = slope * 2.0 * b**2 / L**2 - stiffness[0] * 2.0 * sigma * b**3 / L**3
        return np.zeros(1), np.ascontiguousarray((row @ solution.vectors)[None])
    x = span_stations(beam, solution.n)
    section_check(beam, direction, kind)
    scale = np.ones(x.shape)
    for name in SECTION_PROPERTIES.get(kind, ("EI_{}",)):
        scale = scale * _property(beam, name.format(direction), x)
    curvature = mode_shapes(solution.n, x / L)[2].T / L**2
    return x, np.ascontiguousarray((scale[:, None] * curvature) @ solution.vectors)
