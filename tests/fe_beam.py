"""Independent finite-element reference for a particle striking a rotating cantilever.

Plain numpy/scipy; nothing here imports ``bladestrike`` (the model it is meant to check).

Model (SI units throughout: m, kg, s, N, rad/s)
-----------------------------------------------
Cantilever, length L, bending stiffness EI(x), mass per length rho(x) -- uniform, or
tabulated at stations and linear between them (``table``) -- clamped at x = 0 to a hub of
radius r turning at constant speed omega. Linear (hybrid-deformation) bending:

    M u'' + K(omega) u = f,   K = KB + omega^2 (r KG1 + KG2 - s M)

with s = 1 chordwise (in the plane of rotation), s = 0 flapwise, and

    KB  = int EI w''^2,   KG1 = int A(x) w'^2,   KG2 = int B(x) w'^2,   M = int rho w^2,
    A(x) = int_x^L rho ds  (rho (L - x) uniform),  B(x) = int_x^L rho s ds  (rho (L^2 - x^2)/2).

Discretisation: Hermite cubic elements (w, w' at each node), consistent mass; with a table
the mesh has a node at every station (each interval split into equal elements no longer
than L / n_elements), so that every element has linear properties. All element matrices
are integrated by 5-point Gauss-Legendre, exact for their integrands (polynomials of
degree <= 7: a linear rho or EI, a quadratic A, a cubic B times Hermite products).
A(x), B(x) at a Gauss point are the exact integrals from the point to its element's end
(5-point Gauss again) plus the whole elements outboard. The clamp w = w' = 0 at x = 0
removes the two root DOFs; the free DOFs are ordered (w_1, w'_1, w_2, w'_2, ...) for
nodes 1..ne.

Contact (penalty, Kelvin-Voigt): a particle of mass m meets the beam at x = a. With the
point's rigid velocity V = omega (r + a) (chordwise; 0 flapwise) and the particle velocity
v_p, the penetration delta has d(delta)/dt = V + N(a).u_t - v_p, delta(0) = 0. The force
F = k_c delta + c d(delta)/dt acts while F > 0: -F N(a) on the beam, +F on the particle.
Contact ends at the first root of F (terminal event of the integrator, located by scipy's
root finder on the dense output to ~4 eps in t); afterwards the beam vibrates freely
(evaluated exactly by the FE model's own eigen-decomposition) and the particle flies off.

The contact phase is a direct time integration of the full FE state with
``scipy.integrate.solve_ivp`` (DOP853 by default, Radau available; the system is linear
with a constant Jacobian, which is passed to the implicit methods).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import cho_factor, cho_solve, eigh
from scipy.optimize import minimize_scalar

__all__ = [
    "FEBeam",
    "StrikeResult",
    "element_matrices",
    "hermite",
    "kelvin_voigt_contact",
    "strike",
]

#: Gauss-Legendre rule on [0, 1] with 5 points (exact to degree 9).
_GX, _GW = np.polynomial.legendre.leggauss(5)
_GX = 0.5 * (_GX + 1.0)
_GW = 0.5 * _GW


def hermite(xi, h, derivative=0):
    """Hermite cubic shape functions of an element of length h at local xi in [0, 1].

    Returns an array (..., 4) for the DOFs (w_left, w'_left, w_right, w'_right); the
    derivative (0, 1, 2 or 3) is with respect to x = x_left + xi h.
    """
    xi = np.asarray(xi, dtype=float)
    if derivative == 0:
        n = [1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
             3 * xi**2 - 2 * xi**3, h * (-xi**2 + xi**3)]
    elif derivative == 1:
        n = [(-6 * xi + 6 * xi**2) / h, 1 - 4 * xi + 3 * xi**2,
             (6 * xi - 6 * xi**2) / h, -2 * xi + 3 * xi**2]
    elif derivative == 2:
        n = [(-6 + 12 * xi) / h**2, (-4 + 6 * xi) / h, (6 - 12 * xi) / h**2, (-2 + 6 * xi) / h]
    elif derivative == 3:
        one = np.ones_like(xi)
        n = [12 * one / h**3, 6 * one / h**2, -12 * one / h**3, 6 * one / h**2]
    else:
        raise ValueError("derivative must be 0, 1, 2 or 3")
    return np.stack(np.broadcast_arrays(*n), axis=-1)


def element_matrices(h, x_left, EI, rho, length, hub_radius=0.0, outboard=None):
    """Element matrices (4 x 4) of the element [x_left, x_left + h].

    ``EI`` [N m^2] and ``rho`` [kg/m] are numbers, or their values at the element's five
    Gauss points x_left + _GX h (shape (5,)); ``outboard`` is (A, B) at those points
    (default: the uniform beam's rho (L - x), rho (L^2 - x^2) / 2).

    Returns (Me, KBe, KG1e, KG2e): consistent mass [kg], bending stiffness [N/m], and the
    two centrifugal geometric matrices [kg/m] (multiply by omega^2): KG1e = int A N'N'^T,
    KG2e = int B N'N'^T. ``hub_radius`` is unused here (r enters as r KG1); it is accepted
    for symmetry with FEBeam.
    """
    del hub_radius
    N, dN, d2N = (hermite(_GX, h, d) for d in (0, 1, 2))   # (5, 4)
    x = x_left + _GX * h
    w = _GW * h
    if outboard is None:
        outboard = (rho * (length - x), rho * 0.5 * (length**2 - x**2))
    Me = np.einsum("g,gi,gj->ij", w * rho, N, N)
    KBe = np.einsum("g,gi,gj->ij", w * EI, d2N, d2N)
    KG1e = np.einsum("g,gi,gj->ij", w * outboard[0], dN, dN)
    KG2e = np.einsum("g,gi,gj->ij", w * outboard[1], dN, dN)
    return Me, KBe, KG1e, KG2e


def _mesh(span, n_elements):
    # Nodes [m]: every station, each interval split into equal elements of at most
    # span[-1] / n_elements.
    top = span[-1] / n_elements
    parts = [np.linspace(a, b, max(1, int(np.ceil((b - a) / top * (1 - 1e-12)))) + 1)[:-1]
             for a, b in zip(span[:-1], span[1:])]
    return np.append(np.concatenate(parts), span[-1])


def _outboard(nodes, rho_of):
    # A = int_x^L rho ds and B = int_x^L rho s ds at every element's Gauss points (ne, 5):
    # 5-point Gauss (exact for the linear and quadratic integrands on an element) from the
    # point to the element's end, plus the whole elements outboard.
    def integrals(a, b):
        s = a[..., None] + _GX * (b - a)[..., None]
        w = _GW * (b - a)[..., None]
        r = rho_of(s)
        return np.sum(w * r, axis=-1), np.sum(w * r * s, axis=-1)

    whole_a, whole_b = integrals(nodes[:-1], nodes[1:])
    tail_a = np.append(np.cumsum(whole_a[::-1])[::-1][1:], 0.0)
    tail_b = np.append(np.cumsum(whole_b[::-1])[::-1][1:], 0.0)
    h = np.diff(nodes)
    x = nodes[:-1, None] + _GX[None, :] * h[:, None]
    end = np.broadcast_to(nodes[1:, None], x.shape)
    part_a, part_b = integrals(x, end)
    return part_a + tail_a[:, None], part_b + tail_b[:, None]


@dataclass
class FEBeam:
    """Clamped Hermite-cubic FE beam. Defaults: the paper's Table 1 beam, 40 elements.

    length [m], E [Pa], I [m^4], rho [kg/m], hub_radius [m] (may be 0 or negative).
    ``table`` = (span [m], rho [kg/m], EI [N m^2]), arrays over stations 0 = x_1 < ... <
    x_s: a beam with properties linear between the stations, which replaces length (= x_s),
    E, I and rho; its mesh has a node at every station, each interval split into equal
    elements of at most L / n_elements.
    Attributes after construction: EI [N m^2] (at the root), h [m] (the longest element),
    lengths [m] (ne), nodes [m] (ne + 1), n_dof = 2 ne, and the free-DOF matrices M, KB,
    KG1, KG2 (n_dof x n_dof).
    """

    length: float = 5.0
    E: float = 7e10
    I: float = 1.333e-8
    rho: float = 1.2
    hub_radius: float = 0.0
    n_elements: int = 40
    table: tuple = field(default=None, repr=False)
    M: np.ndarray = field(init=False, repr=False)
    KB: np.ndarray = field(init=False, repr=False)
    KG1: np.ndarray = field(init=False, repr=False)
    KG2: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        for name in ("length", "E", "I", "rho"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        if not math.isfinite(self.hub_radius):
            raise ValueError("hub_radius must be finite")
        if int(self.n_elements) < 1:
            raise ValueError("n_elements must be >= 1")
        self.n_elements = int(self.n_elements)
        if self.table is None:
            span = np.array([0.0, self.length])
            rho_t = np.full(2, float(self.rho))
            EI_t = np.full(2, float(self.E * self.I))
        else:
            span, rho_t, EI_t = (np.asarray(a, dtype=float) for a in self.table)
            if not (span.ndim == 1 and span.size >= 2 and span[0] == 0.0
                    and np.all(np.diff(span) > 0) and rho_t.shape == EI_t.shape == span.shape
                    and np.all(rho_t > 0) and np.all(EI_t > 0)):
                raise ValueError("table must be (span, rho, EI) with span increasing from 0 "
                                 "and positive properties, one per station")
            self.length = float(span[-1])
        self.EI = float(EI_t[0])
        self.nodes = _mesh(span, self.n_elements) if self.table is not None else \
            np.linspace(0.0, self.length, self.n_elements + 1)
        self.n_elements = ne = self.nodes.size - 1
        self.lengths = np.diff(self.nodes)
        self.h = float(self.lengths.max())
        # Properties at every element's Gauss points (ne, 5): linear inside an element.
        x = self.nodes[:-1, None] + _GX[None, :] * self.lengths[:, None]
        self._rho_g = np.interp(x, span, rho_t)
        self._EI_g = np.interp(x, span, EI_t)
        self._outboard_g = _outboard(self.nodes, lambda s: np.interp(s, span, rho_t))
        nfull = 2 * (ne + 1)
        mats = [np.zeros((nfull, nfull)) for _ in range(4)]
        for e in range(ne):
            em = element_matrices(self.lengths[e], self.nodes[e], self._EI_g[e],
                                  self._rho_g[e], self.length,
                                  outboard=(self._outboard_g[0][e], self._outboard_g[1][e]))
            s = slice(2 * e, 2 * e + 4)
            for A, Ae in zip(mats, em):
                A[s, s] += Ae
        self.M, self.KB, self.KG1, self.KG2 = (A[2:, 2:].copy() for A in mats)
        # The root DOFs' rows (deflection, rotation) over the free DOFs: their consistent
        # reactions.
        self._root_rows = tuple(A[:2, 2:].copy() for A in mats)
        self.n_dof = nfull - 2

    # --- matrices and modes ---------------------------------------------------------
    def geometric(self):
        """KG = r KG1 + KG2 [kg/m]: centrifugal stiffness per omega^2."""
        return self.hub_radius * self.KG1 + self.KG2

    def stiffness(self, omega, direction="chordwise"):
        """K(omega) [N/m] for direction 'chordwise' (s = 1) or 'flapwise' (s = 0)."""
        s = _direction_factor(direction)
        return self.KB + omega**2 * (self.geometric() - s * self.M)

    def eig(self, omega, direction="chordwise", refine=True, n_refine=None):
        """All eigenpairs of K(omega) v = lambda M v: (lambda [rad^2/s^2], Phi), Phi^T M Phi = I.

        A plain scipy ``eigh`` leaves each lambda in error by about eps * max(lambda)
        (measured, mode 1 of the Table 1 beam: 2e-8 relative at 80 elements, 2e-6 at 320).
        refine=True re-solves in the span of the lowest ``n_refine`` plain vectors
        (default max(16, n_dof // 4), all if fewer) with reduced matrices formed from the
        vectors' values, slopes and curvatures at the Gauss points (sums of squares, no
        cancellation of the large entries of K), then rotates those vectors accordingly;
        the lowest eigenvalues become exact to about eps * lambda_p (measured: 1e-11 at
        any mesh). The higher vectors are kept: the rotation stays inside the low span,
        so Phi remains M-orthonormal.
        """
        lam, phi = eigh(self.stiffness(omega, direction), self.M)
        if refine:
            p = self.n_dof if n_refine is None else int(n_refine)
            if n_refine is None:
                p = min(self.n_dof, max(16, self.n_dof // 4))
            p = max(1, min(p, self.n_dof))
            lam_r, Q = self._refined(phi[:, :p], omega, direction)
            lam = lam.copy()
            phi = phi.copy()
            lam[:p] = lam_r
            phi[:, :p] = phi[:, :p] @ Q
        return lam, phi

    def frequencies(self, omega=0.0, direction="chordwise", n_modes=None, refine=True):
        """Lowest natural frequencies [rad/s] at speed omega [rad/s] (all if n_modes is None).

        refine: see ``eig``; with n_modes given the refinement subspace is
        max(2 n_modes, n_modes + 8) plain vectors. A negative lambda (a chordwise beam on
        a negative hub can buckle) is returned as -sqrt(-lambda).
        """
        n = self.n_dof if n_modes is None else min(int(n_modes), self.n_dof)
        p = None if n_modes is None else min(self.n_dof, max(2 * n, n + 8))
        lam, _ = self.eig(omega, direction, refine=refine, n_refine=p)
        lam = lam[:n]
        return np.sign(lam) * np.sqrt(np.abs(lam))

    def _gauss_forms(self, V):
        """Values, slopes and curvatures of the columns of V at every element's Gauss points."""
        ne, h = self.n_elements, self.lengths[:, None]
        full = np.zeros((2 * (ne + 1), V.shape[1]))
        full[2:] = V
        idx = 2 * np.arange(ne)[:, None] + np.arange(4)[None, :]      # (ne, 4)
        Ve = full[idx]                                                 # (ne, 4, p)
        N, dN, d2N = (hermite(_GX[None, :], h, d) for d in (0, 1, 2))  # (ne, 5, 4)
        val = np.einsum("egi,eip->egp", N, Ve)
        slope = np.einsum("egi,eip->egp", dN, Ve)
        curv = np.einsum("egi,eip->egp", d2N, Ve)
        x = self.nodes[:-1, None] + _GX[None, :] * h                   # (ne, 5)
        return val, slope, curv, x

    def _refined(self, V, omega, direction):
        """Rayleigh-Ritz in span(V) with Gauss-point (square-root) forms: (lambda, Q)."""
        s = _direction_factor(direction)
        val, slope, curv, x = self._gauss_forms(V)
        w = _GW[None, :] * self.lengths[:, None]
        P = self.hub_radius * self._outboard_g[0] + self._outboard_g[1]   # per omega^2
        Mr = np.einsum("eg,egp,egq->pq", self._rho_g * w, val, val)
        KBr = np.einsum("eg,egp,egq->pq", self._EI_g * w, curv, curv)
        KGr = np.einsum("eg,egp,egq->pq", w * P, slope, slope)
        Kr = KBr + omega**2 * (KGr - s * Mr)
        return eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))

    # --- point functionals ----------------------------------------------------------
    def shape(self, x, derivative=0):
        """Row vector N (n_dof,) with d^k w/dx^k (x) = N . u (Hermite of the element holding x).

        x in [0, L]; a node belongs to the element on its left (any choice gives the same
        w and w'). Units: 1 for k = 0, 1/m per derivative.
        """
        if not (0.0 <= x <= self.length):
            raise ValueError(f"x must lie in [0, {self.length}], got {x!r}")
        e = min(int(np.searchsorted(self.nodes, x, side="right")) - 1, self.n_elements - 1)
        if e > 0 and abs(x - self.nodes[e]) <= 1e-14 * self.length:
            e -= 1
        h = self.lengths[e]
        xi = (x - self.nodes[e]) / h
        full = np.zeros(2 * (self.n_elements + 1))
        full[2 * e: 2 * e + 4] = hermite(xi, h, derivative)
        return full[2:]

    def tip_vector(self):
        """N (n_dof,) with tip deflection w(L) = N . u."""
        return self.shape(self.length)

    def root_moment_vector(self):
        """g (n_dof,) with root bending moment EI w''(0) = g . u [N m per m of DOF]:
        the first element's Hermite second derivative at x = 0."""
        g = np.zeros(self.n_dof)
        h = self.lengths[0]
        g[0] = 6.0 * self.EI / h**2
        g[1] = -2.0 * self.EI / h
        return g


    def root_reaction_rows(self, omega, direction="chordwise"):
        """(k, m), each (2, n_dof): the consistent reactions at the clamp, with no load on
        the first element, are -(k . u + m . u''): row 0 the shear force (EI w'')'(0),
        row 1 the moment EI w''(0) of the exact solution. They converge as the elements'
        energy does, faster than the first element's curvature (:meth:`root_moment_vector`)."""
        s = _direction_factor(direction)
        m, kb, kg1, kg2 = self._root_rows
        return kb + omega**2 * (self.hub_radius * kg1 + kg2 - s * m), m


