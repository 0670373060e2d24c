"""Error bounds that the tests' tolerances are derived from (one place, each with its reason).

A tolerance in the suite is one of: a bound from here, a truncation bound of a reference
(its integrator's tolerance, a series remainder, a discretisation order), the certified
tolerance of the peak search, or the printed precision of a published value. No tolerance
is a value measured on one machine.

eps is the double-precision machine epsilon 2^-52 (the unit roundoff is eps / 2).
"""

import numpy as np

from bladestrike.model.rotating import _REFINE_MIN

EPS = np.finfo(float).eps
#: The constants of the package's certificates that the tolerances here are derived from,
#: pinned: tests/test_kernel.py::test_the_certificates_constants_are_those_the_tests_pin
#: fails when the package changes one, so that loosening it there cannot loosen the tests.
#: kernels/peak.py ROUNDOFF_FACTOR: the peak search's rounding allowance, in n eps sum_k R_k.
ROUNDOFF_FACTOR = 1024.0
#: kernels/roots.py GAP_ROUNDOFF: the root finder's rounding allowance, in n eps of the scale.
GAP_ROUNDOFF = 64.0
#: validation.py DEFAULT_PEAK_RTOL: the default peak tolerance, the one most tests check.
PEAK_RTOL = 1e-6


def refined_block(n, i):
    """Size of the last span in which mode i (0-based) of n is re-solved by the engine.

    bladestrike.model.rotating.generalized_eigh solves all n, then re-solves the lowest n // 2,
    n // 4, ... while the block has at least ``_REFINE_MIN`` vectors.
    """
    m, block = n, n
    while m >= _REFINE_MIN:
        if i < m:
            block = m
        m //= 2
    return block


def eigenvalue_error_bound(lam):
    """Absolute error bound of the engine's eigenvalues ``lam`` (ascending, n of them).

    Mode i is last solved in the span W of the lowest m vectors. Forming W^T K W sums 2n
    products per entry against |W|^T |K| |W| ~ lambda_m (K is diagonally dominant in the
    cantilever basis: 1.0006 lambda_m measured for the paper beam), and the reduced
    symmetric eigh (W^T M W ~ I) is backward stable to ~ m eps lambda_m; the Ritz error of
    the computed span is of second order (eps lambda_2m / gap)^2 lambda_n. Hence
    |d lambda_i| <= (2n + m) eps lambda_m <= 3 n eps lambda_m.
    """
    lam = np.asarray(lam, float)
    n = len(lam)
    block = np.array([refined_block(n, i) for i in range(n)])
    return 3 * n * EPS * lam[block - 1]


def harmonic_rounding(a, b, freq, t):
    """Bound on |y1 - y2| for two double-precision evaluations of one harmonic sum at t.

    y(t) = sum_k a_k cos(Omega_k t) + b_k sin(Omega_k t). Each evaluation forms the phase
    Omega_k t with a relative error eps / 2 (absolute eps / 2 |Omega_k t|) and sin, cos to
    about 1 ulp, so each term is off by at most R_k (eps / 2 |Omega_k t| + eps), R_k =
    hypot(a_k, b_k); the sums add n eps sum R_k. Two evaluations: twice that. Phases reach
    1e4 rad in a 60 s window, where this is ~1e-12 R_k: far above a few ulp of y.
    """
    R = np.hypot(a, b)
    t = np.max(np.abs(np.atleast_1d(t)))
    return EPS * float(np.sum(R * (np.abs(freq) * t + 2.0)) + 2 * len(R) * np.sum(R))


def peak_noise(a, b):
    """The peak search's rounding allowance ROUNDOFF_FACTOR n eps sum_k R_k (kernels/peak.py).

    The search's certificate: M is a value of |y| and M >= max|y| / (1 + rtol) - noise. The
    phase rounding of :func:`harmonic_rounding` is not in ``noise``; tests add both.
    """
    R = np.hypot(a, b)
    return ROUNDOFF_FACTOR * len(R) * EPS * float(np.sum(R))


