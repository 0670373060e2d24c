"""Slow, obvious references that the fast code is held against: the one place to look.

Nothing here calls the engine (imports of bladestrike: none; a Beam is read for its
attributes only). What lives where:

eigenfunctions      cantilever_root_mp, textbook_mode, textbook_modes, mode_row: the textbook
                    form cosh - cos - sigma (sinh - sin) in mpmath
Ritz matrices       dimensionless_matrices, modal_matrices, stiffness: Gauss-Legendre panels
                    of the mpmath modes (M, KB, KG1, KG2, K(omega))
restitution impact  post_impact_state: eqs. 10, 14, 15 as one numpy linear solve
free response       integrate (DOP853 on M q'' + K q = 0), modal_solution / output_harmonics
                    (scipy.linalg.eigh), harmonic_sum, taylor_output (series in M^-1 K),
                    restitution_free_response (the paper's strike from the above)
maxima              dense_max_abs (dense samples + bounded optimiser), harmonic_max_abs
                    (every interval that can hold the maximum, Newton)
contact model       wall_restitution (the Kelvin-Voigt oscillator in mpmath),
                    wall_damping_ratio (its inverse), contact_strike (DOP853 with an event)
force pulse         pulse_force, pulse_strike (DOP853 with modal damping)
first zeros         exp_sum_gap, first_sign_change (dense samples + brentq)

Beside this file: tests/ivp_sequence.py (sequences of impacts, solve_ivp from event to
event, built on the functions here), tests/fe_beam.py (an independent finite-element model
of the rotating beam and its contact) and tests/bounds.py (the error bounds the tolerances
are derived from). ``bladestrike bench`` keeps its own reference in the package
(bladestrike.commands.bench.reference_peaks, needed at run time); tests/test_bench.py holds it
against :func:`dense_max_abs`.
"""

import functools
import math
from types import SimpleNamespace

import mpmath
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar


def cantilever_root_mp(i):
    """i-th (1-based) root of cos(b) cosh(b) = -1 in the current mpmath precision.

    Solved on the bounded form cos(b) + 1/cosh(b) = 0 by the Illinois method on a bracket
    of width 1 around (i - 1/2) pi, in which it changes sign.
    """
    centre = (2 * i - 1) * mpmath.pi / 2
    return mpmath.findroot(lambda x: mpmath.cos(x) + 1 / mpmath.cosh(x),
                           (centre - 0.5, centre + 0.5), solver="illinois")


def _working_digits(i, dps):
    # The textbook form cancels terms of size exp(b): b / ln(10) digits more than asked.
    return dps + int((2 * i - 1) * math.pi / 2 / math.log(10)) + 5


@functools.cache
def _textbook_constants(i, dps):
    # (b_i, sigma_i) of the textbook form at the working precision of mode i.
    with mpmath.workdps(_working_digits(i, dps)):
        b = cantilever_root_mp(i)
        sigma = (mpmath.cosh(b) + mpmath.cos(b)) / (mpmath.sinh(b) + mpmath.sin(b))
        return b, sigma


def textbook_mode(i, xi, dps=40):
    """i-th (1-based) cantilever eigenfunction and its xi-derivatives, textbook form, in mpmath.

    The textbook form cancels terms of size exp(b): ``dps`` digits are added to the
    b / ln(10) digits that the cancellation consumes.
    """
    with mpmath.workdps(_working_digits(i, dps)):
        b, sigma = _textbook_constants(i, dps)
        z = b * mpmath.mpf(xi)
        ch, c, sh, sn = mpmath.cosh(z), mpmath.cos(z), mpmath.sinh(z), mpmath.sin(z)
        phi = ch - c - sigma * (sh - sn)
        d1 = b * (sh + sn - sigma * (ch - c))
        d2 = b * b * (ch + c - sigma * (sh + sn))
        return float(b), float(phi), float(d1), float(d2)


def textbook_mode_double(b, xi):
    """The textbook form evaluated naively in double precision (loses digits past mode 12)."""
    sigma = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    z = b * xi
    return math.cosh(z) - math.cos(z) - sigma * (math.sinh(z) - math.sin(z))


# ---------------------------------------------------------------- the Ritz model's matrices

#: Gauss-Legendre points per panel of the reference quadrature, and panels per mode: a
#: product of two mode-n functions turns through <= 2 b_n ~ 2 n pi radians over the beam,
#: i.e. <= 2 pi per panel, which 24 points integrate to round-off (a degree-47 rule); the
#: boundary layers exp(-b xi) have width 1 / b_n >= one panel / pi.
_REF_POINTS = 24
_REF_PANELS_PER_MODE = 1
_REF_MIN_PANELS = 6