def _direction_factor(direction):
    if direction == "chordwise":
        return 1.0
    if direction == "flapwise":
        return 0.0
    raise ValueError(f"direction must be 'chordwise' or 'flapwise', got {direction!r}")


# --- closed-form single-degree-of-freedom contact ------------------------------------
def kelvin_voigt_contact(m, k, c, v0):
    """Closed-form Kelvin-Voigt contact of a mass m [kg] on a rigid wall, approach speed v0 [m/s].

    m x'' + c x' + k x = 0, x(0) = 0, x'(0) = v0 > 0, contact while F = k x + c x' > 0.
    Returns (duration [s], relative velocity x'(t_c) [m/s], impulse [N s]). Underdamped
    only (c^2 < 4 m k). The force-zero root is found with brentq on the closed form
    (independent of any ODE integrator); Schwager & Poeschel (2007) give the same time as
    t_c = (pi - arctan(2 beta wd / (wd^2 - beta^2))) / wd for beta < w0 / sqrt(2).
    """
    from scipy.optimize import brentq
    w0 = math.sqrt(k / m)
    beta = c / (2.0 * m)
    if beta >= w0:
        raise ValueError("overdamped contact: closed form not implemented")
    wd = math.sqrt(w0**2 - beta**2)

    def x(t):
        return v0 / wd * math.exp(-beta * t) * math.sin(wd * t)

    def xd(t):
        return v0 * math.exp(-beta * t) * (math.cos(wd * t) - beta / wd * math.sin(wd * t))

    if c == 0.0:
        tc = math.pi / wd
    else:
        # F(0+) = c v0 > 0; F < 0 at t = pi/wd (x = 0, x' < 0): one sign change before it.
        tc = brentq(lambda t: k * x(t) + c * xd(t), 1e-12 / wd, math.pi / wd,
                    xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=200)
    vrel = xd(tc)
    return tc, vrel, m * (v0 - vrel)


