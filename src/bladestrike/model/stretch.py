"""The axial tip stretch of a uniform beam under the centrifugal load (eq. 9, stretching).

The first line of eq. 9 is the Rayleigh-Ritz form of the axial equation

    EA u'' + rho omega^2 u = -rho omega^2 (r + x),   u(0) = 0,  EA u'(L) = 0,

(the centrifugal load rho omega^2 (r + x + u) of a point at radius r + x + u; the printed
eq. 9 carries a minus sign on its omega^2 int rho x phi term, which the load's direction
makes a plus). Its axial modes are far stiffer than the bending ones (their lowest
frequency is pi / (2 L) sqrt(EA / rho)), so under a profile whose speed changes over many
of their periods the stretch follows the speed quasi-statically: u(L, t) = u_L(omega(t)).
With k = omega sqrt(rho / EA) and x = k L the exact solution gives

    u_L = (2 r sin^2(x / 2) + L (sin(x) / x - cos(x))) / cos(x),

which for small x is rho omega^2 / EA (r L^2 / 2 + L^3 / 3) (1 + O(x^2)) = rho omega^2 / EA
int_0^L int_x^L (r + s) ds dx: the bar with the load rho omega^2 (r + s) alone, EA u'(x) =
rho omega^2 int_x^L (r + s) ds integrated from the root. At x = pi / 2 (omega at the first
axial frequency) the centrifugal softening cancels EA: the stretch diverges, and such
speeds are refused.
"""

import math

import numpy as np

from .beam import Beam

#: Below this x = k L, sin(x) / x - cos(x) is summed as its series x^2/3 - x^4/30 + x^6/840
#: (the next term, x^8 / 45360, is below 1e-20 there; the direct difference loses
#: eps / x^2 of its digits, 2e-12 at the switch).
_SERIES_BELOW = 1e-2


def _shape_term(x):
    # sin(x) / x - cos(x), without the cancellation at small x.
    small = x < _SERIES_BELOW
    x2 = x * x
    series = x2 * (1.0 / 3.0 - x2 * (1.0 / 30.0 - x2 / 840.0))
    safe = np.where(small, 1.0, x)
    return np.where(small, series, np.sin(safe) / safe - np.cos(x))


def tip_stretch(beam, omega):
    """Axial tip displacement u(L) [m] of a uniform beam at hub speed(s) ``omega`` [rad/s].

    Parameters
    ----------
    beam : Beam
        A uniform beam with its axial stiffness ``EA`` [N].
    omega : float or array_like
        Hub speeds [rad/s], >= 0, below the first axial frequency pi / (2 L) sqrt(EA / rho).

    Returns
    -------
    ndarray
        u(L) [m], of the shape of ``omega`` (module docstring).
    """
    if not isinstance(beam, Beam) or beam.EA is None:
        raise ValueError("tip_stretch needs a uniform beam with its axial stiffness: give "
                         "EA [N] (> 0) in [beam]")
    omega = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(omega)) or np.any(omega < 0.0):
        raise ValueError("omega must be finite speeds >= 0 [rad/s]")
    L = beam.length
    x = omega * math.sqrt(beam.rho / beam.EA) * L
    limit = math.pi / (2.0 * L) * math.sqrt(beam.EA / beam.rho)
    if np.any(x >= 0.5 * math.pi):
        raise ValueError(f"omega must be below the first axial frequency {limit:.6g} rad/s "
                         f"(pi / (2 L) sqrt(EA / rho)) for tip_stretch: there the "
                         f"centrifugal softening cancels EA; got {float(omega.max())!r}")
    return (2.0 * beam.hub_radius * np.sin(0.5 * x) ** 2 + L * _shape_term(x)) / np.cos(x)
