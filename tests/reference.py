"""Slow, obvious references that the fast code is held against.

Nothing here calls the kernels: the eigenfunctions are the textbook form in mpmath, the
response is a direct integration of M q'' + K q = 0 (scipy solve_ivp) or a dense numpy
evaluation of the closed form, and maxima are found by dense sampling refined by a
bounded scalar optimiser.
"""

import math

import mpmath
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar


def cantilever_root_mp(i):
    """i-th (1-based) root of cos(b) cosh(b) = -1 in the current mpmath precision.

    Solved on the bounded form cos(b) + 1/cosh(b) = 0 by the Illinois method on a bracket
    of width 1 around (i - 1/2) pi, in which it changes sign.
    """
    centre = (2 * i - 1) * mpmath.pi / 2
    return mpmath.findroot(lambda x: mpmath.cos(x) + 1 / mpmath.cosh(x),
                           (centre - 0.5, centre + 0.5), solver="illinois")


def textbook_mode(i, xi, dps=40):
    """i-th (1-based) cantilever eigenfunction and its xi-derivatives, textbook form, in mpmath.

    The textbook form cancels terms of size exp(b): ``dps`` digits are added to the
    b / ln(10) digits that the cancellation consumes.
    """
    b_approx = (2 * i - 1) * math.pi / 2
    with mpmath.workdps(dps + int(b_approx / math.log(10)) + 5):
        b = cantilever_root_mp(i)
        sigma = (mpmath.cosh(b) + mpmath.cos(b)) / (mpmath.sinh(b) + mpmath.sin(b))
        z = b * mpmath.mpf(xi)
        phi = mpmath.cosh(z) - mpmath.cos(z) - sigma * (mpmath.sinh(z) - mpmath.sin(z))
        d1 = b * (mpmath.sinh(z) + mpmath.sin(z) - sigma * (mpmath.cosh(z) - mpmath.cos(z)))
        d2 = b * b * (mpmath.cosh(z) + mpmath.cos(z) - sigma * (mpmath.sinh(z) + mpmath.sin(z)))
        return b, float(phi), float(d1), float(d2)


def textbook_mode_double(b, xi):
    """The textbook form evaluated naively in double precision (loses digits past mode 12)."""
    sigma = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    z = b * xi
    return math.cosh(z) - math.cos(z) - sigma * (math.sinh(z) - math.sin(z))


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
    """max |f| on [0, duration]: dense sampling, then a bounded optimiser around the best sample."""
    t = np.linspace(0.0, duration, samples)
    y = np.abs(f(t))
    j = int(np.argmax(y))
    h = t[1] - t[0]
    lo, hi = max(0.0, t[j] - h), min(duration, t[j] + h)
    res = minimize_scalar(lambda s: -abs(float(np.atleast_1d(f(np.array([s])))[0])),
                          bounds=(lo, hi), method="bounded", options={"xatol": 1e-13})
    if -res.fun >= y[j]:
        return -res.fun, res.x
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