# --- the strike ----------------------------------------------------------------------
@dataclass
class StrikeResult:
    """Outputs of one strike over [0, window] after contact start (t = 0).

    impulse [N s] (= int F dt, integrated as an ODE state), contact_duration [s],
    contact_ended (False if F > 0 until the window's end), particle_velocity [m/s] after
    contact, max_tip_deflection [m] (max |w(L, t)|) and time_of_max_tip [s],
    max_root_moment [N m] (max |EI w''(0, t)|) and time_of_max_root_moment [s],
    energy [J] = 1/2 u_t'M u_t + 1/2 u'K u at the end of contact, u_end, v_end (beam DOFs
    at the end of contact), contact_solution (scipy OdeSolution over the contact phase;
    state y = [u, u_t, delta, v_particle, J]), n_steps (integrator steps), runtime [s],
    sampling (how the maxima were searched).
    """

    impulse: float
    contact_duration: float
    contact_ended: bool
    particle_velocity: float
    max_tip_deflection: float
    time_of_max_tip: float
    max_root_moment: float
    time_of_max_root_moment: float
    energy: float
    u_end: np.ndarray
    v_end: np.ndarray
    contact_solution: object
    n_steps: int
    runtime: float
    sampling: dict
    model: FEBeam = field(repr=False, default=None)
    _free: tuple = field(repr=False, default=None)

    def tip(self, t):
        """Tip deflection w(L, t) [m] at times t [s] (t >= 0)."""
        return self._evaluate(np.atleast_1d(np.asarray(t, float)), "tip")

    def root_moment(self, t):
        """Root bending moment EI w''(0, t) [N m] at times t [s]."""
        return self._evaluate(np.atleast_1d(np.asarray(t, float)), "root")

    def state(self, t):
        """Beam DOFs (u, u_t) at the times t [s]: arrays (n_dof, len(t))."""
        t = np.atleast_1d(np.asarray(t, float))
        n = self.model.n_dof
        u = np.empty((n, t.size))
        v = np.empty((n, t.size))
        tc = self.contact_duration
        inside = t <= tc
        if inside.any():
            y = self.contact_solution(t[inside])
            u[:, inside], v[:, inside] = y[:n], y[n:2 * n]
        if (~inside).any():
            lam, phi, eta0, etad0 = self._free
            c0, c1, d0, d1 = _free_basis(lam, t[~inside] - tc)
            eta = eta0[:, None] * c0 + etad0[:, None] * c1
            etad = eta0[:, None] * d0 + etad0[:, None] * d1
            u[:, ~inside], v[:, ~inside] = phi @ eta, phi @ etad
        return u, v

    def _evaluate(self, t, which):
        vec = self.model.tip_vector() if which == "tip" else self.model.root_moment_vector()
        out = np.empty(t.size)
        tc = self.contact_duration
        inside = t <= tc
        n = self.model.n_dof
        if inside.any():
            out[inside] = vec @ self.contact_solution(t[inside])[:n]
        if (~inside).any():
            lam, phi, eta0, etad0 = self._free
            out[~inside] = _modal_series(vec @ phi, lam, eta0, etad0, t[~inside] - tc)
        return out


