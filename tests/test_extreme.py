"""Stiff and extreme cases, each held against an independent value.

Edges covered here (the interior is covered by test_kernel, test_impact, test_rotating):
100 modes in a full strike, dimensionless speed gamma up to 100, EI scaled by 1e+-6,
hub radius up to 10 L (and the refusal of a negative one), particle masses 1e-12..1e12 kg
with a moving beam and particle, e = 0 and e = 1, impacts at the root and at the tip,
windows of a microsecond and of 1e4 periods.

References (tests/reference.py): ``post_impact_state`` (eqs. 10, 14, 15 as one numpy linear
solve, mpmath eigenfunctions), ``integrate`` (DOP853 on M q'' + K q = 0),
``output_harmonics`` / ``harmonic_sum`` (scipy.linalg.eigh, numpy sin/cos), ``dense_max_abs``,
``harmonic_max_abs`` and ``taylor_output`` (Taylor series in M^-1 K, no eigenvectors).
Closed forms: phi_i(L) = 2 (-1)^(i+1), phi_i''(0) = 2 b_i^2 (xi-derivative), the string
limit of the rotating beam, the energy balance of a restitution impact.
"""

import functools
import math

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bounds import EPS, eigenvalue_error_bound, harmonic_rounding, peak_noise
from reference import (
    cantilever_root_mp,
    dense_max_abs,
    harmonic_max_abs,
    harmonic_sum,
    integrate,
    output_harmonics,
    post_impact_state,
    root_moment_row,
    taylor_output,
)

#: The kernel's default peak tolerance (bladestrike.validation.DEFAULT_PEAK_RTOL).
RTOL = 1e-6
#: Unit beam: T = sqrt(rho L^4 / EI) = 1 s, so omega [rad/s] is gamma.
UNIT = Beam(length=1.0, E=1.0, I=1.0, rho=1.0)


@functools.cache
def _roots(n):
    # b_i, i = 1..n, from mpmath (independent of bladestrike.model.modes).
    return np.array([float(cantilever_root_mp(i)) for i in range(1, n + 1)])


def _tip_row(n):
    # phi_i(L) = 2 (-1)^(i+1) for the normalisation int_0^1 phi_i^2 dxi = 1 (closed form).
    return 2.0 * (-1.0) ** np.arange(n)


def _root_row(sol):
    # Root moment per stationary coordinate, by force summation with the matrices the
    # tests integrate with (the engine's M, K and load integrals: reference.root_moment_row).
    return root_moment_row(sol.quad, sol.omega, sol.direction, 0.0)[0]


def _random_state(n, seed, qdot_scale):
    # A pre-impact beam state with amplitudes falling off with the mode number.
    rng = np.random.default_rng(seed)
    k = np.arange(1, n + 1)
    return rng.normal(scale=1e-3, size=n) / k**2, rng.normal(scale=qdot_scale, size=n) / k


def _inverse_mass(quad, phi):
    # G = phi^T M^-1 phi by a numpy linear solve (no eigenvectors).
    return float(phi @ np.linalg.solve(quad.M, phi))


def _vibration_energy(sol, q, qdot):
    return 0.5 * qdot @ sol.quad.M @ qdot + 0.5 * q @ sol.stiffness @ q


def _ivp_maxima(sol, ref, window, per_period=100):
    # max |tip| and max |root moment| of the DOP853 solution from the reference post-impact
    # state, by dense sampling refined with a bounded optimiser.
    n = sol.n
    ivp = integrate(sol.quad, sol.stiffness, ref["q"], ref["qdot"], window)
    tip_row, root_row = _tip_row(n), _root_row(sol)
    samples = int(window * sol.frequencies.max() / (2 * np.pi) * per_period) + 2001
    tip = dense_max_abs(lambda t: tip_row @ ivp.sol(t)[:n], window, samples)
    root = dense_max_abs(lambda t: root_row @ ivp.sol(t)[:n], window, samples)
    return tip, root, ivp


def _ivp_error(ivp):
    # DOP853 holds each step's local error below rtol |y| (reference.integrate: rtol
    # 1e-12), and M q'' + K q = 0 does not amplify it (an isometry in the energy norm):
    # the global error is at most steps * rtol relative.
    return ivp.t.size * 1e-12


def _solve_rtol(ref, value, n):
    # Relative error allowed on a value of the reference's (n + 2) impact solve: kappa
    # (n + 2) eps of the solution's norm, plus the engine's closed form (8 n eps).
    x = np.concatenate([ref["qdot"], [ref["particle_velocity"], ref["impulse"]]])
    return ref["condition"] * (n + 2) * EPS * np.linalg.norm(x) / abs(value) + 8 * n * EPS


