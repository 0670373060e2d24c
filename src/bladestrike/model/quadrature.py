"""Modal integrals of the Rayleigh-Ritz model, computed once per (beam, number of modes).

Uniform beam (:class:`bladestrike.model.beam.Beam`). On xi = x / L the integrals depend only on
the number of modes n:

    m_ij   = int_0^1 phi_i phi_j dxi                    (= delta_ij)
    kb_ij  = int_0^1 phi_i'' phi_j'' dxi                (= b_i^4 delta_ij)
    kg1_ij = int_0^1 (1 - xi) phi_i' phi_j' dxi
    kg2_ij = int_0^1 (1 - xi^2) / 2 phi_i' phi_j' dxi

and the physical matrices follow by scaling (primes on phi are d/dxi):

    M = rho L m,  KB = EI / L^3 kb,  KG1 = rho kg1,  KG2 = rho L kg2.

The load integrals of eq. 9's angular-acceleration term have closed forms, from
phi'''' = b^4 phi, phi''(1) = phi'''(1) = 0 and the stable form of :mod:`bladestrike.model.modes`
(phi''(0) = 2 b^2, phi'''(0) = -2 sigma b^3):

    int_0^1 phi_i dxi = 2 sigma_i / b_i,   int_0^1 xi phi_i dxi = 2 / b_i^2.

Span-varying blade (:class:`bladestrike.model.blade.Blade`, properties linear between stations),
primes d/dx:

    M_ij   = int_0^L rho phi_i phi_j dx          KB_ij = int_0^L EI phi_i'' phi_j'' dx
    KG1_ij = int_0^L A(x) phi_i' phi_j' dx       A(x) = int_x^L rho(s) ds
    KG2_ij = int_0^L B(x) phi_i' phi_j' dx       B(x) = int_x^L rho(s) s ds

so that the outboard centrifugal load T(x) = omega^2 int_x^L rho(s) (r + s) ds =
omega^2 (r A + B) and K(omega) = KB + omega^2 (r KG1 + KG2 [- M chordwise]) is assembled per
speed exactly as for the uniform beam (there A = rho (L - x), B = rho (L^2 - x^2) / 2). The
load integrals are int rho phi_i dx and int rho x phi_i dx, and the root moment uses the
root's EI.

Quadrature of a blade: Gauss-Legendre on panels that never straddle a station (the
integrands are smooth between stations, not across them): each interval between stations,
of width h, is split into ceil(h P / L) equal panels, P = max(16, 4 n), of 20 points each,
so that no panel is wider than the uniform rule's L / P. A(x) and B(x) are exact at every
node (trapezoid and Simpson rules are exact for the linear and quadratic integrands inside
an interval; the intervals outboard are summed).

Accuracy (both rules): the product of two mode-n functions turns through about 2 n pi
radians over the span, i.e. at most about pi / 2 over a panel of width L / (4 n), and the
boundary layers exp(-b xi) have width 1 / b ~ L / (n pi); a 20-point rule (exact to degree
39) integrates such panels to round-off. tests/test_blade.py doubles the panels
(``refine=2``) and finds the matrices unchanged to a few eps times their scale.

The dimensionless integrals are cached per n (``dimensionless_integrals.cache_info()``
counts how often they were really computed); :func:`quadratures` caches the modal data per
(beam, n) and per (blade, n, direction). Every speed and every strike reuses them.
"""

import functools
from dataclasses import dataclass

import numpy as np

from ..validation import DEFAULT_DIRECTION
from .blade import Blade
from .modes import mode_shapes, mode_table

#: Gauss-Legendre points per panel.
_POINTS_PER_PANEL = 20
#: Panels per mode: the product of two mode-n functions turns through about 2 n pi
#: radians over the beam, so 4 n panels of 20 points integrate it to round-off, as do
#: the boundary layers exp(-b xi) of width 1 / b.
_PANELS_PER_MODE = 4
_MIN_PANELS = 16


def _panel_nodes(left, right):
    # Gauss-Legendre nodes and weights of _POINTS_PER_PANEL points on each panel
    # [left[k], right[k]].
    x, w = np.polynomial.legendre.leggauss(_POINTS_PER_PANEL)
    half = 0.5 * (right - left)
    mid = 0.5 * (right + left)
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