def _free_basis(lam, tau):
    """Fundamental solutions of eta'' + lam eta = 0.

    eta = eta0 c0 + etad0 c1 and eta' = eta0 d0 + etad0 d1; returns (c0, c1, d0, d1).

    Arrays (len(lam), len(tau)); lam > 0 oscillates, lam < 0 grows (cosh, sinh), lam = 0 is linear.
    """
    lam = np.asarray(lam, float)
    tau = np.atleast_1d(np.asarray(tau, float))
    shape = (lam.size, tau.size)
    c0, c1, d0 = np.empty(shape), np.empty(shape), np.empty(shape)
    pos, neg, zero = lam > 0, lam < 0, lam == 0
    if pos.any():
        s = np.sqrt(lam[pos])[:, None]
        ph = s * tau[None, :]
        cs, sn = np.cos(ph), np.sin(ph)
        c0[pos], c1[pos], d0[pos] = cs, sn / s, -s * sn
    if neg.any():
        s = np.sqrt(-lam[neg])[:, None]
        ph = s * tau[None, :]
        ch, sh = np.cosh(ph), np.sinh(ph)
        c0[neg], c1[neg], d0[neg] = ch, sh / s, s * sh
    if zero.any():
        c0[zero], c1[zero], d0[zero] = 1.0, tau[None, :], 0.0
    return c0, c1, d0, c0