def _energy_rtol(ref, n):
    # The energy of the reference state: the solve's error doubled in a quadratic form,
    # the modal sum's departure from it by V^T M V - I (3 n eps) and n eps per sum.
    return (2 * ref["condition"] * (n + 2) + 5 * n) * EPS


# --------------------------------------------------------------------------------------
# 100 modes in a full strike
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("direction,location,vm,scale", [("chordwise", 5.0, 0.0, 0.0),
                                                         ("chordwise", 3.7, 0.0, 0.0),
                                                         ("flapwise", 2.2, -4.0, 0.02)])
def test_hundred_mode_strike(direction, location, vm, scale):
    n, window, mass, e = 100, 0.3, 0.01, 0.8
    sol = rotating_solution(PAPER_BEAM, n, 5.0, direction)
    rng = np.random.default_rng(100)
    q0 = rng.normal(scale=1e-2 * scale, size=n) / np.arange(1, n + 1) ** 2
    qdot0 = rng.normal(scale=scale, size=n) / np.arange(1, n + 1)
    state = np.array([q0, qdot0]) if scale else None
    r = strike(sol, location, mass, e, time=0.0, window=window, particle_velocity=vm,
               state=state)
    ref = post_impact_state(sol.quad, sol.stiffness, 5.0, location, mass, e, direction, q0,
                            qdot0, vm)
    # Impulse and particle velocity against the linear solve: phi from mpmath and from the
    # stable form agree to ~1e-13 at mode 100 and the (n + 2) system has condition ~1e3.
    assert r.impulse == pytest.approx(ref["impulse"], rel=_solve_rtol(ref, ref["impulse"], n))
    assert r.particle_velocity == pytest.approx(
        ref["particle_velocity"], rel=_solve_rtol(ref, ref["particle_velocity"], n))
    # Energy: the vibration energy of the reference state (numpy). Both are sums of ~n^2
    # products, each rounded to a few eps: 1e-12 is ~50 n eps (measured: < 1e-13).
    energy = _vibration_energy(sol, ref["q"], ref["qdot"])
    assert r.energy == pytest.approx(energy, rel=_energy_rtol(ref, n))
    assert r.modal_energy().sum() == pytest.approx(energy, rel=_energy_rtol(ref, n))
    if not scale:
        # Beam at rest: energy identity E = 1/2 J^2 G, G = phi^T M^-1 phi (numpy solve).
        g = _inverse_mass(sol.quad, ref["phi"])
        assert r.energy == pytest.approx(0.5 * r.impulse**2 * g, rel=_energy_rtol(ref, n))
    # Max tip against the closed form from scipy's eigendecomposition, sampled densely.
    # Two double-precision eigendecompositions of this K (eigenvalues 20 .. 1.2e10) differ by
    # up to 3e-10 in the lowest frequencies (eps * lambda_max / lambda_k), hence 1e-9 on
    # values; the kernel's maximum is certified to RTOL.
    a, b, freq = output_harmonics(sol.quad, sol.stiffness, ref["q"], ref["qdot"], _tip_row(n))
    f = harmonic_sum(a, b, freq)
    best, _ = dense_max_abs(f, window, int(window * freq.max() / (2 * np.pi) * 40) + 1001)
    assert r.max_tip_deflection >= best * (1 - RTOL - 1e-9)
    # ... and it is a value the response takes (so it is not above the true maximum).
    assert abs(f(r.time_of_max)[0]) == pytest.approx(r.max_tip_deflection, rel=1e-9)


# --------------------------------------------------------------------------------------
# Dimensionless speed gamma up to 100
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("gamma", [25.0, 50.0, 100.0])
def test_chordwise_identity_up_to_gamma_100(gamma):
    # K_chord = K_flap - omega^2 M exactly, so Omega_c^2 = Omega_f^2 - omega^2. At gamma = 100
    # the chordwise fundamental squared (~212) is 2 % of omega^2: the identity is tested
    # under cancellation. eigh is backward stable: each eigenvalue to ~eps * lambda_max.
    c = rotating_solution(UNIT, 40, gamma, "chordwise").frequencies
    f = rotating_solution(UNIT, 40, gamma, "flapwise").frequencies
    # Each solve within bounds.eigenvalue_error_bound; K_chord formed with eps |K| entrywise,
    # and the squares and the subtraction (as tests/test_rotating.py's identity).
    atol = (eigenvalue_error_bound(c**2) + eigenvalue_error_bound(f**2)
            + 3 * EPS * (f**2 + gamma**2))
    assert np.all(np.abs(c**2 - (f**2 - gamma**2)) <= atol)
    assert c[0] > 0.0


