"""The eigen-solution of the rotating beam at one hub speed.

    K(omega) = KB + omega^2 (r KG1 + KG2 - M)    chordwise (in the plane of rotation)
    K(omega) = KB + omega^2 (r KG1 + KG2)        flapwise

The generalized eigenproblem K V = M V diag(Omega^2) gives the rotating natural
frequencies Omega [rad/s] and M-orthonormal modes V (V^T M V = I), so that
M^-1 = V V^T. A solution is built once per (beam, n, omega, direction) and cached; the beam
may be a uniform Beam or a span-varying Blade, whose modal matrices
(:mod:`bladestrike.model.quadrature`) enter the same way.

Arrays: ``frequencies`` (n,), ``vectors`` (n, n) with modes in columns,
``stiffness`` (n, n).
"""

import functools
import math
from dataclasses import dataclass

import numpy as np

from .. import validation
from .beam import Beam
from .blade import Blade
from .force_summation import root_moment
from .modes import mode_shapes
from .quadrature import Quadratures, quadratures


@dataclass(frozen=True, eq=False)
class RotatingSolution:
    """Rotating frequencies and modes of one beam at one speed.

    Attributes
    ----------
    quad : Quadratures
        The modal matrices it was built from.
    omega : float
        Hub speed [rad/s].
    direction : str
        ``"chordwise"`` or ``"flapwise"``.
    stiffness : ndarray, shape (n, n)
        K(omega) [N/m].
    frequencies : ndarray, shape (n,)
        Rotating natural frequencies Omega_k [rad/s], ascending.
    vectors : ndarray, shape (n, n)
        M-orthonormal modes V in columns [kg^-1/2].
    tip_coefficients : ndarray, shape (n,)
        Tip deflection per unit modal coordinate, phi(L)^T V [m kg^-1/2].
    root_moment_coefficients : ndarray, shape (n,)
        Root bending moment per unit modal coordinate by force summation [N m kg^-1/2]
        (:func:`bladestrike.model.force_summation.root_moment`: the outboard inertial and
        centrifugal loads, which converge like the deflection; while a force acts, its
        static share of the modes left out is added, :func:`~bladestrike.model.
        force_summation.root_static_weights`).
    """

    quad: Quadratures
    omega: float
    direction: str
    stiffness: np.ndarray
    frequencies: np.ndarray
    vectors: np.ndarray
    tip_coefficients: np.ndarray
    root_moment_coefficients: np.ndarray

    @property
    def beam(self):
        return self.quad.beam

    @property
    def n(self):
        return self.quad.n

    @property
    def frequencies_hz(self):
        """Rotating natural frequencies [Hz]."""
        return self.frequencies / (2.0 * math.pi)

    def shape_coefficients(self, x):
        """Deflection per unit modal coordinate at positions ``x`` [m], shape (len(x), n)."""
        xi = np.asarray(x, dtype=float).ravel() / self.beam.length
        return mode_shapes(self.n, xi)[0].T @ self.vectors


#: Smallest block re-solved in the span of the lowest vectors.
_REFINE_MIN = 4


def _reduced_eigh(K, M):
    # The standard reduction of LAPACK's sygv: M = C C^T, eigh of C^-1 K C^-T, v = C^-T w.
    c = np.linalg.cholesky(M)
    ci = np.linalg.inv(c)
    a = ci @ K @ ci.T
    eigval, w = np.linalg.eigh(0.5 * (a + a.T))
    return eigval, ci.T @ w


def generalized_eigh(K, M):
    """Eigenvalues (ascending) and M-orthonormal eigenvectors of K v = lambda M v.

    A symmetric eigensolver's eigenvalue errors are of order eps * lambda_max, which for
    the lowest of many modes is a relative error of eps * lambda_max / lambda_1 (about 1e-10
    at 100 modes, where lambda_max / lambda_1 ~ 1e9). So after the full solve, the lowest
    half of the vectors is re-solved in its own span (Rayleigh-Ritz: the projected matrices
    have norm ~ lambda_{n/2}), then the lowest quarter of those, and so on down to
    ``_REFINE_MIN`` vectors: mode k ends with an error of order eps * lambda_{2k}. The span
    of each block is unchanged, so M-orthogonality to the higher vectors is kept. In numpy
    (which spares the start-up cost of importing scipy.linalg).

    Parameters
    ----------
    K : ndarray, shape (n, n)
        Symmetric.
    M : ndarray, shape (n, n)
        Symmetric positive definite.
    """
    eigval, vectors = _reduced_eigh(K, M)
    m = len(eigval) // 2
    while m >= _REFINE_MIN:
        w = vectors[:, :m]
        lam, y = _reduced_eigh(w.T @ K @ w, w.T @ M @ w)
        eigval[:m] = lam
        vectors[:, :m] = w @ y
        m //= 2
    return eigval, vectors