@functools.cache
def _reference_nodes(n):
    panels = max(_REF_MIN_PANELS, _REF_PANELS_PER_MODE * n)
    x, w = np.polynomial.legendre.leggauss(_REF_POINTS)
    edges = np.linspace(0.0, 1.0, panels + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    return (0.5 * (lo + hi) + 0.5 * (hi - lo) * x).ravel(), (0.5 * (hi - lo) * w).ravel()


@functools.cache
def textbook_modes(n, xi):
    """(phi, phi', phi'') of modes 1..n at the points ``xi`` (a tuple), shape (3, n, len(xi)).

    The textbook form in mpmath (:func:`textbook_mode`), xi-derivatives, normalised so that
    int_0^1 phi_i^2 dxi = 1.
    """
    out = np.empty((3, n, len(xi)))
    for i in range(n):
        for j, x in enumerate(xi):
            out[:, i, j] = textbook_mode(i + 1, x, dps=25)[1:]
    out.setflags(write=False)
    return out


@functools.cache
def dimensionless_matrices(n):
    """int phi_i phi_j, int phi_i'' phi_j'', int (1 - xi) phi_i' phi_j', int (1 - xi^2) / 2
    phi_i' phi_j' over [0, 1] (xi-derivatives), by composite Gauss-Legendre of the
    mpmath textbook eigenfunctions; no code of the engine's."""
    xi, w = _reference_nodes(n)
    phi, d1, d2 = textbook_modes(n, tuple(xi))
    gram = lambda f, weight: (f * weight) @ f.T  # noqa: E731
    return gram(phi, w), gram(d2, w), gram(d1, w * (1 - xi)), gram(d1, w * (1 - xi**2) / 2)


def modal_matrices(beam, n):
    """The Rayleigh-Ritz matrices of docs/model.md from their definitions, x = L xi:

        M   = rho int phi_i phi_j dx                     = rho L  m
        KB  = EI int phi_i'' phi_j'' dx                  = EI / L^3 kb
        KG1 = rho int (L - x) phi_i' phi_j' dx           = rho kg1
        KG2 = rho int (L^2 - x^2) / 2 phi_i' phi_j' dx   = rho L kg2

    Returns a namespace (beam, n, M, KB, KG1, KG2) that :func:`post_impact_state` and
    :func:`integrate` accept in place of the engine's Quadratures.
    """
    m, kb, kg1, kg2 = dimensionless_matrices(n)
    L, rho, EI = beam.length, beam.rho, beam.E * beam.I
    return SimpleNamespace(beam=beam, n=n, M=rho * L * m, KB=EI / L**3 * kb, KG1=rho * kg1,
                           KG2=rho * L * kg2)


def stiffness(mats, omega, direction):
    """K(omega) = KB + omega^2 (r KG1 + KG2 [- M chordwise]) of :func:`modal_matrices`."""
    geometric = mats.beam.hub_radius * mats.KG1 + mats.KG2
    if direction == "chordwise":
        geometric = geometric - mats.M
    return mats.KB + omega**2 * geometric


def root_moment_row(mats, omega, direction, location):
    """The root moment by force summation in the Ritz coordinates: (row, share) with
    M(0, t) = row . q(t) - share F(t) under a force -F(t) at ``location`` [m]; ``mats`` is
    :func:`modal_matrices`' namespace (or the engine's Quadratures, whose M, K and load
    integrals are then used).

    From M(0) = int_0^L x g dx - int_0^L T u' dx, g = f - d - rho (u_tt - s omega^2 u)
    (s = 1 chordwise), T = omega^2 int_x^L rho (r + y) dy, and with the Ritz accelerations
    M q'' = -K q - C q' - phi F: the damping force d, of density rho phi . M^-1 C q', adds
    P1 . M^-1 C q' (P1 = int rho x phi) and cancels C q'; by parts int T u' dx =
    omega^2 (r P0 + P1) . q (P0 = int rho phi), so

        row = P1 M^-1 K + omega^2 (s P1 - r P0 - P1),   share = a - P1 . M^-1 phi(a).
    """
    beam = mats.beam
    L, r = beam.length, beam.hub_radius
    # The engine's Quadratures carry the integrals (a test that integrates with its M, K
    # takes them too); the reference's own matrices take load_integrals.
    p0, p1 = (mats.rho_phi, mats.rho_x_phi) if hasattr(mats, "rho_phi") else \
        load_integrals(beam, mats.n)
    s = 1.0 if direction == "chordwise" else 0.0
    weights = np.linalg.solve(mats.M, p1)
    row = weights @ stiffness(mats, omega, direction) + omega**2 * (s * p1 - r * p0 - p1)
    return row, location - weights @ mode_row(mats.n, location / L)


def station_rows(beam, n, omega, direction, x, M, K):
    """Moment and root shear by force summation at stations ``x`` [m], rows over the Ritz
    coordinates q: (moment (S, n), shear at the root (n,)).

    M(x) = int_x^L (y - x) g dy - int_x^L T u' dy and Q(0) = -int_0^L g dy (u'(0) = 0),
    g = -rho (u_tt - s omega^2 u) in a free response, M q'' = -K q (the damping force
    cancels, :func:`root_moment_row`); by parts int_x^L T u' = -T(x) u(x) + omega^2
    int_x^L rho (r + y) u. ``beam`` a uniform Beam or a Blade (rho linear between its
    stations); the tails by composite Gauss-Legendre of the textbook modes on panels that
    end at every station of ``x`` and of the blade; ``M``, ``K`` the Ritz matrices the
    caller's response uses.
    """
    L, r = beam.length, beam.hub_radius
    if hasattr(beam, "stations"):
        span, rho = beam.stations("span"), beam.stations("rho")
    else:
        span, rho = np.array([0.0, L]), np.full(2, beam.rho)
    edges = np.union1d(span, x)
    g, gw = np.polynomial.legendre.leggauss(_REF_POINTS)
    per = max(_REF_MIN_PANELS, n)
    nodes, weights = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        cuts = np.linspace(a, b, max(1, math.ceil((b - a) / L * per)) + 1)
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            nodes.append(0.5 * (lo + hi) + 0.5 * (hi - lo) * g)
            weights.append(0.5 * (hi - lo) * gw)
    y, w = np.concatenate(nodes), np.concatenate(weights)
    dens = np.interp(y, span, rho) * w
    phi = textbook_modes(n, tuple(y / L))[0]
    at = textbook_modes(n, tuple(float(v) for v in x / L))[0]
    s = 1.0 if direction == "chordwise" else 0.0
    solve = np.linalg.solve(M, K)
    moment = np.empty((len(x), n))
    for j, xj in enumerate(x):
        out = y > xj
        arm = (y[out] - xj) * dens[out]
        outboard = (r + y[out]) * dens[out]
        tension = np.sum(outboard)                       # T(x) / omega^2
        accel = arm @ phi[:, out].T                      # int (y - x) rho phi
        moment[j] = accel @ solve + omega**2 * (s * accel - outboard @ phi[:, out].T
                                                + tension * at[:, j])
    shear = -(dens @ phi.T) @ solve - s * omega**2 * (dens @ phi.T)
    return moment, shear


def mode_row(n, xi, derivative=0):
    """phi_i(xi) (derivative 0) or its xi-derivatives, i = 1..n, textbook form in mpmath."""
    return np.array(textbook_modes(n, (float(xi),))[derivative, :, 0])


# ---------------------------------------------------------------- impact and response

def post_impact_state(quad, K, omega, location, mass, restitution, direction="chordwise",
                      q0=None, qdot0=None, particle_velocity=0.0):
    """Eqs. 10, 14, 15 solved as a linear system with numpy (no kernel, no eigenvectors)."""
    n = quad.n
    L = quad.beam.length
    phi = np.array([textbook_mode(i + 1, location / L, dps=40)[1] for i in range(n)])
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    qdot0 = np.zeros(n) if qdot0 is None else np.asarray(qdot0, float)
    rigid = omega * (quad.beam.hub_radius + location) if direction == "chordwise" else 0.0
    vb = rigid + phi @ qdot0
    # Unknowns: qdot+ (n), v_m+ (1), J (1).
    A = np.zeros((n + 2, n + 2))
    rhs = np.zeros(n + 2)
    A[:n, :n] = quad.M          # M (qdot+ - qdot) = -J phi
    A[:n, n + 1] = phi
    rhs[:n] = quad.M @ qdot0
    A[n, n] = mass              # m (v_m+ - v_m) - J = 0
    A[n, n + 1] = -1.0
    rhs[n] = mass * particle_velocity
    A[n + 1, :n] = -phi         # v_m+ - vb+ = e (vb - v_m), vb+ = rigid + phi . qdot+
    A[n + 1, n] = 1.0
    rhs[n + 1] = restitution * (vb - particle_velocity) + rigid
    x = np.linalg.solve(A, rhs)
    # "condition": kappa_2(A); a backward-stable solve has relative error <= ~ kappa n eps.
    return {"phi": phi, "q": q0, "qdot": x[:n], "particle_velocity": x[n], "impulse": x[n + 1],
            "beam_velocity": vb, "condition": float(np.linalg.cond(A))}


def integrate(quad, K, q0, qdot0, duration, rtol=1e-12, atol=1e-14):
    """Dense solution of M q'' + K q = 0 by DOP853 (state (q, qdot))."""
    n = quad.n
    Minv_K = np.linalg.solve(quad.M, K)

    def rhs(t, y):
        return np.concatenate([y[n:], -Minv_K @ y[:n]])

    return solve_ivp(rhs, (0.0, duration), np.concatenate([q0, qdot0]), method="DOP853",
                     rtol=rtol, atol=atol, dense_output=True)


def dense_max_abs(f, duration, samples):
    """max |f| on [0, duration]: dense sampling, then a bounded optimiser around the best sample.

    The optimiser works in the offset u = t - lo from the bracket's start: scipy's bounded
    method stops at sqrt(eps) |u| + xatol / 3, so in t it would resolve only sqrt(eps) t.
    """
    t = np.linspace(0.0, duration, samples)
    y = np.abs(f(t))
    j = int(np.argmax(y))
    h = t[1] - t[0]
    lo, hi = max(0.0, t[j] - h), min(duration, t[j] + h)
    res = minimize_scalar(lambda u: -abs(float(np.atleast_1d(f(np.array([lo + u])))[0])),
                          bounds=(0.0, hi - lo), method="bounded", options={"xatol": 1e-13})
    if -res.fun >= y[j]:
        return -res.fun, lo + res.x
    return y[j], t[j]


def modal_solution(quad, K):
    """Frequencies [rad/s] and M-orthonormal modes of K v = Omega^2 M v by scipy.linalg.eigh.

    LAPACK's generalized driver (sygvd), not the engine's own Cholesky reduction.
    """
    from scipy.linalg import eigh

    lam, vectors = eigh(K, quad.M)
    return np.sqrt(lam), vectors


def output_harmonics(quad, K, q0, qdot0, row):
    """y(t) = row . q(t) of the free response of M q'' + K q = 0 as sum a_k cos + b_k sin.

    Returns (a, b, freq) from :func:`modal_solution` (scipy's eigendecomposition).
    """
    freq, vectors = modal_solution(quad, K)
    c = np.asarray(row, float) @ vectors
    eta0 = vectors.T @ (quad.M @ np.asarray(q0, float))
    etadot0 = vectors.T @ (quad.M @ np.asarray(qdot0, float))
    return c * eta0, c * etadot0 / freq, freq


def harmonic_sum(a, b, freq, chunk=4096):
    """f(t) = sum_k a_k cos(freq_k t) + b_k sin(freq_k t), evaluated with numpy sin/cos."""
    def f(t):
        t = np.atleast_1d(np.asarray(t, float))
        out = np.empty(t.size)
        for s in range(0, t.size, chunk):
            x = np.outer(t[s:s + chunk], freq)
            out[s:s + chunk] = np.cos(x) @ a + np.sin(x) @ b
        return out
    return f


def harmonic_max_abs(a, b, freq, duration, per_period=16):
    """max |f| of a harmonic sum over a window: direct sin/cos samples, then Newton.

    ``per_period`` samples per period of the fastest mode (step h). On a sample interval
    |f| <= max(|f_j|, |f_j+1|) + C h^2 / 8 with C = sum_k R_k Omega_k^2 (R_k = hypot(a_k,
    b_k)), so the true maximum lies in an interval whose better end is within C h^2 / 8 of
    the best sample: every such interval is searched by Newton on f' = 0 from its better
    end, kept inside it (the search of ``bladestrike bench``'s reference, written again
    here so that the tests do not hold the engine against the package). Returns (maximum,
    time); the maximum is a value that f takes.
    """
    f = harmonic_sum(a, b, freq)
    count = int(math.ceil(duration * freq.max() / (2 * np.pi) * per_period))
    t = np.linspace(0.0, duration, count + 1)
    h = t[1] - t[0]
    y = np.abs(f(t))
    slack = float(np.sum(np.hypot(a, b) * freq**2)) * h * h / 8
    ends = np.maximum(y[:-1], y[1:])
    cols = np.flatnonzero(ends >= y.max() - slack)
    lo = t[cols]
    s = np.where(y[cols] >= y[cols + 1], lo, lo + h)
    for _ in range(30):
        x = np.outer(s, freq)
        d1 = (np.cos(x) * (freq * b) - np.sin(x) * (freq * a)).sum(1)
        d2 = -(np.cos(x) * (freq**2 * a) + np.sin(x) * (freq**2 * b)).sum(1)
        step = np.where(d2 != 0.0, -d1 / np.where(d2 != 0.0, d2, 1.0), 0.0)
        s = np.clip(s + step, lo, lo + h)
    cand = np.concatenate([t[[int(np.argmax(y))]], s])
    v = np.abs(f(cand))
    j = int(np.argmax(v))
    return v[j], cand[j]


def taylor_output(quad, K, q0, qdot0, row, tau, terms=16):
    """row . q(tau) of M q'' + K q = 0 by its Taylor series at tau = 0 (no eigenvectors).

    q(tau) = sum_j (-A)^j (q0 tau^(2j) / (2j)! + qdot0 tau^(2j+1) / (2j+1)!), A = M^-1 K;
    ``tau`` a scalar or an array (the series' coefficients are computed once).
    """
    A = np.linalg.solve(quad.M, K)
    u = np.asarray(q0, float).copy()
    v = np.asarray(qdot0, float).copy()
    row = np.asarray(row, float)
    coef = np.zeros(2 * terms)
    for j in range(terms):
        coef[2 * j] = row @ u / math.factorial(2 * j)
        coef[2 * j + 1] = row @ v / math.factorial(2 * j + 1)
        u = -A @ u
        v = -A @ v
    tau = np.asarray(tau, float)
    # Horner's rule, highest power first.
    total = np.zeros_like(tau)
    for c in coef[::-1]:
        total = total * tau + c
    return total if total.ndim else float(total)


# ---------------------------------------------------------------- the contact spring and dashpot

def wall_restitution(zeta):
    """Restitution of a mass on a spring and dashpot striking a rigid wall (force criterion).

    m = k = 1: x'' + 2 zeta x' + x = 0 from x = 0, x' = 1; the contact ends at the first
    zero t_e of the force x + 2 zeta x' after t = 0, and e = -x'(t_e). The closed-form
    solution is evaluated in mpmath (30 digits: no cancellation as zeta -> 1) and t_e
    found by brentq; as x'' = -F = 0 at t_e, an error in t_e leaves e unchanged to first
    order. Independent of the engine's closed form in t_e
    (bladestrike.kernels.contact.kelvin_voigt_restitution).
    """
    if zeta == 0.0:
        return 1.0
    with mpmath.workdps(30):
        z = mpmath.mpf(zeta)

        def x_xd(t):
            t = mpmath.mpf(t)
            if z == 1:
                return t * mpmath.exp(-t), (1 - t) * mpmath.exp(-t)
            # sqrt(zeta^2 - 1), imaginary when underdamped: the same formula covers both.
            W = mpmath.sqrt(mpmath.mpc(z * z - 1))
            r1, r2 = -z + W, -z - W
            x = (mpmath.exp(r1 * t) - mpmath.exp(r2 * t)) / (2 * W)
            xd = (r1 * mpmath.exp(r1 * t) - r2 * mpmath.exp(r2 * t)) / (2 * W)
            return mpmath.re(x), mpmath.re(xd)

        def force(t):
            # F exp(zeta t): the same zeros, and no underflow to 0.0 in float().
            x, xd = x_xd(t)
            return float((x + 2 * z * xd) * mpmath.exp(z * t))

        # Underdamped, F = A exp(-zeta t) sin(w (t_e - t)) with w t_e in (0, pi) and t_e in
        # (2, pi) (its limits as zeta -> 1 and 0), so F < 0 at pi / w + 1/2; overdamped,
        # F ~ exp(r1 t) (1 + 2 zeta r1) < 0 eventually, bracketed by doubling.
        if zeta < 1:
            hi = math.pi / math.sqrt(1 - zeta * zeta) + 0.5
        else:
            hi = 1.0
            while force(hi) > 0:
                hi *= 2
        te = brentq(force, 1e-300, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps)
        return float(-x_xd(te)[1])


@functools.cache
def wall_damping_ratio(restitution):
    """Damping ratio zeta = c / (2 sqrt(k m)) whose :func:`wall_restitution` is ``restitution``.

    e(zeta) decreases from 1 (zeta = 0) towards 0; brentq on ln(zeta) in [-40, 6] (e from
    1 - 1e-17 to ~2e-6) to 1e-15. The contact model's dashpot is c = 2 zeta sqrt(k m).
    """
    if restitution >= 1.0:
        return 0.0
    log_zeta = brentq(lambda s: wall_restitution(math.exp(s)) - restitution, -40.0, 6.0,
                      xtol=1e-15, rtol=1e-15)
    return math.exp(log_zeta)


def contact_strike(beam, n, omega, direction, location, mass, restitution, stiffness_c,
                   window, particle_velocity=0.0, q0=None, qdot0=None, samples=40001):
    """One strike of the contact model by DOP853 in the Ritz coordinates q.

    (M) q'' + K q = -phi F, m y'' = F with F = k_c (phi . q - y) + c (phi . q' - y') while
    F > 0 (y: the particle's displacement less the rigid motion of its point), then
    M q'' + K q = 0. M, K from :func:`modal_matrices`, phi from the textbook modes, c from
    :func:`wall_damping_ratio`: nothing of the engine's. The end of contact is solve_ivp's
    event on F; maxima by :func:`dense_max_abs` on each phase's dense output.
    """
    mats = modal_matrices(beam, n)
    K = stiffness(mats, omega, direction)
    Minv = np.linalg.inv(mats.M)
    phi = mode_row(n, location / beam.length)
    k, m = float(stiffness_c), float(mass)
    c = 2 * wall_damping_ratio(restitution) * math.sqrt(k * m)
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    qdot0 = np.zeros(n) if qdot0 is None else np.asarray(qdot0, float)
    rigid = omega * (beam.hub_radius + location) if direction == "chordwise" else 0.0

    def force(y):
        return k * (phi @ y[:n] - y[n]) + c * (phi @ y[n + 1:2 * n + 1] - y[2 * n + 1])

    def rhs(_, y):
        f = force(y)
        return np.concatenate([y[n + 1:], Minv @ (-K @ y[:n] - phi * f), [f / m]])

    def end(_, y):
        return force(y)
    end.terminal, end.direction = True, -1
    y0 = np.concatenate([q0, [phi @ q0], qdot0, [particle_velocity - rigid]])
    # A first sliver without the event: F starts at c * (approach speed) >= 0, at 0.
    first = solve_ivp(rhs, (0.0, 1e-12), y0, method="DOP853", rtol=1e-13, atol=1e-16)
    ph1 = solve_ivp(rhs, (1e-12, window), first.y[:, -1], method="DOP853", rtol=1e-12,
                    atol=1e-15, events=end, dense_output=True)
    te = ph1.t_events[0][0]
    ye = ph1.y_events[0][0]
    free = np.linalg.solve(mats.M, K)
    ph2 = solve_ivp(lambda _, y: np.concatenate([y[n:], -free @ y[:n]]), (te, window),
                    np.concatenate([ye[:n], ye[n + 1:2 * n + 1]]), method="DOP853",
                    rtol=1e-12, atol=1e-15, dense_output=True)
    root, share = root_moment_row(mats, omega, direction, location)
    coef = np.vstack([mode_row(n, 1.0), root])
    shares = (0.0, share)
    maxima = []
    for row, share in zip(coef, shares):
        best, tbest = 0.0, 0.0
        for seg, lo, hi, on in ((ph1, 1e-12, te, True), (ph2, te, window, False)):
            def output(t, seg=seg, lo=lo, row=row, share=share, on=on):
                y = seg.sol(lo + np.atleast_1d(t))
                if not on:                           # free: no force, a state of 2 n
                    return row @ y[:n]
                return row @ y[:n] - share * np.array([force(v) for v in y.T])
            value, at = dense_max_abs(output, hi - lo, samples)
            if value > best:
                best, tbest = value, lo + at
        maxima.append((best, tbest))
    q, qdot = ye[:n], ye[n + 1:2 * n + 1]
    return {"duration": te, "impulse": m * (ye[2 * n + 1] - y0[2 * n + 1]), "q": q,
            "qdot": qdot, "energy": 0.5 * qdot @ mats.M @ qdot + 0.5 * q @ K @ q,
            "maxima": maxima, "phase1": ph1, "coef": coef, "shares": shares, "force": force,
            "steps": ph1.t.size + ph2.t.size}


# ---------------------------------------------------------------- the force pulse

def pulse_force(shape, impulse, width):
    """F(t) of a pulse of the given impulse [N s] and width [s]: "rect" (constant J / T) or
    "half-sine" (pi J / (2 T) sin(pi t / T)), zero after T."""
    if shape == "rect":
        return lambda t: impulse / width if t <= width else 0.0
    return lambda t: (math.pi * impulse / (2 * width) * math.sin(math.pi * t / width)
                      if t <= width else 0.0)


def pulse_strike(beam, n, omega, direction, location, impulse, shape, width, window,
                 q0=None, qdot0=None, zeta=0.0, samples=40001):
    """A prescribed force pulse at ``location`` by DOP853 in the Ritz coordinates q.

    M q'' + C q' + K q = -phi F(t) over the pulse, then free; C = M V diag(2 zeta Omega)
    V^T M is modal damping with the modes of scipy.linalg.eigh(K, M) (LAPACK's sygvd).
    M, K, phi as in :func:`contact_strike`. Returns the maxima of tip deflection and root
    moment, the vibration energy at the end of the pulse, the pulse phase's solution.
    """
    from scipy.linalg import eigh

    mats = modal_matrices(beam, n)
    K = stiffness(mats, omega, direction)
    lam, vectors = eigh(K, mats.M)
    C = mats.M @ vectors @ np.diag(2.0 * zeta * np.sqrt(lam)) @ vectors.T @ mats.M
    Minv = np.linalg.inv(mats.M)
    phi = mode_row(n, location / beam.length)
    f = pulse_force(shape, impulse, width)
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    qdot0 = np.zeros(n) if qdot0 is None else np.asarray(qdot0, float)
    opts = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-15, "dense_output": True}
    ph1 = solve_ivp(lambda t, y: np.concatenate([y[n:], Minv @ (-K @ y[:n] - C @ y[n:]
                                                                - phi * f(t))]),
                    (0.0, width), np.concatenate([q0, qdot0]), **opts)
    ph2 = solve_ivp(lambda _, y: np.concatenate([y[n:], Minv @ (-K @ y[:n] - C @ y[n:])]),
                    (width, window), ph1.y[:, -1], **opts)
    root, share = root_moment_row(mats, omega, direction, location)
    coef = np.vstack([mode_row(n, 1.0), root])
    shares = (0.0, share)
    maxima = []
    for row, share in zip(coef, shares):
        best = 0.0
        for seg, lo, hi in ((ph1, 0.0, width), (ph2, width, window)):
            def output(t, seg=seg, lo=lo, row=row, share=share):
                tt = lo + np.atleast_1d(t)
                return row @ seg.sol(tt)[:n] - share * np.array([f(v) for v in tt])
            value, _ = dense_max_abs(output, hi - lo, samples)
            best = max(best, value)
        maxima.append(best)
    q, qdot = ph1.y[:n, -1], ph1.y[n:, -1]
    return {"maxima": maxima, "energy": 0.5 * qdot @ mats.M @ qdot + 0.5 * q @ K @ q,
            "phase1": ph1, "coef": coef, "shares": shares, "force": f,
            "steps": ph1.t.size + ph2.t.size}