def _string_limit(k):
    # gamma -> inf, r = 0: the beam becomes a string under T(x) = rho omega^2 (L^2 - x^2) / 2,
    # ((1 - xi^2) u')' + 2 lambda u = 0, u(0) = 0, bounded at xi = 1: Legendre polynomials of
    # odd degree 2k - 1, lambda_k = (Omega_k / omega)^2 = k (2k - 1) (1, 6, 15, ...).
    # First correction: the clamp's boundary layer, of width sqrt(EI / T(0)) = L sqrt(2) /
    # gamma, pins the string at xi = delta = sqrt(2) / gamma (outer solution u ~ x - delta);
    # Hadamard's formula gives d lambda / d delta = p(0) P'(0)^2 / int_0^1 P^2 with p = 1/2,
    # P'_{2k-1}(0) = (2k - 1) P_{2k-2}(0) and int_0^1 P_{2k-1}^2 = 1 / (4k - 1).
    deg = 2 * k - 1
    p_prev = (-1) ** (k - 1) * math.comb(2 * k - 2, k - 1) / 4 ** (k - 1)   # P_{2k-2}(0)
    slope = deg * p_prev
    return k * (2 * k - 1), 0.5 * slope**2 * (4 * k - 1)


def test_string_limit_coefficients():
    # The closed forms above, checked against the Legendre polynomials themselves.
    from numpy.polynomial import legendre as leg

    for k in (1, 2, 3):
        lam, c = _string_limit(k)
        p = leg.Legendre.basis(2 * k - 1)
        norm = (p * p).integ(lbnd=0)(1.0)
        assert c == pytest.approx(0.5 * p.deriv()(0.0) ** 2 / norm, rel=1e-14)
        # ((1 - xi^2) P')' + 2 lambda P = 0
        resid = (leg.Legendre(leg.poly2leg([1, 0, -1])) * p.deriv()).deriv() + 2 * lam * p
        assert np.max(np.abs(resid.coef)) < 1e-12
    assert _string_limit(1) == (1, 1.5) and _string_limit(2) == (6, 7.875)


def test_flapwise_approaches_the_string_limit_at_gamma_100():
    # lambda_k(gamma) = k (2k - 1) + c_k delta + O(delta^2), delta = sqrt(2) / gamma.
    n = 100   # the boundary layer (width 0.014 L at gamma = 100) needs b ~ 70: 100 modes
    d = {}
    for gamma in (50.0, 100.0):
        f = rotating_solution(UNIT, n, gamma, "flapwise").frequencies
        delta = math.sqrt(2.0) / gamma
        for k in (1, 2):
            lam0, c = _string_limit(k)
            lam = (f[k - 1] / gamma) ** 2
            # Rigorous: Ritz values bound the beam's from above, and the beam's lie above the
            # string's (bending adds a non-negative term; u'(0) = 0 restricts the space).
            assert lam > lam0
            d[gamma, k] = (lam - lam0) / delta - c
    # Fundamental: the remainder is O(delta). Hamza-Cherif & Houmat's published gamma = 50
    # value (51.0805) gives (lambda - 1) / delta - 1.5 = 1.6 delta; allow 3 delta.
    assert abs(d[100.0, 1]) < 3 * math.sqrt(2.0) / 100.0
    # Both modes: halving delta halves the remainder (first-order term right, O(delta^2)
    # next); at these delta the ratio is 0.5 to within +-0.1 (O(delta) of the ratio itself).
    for k in (1, 2):
        assert 0.4 < d[100.0, k] / d[50.0, k] < 0.6


@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_strike_at_gamma_100_against_solve_ivp(direction):
    # A physical beam (T = 0.214 s) at gamma = 100; flapwise with a moving beam and particle.
    beam = Beam(length=2.0, E=7e10, I=1e-8, rho=2.0)
    n = 8
    omega = 100.0 / beam.time_scale
    sol = rotating_solution(beam, n, omega, direction)
    assert beam.gamma(omega) == pytest.approx(100.0, rel=1e-15)
    rng = np.random.default_rng(3)
    if direction == "flapwise":
        q0 = rng.normal(scale=1e-4, size=n) / np.arange(1, n + 1) ** 2
        qdot0 = rng.normal(scale=0.05, size=n)
        state, vm, mass = np.array([q0, qdot0]), -20.0, 1e-4
    else:
        q0 = qdot0 = np.zeros(n)
        state, vm, mass = None, 0.0, 1e-5
    window = 0.2
    r = strike(sol, 1.4, mass, 0.7, time=1.0, window=window, particle_velocity=vm, state=state,
               peak_rtol=1e-10)
    ref = post_impact_state(sol.quad, sol.stiffness, omega, 1.4, mass, 0.7, direction, q0,
                            qdot0, vm)
    assert r.impulse == pytest.approx(ref["impulse"], rel=_solve_rtol(ref, ref["impulse"], n))
    (tip, tip_t), (root, root_t), ivp = _ivp_maxima(sol, ref, window)
    # The reference within _ivp_error, the maxima asked for to 1e-10.
    err = _ivp_error(ivp) + 1e-10
    assert r.max_tip_deflection == pytest.approx(tip, rel=err)
    assert r.max_root_moment == pytest.approx(root, rel=err)
    # Times of isolated maxima: within sqrt(2 err y / |y''|), y'' of the reference's
    # dense output by a central difference.
    tip_row, root_row = _tip_row(n), _root_row(sol)
    for got, value, at, row in ((r.time_of_max, tip, tip_t, tip_row),
                                (r.time_of_max_root_moment, root, root_t, root_row)):
        if 0.0 < at < window:
            h = 1e-3 / sol.frequencies.max()
            y = [row @ ivp.sol(x)[:n] for x in (at - h, at, at + h)]
            curvature = abs(y[0] - 2 * y[1] + y[2]) / h**2
            assert got == pytest.approx(1.0 + at, abs=np.sqrt(2 * err * value / curvature))


