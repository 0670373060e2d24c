"""Validation of the independent finite-element reference (tests/fe_beam.py).

Every check is against a value obtained without the FE model: closed forms, published
tables, an ODE shooting solution of the rotating-beam equation, exact polynomial
integration, or conservation laws. Tolerances are stated with their reasons. Nothing here
imports ``bladestrike``.
"""

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from fe_beam import FEBeam, element_matrices, hermite, kelvin_voigt_contact, strike

#: beta_i L, roots of cos(b) cosh(b) = -1 (closed-form cantilever), 11 digits.
BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])

#: Unit beam: sqrt(rho L^4 / EI) = 1 s, so omega is gamma and Omega is lambda.
UNIT = {"length": 1.0, "E": 1.0, "I": 1.0, "rho": 1.0}

#: Flapwise fundamental lambda, hub radius 0, by gamma, as published. Checked here by
#: shooting (test below): 3.516015, 4.137320, 5.585001, 7.360373, 9.256838, 11.202328,
#: 13.170150.
#: Wright, Smith, Thresher & Wang (1982) J. Appl. Mech. 49, 197 (as printed in Bir 2009,
#: NREL/CP-500-44749, Table 3a): 3 decimals, rounded by way of 4 decimals (22.034492 is
#: printed 22.035, see tests/test_rotating.py), so within 5e-5 + 5e-4 of the exact value.
WRIGHT_FLAP_1 = {0: 3.516, 2: 4.137, 4: 5.585, 6: 7.360, 8: 9.257, 10: 11.202, 12: 13.170}
#: Hamza-Cherif & Houmat (2004), 24th ICAS Congress, Table 2: 4 decimals, truncated (the
#: exact 7.360373 is printed 7.3603, which an upper-bound method cannot round to), so the
#: exact value lies in [table, table + 1e-4).
HAMZA_CHERIF_FLAP_1 = {2: 4.1373, 4: 5.5850, 6: 7.3603, 8: 9.2568, 10: 11.2023}
#: Second flapwise mode at gamma = 12. The brief quoted 37.4130; that disagrees with
#: Wright et al. / Bir Table 3a (37.603, 3 decimals) and with the shooting solution
#: (37.603112) by 0.19, so the published 37.603 is used (see the report).
PUBLISHED_FLAP_2_G12 = 37.603


def cantilever_frequencies(beam, n=4):
    return BETA_L[:n] ** 2 * math.sqrt(beam.EI / (beam.rho * beam.length**4))


# --- an FE-independent reference for rotating frequencies: shooting -------------------
def _shoot_det(lam, gamma, hub=0.0):
    """Boundary determinant of w'''' - (P w')' = lam^2 w on the unit beam (flapwise).

    P = gamma^2 (hub (1 - x) + (1 - x^2) / 2); clamp at 0; at 1: w'' = 0 and
    w''' - P w' = w''' = 0 (P(1) = 0). Two solutions from (w'', w''')(0) = (1, 0), (0, 1).
    """
    g2 = gamma * gamma

    def f(x, y):
        out = np.empty_like(y)
        P = g2 * (hub * (1 - x) + 0.5 * (1 - x * x))
        dP = -g2 * (hub + x)
        for j in (0, 4):
            w, w1, w2, w3 = y[j:j + 4]
            out[j:j + 4] = w1, w2, w3, dP * w1 + P * w2 + lam * lam * w
        return out

    y = solve_ivp(f, (0.0, 1.0), [0, 0, 1, 0, 0, 0, 0, 1.0], method="DOP853",
                  rtol=1e-13, atol=1e-15).y[:, -1]
    return y[2] * y[7] - y[3] * y[6]


def shooting_frequency(gamma, guess, hub=0.0, width=0.05):
    lo, hi = guess * (1 - width), guess * (1 + width)
    return brentq(_shoot_det, lo, hi, args=(gamma, hub), xtol=1e-13, rtol=1e-14)


# --- element matrices ------------------------------------------------------------------
def _poly_shapes(h):
    """Hermite shape functions as numpy Polynomials in xi = (x - x0) / h (independent form)."""
    xi = Polynomial([0.0, 1.0])
    return [1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3),
            3 * xi**2 - 2 * xi**3, h * (-xi**2 + xi**3)]