def _gauss_nodes(n):
    edges = np.linspace(0.0, 1.0, max(_MIN_PANELS, _PANELS_PER_MODE * n) + 1)
    return _panel_nodes(edges[:-1], edges[1:])


def _gram(f, weight):
    # sum_k f_i(x_k) f_j(x_k) weight_k, shape (n, n), read-only.
    g = (f * weight) @ f.T
    g = 0.5 * (g + g.T)  # exactly symmetric; the two halves differ by round-off only
    g.setflags(write=False)
    return g


@functools.cache
def dimensionless_integrals(n):
    """The four dimensionless modal integral matrices for ``n`` modes.

    Returns
    -------
    tuple of ndarray, each shape (n, n), read-only
        (m, kb, kg1, kg2) as defined in the module docstring.
    """
    xi, w = _gauss_nodes(n)
    shapes = mode_shapes(n, xi)
    phi, dphi, ddphi = shapes[0], shapes[1], shapes[2]

    return (_gram(phi, w), _gram(ddphi, w), _gram(dphi, w * (1.0 - xi)),
            _gram(dphi, w * 0.5 * (1.0 - xi * xi)))


@dataclass(frozen=True, eq=False)
class Quadratures:
    """Physical modal data of one beam or blade with ``n`` modes (in one bending direction).

    Attributes
    ----------
    beam : Beam or Blade
    n : int
    M : ndarray, shape (n, n)
        Mass matrix [kg].
    KB : ndarray, shape (n, n)
        Bending stiffness matrix [N/m].
    KG1 : ndarray, shape (n, n)
        Hub-radius centrifugal stiffness per (r omega^2) [kg/m]: K gains r omega^2 KG1.
    KG2 : ndarray, shape (n, n)
        Centrifugal stiffness per omega^2 [kg]: K gains omega^2 KG2.
    rho_phi : ndarray, shape (n,)
        int_0^L rho phi_i dx [kg]: with rho_x_phi, the generalized load of an angular
        acceleration w_dot is -w_dot (r rho_phi + rho_x_phi) (eq. 9).
    rho_x_phi : ndarray, shape (n,)
        int_0^L rho x phi_i dx [kg m].
    root_stiffness : float
        Bending stiffness at the root EI(0) [N m^2], of the root moment EI(0) u''(0).
    """

    beam: object
    n: int
    M: np.ndarray
    KB: np.ndarray
    KG1: np.ndarray
    KG2: np.ndarray
    rho_phi: np.ndarray
    rho_x_phi: np.ndarray
    root_stiffness: float


def quadratures(beam, n, direction=DEFAULT_DIRECTION):
    """Modal data of ``beam`` with ``n`` modes, computed once and cached.

    Parameters
    ----------
    beam : Beam or Blade
        A uniform beam (its integrals do not depend on the direction: cached per
        (beam, n), :func:`uniform_quadratures`) or a span-varying blade (its bending
        stiffness does: cached per (blade, n, direction), :func:`blade_quadratures`).
    n : int
        Number of modes.
    direction : {"chordwise", "flapwise"}
        Bending direction (which of the blade's two stiffnesses).

    Returns
    -------
    Quadratures
    """
    if isinstance(beam, Blade):
        return blade_quadratures(beam, n, direction)
    return uniform_quadratures(beam, n)


def _frozen(*arrays):
    for a in arrays:
        a.setflags(write=False)
    return arrays


@functools.lru_cache(maxsize=256)
def uniform_quadratures(beam, n):
    """Modal data of a uniform :class:`~bladestrike.model.beam.Beam` with ``n`` modes, cached
    per (beam, n): the dimensionless integrals scaled (module docstring)."""
    m, kb, kg1, kg2 = dimensionless_integrals(n)
    b, sigma = mode_table(n)[0], mode_table(n)[1]
    L = beam.length
    mats = _frozen(beam.rho * L * m, beam.EI / L**3 * kb, beam.rho * kg1, beam.rho * L * kg2,
                   beam.rho * L * 2.0 * sigma / b, beam.rho * L**2 * 2.0 / b**2)
    return Quadratures(beam, n, *mats, beam.EI)