# --------------------------------------------------------------------------------------
# EI scaled by 1e6 and 1e-6
# --------------------------------------------------------------------------------------

BASE = Beam(length=2.0, E=7e10, I=2e-8, rho=1.5, hub_radius=0.3)


def _scaled(s):
    return Beam(BASE.length, BASE.E * s, BASE.I, BASE.rho, BASE.hub_radius)


@pytest.mark.parametrize("s", [1e6, 1e-6])
def test_frequencies_scale_as_sqrt_ei_at_rest(s):
    n = 10
    base = rotating_solution(BASE, n, 0.0).frequencies
    scaled = rotating_solution(_scaled(s), n, 0.0).frequencies
    # K = KB is proportional to EI, M does not change: Omega ~ sqrt(EI) exactly; the
    # eigensolver's error on the lowest eigenvalue is ~ eps lambda_max / lambda_1 = 1e-11.
    np.testing.assert_allclose(scaled, math.sqrt(s) * base, rtol=1e-10)
    # ... and both equal the closed form b_i^2 sqrt(EI / (rho L^4)) (mpmath roots).
    closed = _roots(n) ** 2 * math.sqrt(_scaled(s).EI / (BASE.rho * BASE.length**4))
    np.testing.assert_allclose(scaled, closed, rtol=1e-10)


@pytest.mark.parametrize("s", [1e6, 1e-6])
@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_dimensionless_strike_is_invariant_at_fixed_gamma(s, direction):
    # At fixed gamma, K(omega') = s K(omega) with omega' = sqrt(s) omega, and M is unchanged:
    # Omega' = sqrt(s) Omega, V' = V. With every velocity scaled by sqrt(s) (rigid speed,
    # particle, beam) and the window by 1/sqrt(s): v_b, v_m+ and J scale as sqrt(s), the
    # energy as s, displacements are invariant, the root moment (EI u'') scales as s and
    # times as 1/sqrt(s). Relative 1e-10: the rounding of EI, of the eigensolver (~1e-11
    # on the lowest mode) and of the peak, asked for to 1e-12 so that both searches settle
    # the same maximum.
    n, gamma, window = 10, 6.0, 3.0
    k = math.sqrt(s)
    omega = gamma / BASE.time_scale
    sol = rotating_solution(BASE, n, omega, direction)
    sol_s = rotating_solution(_scaled(s), n, omega * k, direction)
    assert _scaled(s).gamma(omega * k) == pytest.approx(gamma, rel=1e-14)
    np.testing.assert_allclose(sol_s.frequencies, k * sol.frequencies, rtol=1e-10)
    rng = np.random.default_rng(6)
    q0 = rng.normal(scale=1e-3, size=n) / np.arange(1, n + 1) ** 2
    qdot0 = rng.normal(scale=0.05, size=n)
    vm = -4.0 if direction == "flapwise" else 0.0
    kw = {"time": 0.0, "peak_rtol": 1e-12}
    r = strike(sol, 1.4, 0.05, 0.6, window=window, particle_velocity=vm,
               state=np.array([q0, qdot0]), **kw)
    r_s = strike(sol_s, 1.4, 0.05, 0.6, window=window / k, particle_velocity=vm * k,
                 state=np.array([q0, k * qdot0]), **kw)
    for name, power in [("beam_velocity", 1), ("particle_velocity", 1), ("impulse", 1),
                        ("energy", 2), ("max_tip_deflection", 0), ("max_root_moment", 2)]:
        assert getattr(r_s, name) == pytest.approx(getattr(r, name) * k**power, rel=1e-10), name
    # The time of an isolated interior maximum is a Newton root of y' = 0: to ~1e-9.
    assert r_s.time_of_max == pytest.approx(r.time_of_max / k, rel=1e-9)
    # The whole response is invariant in dimensionless time.
    t = np.linspace(0.0, window, 41)
    np.testing.assert_allclose(r_s.tip_deflection(t / k), r.tip_deflection(t), rtol=0,
                               atol=1e-10 * r.max_tip_deflection)


