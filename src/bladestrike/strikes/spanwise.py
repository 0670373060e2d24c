"""Spanwise outputs: bending moment, strain and stress along the span, root shear force.

With u(x, t) = phi(x) . V eta(t) (:mod:`bladestrike.model.rotating`; primes d/dx), the outputs
of one strike's free response are linear in the rotating modal coordinates eta:

    bending moment   M(x, t) = EI(x) u''(x, t)                  [N m]
    bending strain   eps(x, t) = c(x) u''(x, t) = c M / EI      [1]  (c: extreme fibre)
    bending stress   s(x, t) = E(x) c(x) u''(x, t) = E c M / EI [Pa] (E: the fibre's modulus)
    root shear       Q(0, t) = (EI u'')'(0, t)                  [N]

with M and Q by force summation (:mod:`bladestrike.model.force_summation`: the outboard
inertial and centrifugal loads, whose modal weights converge like the deflection), so each
is a row of output coefficients per station, shape (S, n), and its maximum over the window
is the certified peak search of :func:`bladestrike.kernels.peak.peak_abs` at every station
(:func:`bladestrike.kernels.spanwise.station_peaks`). The span is resolved at
:func:`span_stations`: the table's breakpoints (where EI and c have kinks) and a uniform
grid of max(64, 4 n) intervals. Between stations the maximum is not searched: the
spanwise resolution is stated and measured in docs/blades.md.

The stress E c u'' needs E (or I) besides EI and c: a blade table or ElastoDyn file does
not hold it, so the stress is computed where the blade gives ``youngs_modulus``
(:class:`bladestrike.model.blade.Blade`). E c / EI is taken at the stations exactly.
"""

import numpy as np

from ..model.beam import Beam
from ..model.blade import SECTION_PROPERTIES, section_check
from ..model.force_summation import moment_coefficients, root_shear_coefficients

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

    The moment is the force summation of :mod:`bladestrike.model.force_summation`, the
    strain and the stress are that moment times c / EI and E c / EI, and the root shear
    is the same module's inertial form.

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
    if kind == "shear":
        return np.zeros(1), np.ascontiguousarray(root_shear_coefficients(solution)[None])
    beam = solution.beam
    direction = solution.direction
    x = span_stations(beam, solution.n)
    section_check(beam, direction, kind)
    scale = np.ones(x.shape)
    if kind in SECTION_PROPERTIES:
        scale = scale / _property(beam, f"EI_{direction}", x)
        for name in SECTION_PROPERTIES[kind]:
            scale = scale * _property(beam, name.format(direction), x)
    return x, np.ascontiguousarray(scale[:, None] * moment_coefficients(solution, x))