def root_tolerance(amps, rates, y0, v, s, horizon):
    """Tolerance on a simple zero s of g(s) = y0 + v s - Re sum_j C_j exp(r_j s).

    kernels/roots.py resolves an interval once |g| and its width times |g'| are within
    tol0 = GAP_ROUNDOFF n eps (|y0| + |v| horizon + sum_j |C_j| max(1, exp(Re r_j horizon)))
    and returns its right end: within 2 tol0 / |g'(s)| of the zero. The reference (brentq
    on numpy values) is within a few eps of that scale over |g'|.
    """
    amps, rates = np.asarray(amps), np.asarray(rates)
    scale = (abs(y0) + abs(v) * horizon
             + float(np.sum(np.abs(amps) * np.maximum(1.0, np.exp(rates.real * horizon)))))
    slope = abs(v - float(np.sum(amps * rates * np.exp(rates * s)).real))
    return (2 * GAP_ROUNDOFF * max(len(amps), 1) + 4) * EPS * scale / slope


def eigen_pair_errors(ref):
    """(relative frequency error, eigenvector angle) per mode between the engine's
    eigen-solution and reference.restitution_free_response's (``ref``)."""
    # Relative frequency error and eigenvector angle allowed between the engine's
    # eigen-solution and scipy's plain eigh: each within 3 n eps lambda_max absolute on
    # the eigenvalues (bounds.eigenvalue_error_bound, unrefined), both counted; angles by
    # Davis-Kahan, that over the gap to the nearest other eigenvalue.
    lam = ref.lam
    n = len(lam)
    e_abs = 2 * 3 * n * EPS * lam.max()
    gaps = np.array([np.min(np.abs(np.delete(lam, k) - lam[k])) for k in range(n)])
    return 0.5 * e_abs / lam, e_abs / gaps


def free_response_bound(ref, rows, tau):
    """Bound on |engine - reference| of rows @ q(tau): frequency errors grow in phase
    (Omega tau) and amplitude (1 / Omega), eigenvector angles move both the output
    coefficients and the modal velocities, the reference's state solve carries kappa (n + 2)
    eps, and the sine sums round as bounds.harmonic_rounding says."""
    rel_freq, angle = eigen_pair_errors(ref)
    n = len(ref.lam)
    rows = np.atleast_2d(rows)
    tau = np.max(np.atleast_1d(tau))
    amp = np.abs(rows @ ref.vectors) * np.abs(ref.etadot) / ref.freq          # (rows, n)
    norm_v = np.linalg.norm(ref.vectors, 2)
    mq = np.linalg.norm(ref.mats.M @ ref.state["qdot"])
    cross = (np.linalg.norm(rows, axis=1)[:, None] * norm_v * mq * norm_v / ref.freq)
    phase = amp * rel_freq * (1 + ref.freq * tau) + 2 * angle * cross
    total = phase.sum(1) + ref.state["condition"] * (n + 2) * EPS * amp.sum(1)
    rounding = np.array([harmonic_rounding(np.zeros(n), a, ref.freq, tau) for a in amp])
    return total + rounding


def magnus_error_bound(mats, profile, t0, t1, tol, scale, samples=2001):
    """Energy-norm error bound of the changing-speed integrator over [t0, t1].

    Its step control keeps the sum of the local error estimates of a segment below
    tol * scale (bladestrike.kernels.changing_speed). A local error e then moves with the error
    equation e'' + A(t) e = 0, whose energy E = e^T A e + |e'|^2 changes as dE/dt =
    e^T A' e <= mu(t) E, mu = 2 |omega omega_dot| rho(A^-1/2 A2 A^-1/2): its energy norm
    grows by at most exp(1/2 int mu dt). The integral is evaluated by the trapezoid rule
    on ``samples`` points (mu is smooth between breakpoints; the bound is rounded up by
    taking the larger end value of each interval).
    """
    t = np.linspace(t0, t1, samples)
    omega, rate = profile.speed(t)
    mu = np.empty(t.size)
    for j, (w, wd) in enumerate(zip(omega, rate)):
        a = mats[0] + w * w * mats[1]
        lam, u = np.linalg.eigh(a)
        half = u @ np.diag(lam ** -0.5) @ u.T
        mu[j] = 2 * abs(w * wd) * np.abs(np.linalg.eigvalsh(half @ mats[1] @ half)).max()
    integral = np.sum(np.maximum(mu[1:], mu[:-1]) * np.diff(t))
    return tol * scale * np.exp(0.5 * integral)


def output_norm(mats, omega, coef):
    """Largest |coef . p| per unit energy norm at speed omega: |A^-1/2 coef| (the output
    error per unit energy-norm error of the displacement)."""
    lam, u = np.linalg.eigh(mats[0] + omega * omega * mats[1])
    return float(np.linalg.norm((u.T @ coef) / np.sqrt(lam)))