# --------------------------------------------------------------------------------------
# Hub radius up to 10 L, and the refusal of a negative one
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("ratio", [1.0, 10.0])
@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_large_hub_radius_against_linear_solve_and_solve_ivp(ratio, direction):
    beam = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=ratio * 5.0)
    n, omega, location, window = 8, 5.0, 3.0, 0.8
    sol = rotating_solution(beam, n, omega, direction)
    rng = np.random.default_rng(10)
    if direction == "flapwise":
        q0 = rng.normal(scale=1e-3, size=n) / np.arange(1, n + 1) ** 2
        qdot0 = rng.normal(scale=0.1, size=n) / np.arange(1, n + 1)
        vm, state = -30.0, np.array([q0, qdot0])
    else:
        q0 = qdot0 = np.zeros(n)
        vm, state = 0.0, None
    mass = 1e-3
    r = strike(sol, location, mass, 0.5, time=1.0, window=window, particle_velocity=vm,
               state=state, peak_rtol=1e-10)
    ref = post_impact_state(sol.quad, sol.stiffness, omega, location, mass, 0.5, direction,
                            q0, qdot0, vm)
    # v_b = omega (r + a) + phi . qdot (265 m/s chordwise at r = 10 L): n-term sums and the
    # two forms of phi (a few eps each).
    scale_v = abs(ref["beam_velocity"]) + np.abs(ref["phi"]) @ np.abs(qdot0)
    assert r.beam_velocity == pytest.approx(ref["beam_velocity"], abs=(2 * n + 4) * EPS * scale_v)
    assert r.impulse == pytest.approx(ref["impulse"], rel=_solve_rtol(ref, ref["impulse"], n))
    assert r.particle_velocity == pytest.approx(
        ref["particle_velocity"], rel=_solve_rtol(ref, ref["particle_velocity"], n))
    assert r.energy == pytest.approx(_vibration_energy(sol, ref["q"], ref["qdot"]),
                                     rel=_energy_rtol(ref, n))
    (tip, _), (root, _), ivp = _ivp_maxima(sol, ref, window)
    err = _ivp_error(ivp) + 1e-10                                   # and peak_rtol
    assert r.max_tip_deflection == pytest.approx(tip, rel=err)
    assert r.max_root_moment == pytest.approx(root, rel=err)


@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_negative_hub_radius_refused_exactly_past_the_stability_boundary(direction):
    from scipy.linalg import eigh
    from scipy.optimize import brentq

    from bladestrike.model.quadrature import quadratures

    n, omega = 7, 5.0
    q = quadratures(PAPER_BEAM, n)   # the modal matrices do not depend on the hub radius

    def lowest(r):
        # Lowest eigenvalue of K(omega) v = lambda M v, K assembled here from the modal
        # matrices and solved by scipy (not the engine's stiffness_matrix / eigensolver).
        geometric = r * q.KG1 + q.KG2 - (q.M if direction == "chordwise" else 0.0)
        return eigh(q.KB + omega**2 * geometric, q.M, eigvals_only=True)[0]

    critical = brentq(lowest, -50.0, 0.0, xtol=1e-15, rtol=4 * EPS)
    assert critical < 0.0
    # 1e-6 inside the boundary lambda_min is ~2e-5 rad^2/s^2, 4e5 times the eigensolvers'
    # error ~eps lambda_max = 5e-11 (so the two agree to ~2.5e-6 relative; 1e-4 allowed):
    # accepted; 1e-6 outside, refused.
    inside = rotating_solution(Beam(hub_radius=critical * (1 - 1e-6)), n, omega, direction)
    assert inside.frequencies[0] ** 2 == pytest.approx(lowest(critical * (1 - 1e-6)), rel=1e-4)
    with pytest.raises(ValueError, match="hub_radius") as info:
        rotating_solution(Beam(hub_radius=critical * (1 + 1e-6)), n, omega, direction)
    assert "positive definite" in str(info.value)
    # 10 L on the wrong side is refused at speed, and harmless at rest (K = KB exactly).
    far = Beam(hub_radius=-50.0)
    with pytest.raises(ValueError, match="not positive definite"):
        rotating_solution(far, n, omega, direction)
    assert np.array_equal(rotating_solution(far, n, 0.0, direction).frequencies,
                          rotating_solution(PAPER_BEAM, n, 0.0, direction).frequencies)