def stiffness_matrix(quad, omega, direction):
    """K(omega) for the given direction [N/m], shape (n, n)."""
    geometric = quad.beam.hub_radius * quad.KG1 + quad.KG2
    if direction == "chordwise":
        geometric = geometric - quad.M
    return quad.KB + omega * omega * geometric


def _solve(quad, omega, direction):
    K = stiffness_matrix(quad, omega, direction)
    eigval, vectors = generalized_eigh(K, quad.M)
    if not eigval[0] > 0.0:
        beam = quad.beam
        raise ValueError(
            f"the stiffness matrix K(omega) is not positive definite at omega = {omega:g} rad/s "
            f"({direction}, hub_radius = {beam.hub_radius:g} m, lowest eigenvalue "
            f"{eigval[0]:.4g} [rad^2/s^2]): the linear model is unstable here; use a hub_radius "
            f"and omega for which the centrifugal stiffening stays positive")
    frequencies = np.sqrt(eigval)
    tip = mode_shapes(quad.n, np.array([1.0]))[0, :, 0] @ vectors
    root = root_moment(quad, omega, direction, frequencies, vectors)
    arrays = (K, frequencies, vectors, tip, root)
    for a in arrays:
        a.setflags(write=False)
    return RotatingSolution(quad, omega, direction, *arrays)


@functools.lru_cache(maxsize=1024)
def _cached(beam, n, omega, direction):
    return _solve(quadratures(beam, n, direction), omega, direction)


def rotating_solution(beam, n, omega, direction="chordwise"):
    """Frequencies and M-orthonormal modes of ``beam`` at hub speed ``omega``.

    Parameters
    ----------
    beam : Beam or Blade
        A uniform beam or a span-varying blade (:mod:`bladestrike.model.blade`).
    n : int
        Number of modes, 1..MAX_MODES.
    omega : float
        Hub speed [rad/s], in [0, MAX_GAMMA / T] (:data:`bladestrike.validation.MAX_GAMMA`:
        a dimensionless speed gamma = omega T up to 1e4).
    direction : {"chordwise", "flapwise"}

    Returns
    -------
    RotatingSolution
        Cached per (beam, n, omega, direction).

    Raises
    ------
    ValueError
        For invalid input, or when K(omega) is not positive definite.
    """
    if not isinstance(beam, (Beam, Blade)):
        raise ValueError(f"beam must be a Beam or a Blade, got {type(beam).__name__}")
    n = validation.mode_count(n)
    omega = validation.hub_speed(omega, beam.time_scale)
    direction = validation.choice("direction", direction, validation.DIRECTIONS)
    return _cached(beam, n, omega, direction)


def check_speed_range(beam, n, direction, low, high):
    """Refuse a range of hub speeds [low, high] [rad/s] over which K(omega) loses definiteness.

    K = KB + omega^2 G is affine in omega^2, so the speeds at which it is positive
    definite form an interval in omega^2: checking the two ends suffices. For an unbounded
    range (high = inf) the end check becomes: G must be positive semi-definite.

    Raises
    ------
    ValueError
        As :func:`rotating_solution` does for a single speed.
    """
    rotating_solution(beam, n, low, direction)
    if math.isfinite(high):
        rotating_solution(beam, n, high, direction)
        return
    quad = quadratures(beam, n, direction)
    slope = stiffness_matrix(quad, 1.0, direction) - quad.KB
    lowest = generalized_eigh(slope, quad.M)[0][0]
    if lowest < 0.0:
        raise ValueError(
            f"the stiffness matrix K(omega) loses positive definiteness at high speed "
            f"({direction}, hub_radius = {beam.hub_radius:g} m) and this omega distribution is "
            f"unbounded; bound it (uniform, truncnormal, beta, empirical)")


def critical_speed(beam, n, direction="chordwise"):
    """Lowest hub speed [rad/s] at which K(omega) = KB + omega^2 G stops being positive
    definite, inf if it never does.

    K is singular where KB v = -omega^2 G v: with G v = mu KB v (KB positive definite),
    at omega^2 = -1 / mu for the most negative mu. Chordwise, G = r KG1 + KG2 - M can be
    indefinite (the -omega^2 M softening; a hub radius r < 0 puts the root inside the
    axis); flapwise G >= 0 unless r < 0.
    """
    quad = quadratures(beam, n, direction)
    slope = stiffness_matrix(quad, 1.0, direction) - quad.KB
    lowest = generalized_eigh(slope, quad.KB)[0][0]
    return math.sqrt(-1.0 / lowest) if lowest < 0.0 else math.inf