# ---------------------------------------------------------------- first zeros

def exp_sum_gap(amps, rates, y0, v):
    """g(s) = y0 + v s - Re sum_j C_j exp(r_j s), vectorised with numpy (the function whose
    first zero bladestrike.kernels.roots.first_root certifies)."""
    amps, rates = np.asarray(amps), np.asarray(rates)

    def g(s):
        s = np.atleast_1d(np.asarray(s, dtype=float))
        return y0 + v * s - (amps[:, None] * np.exp(rates[:, None] * s)).real.sum(0)
    return g


def first_sign_change(g, horizon, samples):
    """First zero of g from above on [0, horizon]: the first sign change from positive to
    non-positive on a dense grid (after g has been positive), refined by brentq; None when
    there is none on the grid."""
    s = np.linspace(0.0, horizon, samples)
    y = g(s)
    start = np.argmax(y > 0)
    if not (y > 0).any():
        return None
    down = np.flatnonzero((y[start:-1] > 0) & (y[start + 1:] <= 0))
    if down.size == 0:
        return None
    j = start + down[0]
    return brentq(lambda x: g(x)[0], s[j], s[j + 1], xtol=1e-15, rtol=1e-15)


# ---------------------------------------------------------------- the paper's free response

def restitution_free_response(beam, n, omega, location, mass, restitution,
                              direction="chordwise", particle_velocity=0.0, zeta=0.0):
    """The paper's strike on a beam at rest, from the references only.

    The post-impact velocities by :func:`post_impact_state` on :func:`modal_matrices`,
    the rotating modes by scipy.linalg.eigh (LAPACK sygvd, no refinement), and the free
    response q(tau) = V eta(tau), eta_k = etadot_k exp(-zeta Omega_k tau) sin(w_k tau) / w_k
    (w_k = Omega_k sqrt(1 - zeta^2)) with etadot = V^T M qdot+.
    Returns a namespace with freq (Omega [rad/s]), lam (Omega^2), vectors V, etadot,
    impulse, particle_velocity, energy (1/2 qdot+^T M qdot+), modal_energy (1/2 etadot^2),
    the matrices, and ``deflection(rows, tau)`` = rows @ q(tau) for tau >= 0.
    """
    from scipy.linalg import eigh

    mats = modal_matrices(beam, n)
    K = stiffness(mats, omega, direction)
    st = post_impact_state(mats, K, omega, location, mass, restitution, direction,
                           particle_velocity=particle_velocity)
    lam, vectors = eigh(K, mats.M)
    freq = np.sqrt(lam)
    damped = freq * math.sqrt(1.0 - zeta * zeta)
    etadot = vectors.T @ (mats.M @ st["qdot"])

    def deflection(rows, tau):
        tau = np.atleast_1d(np.asarray(tau, float))
        modal = (np.exp(-zeta * np.outer(freq, tau)) * np.sin(np.outer(damped, tau))
                 * (etadot / damped)[:, None])
        return np.asarray(rows) @ (vectors @ modal)

    return SimpleNamespace(freq=freq, lam=lam, vectors=vectors, etadot=etadot,
                           impulse=st["impulse"], particle_velocity=st["particle_velocity"],
                           energy=0.5 * st["qdot"] @ mats.M @ st["qdot"],
                           modal_energy=0.5 * etadot**2, mats=mats, K=K, state=st,
                           deflection=deflection)