# --------------------------------------------------------------------------------------
# Particle mass from 1e-12 to 1e12 kg (eqs. 17, 18), 40 modes, moving beam and particle
# --------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def forty_modes():
    beam = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=0.8)
    return {d: rotating_solution(beam, 40, 5.0, d) for d in ("chordwise", "flapwise")}


@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
@pytest.mark.parametrize("location", [0.5, 2.5, 5.0])
def test_mass_limits_with_moving_beam_and_particle_40_modes(forty_modes, direction, location):
    sol = forty_modes[direction]
    n = sol.n
    rng = np.random.default_rng(40)
    qdot0 = rng.normal(scale=0.2, size=n) / np.arange(1, n + 1)
    state = np.array([[np.zeros(n), qdot0]] * 3)
    vm = -7.0
    e = np.array([0.0, 0.5, 1.0])
    ref = post_impact_state(sol.quad, sol.stiffness, sol.omega, location, 1.0, 0.0, direction,
                            None, qdot0, vm)
    vb, phi = ref["beam_velocity"], ref["phi"]
    g = _inverse_mass(sol.quad, phi)
    rel = vb - vm
    assert rel > 0.0
    tiny = strike_many(sol, location, 1e-12, e, vm, state=state, peaks=())
    huge = strike_many(sol, location, 1e12, e, vm, state=state, peaks=())
    np.testing.assert_allclose(tiny["beam_velocity"], vb, rtol=1e-12)
    # m -> 0: the particle bounces off the moving point as off an infinite mass,
    # v_m+ = v_m + (1 + e) (v_b - v_m), J / m -> (1 + e) (v_b - v_m). The deviation is
    # m G < 3e-11 relative (G <= 160 / (rho L) at 40 modes): 1e-9 is eqs. 17-18's tolerance.
    np.testing.assert_allclose(tiny["particle_velocity"], vm + (1 + e) * rel, rtol=1e-9)
    np.testing.assert_allclose(tiny["impulse"] / 1e-12, (1 + e) * rel, rtol=1e-9)
    # m -> inf: the particle goes on unaffected, J -> (1 + e) (v_b - v_m) / G (deviation
    # 1 / (m G) < 1e-11 here).
    np.testing.assert_allclose(huge["particle_velocity"], vm, rtol=0, atol=1e-9 * rel)
    np.testing.assert_allclose(huge["impulse"], (1 + e) * rel / g, rtol=1e-9)


# --------------------------------------------------------------------------------------
# e = 0 and e = 1: the energy balance of a restitution impact
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_energy_balance_and_equal_velocities(forty_modes, direction, e):
    # Seen from the impact point's rigid motion v_r = omega (r + a) (0 flapwise), the impact
    # is a collision of the particle (velocity v_m - v_r) with the beam (modal velocity
    # qdot); the hub's constant speed cancels. Energy lost: (1 - e^2) / 2 mu (v_b - v_m)^2,
    # mu = 1 / (1/m + G): zero for e = 1; for e = 0 the two velocities end equal.
    sol = forty_modes[direction]
    n, location, mass, vm = sol.n, 4.1, 0.3, -2.0
    rng = np.random.default_rng(41)
    q0 = rng.normal(scale=1e-3, size=n) / np.arange(1, n + 1) ** 2
    qdot0 = rng.normal(scale=0.2, size=n) / np.arange(1, n + 1)
    r = strike(sol, location, mass, e, particle_velocity=vm, state=np.array([q0, qdot0]),
               peaks=())
    ref = post_impact_state(sol.quad, sol.stiffness, sol.omega, location, mass, e, direction,
                            q0, qdot0, vm)
    rigid = sol.omega * (sol.beam.hub_radius + location) if direction == "chordwise" else 0.0
    before = _vibration_energy(sol, q0, qdot0) + 0.5 * mass * (vm - rigid) ** 2
    after = r.energy + 0.5 * mass * (r.particle_velocity - rigid) ** 2
    mu = 1.0 / (1.0 / mass + _inverse_mass(sol.quad, ref["phi"]))
    lost = 0.5 * (1 - e * e) * mu * (ref["beam_velocity"] - vm) ** 2
    # Round-off: the energies are sums of n = 40 terms (n^2 products for 1/2 q^T K q in
    # numpy), each to a few eps: allow 10 n eps of the total (measured: ~5 eps).
    assert after - (before - lost) == pytest.approx(0.0, abs=10 * n * EPS * before)
    if e == 0.0:
        # Equal velocities: v_m+ = v_b+ = v_r + phi . qdot+ (reference qdot+).
        vb_after = rigid + ref["phi"] @ ref["qdot"]
        scale = abs(ref["beam_velocity"]) + abs(vm)
        assert r.particle_velocity == pytest.approx(vb_after, abs=1e-12 * scale)