@pytest.mark.parametrize("x0,h", [(0.0, 0.5), (1.25, 0.125), (3.0, 2.0)])
def test_element_matrices_against_exact_polynomial_integration(x0, h):
    L, EI, rho = 5.0, 933.1, 1.2
    Me, KBe, KG1e, KG2e = element_matrices(h, x0, EI, rho, L)
    N = _poly_shapes(h)
    x = Polynomial([x0, h])                        # x(xi)

    def integ(p):                                  # int over the element dx = h dxi
        q = p.integ()
        return h * (q(1.0) - q(0.0))

    def d(p, k=1):                                 # d^k/dx^k
        return p.deriv(k) / h**k

    M = np.array([[rho * integ(a * b) for b in N] for a in N])
    KB = np.array([[EI * integ(d(a, 2) * d(b, 2)) for b in N] for a in N])
    KG1 = np.array([[rho * integ((L - x) * d(a) * d(b)) for b in N] for a in N])
    KG2 = np.array([[rho * integ(0.5 * (L**2 - x**2) * d(a) * d(b)) for b in N] for a in N])
    # Exact integrals of polynomials on both sides: agreement to round-off.
    for A, B in ((Me, M), (KBe, KB), (KG1e, KG1), (KG2e, KG2)):
        np.testing.assert_allclose(A, B, rtol=1e-12, atol=1e-13 * np.abs(B).max())
    # Textbook consistent mass rho h / 420 [156 22h 54 -13h; ...].
    Mt = rho * h / 420 * np.array([[156, 22 * h, 54, -13 * h],
                                   [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                   [54, 13 * h, 156, -22 * h],
                                   [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    np.testing.assert_allclose(Me, Mt, rtol=1e-13, atol=1e-15 * np.abs(Mt).max())


def test_hermite_derivatives_consistent():
    h, xi, d = 0.37, np.linspace(0.05, 0.95, 7), 1e-6
    for k in (1, 2, 3):
        num = (hermite(xi + d / h, h, k - 1) - hermite(xi - d / h, h, k - 1)) / (2 * d)
        np.testing.assert_allclose(hermite(xi, h, k), num, rtol=1e-6, atol=1e-6 / h**k)


@pytest.mark.parametrize("a", [5.0, 2.0, 3.3, 0.07])
def test_static_point_load_exact(a):
    # Hermite elements give exact nodal values for point loads anywhere (each nodal Green's
    # function is piecewise cubic on the mesh): tip deflection under P at a, and (tip
    # load, exact solution one cubic) the deflection at a, both P a^2 (3L - a) / (6 EI).
    fe = FEBeam(n_elements=7)
    P = 3.0
    u = np.linalg.solve(fe.KB, P * fe.shape(a))
    exact = P * a**2 * (3 * fe.length - a) / (6 * fe.EI)
    assert fe.tip_vector() @ u == pytest.approx(exact, rel=1e-11)
    u_tip = np.linalg.solve(fe.KB, P * fe.tip_vector())
    assert fe.shape(a) @ u_tip == pytest.approx(exact, rel=1e-11)
    # Root moment of the tip load: EI w''(0) = P L exactly (w is one cubic).
    assert fe.root_moment_vector() @ u_tip == pytest.approx(P * fe.length, rel=1e-10)


# --- 1. non-rotating frequencies ---------------------------------------------------------
def test_nonrotating_frequencies_converge_at_fourth_order():
    errs = {}
    for ne in (10, 20, 40):
        fe = FEBeam(n_elements=ne)
        exact = cantilever_frequencies(fe)
        errs[ne] = fe.frequencies(0.0, "flapwise", 4) / exact - 1
        # Rayleigh-Ritz (consistent mass): every FE frequency is an upper bound.
        assert np.all(errs[ne] > 0)
    order_1 = np.log2(errs[10] / errs[20])
    order_2 = np.log2(errs[20] / errs[40])
    assert np.all(order_1 > 3.8) and np.all(order_2 > 3.9), (order_1, order_2)
    # Leading error of the Hermite cubic with consistent mass: (beta h)^4 / 1440; holds to
    # 3 % on every one of the 4 modes at 40 elements.
    fe = FEBeam(n_elements=40)
    leading = (BETA_L / fe.length * fe.h) ** 4 / 1440
    np.testing.assert_allclose(errs[40] / leading, 1.0, atol=0.03)


def test_nonrotating_frequencies_to_1e6():
    # Mode 1 at 20 elements is within 1e-6 (error 5.4e-8). Modes 2-4 at 20 elements are
    # NOT: their discretisation errors are 2.1e-6, 1.6e-5, 6.2e-5 (= (beta h)^4 / 1440);
    # the first 4 are all within 1e-6 from 80 elements (errors 2e-10 .. 2.5e-7).
    fe20 = FEBeam(n_elements=20)
    assert fe20.frequencies(0.0, "flapwise", 1)[0] == pytest.approx(
        cantilever_frequencies(fe20, 1)[0], rel=1e-6)
    fe80 = FEBeam(n_elements=80)
    np.testing.assert_allclose(fe80.frequencies(0.0, "flapwise", 4),
                               cantilever_frequencies(fe80), rtol=1e-6)


def test_refined_eigenvalues_beat_plain_eigh_on_fine_meshes():
    # Plain eigh: error ~ eps * max(lambda), 2.4e-6 on mode 1 at 320 elements (measured).
    # The refined solve is held to 1e-9 there, which the plain one misses.
    fe = FEBeam(n_elements=320)
    exact = cantilever_frequencies(fe, 1)[0]
    leading = (BETA_L[0] / fe.length * fe.h) ** 4 / 1440
    refined = fe.frequencies(0.0, "flapwise", 1)[0] / exact - 1 - leading
    assert abs(refined) < 1e-9
    _lam, phi = fe.eig(0.0, "flapwise")
    np.testing.assert_allclose(phi.T @ fe.M @ phi, np.eye(fe.n_dof), atol=1e-9)


# --- 2. rotating flapwise frequencies -----------------------------------------------------
def _fe_error_40(gamma, mode):
    # Discretisation error of the 40-element frequency: fourth order in h (asserted in
    # test_nonrotating_frequencies_converge_at_fourth_order), so Richardson's estimate
    # (f40 - f80) * 16 / 15; Rayleigh-Ritz makes both values upper bounds.
    f40 = FEBeam(n_elements=40, **UNIT).frequencies(gamma, "flapwise", mode + 1)[mode]
    f80 = FEBeam(n_elements=80, **UNIT).frequencies(gamma, "flapwise", mode + 1)[mode]
    return f40, (f40 - f80) * 16 / 15


@pytest.mark.parametrize("gamma", sorted(WRIGHT_FLAP_1))
def test_rotating_flapwise_fundamental_against_wright(gamma):
    lam1, fe_err = _fe_error_40(float(gamma), 0)
    assert lam1 == pytest.approx(WRIGHT_FLAP_1[gamma], abs=5e-5 + 5e-4 + fe_err)


@pytest.mark.parametrize("gamma", sorted(HAMZA_CHERIF_FLAP_1))
def test_rotating_flapwise_fundamental_against_hamza_cherif(gamma):
    lam1, fe_err = _fe_error_40(float(gamma), 0)
    # Exact in [table, table + 1e-4); the FE value is above the exact one by fe_err.
    assert HAMZA_CHERIF_FLAP_1[gamma] <= lam1 < HAMZA_CHERIF_FLAP_1[gamma] + 1e-4 + fe_err


def test_rotating_flapwise_second_mode_gamma_12():
    lam2, fe_err = _fe_error_40(12.0, 1)
    # Published to 3 decimals by way of 4 (as WRIGHT_FLAP_1): 5e-5 + 5e-4, plus the FE error.
    assert lam2 == pytest.approx(PUBLISHED_FLAP_2_G12, abs=5e-5 + 5e-4 + fe_err)
    assert abs(lam2 - 37.4130) > 0.1      # the brief's value is not this model's


@pytest.mark.parametrize("gamma,hub,modes", [(0.0, 0.0, (3.516, 22.03)),
                                             (6.0, 0.0, (7.36, 26.81)),
                                             (12.0, 0.0, (13.17, 37.60, 79.61)),
                                             (6.0, 1.0, (10.44, 32.03))])
def test_rotating_flapwise_against_shooting(gamma, hub, modes):
    # Shooting on the ODE (DOP853 rtol 1e-13, brentq) is independent of the FE (and of the
    # tables). FE error at 160 elements: about (beta_i h)^4 / 1440, at most 4e-9 on mode 3
    # (80 elements would give 5e-8 there); 1e-8 relative is asserted.
    fe = FEBeam(n_elements=160, hub_radius=hub, **UNIT)
    f = fe.frequencies(gamma, "flapwise", len(modes))
    ref = [shooting_frequency(gamma, g, hub) for g in modes]
    np.testing.assert_allclose(f, ref, rtol=1e-8)


# --- 3. chordwise identity -------------------------------------------------------------------
@pytest.mark.parametrize("omega,hub", [(0.5, 0.0), (5.0, 0.0), (10.0, 0.0), (5.0, 0.7),
                                       (3.0, -0.5)])
def test_chordwise_identity(omega, hub):
    fe = FEBeam(n_elements=40, hub_radius=hub)
    # Plain eigh, all modes: each eigenvalue to eps * max(lambda); 100 eps max(lambda) is
    # allowed (round-off, here about 3e-5 rad^2/s^2 on eigenvalues up to 1.1e10).
    lc, _ = fe.eig(omega, "chordwise", refine=False)
    lf, _ = fe.eig(omega, "flapwise", refine=False)
    np.testing.assert_allclose(lc, lf - omega**2, rtol=1e-13,
                               atol=100 * np.finfo(float).eps * lf.max())
    # Refined lowest 10: to 1e-12 of Omega_flap^2 (round-off of the small problem).
    fc = fe.frequencies(omega, "chordwise", 10)
    ff = fe.frequencies(omega, "flapwise", 10)
    np.testing.assert_allclose(fc**2, ff**2 - omega**2, rtol=0, atol=1e-12 * ff.max() ** 2)


# --- 4. contact phase against the closed-form Kelvin-Voigt oscillator -------------------
def test_kelvin_voigt_closed_form_matches_schwager_poschel():
    m, k, v0 = 0.01, 2e4, 3.0
    w0 = math.sqrt(k / m)
    for zeta in (0.0, 0.05, 0.2, 0.5, 0.7):
        c = 2 * zeta * math.sqrt(k * m)
        tc, vrel, J = kelvin_voigt_contact(m, k, c, v0)
        beta = c / (2 * m)
        wd = math.sqrt(w0**2 - beta**2)
        sp = (math.pi - math.atan(2 * beta * wd / (wd**2 - beta**2))) / wd
        assert tc == pytest.approx(sp, rel=1e-13)
        assert pytest.approx(m * (v0 - vrel), rel=1e-15) == J
        if zeta == 0.0:
            assert tc == pytest.approx(math.pi * math.sqrt(m / k), rel=1e-15)
            assert vrel == pytest.approx(-v0, rel=1e-14)


@pytest.mark.parametrize("omega,direction,vm,a", [(0.0, "flapwise", -1.0, 5.0),
                                                 (0.0, "flapwise", -2.0, 3.3),
                                                 (5.0, "chordwise", 0.0, 5.0),
                                                 (5.0, "chordwise", 4.0, 2.5)])
@pytest.mark.parametrize("zeta", [0.0, 0.2])
def test_contact_on_rigid_beam_is_kelvin_voigt(omega, direction, vm, a, zeta):
    # EI scaled by 1e8: beam compliance at a is a^3 / (3 EI) <= 4.5e-10 m/N against the
    # contact's 1e-3 m/N, and the beam's first frequency (3.9e4 rad/s) is 12 times the
    # contact's (3.2e3 rad/s): the beam is a rigid wall to a few 1e-7. Tolerance 1e-6
    # relative (on the approach speed for the velocity).
    m, k = 1e-4, 1e3
    c = 2 * zeta * math.sqrt(k * m)
    fe = FEBeam(n_elements=2, E=7e18)
    r = strike(fe, omega, a, m, k, damping=c, direction=direction, particle_velocity=vm,
               window=0.01)
    V = omega * a if direction == "chordwise" else 0.0
    v0 = V - vm
    tc, vrel, J = kelvin_voigt_contact(m, k, c, v0)
    assert r.contact_ended
    assert r.contact_duration == pytest.approx(tc, rel=1e-6)
    assert r.particle_velocity == pytest.approx(V - vrel, abs=1e-6 * v0)
    assert r.impulse == pytest.approx(J, rel=1e-6)
    if zeta == 0.0:
        assert r.contact_duration == pytest.approx(math.pi * math.sqrt(m / k), rel=1e-6)
        assert r.particle_velocity == pytest.approx(V + v0, abs=1e-6 * v0)


# --- 5. momentum ------------------------------------------------------------------------
def _gauss_over_steps(sol, t_end, fun, n_gauss=6):
    """int_0^t_end fun(y(t)) dt over the dense output, Gauss-Legendre per solver step."""
    ts = np.asarray(sol.ts)
    ts = np.append(ts[ts < t_end], t_end)
    x, w = np.polynomial.legendre.leggauss(n_gauss)
    mid, half = 0.5 * (ts[1:] + ts[:-1]), 0.5 * np.diff(ts)
    tq = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    wq = (half[:, None] * w[None, :]).ravel()
    return fun(sol(tq)) @ wq


@pytest.mark.parametrize("damping", [0.0, 5.0])
def test_momentum(damping):
    fe = FEBeam(n_elements=20)
    m, k, omega, a = 0.1, 1e5, 5.0, 4.1
    r = strike(fe, omega, a, m, k, damping=damping, window=0.05)
    n = fe.n_dof
    # Particle: m (v+ - v_m) = J. Both are ODE states with v_p' = F / m, J' = F: a linear
    # invariant that Runge-Kutta keeps to round-off.
    assert m * r.particle_velocity == pytest.approx(r.impulse, rel=1e-12)
    # J against an independent quadrature of F over the dense output (interpolation error
    # of the order of the integrator tolerance 1e-10): 1e-8.
    N = fe.shape(a)
    V = omega * a

    def force(y):
        return k * y[2 * n] + damping * (V + N @ y[n:2 * n] - y[2 * n + 1])
    J_quad = _gauss_over_steps(r.contact_solution, r.contact_duration, force)
    assert J_quad == pytest.approx(r.impulse, rel=1e-8)
    # Beam, generalised momentum (exact for the FE ODE): M (u_t+ - u_t-) + K int u dt = -N J.
    K = fe.stiffness(omega)
    U = _gauss_over_steps(r.contact_solution, r.contact_duration, lambda y: y[:n])
    lhs = fe.M @ r.v_end + K @ U
    np.testing.assert_allclose(lhs, -N * r.impulse, atol=1e-7 * np.abs(N * r.impulse).max())


# --- 6. energy -----------------------------------------------------------------------------
@pytest.mark.parametrize("omega,direction,a", [(0.0, "chordwise", 5.0), (0.0, "flapwise", 3.3),
                                               (5.0, "flapwise", 3.3)])
def test_energy_conserved_through_contact(omega, direction, a):
    # No rigid motion of the struck point (omega = 0, or flapwise: V = 0) and c = 0: the
    # beam (with K(omega)), particle and contact spring form a conservative system.
    fe = FEBeam(n_elements=20)
    m, k, vm = 0.1, 1e5, -2.0
    r = strike(fe, omega, a, m, k, direction=direction, particle_velocity=vm, window=0.05)
    n = fe.n_dof
    K = fe.stiffness(omega, direction)
    t = np.linspace(0.0, r.contact_duration, 401)
    y = r.contact_solution(t)
    u, v, delta, vp = y[:n], y[n:2 * n], y[2 * n], y[2 * n + 1]
    total = (0.5 * np.einsum("it,ij,jt->t", v, fe.M, v) + 0.5 * np.einsum("it,ij,jt->t", u, K, u)
             + 0.5 * m * vp**2 + 0.5 * k * delta**2)
    E0 = 0.5 * m * vm**2
    # DOP853 at rtol 1e-10 over a few hundred steps: 1e-8 relative.
    np.testing.assert_allclose(total, E0, rtol=1e-8)
    assert r.energy + 0.5 * m * r.particle_velocity**2 == pytest.approx(E0, rel=1e-8)


# --- integrator and peak search ------------------------------------------------------------
def test_two_integrators_agree():
    # DOP853 (explicit, rtol 1e-10) and Radau (implicit, rtol 1e-9): 1e-8 on every output.
    fe = FEBeam(n_elements=20)
    kw = {"omega": 5.0, "location": 5.0, "mass": 0.1, "k_contact": 1e5, "window": 1.0}
    a = strike(fe, **kw)
    b = strike(fe, method="Radau", rtol=1e-9, **kw)
    for name in ("impulse", "contact_duration", "particle_velocity", "max_tip_deflection",
                 "max_root_moment", "energy"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-8), name


@pytest.fixture(scope="module")
def paper_40():
    return strike(FEBeam(n_elements=40), 5.0, 5.0, 0.1, 1e5, window=5.0)


def test_paper_case_contact_ends(paper_40):
    assert paper_40.contact_ended


def test_response_continuous_at_separation(paper_40):
    tc = paper_40.contact_duration
    t = tc * (1 + np.array([-1e-9, 1e-9]))
    u, v = paper_40.state(t)
    np.testing.assert_allclose(u[:, 0], u[:, 1], atol=1e-9 * np.abs(u).max())
    np.testing.assert_allclose(v[:, 0], v[:, 1], atol=1e-6 * np.abs(v).max())


@pytest.mark.parametrize("which", ["tip", "root"])
def test_maxima_against_brute_force_sampling(paper_40, which):
    # An independent uniform grid (300 001 points over [0, 5] s, dt = 1.7e-5 s): no sample
    # may exceed the reported maximum (beyond 1e-12 relative), and the reported maximum
    # may exceed the best sample by at most B2 dt^2 / 8 (|f''| <= B2).
    r = paper_40
    f = r.tip if which == "tip" else r.root_moment
    best = r.max_tip_deflection if which == "tip" else r.max_root_moment
    t_best = r.time_of_max_tip if which == "tip" else r.time_of_max_root_moment
    t = np.linspace(0.0, 5.0, 300_001)
    brute = np.abs(f(t)).max()
    B2 = r.sampling[which]["f2_bound"]
    dt = t[1] - t[0]
    assert brute <= best * (1 + 1e-12)
    assert best - brute <= B2 * dt**2 / 8
    assert abs(f(np.array([t_best]))[0]) == pytest.approx(best, rel=1e-12)


# --- 7. mesh convergence of the paper's case ---------------------------------------------
MESHES = (10, 20, 40, 80)


@pytest.fixture(scope="module")
def convergence():
    rows = {}
    for ne in MESHES:
        r = strike(FEBeam(n_elements=ne), 5.0, 5.0, 0.1, 1e5, window=5.0)
        early = strike(FEBeam(n_elements=ne), 5.0, 5.0, 0.1, 1e5, window=0.1)
        rows[ne] = {"J": r.impulse, "tip": r.max_tip_deflection, "t_tip": r.time_of_max_tip,
                        "root": r.max_root_moment, "t_root": r.time_of_max_root_moment,
                        "root_early": early.max_root_moment, "energy": r.energy,
                        "duration": r.contact_duration, "seconds": r.runtime}
    print("\nne  J [N s]      max|tip| [m]  t [s]     max|M0| [N m] t [s]    "
          "max|M0|,0.1s  E [J]        tc [s]        run [s]")
    for ne, q in rows.items():
        print(f"{ne:3d} {q['J']:.9f} {q['tip']:.9f} {q['t_tip']:.5f} {q['root']:12.5f} "
              f"{q['t_root']:.4f} {q['root_early']:11.5f} {q['energy']:.9f} "
              f"{q['duration']:.9e} {q['seconds']:.2f}")
    return rows


def _rel(rows, key, a, b):
    return abs(rows[b][key] - rows[a][key]) / abs(rows[b][key])


def test_mesh_convergence_paper_case(convergence):
    rows = convergence
    # Hermite cubics: frequencies converge at O(h^4) (test above), displacements at O(h^4)
    # in L2, so the impulse, the tip deflection and the energy must converge at least at
    # third order: each halving of h divides their change by >= 2^3 (measured: J 1.1e-3 ->
    # 1.0e-4, max|tip| 7.7e-3 -> 1.3e-4, energy 3.8e-4 -> 3.4e-5, printed above).
    for key in ("J", "tip", "energy"):
        assert _rel(rows, key, 40, 80) <= _rel(rows, key, 20, 40) / 2**3, key
    # The root moment is EI w'', which converges one order lower per derivative, O(h^2)
    # asymptotically; over the first 0.1 s it must at least converge (first order
    # asserted: 4 % -> 1.2 % measured, still pre-asymptotic). Over 5 s its maximum is set
    # by near-coincident peaks of modes up to ~3e3 rad/s whose phases are not converged at
    # these meshes (16 %, 1.3 %, 2.3 % changes): no convergence is claimed for it.
    assert _rel(rows, "root_early", 40, 80) <= _rel(rows, "root_early", 20, 40) / 2


# --- input checks ------------------------------------------------------------------------
@pytest.mark.parametrize("kw", [{"location": 0.0}, {"location": 5.5}, {"mass": 0.0},
                                {"k_contact": -1.0}, {"damping": -0.1},
                                {"direction": "sideways"}, {"particle_velocity": 30.0}])
def test_bad_input_refused(kw):
    args = {"omega": 5.0, "location": 5.0, "mass": 0.1, "k_contact": 1e5}
    args.update(kw)
    with pytest.raises(ValueError):
        strike(FEBeam(n_elements=4), **args)


@pytest.mark.parametrize("kw", [{"length": 0.0}, {"E": -1.0}, {"rho": float("nan")},
                                {"n_elements": 0}])
def test_bad_beam_refused(kw):
    with pytest.raises(ValueError):
        FEBeam(**kw)