# ---------------------------------------------------------------- changing hub speed

def load_integrals(beam, n):
    """int rho phi_i dx and int rho x phi_i dx of a uniform beam, by composite
    Gauss-Legendre of the mpmath textbook eigenfunctions (no closed form, no engine code)."""
    xi, w = _reference_nodes(n)
    phi = textbook_modes(n, tuple(xi))[0]
    L = beam.length
    return beam.rho * L * (phi @ w), beam.rho * L**2 * (phi @ (w * xi))


def profile_ivp(M, KB, G, load, speed, breaks, t_strike, window, phi_a, rigid_radius, mass,
                restitution, rtol=1e-12, atol=1e-15):
    """A strike under a changing hub speed by DOP853 on the same modal equations
    M q'' + (KB + omega(t)^2 G) q = -omega_dot(t) load, from rest at t = 0.

    ``speed(t)`` gives (omega, omega_dot) [rad/s, rad/s^2]; ``breaks``: the times where
    omega_dot may jump (the integration restarts there). The restitution impact at
    t_strike (eqs. 10-16 with the beam's velocity; ``rigid_radius`` = r + a chordwise,
    0 flapwise). Returns a namespace: ``before`` (q, qdot at t_strike), ``beam_velocity``,
    ``impulse``, ``after`` (2n state just after), ``state(t)`` (the 2n state at absolute
    times t in the window, shape (2n, m)).
    """
    n = M.shape[0]
    Minv = np.linalg.inv(M)

    def rhs(t, y):
        w, wd = speed(t)
        return np.concatenate([y[n:], Minv @ (-(KB + w * w * G) @ y[:n] - wd * load)])

    def run(y0, t0, t1):
        cuts = [t0] + [b for b in breaks if t0 < b < t1] + [t1]
        pieces = []
        for a, b in zip(cuts[:-1], cuts[1:]):
            s = solve_ivp(rhs, (a, b), y0, method="DOP853", rtol=rtol, atol=atol,
                          dense_output=True)
            pieces.append((a, b, s.sol))
            y0 = s.y[:, -1]
        return y0, pieces

    y, _ = run(np.zeros(2 * n), 0.0, t_strike) if t_strike > 0 else (np.zeros(2 * n), None)
    q, qdot = y[:n].copy(), y[n:].copy()
    vb = speed(t_strike)[0] * rigid_radius + phi_a @ qdot
    g = phi_a @ Minv @ phi_a
    impulse = mass * (1 + restitution) * vb / (1 + mass * g) if vb > 0 else 0.0
    after = y.copy()
    after[n:] -= impulse * Minv @ phi_a
    _, pieces = run(after.copy(), t_strike, t_strike + window)

    def state(t):
        t = np.atleast_1d(t)
        out = np.empty((2 * n, t.size))
        for a, b, sol in pieces:
            sel = (t >= a) & (t <= b)
            out[:, sel] = sol(t[sel])
        return out

    return SimpleNamespace(before=(q, qdot), beam_velocity=vb, impulse=impulse, after=after,
                           state=state)