# --------------------------------------------------------------------------------------
# Impact at the root (a = 0) and at the tip (a = L)
# --------------------------------------------------------------------------------------

def _all_values(r):
    fields = [r.beam_velocity, r.particle_velocity, r.impulse, r.energy, r.max_tip_deflection,
              r.time_of_max, r.max_root_moment, r.time_of_max_root_moment]
    t = r.time + np.linspace(0.0, r.window, 7)
    arrays = [r.eta0, r.etadot0, r.modal_energy(), r.tip_deflection(t), r.root_moment(t),
              r.shape(np.linspace(0.0, r.solution.beam.length, 5), r.time + 0.5)]
    return np.array(fields), np.concatenate(arrays)


@pytest.mark.parametrize("hub,direction,vm", [(0.0, "chordwise", 0.0), (2.0, "chordwise", -1.0),
                                              (0.0, "flapwise", -3.0)])
def test_root_impact_hundred_modes(hub, direction, vm):
    # phi_i(0) = 0 for every mode (exactly, in the stable form): G = 0, the root is a rigid
    # point moving at v_b = omega r (chordwise) or 0 (flapwise). The particle bounces off it
    # as off an infinite mass: J = m (1 + e) (v_b - v_m), v_m+ = v_m + (1 + e) (v_b - v_m);
    # nothing reaches the beam and nothing is NaN.
    beam = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=hub)
    sol = rotating_solution(beam, 100, 5.0, direction)
    m, e = 0.1, 0.3
    r = strike(sol, 0.0, m, e, particle_velocity=vm)
    fields, arrays = _all_values(r)
    assert np.all(np.isfinite(fields)) and np.all(np.isfinite(arrays))
    vb = 5.0 * hub if direction == "chordwise" else 0.0
    assert r.beam_velocity == vb
    if vb > vm:
        assert r.impulse == pytest.approx(m * (1 + e) * (vb - vm), rel=4 * EPS)
        assert r.particle_velocity == pytest.approx(vm + (1 + e) * (vb - vm), rel=4 * EPS)
    else:   # a = 0, r = 0, particle at rest: the point does not approach it
        assert r.impulse == 0.0 and r.particle_velocity == vm
    assert r.energy == 0.0 and r.max_tip_deflection == 0.0 and r.max_root_moment == 0.0
    assert np.all(r.etadot0 == 0.0) and np.all(r.eta0 == 0.0)
    assert r.time <= r.time_of_max <= r.time + r.window


def test_root_impact_on_a_moving_beam_leaves_its_free_response():
    # a = 0 with a moving beam (flapwise, particle approaching): the impulse does not reach
    # the beam, whose response is the free response of its pre-impact state (DOP853).
    sol = rotating_solution(PAPER_BEAM, 8, 5.0, "flapwise")
    n = sol.n
    q0, qdot0 = _random_state(n, seed=0, qdot_scale=0.1)
    r = strike(sol, 0.0, 0.2, 0.9, particle_velocity=-2.0, window=1.0,
               state=np.array([q0, qdot0]), peak_rtol=1e-10)
    assert r.beam_velocity == 0.0                       # phi(0) . qdot = 0
    assert r.impulse == pytest.approx(0.2 * 1.9 * 2.0, rel=4 * EPS)
    assert r.particle_velocity == pytest.approx(0.9 * 2.0, rel=4 * EPS)
    ref = {"q": q0, "qdot": qdot0}
    # Energy of the untouched state: modal sum against the quadratic form (3 n eps for
    # V^T M V - I, n eps per sum).
    assert r.energy == pytest.approx(_vibration_energy(sol, q0, qdot0), rel=5 * n * EPS)
    (tip, _), (root, _), ivp = _ivp_maxima(sol, ref, 1.0)
    err = _ivp_error(ivp) + 1e-10                                   # and peak_rtol
    assert r.max_tip_deflection == pytest.approx(tip, rel=err)
    assert r.max_root_moment == pytest.approx(root, rel=err)


