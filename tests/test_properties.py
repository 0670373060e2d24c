"""Property-based checks over random valid beams and strikes (hypothesis).

Each example builds a beam, a speed and a strike; the identities are the restitution law
(eq. 10), momentum (eqs. 14-15) and the energy the impulse puts into a beam at rest,
1/2 J^2 G (G = phi(a)^T M^-1 phi(a)), all evaluated from the public API against a direct
numpy linear solve (tests/reference.py does the same with mpmath eigenfunctions).
Two more properties: the free response after impact keeps the strike's energy at random
times over a long window (in modal and in stationary coordinates, to a stated number of
eps), and the modal matrices are exactly symmetric with Rayleigh-Ritz lower bounds.
Examples are derandomized (the same ones every run); to explore further, run with
``--hypothesis-seed=N`` after removing ``derandomize``.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bladestrike import Beam, response_series, rotating_solution, strike_many
from bladestrike.kernels.modes import eval_phi_at
from bladestrike.model.modes import mode_table
from bounds import EPS

beams = st.builds(
    Beam,
    length=st.floats(0.2, 20.0),
    E=st.floats(1e9, 3e11),
    I=st.floats(1e-10, 1e-4),
    rho=st.floats(0.05, 50.0),
    hub_radius=st.floats(0.0, 5.0),
)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(beam=beams, n=st.integers(1, 12), gamma=st.floats(0.0, 20.0),
       direction=st.sampled_from(["chordwise", "flapwise"]), where=st.floats(0.0, 1.0),
       log_mass=st.floats(-6.0, 4.0), e=st.floats(0.0, 1.0), vm=st.floats(-50.0, 50.0),
       seed=st.integers(0, 2**31 - 1))
def test_restitution_momentum_and_energy(beam, n, gamma, direction, where, log_mass, e, vm,
                                         seed):
    omega = gamma / beam.time_scale
    sol = rotating_solution(beam, n, omega, direction)
    a = where * beam.length
    m = 10.0**log_mass
    rng = np.random.default_rng(seed)
    qdot0 = rng.normal(scale=0.1, size=n)
    state = np.array([[np.zeros(n), qdot0]])
    r = strike_many(sol, a, m, e, vm, state=state, modal=True)
    # The identities hold for the eigenfunction values the kernel used at the impact point
    # (eval_phi_at's recurrence, within a few (i + 1) u of mode_shapes' direct evaluation:
    # tests/test_modes.py); these bounds allow round-off of the impact, not of phi.
    phi = np.empty(n)
    eval_phi_at(mode_table(n), where, phi)
    rigid = omega * (beam.hub_radius + a) if direction == "chordwise" else 0.0
    vb = rigid + phi @ qdot0
    qdot = sol.vectors @ r["modal"][0, 1]                      # qdot+ = V etadot0
    j = r["impulse"][0]
    vm_after = r["particle_velocity"][0]
    if vb <= vm:                                               # no approach: no impact
        assert j == 0.0 and vm_after == vm
        return
    # Round-off allowances (derived, as in tests/test_impact.py): qdot+ = V etadot0 returns
    # through the modes, V V^T M = I to ortho = 3 n eps ||V||^2 ||M||; v_b and v_b+ are
    # n-term sums; J = m (1 + e)(v_b - v_m) / (1 + m G) carries the approach speed's error
    # relative to v_b - v_m.
    M = sol.quad.M
    ortho = 3 * n * EPS * np.linalg.norm(sol.vectors, 2) ** 2 * np.linalg.norm(M, 2)
    speeds = abs(rigid) + np.abs(phi) @ np.abs(qdot0)
    rel_j = (2 * n + 4) * EPS * speeds / (vb - vm) + (n + 8) * EPS + ortho
    # eq. 14: M (qdot+ - qdot) = -J phi(a), to round-off of the terms involved
    resid = M @ (qdot - qdot0) + j * phi
    size = np.abs(M) @ (np.abs(qdot) + np.abs(qdot0)) + j * np.abs(phi)
    assert np.all(np.abs(resid) <= (ortho + 4 * n * EPS) * np.max(size))
    # eq. 15: J = m (v_m+ - v_m), v_m+ = v_m + J / m: two roundings
    assert abs(j - m * (vm_after - vm)) <= 4 * EPS * m * (abs(vm) + abs(vm_after))
    # eq. 10: v_m+ - v_b+ = e (v_b - v_m), v_b+ = rigid + phi . qdot+
    vb_after = rigid + phi @ qdot
    every = speeds + np.abs(phi) @ np.abs(qdot) + abs(vm) + abs(vm_after)
    bound = (8 * n * EPS + ortho) * every + rel_j * j / m
    assert abs((vm_after - vb_after) - e * (vb - vm)) <= bound
    # Energy of the beam (at rest before the strike, q = 0): the kinetic energy gained
    # 1/2 (qdot+^T M qdot+ - qdot^T M qdot) equals J (1/2 J G - phi . qdot); both sides
    # are differences of terms whose size bounds their rounding.
    g = phi @ np.linalg.solve(M, phi)
    gained = 0.5 * (qdot @ M @ qdot - qdot0 @ M @ qdot0)
    expected = j * (0.5 * j * g - phi @ qdot0)
    terms = qdot @ M @ qdot + qdot0 @ M @ qdot0 + j * (j * g + np.abs(phi) @ np.abs(qdot0))
    assert abs(gained - expected) <= (8 * n * EPS + 2 * ortho + 2 * rel_j) * terms
    # The modal energy 1/2 |etadot|^2 against 1/2 qdot+^T M qdot+, qdot+ = V etadot.
    assert abs(r["energy"][0] - 0.5 * qdot @ M @ qdot) <= (ortho + 4 * n * EPS) * r["energy"][0]


@settings(max_examples=40, deadline=None, derandomize=True)
@given(beam=beams, n=st.integers(1, 16), gamma=st.floats(0.0, 20.0),
       direction=st.sampled_from(["chordwise", "flapwise"]), where=st.floats(0.0, 1.0),
       log_mass=st.floats(-6.0, 4.0), e=st.floats(0.0, 1.0), vm=st.floats(-50.0, 50.0),
       seed=st.integers(0, 2**31 - 1))
def test_free_response_conserves_the_strike_energy(beam, n, gamma, direction, where, log_mass,
                                                    e, vm, seed):
    # After impact the beam is free: E(t) = 1/2 qdot^T M qdot + 1/2 q^T K(omega) q must stay
    # the strike's ``energy`` at every time. q(t) = V eta(t) from the response series with
    # coefficients V; qdot(t) from the same series started from (etadot0, -Omega^2 eta0),
    # since d/dt [eta0 cos + etadot0 / Omega sin] = etadot0 cos + (-Omega^2 eta0) / Omega sin.
    omega = gamma / beam.time_scale
    sol = rotating_solution(beam, n, omega, direction)
    rng = np.random.default_rng(seed)
    q0 = rng.normal(scale=1e-3, size=n)
    qdot0 = rng.normal(scale=0.1, size=n)
    r = strike_many(sol, where * beam.length, 10.0**log_mass, e, vm,
                    state=np.array([[q0, qdot0]]), modal=True, peaks=())
    modal = r["modal"]
    eta0, etadot0 = modal[0]
    w = sol.frequencies
    # Random times over 1e3 periods of the fundamental (phases Omega_k t up to ~1e6 rad).
    tau = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 1e3 * 2 * np.pi / w[0], 24))])
    q = response_series(sol, modal, sol.vectors, tau)[0]                      # (n, times)
    qdot = response_series(sol, np.stack([etadot0, -w**2 * eta0])[None], sol.vectors, tau)[0]
    M, K = sol.quad.M, sol.stiffness
    energy = 0.5 * np.einsum("it,ij,jt->t", qdot, M, qdot) + 0.5 * np.einsum("it,ij,jt->t", q,
                                                                               K, q)
    eps = np.finfo(float).eps
    # In modal coordinates (coefficients I) each mode's energy is kept by cos^2 + sin^2 = 1,
    # both series using the same rounded phase Omega_k t: a few eps per mode, plus n eps for
    # the sum of n positive terms. Allowed (8 + n) eps E (measured: < 3 eps E).
    eta = response_series(sol, modal, np.eye(n), tau)[0]
    etadot = response_series(sol, np.stack([etadot0, -w**2 * eta0])[None], np.eye(n), tau)[0]
    modal_energy = 0.5 * (etadot**2 + (w[:, None] * eta) ** 2).sum(0)
    assert np.all(np.abs(modal_energy - r["energy"][0]) <= (8 + n) * eps * r["energy"][0])
    # In the stationary coordinates the sum over modes goes through V^T K V = Omega^2 and
    # V^T M V = I, which hold to round-off of two kinds: ~n eps of |V|^T |K| |V| for the
    # products, and ~eps lambda_max = eps Omega_n^2 for the eigenvalues themselves (eigh is
    # backward stable, not relatively accurate: the strike's energy uses these Omega_k^2).
    # With amplitudes R_k = hypot(eta0_k, etadot0_k / Omega_k) >= |eta_k(t)|, u = |V| R and
    # udot = |V| Omega R, the budget
    #     B = 1/2 (udot^T |M| udot + u^T |K| u) + 1/2 Omega_n^2 |R|^2
    # bounds every term. Allowed: 8 n eps B (measured: < 1.2 n eps B over 400 random cases;
    # without the eigenvalue term the error reaches 58 n eps of the first part).
    amp = np.hypot(eta0, etadot0 / w)
    u = np.abs(sol.vectors) @ amp
    udot = np.abs(sol.vectors) @ (w * amp)
    budget = 0.5 * (udot @ np.abs(M) @ udot + u @ np.abs(K) @ u) + 0.5 * w[-1] ** 2 * amp @ amp
    assert np.all(np.abs(energy - r["energy"][0]) <= 8 * n * eps * budget)


# n: any count up to 64, and a few large ones up to MAX_MODES = 200 (each new n costs a
# quadrature of 80 n points; under CPU contention threaded BLAS makes the large ones slow).
@settings(max_examples=16, deadline=None, derandomize=True)
@given(beam=beams, n=st.one_of(st.integers(1, 64), st.sampled_from([100, 150, 200])))
def test_quadrature_matrices_symmetric_and_bounded_below(beam, n):
    # M = rho L int phi phi, KB = EI / L^3 int phi'' phi'', KG1 = rho int (1 - xi) phi' phi',
    # KG2 = rho L int (1 - xi^2) / 2 phi' phi': Gram matrices, symmetrised exactly in the
    # dimensionless integrals and scaled by one positive number each, so exactly symmetric.
    from bladestrike.model.quadrature import dimensionless_integrals, quadratures

    q = quadratures(beam, n)
    for mat in (q.M, q.KB, q.KG1, q.KG2, *dimensionless_integrals(n)):
        assert mat.shape == (n, n)
        assert np.array_equal(mat, mat.T)
    # Rayleigh-Ritz bounds (u(0) = 0 for every phi): the generalized eigenvalues of
    # (kg2, m) lie above the string's lowest, 1 (Legendre P1: ((1 - xi^2) u')' + 2 u = 0), and
    # those of (kg1, m) above j_{0,1}^2 / 4 = 1.4458 (u = J0(2 sqrt(lambda (1 - xi))));
    # those of (kb, m) are b_i^4 > 12.36. Tolerance: eigh's ~eps lambda_max (bounded by the
    # largest row sum, m being within 1e-13 of I), times 16 n.
    from scipy.linalg import eigh

    m, kb, kg1, kg2 = dimensionless_integrals(n)
    eps = np.finfo(float).eps
    j01 = 2.404825557695773
    for mat, floor in ((kg2, 1.0), (kg1, j01**2 / 4), (kb, 1.8751040687119611**4)):
        lowest = eigh(mat, m, eigvals_only=True, subset_by_index=[0, 0])[0]
        assert lowest >= floor * (1 - 1e-12) - 16 * n * eps * np.abs(mat).sum(1).max()