def _modal_series(coef, lam, eta0, etad0, tau, chunk=4096):
    """sum_k coef_k eta_k(tau) for free vibration from (eta0, etad0), evaluated in chunks."""
    tau = np.atleast_1d(np.asarray(tau, float))
    out = np.empty(tau.size)
    a = coef * eta0
    b = coef * etad0
    keep = (np.abs(a) + np.abs(b)) > 0
    lam, a, b = lam[keep], a[keep], b[keep]
    for i in range(0, tau.size, chunk):
        c0, c1, _, _ = _free_basis(lam, tau[i:i + chunk])
        out[i:i + chunk] = a @ c0 + b @ c1
    return out


def _modal_series_grid(coef, lam, eta0, etad0, dt, m_pts, block=512):
    """The same series on the uniform grid tau_j = j dt, j = 0..m_pts-1.

    Oscillating modes: f = Re sum_k C_k exp(i W_k tau); with j = block p + l the phase
    factor splits into exp(i W_k block p dt) exp(i W_k l dt), so the grid is one complex
    matrix product (no recurrence, hence no drift: each sample has two rounded factors).
    Non-oscillating modes (lam <= 0) are added by direct evaluation.
    """
    out = np.zeros(m_pts)
    pos = lam > 0
    a = coef * eta0
    b = coef * etad0
    keep = pos & ((np.abs(a) + np.abs(b)) > 0)
    if keep.any():
        W = np.sqrt(lam[keep])
        C = a[keep] - 1j * b[keep] / W
        n_blocks = -(-m_pts // block)
        P = C[None, :] * np.exp(1j * np.outer(np.arange(n_blocks) * (block * dt), W))
        Q = np.exp(1j * np.outer(W, np.arange(block) * dt))
        out += (P @ Q).real.ravel()[:m_pts]
    if (~pos).any():
        tau = np.arange(m_pts) * dt
        out += _modal_series(coef[~pos], lam[~pos], eta0[~pos], etad0[~pos], tau)
    return out


def _free_max(coef, lam, eta0, etad0, span, peak_rtol):
    """max |f(tau)| over [0, span] for the free series f = sum_k coef_k eta_k(tau).

    Uniform samples with step dt chosen so that B2 dt^2 / 8 <= peak_rtol * (sampled max),
    B2 = sum_k |coef_k| |eta_k|max Omega_k^2 >= |f''| (oscillating modes; the bound is
    what makes a sample near the true peak at most B2 dt^2/8 below it). Every sample within
    that bound of the sampled maximum is a candidate, refined over its two neighbouring
    intervals by ``_refine_max``. Returns (tau*, max, info).
    """
    lam_abs = np.abs(lam)
    amp = np.abs(coef) * np.sqrt(eta0**2 + etad0**2 / np.where(lam_abs > 0, lam_abs, 1.0))
    B2 = float(np.sum(amp * lam_abs)) + 1e-300
    w_eff = math.sqrt(B2 / max(float(np.sum(amp)), 1e-300))
    dt = min(span / 64, 2 * math.pi / (16 * w_eff))
    converged = False
    for _ in range(20):
        m_pts = math.ceil(span / dt) + 1
        dt = span / (m_pts - 1)
        vals = np.abs(_modal_series_grid(coef, lam, eta0, etad0, dt, m_pts))
        vmax = float(vals.max())
        bound = B2 * dt**2 / 8
        if bound <= peak_rtol * vmax or vmax == 0:
            converged = True
            break
        dt = math.sqrt(8 * peak_rtol * vmax / B2) * 0.999
    grid = np.arange(m_pts) * dt

    def g(t):
        return np.abs(_modal_series(coef, lam, eta0, etad0, t))
    t_best, v_best, n_cand = _refine_max(g, grid, vals, threshold=vmax - bound)
    info = {"free_samples": m_pts, "free_dt": dt, "f2_bound": B2,
            "sampling_bound": bound, "free_candidates": n_cand, "bound_met": converged}
    return t_best, v_best, info


def _contact_system(model, K, N, m, k_c, c, V):
    """y' = A y + b for y = [u, u_t, delta, v_p, J] during contact."""
    n = model.n_dof
    cho = cho_factor(model.M)
    MinvK = cho_solve(cho, K)
    MinvN = cho_solve(cho, N)
    size = 2 * n + 3
    iD, iP, iJ = 2 * n, 2 * n + 1, 2 * n + 2
    # F = k_c delta + c (V + N.u_t - v_p) = f . y + c V
    f = np.zeros(size)
    f[iD] = k_c
    f[n:2 * n] = c * N
    f[iP] = -c
    f0 = c * V
    A = np.zeros((size, size))
    b = np.zeros(size)
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -MinvK
    A[n:2 * n, :] -= np.outer(MinvN, f)
    b[n:2 * n] = -MinvN * f0
    A[iD, n:2 * n] = N
    A[iD, iP] = -1.0
    b[iD] = V
    A[iP, :] = f / m
    b[iP] = f0 / m
    A[iJ, :] = f
    b[iJ] = f0
    return A, b, f, f0


def strike(model, omega, location, mass, k_contact, damping=0.0, direction="chordwise",
           particle_velocity=0.0, window=5.0, u0=None, v0=None, rtol=1e-10,
           method="DOP853", max_step=np.inf, samples_per_step=16, peak_rtol=1e-4,
           refine_modes=True):
    """One strike on the FE beam ``model`` (an FEBeam) and the outputs over [0, window].

    omega [rad/s], location a [m] in (0, L], mass m [kg] > 0, k_contact k_c [N/m] > 0,
    damping c [N s/m] >= 0, direction 'chordwise' (rigid point velocity omega (r + a))
    or 'flapwise' (0), particle_velocity v_m [m/s] before contact, window T [s], u0, v0
    the beam's initial DOFs (default at rest). Contact requires F to rise from t = 0.

    Integration: solve_ivp(method) on the full FE state with rtol; atol per component is
    rtol times a scale (velocity scale v* = |approach velocity|, time scale
    t* = sqrt(m / k_c), displacement scale v* t*; rotations and their rates divided by L;
    impulse m v*). The terminal event F = 0 (direction -1) ends the contact.

    Maxima over [0, T]: contact phase sampled at ``samples_per_step`` points per solver
    step of the dense output (steps are accuracy-limited, far shorter than the response's
    periods), samples within 1e-3 of the sampled maximum refined; free phase (exact
    modal series of the FE model, its eigenpairs from ``FEBeam.eig``) sampled on a uniform
    grid whose step dt makes the sampling bound B2 dt^2 / 8 (B2 = sum_k |amplitude_k|
    Omega_k^2, a bound on |f''|) at most ``peak_rtol`` of the sampled maximum, and every
    sample within that bound of the sampled maximum refined over its two neighbouring
    intervals (so the sample nearest the true peak is always refined). Refinement: a
    vectorised bracket zoom to 1e-13 of the span, then a bounded Brent search (scipy
    minimize_scalar) on the best bracket.
    ``result.sampling`` records the sample counts, dt, the bound and the candidates.
    """
    t_start = time.perf_counter()
    L = model.length
    if not (0.0 < location <= L):
        raise ValueError(f"location must lie in (0, {L}], got {location!r}")
    if not (mass > 0 and math.isfinite(mass)):
        raise ValueError("mass must be finite and > 0")
    if not (k_contact > 0 and math.isfinite(k_contact)):
        raise ValueError("k_contact must be finite and > 0")
    if not (damping >= 0 and math.isfinite(damping)):
        raise ValueError("damping must be finite and >= 0")
    if not (window > 0):
        raise ValueError("window must be > 0")
    n = model.n_dof
    s = _direction_factor(direction)
    V = omega * (model.hub_radius + location) * s
    K = model.stiffness(omega, direction)
    N = model.shape(location)
    u0 = np.zeros(n) if u0 is None else np.asarray(u0, float).copy()
    v0 = np.zeros(n) if v0 is None else np.asarray(v0, float).copy()
    A, b, f, f0 = _contact_system(model, K, N, mass, k_contact, damping, V)

    y0 = np.concatenate([u0, v0, [0.0, particle_velocity, 0.0]])
    approach = V + N @ v0 - particle_velocity            # d(delta)/dt at t = 0
    F0 = f @ y0 + f0
    dF0 = f @ (A @ y0 + b)
    if not (F0 > 0 or (F0 == 0 and dF0 > 0)):
        raise ValueError("no contact: the force does not rise from t = 0 "
                         f"(approach velocity {approach!r} m/s)")

    vscale = abs(approach)
    tscale = math.sqrt(mass / k_contact)
    xscale = vscale * tscale
    atol = np.empty(2 * n + 3)
    atol[0:n:2] = xscale
    atol[1:n:2] = xscale / L
    atol[n:2 * n:2] = vscale
    atol[n + 1:2 * n:2] = vscale / L
    atol[2 * n:] = [xscale, vscale, mass * vscale]
    atol *= rtol

    def rhs(t, y):
        return A @ y + b

    def force(t, y):
        return f @ y + f0
    force.terminal = True
    force.direction = -1

    kwargs = {"method": method, "rtol": rtol, "atol": atol, "dense_output": True,
                  "events": force, "max_step": max_step}
    if method in ("Radau", "BDF", "LSODA"):
        kwargs["jac"] = A
    sol = solve_ivp(rhs, (0.0, window), y0, **kwargs)
    if sol.status < 0:
        raise RuntimeError(f"contact integration failed: {sol.message}")
    ended = sol.status == 1
    if ended:
        tc = float(sol.t_events[0][0])
        yc = sol.y_events[0][0]
    else:
        tc = float(sol.t[-1])
        yc = sol.y[:, -1]
    dense = sol.sol
    u_c, v_c = yc[:n].copy(), yc[n:2 * n].copy()
    J = float(yc[2 * n + 2])
    vp_after = float(yc[2 * n + 1])
    energy = 0.5 * v_c @ model.M @ v_c + 0.5 * u_c @ K @ u_c

    lam, phi = model.eig(omega, direction, refine=refine_modes)
    eta0 = phi.T @ (model.M @ u_c)
    etad0 = phi.T @ (model.M @ v_c)
    result = StrikeResult(
        impulse=J, contact_duration=tc, contact_ended=ended, particle_velocity=vp_after,
        max_tip_deflection=np.nan, time_of_max_tip=np.nan, max_root_moment=np.nan,
        time_of_max_root_moment=np.nan, energy=float(energy), u_end=u_c, v_end=v_c,
        contact_solution=dense, n_steps=len(sol.t) - 1, runtime=0.0, sampling={},
        model=model, _free=(lam, phi, eta0, etad0))

    sampling = {}
    for which, vec in (("tip", model.tip_vector()), ("root", model.root_moment_vector())):
        # contact phase
        ts = np.asarray(dense.ts)
        ts = ts[ts <= tc]
        if ts[-1] < tc:
            ts = np.append(ts, tc)
        sub = np.linspace(0.0, 1.0, samples_per_step + 1)[:-1]
        grid_c = (ts[:-1, None] + np.diff(ts)[:, None] * sub[None, :]).ravel()
        grid_c = np.append(grid_c, tc)

        def g_contact(t, vec=vec):
            return np.abs(vec @ dense(np.atleast_1d(t))[:n])
        vals_c = g_contact(grid_c)
        best_c = _refine_max(g_contact, grid_c, vals_c, threshold=vals_c.max() * (1 - 1e-3))
        info = {"contact_samples": grid_c.size}
        best = best_c
        if ended and tc < window:
            tau_b, v_b, info_f = _free_max(vec @ phi, lam, eta0, etad0, window - tc, peak_rtol)
            info.update(info_f)
            if v_b > best[1]:
                best = (tc + tau_b, v_b, info_f["free_candidates"])
        sampling[which] = info
        if which == "tip":
            result.max_tip_deflection, result.time_of_max_tip = best[1], best[0]
        else:
            result.max_root_moment, result.time_of_max_root_moment = best[1], best[0]
    result.sampling = sampling
    result.runtime = time.perf_counter() - t_start
    return result


def _refine_max(g, grid, vals, threshold, n_sub=8, xtol=1e-13):
    """Refine max g over the grid around every sample above threshold.

    g maps an array of times to an array of values. Each candidate sample i brackets
    [t_{i-1}, t_{i+1}]; all brackets are zoomed together: n_sub + 1 points, keep the two
    subintervals around the largest, until the brackets are narrower than xtol (relative
    to the grid's span), i.e. a vectorised grid search that shrinks by n_sub / 2 per
    pass. The best bracket is finally polished by a bounded Brent search (scipy
    minimize_scalar) over its original interval, whichever is larger being kept.
    Returns (t*, g(t*), number of candidates).
    """
    idx = np.flatnonzero(vals >= threshold)
    i_best = int(np.argmax(vals))
    best_t, best_v = float(grid[i_best]), float(vals[i_best])
    if grid.size < 2:
        return best_t, best_v, int(idx.size)
    lo0 = grid[np.maximum(idx - 1, 0)]
    hi0 = grid[np.minimum(idx + 1, grid.size - 1)]
    lo, hi = lo0.copy(), hi0.copy()
    frac = np.linspace(0.0, 1.0, n_sub + 1)
    width_tol = xtol * max(grid[-1] - grid[0], 1e-300)
    for _ in range(200):
        pts = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
        v = g(pts.ravel()).reshape(pts.shape)
        j = np.argmax(v, axis=1)
        r = np.arange(idx.size)
        k = int(np.argmax(v[r, j]))
        if v[k, j[k]] > best_v:
            best_t, best_v = float(pts[k, j[k]]), float(v[k, j[k]])
        if np.max(hi - lo) < width_tol:
            break
        lo, hi = pts[r, np.maximum(j - 1, 0)], pts[r, np.minimum(j + 1, n_sub)]
    k = int(np.argmin(np.abs(0.5 * (lo0 + hi0) - best_t)))
    res = minimize_scalar(lambda t: -float(g(np.array([t]))[0]), bounds=(lo0[k], hi0[k]),
                          method="bounded", options={"xatol": width_tol})
    if -res.fun > best_v:
        best_t, best_v = float(res.x), float(-res.fun)
    return best_t, best_v, int(idx.size)


# --- a prescribed force pulse ---------------------------------------------------------
def pulse_force_function(shape, peak, width):
    """F(t) [N] of a pulse of peak force ``peak``: half-sine or rect on [0, width], 0 after."""
    if shape == "rect":
        return lambda t: peak if 0.0 <= t <= width else 0.0
    return lambda t: peak * math.sin(math.pi * t / width) if 0.0 <= t <= width else 0.0


def pulse_response(model, omega, location, impulse, width, window, direction="chordwise",
                   shape="half-sine", cutoff_hz=3000.0, per_period=24, damping=0.0):
    """Tip deflection and root reaction moment of a force pulse -F(t) at ``location``.

    F(t) = (pi J / (2 T)) sin(pi t / T) (``"half-sine"``) or J / T (``"rect"``) on
    [0, T], T = ``width`` [s], J = ``impulse`` [N s]; the beam at rest before. Modal
    superposition of the FE modes below ``cutoff_hz`` [Hz] (FEBeam.eig), each by the
    textbook forced response of an undamped oscillator, eta'' + w^2 eta = g F(t):

        half-sine, t <= T: eta = g F0 (sin(v t) - (v / w) sin(w t)) / (w^2 - v^2), v = pi / T
                           (at w = v the limit g F0 (sin(w t) - w t cos(w t)) / (2 w^2))
        rect,      t <= T: eta = g F0 (1 - cos(w t)) / w^2

    and freely after T. With modal ``damping`` zeta > 0 (every mode kept) the pulse is
    integrated instead by solve_ivp (DOP853, rtol 1e-11) over the modal equations
    eta'' + 2 zeta w eta' + w^2 eta = g F(t), and the free response after it is the damped
    oscillator's; the modal damping force M Phi diag(2 zeta w) Phi^T M u' is a load like the
    inertia's, so the reactions below take u'' + Phi diag(2 zeta w) eta' = Phi (g F - w^2
    eta): the elastic reactions, as the engine's moment is EI u''. The root moment is the
    consistent reaction R = -(k . u + m . u'')
    (:meth:`FEBeam.root_reaction_rows`; a load on the first element would add to it and is
    refused), the root shear its force row's. Samples ``per_period`` points a period of
    the fastest mode kept and refines the largest by a bounded Brent search.

    Returns
    -------
    dict
        ``max_tip_deflection`` [m], ``max_root_moment`` [N m], ``max_root_shear`` [N],
        their times [s], ``modes`` (the count kept) and ``series(t)`` -> (tip, root moment,
        root shear) at times t [s].
    """
    if location <= model.nodes[1]:
        raise ValueError("a load on the first element adds to the root reaction")
    lam, phi = model.eig(omega, direction)
    keep = lam < (2 * math.pi * cutoff_hz) ** 2
    lam, phi = lam[keep], phi[:, keep]
    w = np.sqrt(lam)
    g = -(phi.T @ model.shape(location))
    tip = model.tip_vector() @ phi
    k_row, m_row = model.root_reaction_rows(omega, direction)
    rk, rm = k_row @ phi, m_row @ phi
    v = math.pi / width
    f0 = math.pi * impulse / (2 * width) if shape == "half-sine" else impulse / width

    def forced(t):
        # eta, eta' (modes x times) for 0 <= t <= T, and F(t).
        wt = np.outer(w, t)
        if shape == "rect":
            return (g * f0 / lam)[:, None] * (1 - np.cos(wt)), (g * f0 / w)[:, None] * np.sin(
                wt), np.full(t.shape, f0)
        res = np.isclose(w, v, rtol=1e-9)
        d = np.where(res, 1.0, lam - v * v)[:, None]
        eta = g[:, None] * f0 * (np.sin(v * t)[None] - (v / w)[:, None] * np.sin(wt)) / d
        vel = g[:, None] * f0 * v * (np.cos(v * t)[None] - np.cos(wt)) / d
        if res.any():
            wr = w[res][:, None]
            eta[res] = g[res, None] * f0 * (np.sin(wr * t) - wr * t * np.cos(wr * t)) / (
                2 * wr * wr)
            vel[res] = g[res, None] * f0 * t * np.sin(wr * t) / 2
        return eta, vel, f0 * np.sin(v * t)

    sigma = damping * w
    wd = w * math.sqrt(1.0 - damping * damping)
    force = pulse_force_function(shape, f0, width)
    if damping > 0.0:
        k = w.size

        def rhs(t, y):
            return np.concatenate([y[k:], -lam * y[:k] - 2 * sigma * y[k:] + g * force(t)])
        scale = np.abs(g) * f0 * width / w
        ivp = solve_ivp(rhs, (0.0, width), np.zeros(2 * k), method="DOP853", rtol=1e-11,
                        atol=1e-14 * np.concatenate([scale, scale * w]), dense_output=True)

        def forced(t):                                   # noqa: F811 (the damped pulse)
            y = ivp.sol(t)
            return y[:k], y[k:], np.array([force(v) for v in t])
    end_eta, end_vel, _ = forced(np.array([width]))
    end_eta, end_vel = end_eta[:, 0], end_vel[:, 0]

    def series(t):
        t = np.atleast_1d(np.asarray(t, float))
        eta = np.empty((w.size, t.size))
        acc = np.empty_like(eta)
        inside = t <= width
        if inside.any():
            e, _, f = forced(t[inside])
            eta[:, inside] = e
            acc[:, inside] = -lam[:, None] * e + g[:, None] * f[None]
        if (~inside).any():
            tau = t[~inside] - width
            decay = np.exp(-np.outer(sigma, tau))
            c, sn = np.cos(np.outer(wd, tau)) * decay, np.sin(np.outer(wd, tau)) * decay
            e = end_eta[:, None] * c + ((end_vel + sigma * end_eta) / wd)[:, None] * sn
            eta[:, ~inside] = e
            acc[:, ~inside] = -lam[:, None] * e
        shear, moment = -(rk @ eta + rm @ acc)
        return tip @ eta, moment, shear

    dt = 2 * math.pi / w.max() / per_period
    grid = np.linspace(0.0, window, int(math.ceil(window / dt)) + 1)
    out = {"modes": int(w.size), "series": series}
    chunks = [series(part) for part in np.array_split(grid, max(1, grid.size // 20000))]
    for i, name in enumerate(("tip_deflection", "root_moment", "root_shear")):
        vals = np.abs(np.concatenate([c[i] for c in chunks]))
        j = int(np.argmax(vals))
        lo, hi = grid[max(0, j - 1)], grid[min(grid.size - 1, j + 1)]
        res = minimize_scalar(lambda t, i=i: -abs(series(t)[i][0]), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-14})
        best, at = (-res.fun, float(res.x)) if -res.fun > vals[j] else (vals[j], grid[j])
        out[f"max_{name}"] = float(best)
        out[f"time_of_max_{name}"] = float(at)
    return out