@pytest.mark.parametrize("n", [7, 40, 100])
@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_tip_impact_inverse_mass_is_4n_over_rho_l(n, direction):
    # At a = L, phi_i(L)^2 = 4 for every mode, so G = 4 n / (rho L) (M = rho L I) and
    # J = m (1 + e) v / (1 + m G), E = 1/2 J^2 G in closed form. Tolerance 1e-11: the
    # quadrature's M differs from rho L I by < 2e-14 relative (so G by < n * 2e-14) and
    # phi(L) from +-2 by ~1e-13.
    beam = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=0.4)
    sol = rotating_solution(beam, n, 5.0, direction)
    g = 4.0 * n / beam.mass
    m = np.array([1e-3, 0.05, 1.0, 30.0])
    vm = -2.5
    v = (5.0 * (0.4 + 5.0) if direction == "chordwise" else 0.0) - vm
    r = strike_many(sol, 5.0, m, 0.7, vm, peaks=())
    np.testing.assert_allclose(r["impulse"], m * 1.7 * v / (1 + m * g), rtol=1e-11)
    np.testing.assert_allclose(r["particle_velocity"], vm + 1.7 * v / (1 + m * g), rtol=1e-11)
    np.testing.assert_allclose(r["energy"], 0.5 * r["impulse"] ** 2 * g, rtol=1e-11)


# --------------------------------------------------------------------------------------
# Windows: one microsecond, and 1e4 periods of the first mode
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [7, 100])
def test_microsecond_window_against_taylor_series(n):
    sol = rotating_solution(PAPER_BEAM, n, 5.0)
    w = 1e-6
    r = strike(sol, 5.0, 0.1, 1.0, time=1.0, window=w, peak_rtol=1e-12)
    ref = post_impact_state(sol.quad, sol.stiffness, 5.0, 5.0, 0.1, 1.0)
    zero = np.zeros(n)
    # Tip at a = L: every mode moves the tip the same way (c_k p_k = (V^T phi(L))_k^2 >= 0),
    # and Omega_max w <= 0.11 < pi / 2, so |tip| grows on the whole window: its maximum is at
    # the end, = |tip(w)| by the Taylor series in M^-1 K (truncation (0.11)^32 / 32!).
    # To 1e-11: the tip velocity -J G is a sum of n positive terms, and the frequencies
    # (differing by ~1e-10 between eigensolvers at 100 modes) enter only at (Omega w)^2.
    tip_w = taylor_output(sol.quad, sol.stiffness, zero, ref["qdot"], _tip_row(n), w)
    assert r.max_tip_deflection == pytest.approx(abs(tip_w), rel=1e-11)
    assert r.time_of_max == pytest.approx(1.0 + w, abs=4 * EPS)
    # To first order it is the tip velocity times w (relative (Omega w)^2 / 6 ~ 2e-3 at 100).
    assert abs(tip_w) == pytest.approx(r.impulse * 4 * n / PAPER_BEAM.mass * w, rel=3e-3)
    # Root moment: no such monotonicity; its maximum against the Taylor series sampled
    # densely (1e-10: the reference's rounding of the alternating sum over b_i^2 weights).
    root_row = _root_row(sol)

    def root(t):
        return taylor_output(sol.quad, sol.stiffness, zero, ref["qdot"], root_row,
                             np.atleast_1d(t))

    best, _ = dense_max_abs(root, w, 2001)
    assert r.max_root_moment == pytest.approx(best, rel=1e-10)


def test_ten_thousand_periods_flapwise_strike_has_no_drift():
    # A flapwise strike on a moving beam, observed for 1e4 periods of its first mode
    # (9.5e3 s, 3.4e5 periods of the fastest of 5 modes): the kernel's phasor recurrences
    # against direct numpy sin/cos of the reference response (scipy eigendecomposition,
    # linear-solve impact), sampled 16 times per fastest period and Newton-refined.
    sol = rotating_solution(PAPER_BEAM, 5, 5.0, "flapwise")
    n = sol.n
    q0, qdot0 = _random_state(n, seed=4, qdot_scale=0.05)
    window = 1e4 * 2 * np.pi / sol.frequencies[0]
    r = strike(sol, 3.0, 0.05, 0.8, time=0.0, window=window, particle_velocity=-3.0,
               state=np.array([q0, qdot0]), peaks=("tip",))
    ref = post_impact_state(sol.quad, sol.stiffness, 5.0, 3.0, 0.05, 0.8, "flapwise", q0,
                            qdot0, -3.0)
    a, b, freq = output_harmonics(sol.quad, sol.stiffness, ref["q"], ref["qdot"], _tip_row(n))
    best, _ = harmonic_max_abs(a, b, freq, window)
    # The two eigendecompositions' frequencies differ by dOmega_k (~1e-14 relative): over the
    # window the two responses may drift apart by sum_k R_k |dOmega_k| window; on top,
    # 1e-11 of the peak for amplitudes and rounding.
    drift = np.sum(np.hypot(a, b) * np.abs(freq - sol.frequencies)) * window
    tol = drift + harmonic_rounding(a, b, freq, window) + peak_noise(a, b)
    assert r.max_tip_deflection >= best * (1 - RTOL) - tol
    assert abs(harmonic_sum(a, b, freq)(r.time_of_max)[0]) == pytest.approx(
        r.max_tip_deflection, abs=tol)