def span_nodes(span, n, refine=1):
    """Gauss-Legendre nodes and weights on [0, L] that respect the stations.

    Parameters
    ----------
    span : ndarray, shape (s,)
        Stations [m], 0 = x_1 < ... < x_s = L.
    n : int
        Number of modes.
    refine : int
        Panels per interval multiplied by this factor (1: the stated rule; 2 halves every
        panel, as the convergence tests do).

    Returns
    -------
    x, w, interval : ndarray, shape (N,)
        Nodes [m], weights [m] and the interval (0-based index of the station to the
        left) of every node.
    """
    h = np.diff(span)
    per_length = refine * max(_MIN_PANELS, _PANELS_PER_MODE * n) / span[-1]
    panels = np.maximum(1, np.ceil(h * per_length * (1.0 - 1e-12))).astype(np.int64)
    interval = np.repeat(np.arange(h.size), panels)                 # of every panel
    j = np.arange(interval.size) - np.repeat(np.cumsum(panels) - panels, panels)
    count = panels[interval]
    left = span[interval] + h[interval] * (j / count)
    right = np.where(j + 1 == count, span[interval + 1],
                     span[interval] + h[interval] * ((j + 1) / count))
    x, w = _panel_nodes(left, right)
    return x, w, np.repeat(interval, _POINTS_PER_PANEL)


def outboard_loads(span, rho, x, interval):
    """A(x) = int_x^L rho ds [kg] and B(x) = int_x^L rho s ds [kg m] at nodes ``x`` [m]
    inside the intervals ``interval`` (as from :func:`span_nodes`), for rho [kg/m] linear
    between the stations ``span`` [m]; exact up to round-off (trapezoid and Simpson rules
    on the linear and quadratic integrands, then the intervals outboard)."""
    h = np.diff(span)
    mid = 0.5 * (span[1:] + span[:-1])
    whole_a = 0.5 * h * (rho[1:] + rho[:-1])
    whole_b = h / 6.0 * (rho[:-1] * span[:-1] + 2.0 * (rho[1:] + rho[:-1]) * mid
                         + rho[1:] * span[1:])
    # Sums over the intervals right of k: reversed cumulative sums, 0 for the last.
    tail_a = np.append(np.cumsum(whole_a[::-1])[::-1][1:], 0.0)
    tail_b = np.append(np.cumsum(whole_b[::-1])[::-1][1:], 0.0)
    right = span[interval + 1]
    rho_x = np.interp(x, span, rho)
    rho_right = rho[interval + 1]
    centre = 0.5 * (x + right)
    a = 0.5 * (right - x) * (rho_x + rho_right) + tail_a[interval]
    b = (right - x) / 6.0 * (rho_x * x + 2.0 * (rho_x + rho_right) * centre
                             + rho_right * right) + tail_b[interval]
    return a, b


def tabulated_integrals(blade, n, direction, refine=1):
    """The modal data of a :class:`~bladestrike.model.blade.Blade` by quadrature (module
    docstring): (M, KB, KG1, KG2, rho_phi, rho_x_phi), not cached (see :func:`quadratures`).

    ``refine`` multiplies the panels (:func:`span_nodes`): the tests compare refine = 1
    with 2 to show the stated rule at round-off.
    """
    span = blade.stations("span")
    rho = blade.stations("rho")
    L = blade.length
    x, w, interval = span_nodes(span, n, refine)
    shapes = mode_shapes(n, x / L)
    phi, dphi, ddphi = shapes[0], shapes[1] / L, shapes[2] / L**2
    rho_x = np.interp(x, span, rho)
    stiffness = np.interp(x, span, blade.bending_stiffness(direction))
    a, b = outboard_loads(span, rho, x, interval)
    return (_gram(phi, w * rho_x), _gram(ddphi, w * stiffness), _gram(dphi, w * a),
            _gram(dphi, w * b), phi @ (w * rho_x), phi @ (w * rho_x * x))


@functools.lru_cache(maxsize=256)
def blade_quadratures(blade, n, direction):
    """Modal data of a :class:`~bladestrike.model.blade.Blade` with ``n`` modes in ``direction``,
    cached per (blade, n, direction) (:func:`tabulated_integrals`)."""
    mats = _frozen(*tabulated_integrals(blade, n, direction))
    return Quadratures(blade, n, *mats, float(blade.bending_stiffness(direction)[0]))
