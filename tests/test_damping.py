"""Modal damping in the closed-form kernels, against dense evaluation and solve_ivp.

The references build the damping matrix C = M V diag(2 zeta Omega) V^T M from scipy's
eigen-decomposition and integrate M q'' + C q' + K q = 0 (or with the contact spring)
with DOP853; nothing here uses the kernel's phasors.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.kernels.free_response import spectrum
from bladestrike.kernels.peak import peak_abs
from bladestrike.model.modes import mode_shapes
from bounds import EPS, harmonic_rounding, peak_noise
from bounds import PEAK_RTOL as RTOL
from reference import (
    dense_max_abs,
    modal_matrices,
    modal_solution,
    mode_row,
    post_impact_state,
    root_moment_row,
    wall_damping_ratio,
)

#: DOP853's relative tolerance in the solve_ivp references of this file.
IVP_RTOL = 1e-12


def _damped_sum(a, b, freq, zeta):
    sigma = zeta * freq
    wd = freq * np.sqrt(1.0 - zeta**2)

    def f(t):
        t = np.atleast_1d(t)
        return (np.exp(-sigma[:, None] * t) * (a[:, None] * np.cos(wd[:, None] * t)
                                               + b[:, None] * np.sin(wd[:, None] * t))).sum(0)
    return f


@pytest.mark.parametrize("n,duration,zeta", [(1, 3.0, 0.3), (7, 5.0, 0.02), (7, 60.0, 0.001),
                                             (20, 2.0, 0.05), (5, 1.0, 0.9)])
@pytest.mark.parametrize("seed", [0, 1])
def test_damped_peak_against_dense_oversampled_evaluation(n, duration, zeta, seed):
    rng = np.random.default_rng(seed)
    freq = np.sort(3.9 * np.arange(1, n + 1) ** 2 * rng.uniform(0.9, 1.1, n))
    z = np.full(n, zeta) * rng.uniform(0.5, 1.0, n)
    a = rng.normal(size=n) / freq
    b = rng.normal(size=n) / freq
    f = _damped_sum(a, b, freq, z)
    samples = int(duration * freq.max() / (2 * np.pi) * 200) + 1001
    ref, ref_t = dense_max_abs(f, duration, samples)
    peak, tau, _ = peak_abs(a, b, spectrum(freq, z), duration, 1e-9)
    # The certificate (kernels/peak.py) up to the rounding of two evaluations of the sum:
    # the phases as in bounds.harmonic_rounding, the decays exp(-sigma t) as much again
    # (sigma <= Omega).
    slack = 2 * harmonic_rounding(a, b, freq, duration) + peak_noise(a, b)
    assert peak <= ref + slack
    assert peak >= ref / (1 + 1e-9) - slack
    assert abs(abs(f(tau)[0]) - peak) <= slack


def test_zero_damping_is_the_undamped_kernel(paper_solution):
    # zeta = 0 goes through the same code; results must be identical to the bit.
    a = np.linspace(0.5, 5.0, 9)
    r0 = strike_many(paper_solution, a, 0.1, 0.7)
    r1 = strike_many(paper_solution, a, 0.1, 0.7, damping=np.zeros(7))
    for k in ("impulse", "energy", "max_tip_deflection", "time_of_max", "max_root_moment"):
        np.testing.assert_array_equal(r0[k], r1[k])


def _damping_matrix(sol, zeta):
    freq, vectors = modal_solution(sol.quad, sol.stiffness)
    M = sol.quad.M
    return M @ vectors @ np.diag(2.0 * zeta * freq) @ vectors.T @ M


CASES = [
    # beam, n, omega, direction, location, mass, restitution, window, zeta
    (PAPER_BEAM, 7, 5.0, "chordwise", 5.0, 0.1, 1.0, 5.0, 0.02),
    (PAPER_BEAM, 7, 10.0, "chordwise", 2.5, 1.0, 0.3, 3.0, np.linspace(0.01, 0.1, 7)),
    (PAPER_BEAM, 12, 2.0, "flapwise", 4.0, 0.5, 0.0, 2.0, 0.05),
    (Beam(length=1.0, E=2e11, I=1e-9, rho=2.0, hub_radius=0.2), 7, 300.0, "chordwise", 0.9,
     0.01, 0.5, 0.05, 0.005),
]


@pytest.mark.parametrize("case", CASES)
def test_damped_strike_against_solve_ivp(case):
    beam, n, omega, direction, a, m, e, window, zeta = case
    sol = rotating_solution(beam, n, omega, direction)
    zeta = np.broadcast_to(zeta, (n,)).astype(float)
    vm = -3.0 if direction == "flapwise" else 0.0
    r = strike(sol, a, m, e, time=1.0, window=window, particle_velocity=vm, damping=zeta)
    ref = post_impact_state(sol.quad, sol.stiffness, omega, a, m, e, direction,
                            particle_velocity=vm)
    # The reference's (n + 2) solve to kappa (n + 2) eps; the engine's closed form n eps.
    assert r.impulse == pytest.approx(ref["impulse"],
                                      rel=(ref["condition"] * (n + 2) + 8 * n) * EPS)
    M = sol.quad.M
    A = np.linalg.solve(M, sol.stiffness)
    B = np.linalg.solve(M, _damping_matrix(sol, zeta))

    def rhs(t, y):
        return np.concatenate([y[n:], -A @ y[:n] - B @ y[n:]])

    ivp = solve_ivp(rhs, (0.0, window), np.concatenate([ref["q"], ref["qdot"]]),
                    method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    ends = mode_shapes(n, np.array([0.0, 1.0]))
    tip_row = ends[0, :, 1]
    root_row = root_moment_row(modal_matrices(beam, n), omega, direction, a)[0]
    samples = int(window * sol.frequencies.max() / (2 * np.pi) * 100) + 2001
    for value, t_max, row in ((r.max_tip_deflection, r.time_of_max, tip_row),
                              (r.max_root_moment, r.time_of_max_root_moment, root_row)):
        ref_max, ref_t = dense_max_abs(lambda t, row=row: row @ ivp.sol(t)[:n], window, samples)
        # DOP853's global error <= steps * rtol (local errors not amplified by a stable
        # linear system), the engine's maxima certified to RTOL; the time of an isolated
        # maximum within sqrt(2 delta y / |y''|), y'' from the reference's dense output.
        ivp_err = ivp.t.size * IVP_RTOL
        assert value == pytest.approx(ref_max, rel=RTOL + ivp_err)
        h = 1e-3 / sol.frequencies.max()
        lo, hi = max(ref_t - h, 0.0), min(ref_t + h, window)
        if 0.0 < ref_t < window:
            y = [row @ ivp.sol(x)[:n] for x in (lo, ref_t, hi)]
            curvature = abs(y[0] - 2 * y[1] + y[2]) / h**2
            delta = (RTOL + ivp_err) * ref_max
            assert t_max == pytest.approx(1.0 + ref_t, abs=np.sqrt(2 * delta / curvature))
    t = np.linspace(0.0, window, 41)
    np.testing.assert_allclose(r.tip_deflection(1.0 + t), tip_row @ ivp.sol(t)[:n], rtol=0,
                               atol=ivp.t.size * IVP_RTOL * r.max_tip_deflection)


def test_damped_energy_decays_at_the_modal_rates(paper_solution):
    # One mode excited alone: its energy falls as exp(-2 zeta Omega t) exactly.
    zeta = 0.03
    r = strike(paper_solution, 5.0, 0.1, 1.0, time=0.0, damping=zeta)
    sol = paper_solution
    freq = sol.frequencies
    t = np.array([0.0, 0.4, 1.3])
    modal = np.stack([r.eta0, r.etadot0])
    from bladestrike.strikes.free_response import response_series
    for k in range(3):
        coef = np.zeros((2, sol.n))
        coef[0, k] = 1.0
        eta = response_series(sol, modal[None], coef[:1], t, damping=zeta)[0, 0]
        # eta_k(t) = exp(-sigma t) etadot0 / omega_d sin(omega_d t), from rest.
        wd = freq[k] * np.sqrt(1 - zeta**2)
        expect = np.exp(-zeta * freq[k] * t) * r.etadot0[k] / wd * np.sin(wd * t)
        # Two evaluations of one damped mode: phase and decay rounded (eps (omega_d t +
        # sigma t) each), sin, exp and the products a few ulp.
        bound = 2 * EPS * abs(r.etadot0[k] / wd) * (wd * t + zeta * freq[k] * t + 4)
        assert np.all(np.abs(eta - expect) <= bound)


@pytest.mark.parametrize("e,zeta", [(0.8, 0.05), (0.3, 0.2)])
def test_damped_contact_phase_against_solve_ivp(paper_solution, e, zeta):
    # The contact spring and dashpot with a damped beam, integrated directly until the
    # force returns to zero.
    sol = paper_solution
    n = sol.n
    k, m, a = 1e5, 0.2, 5.0
    c = 2 * wall_damping_ratio(e) * np.sqrt(k * m)      # the reference's own dashpot
    r = strike(sol, a, m, e, time=0.0, window=0.5, impact="contact", damping=zeta)
    M = sol.quad.M
    phi = mode_row(n, a / 5.0)
    A = np.linalg.solve(M, sol.stiffness)
    B = np.linalg.solve(M, _damping_matrix(sol, np.full(n, zeta)))
    Mphi = np.linalg.solve(M, phi)
    rigid = 5.0 * a

    def force(y):
        return k * (phi @ y[:n] - y[2 * n]) + c * (phi @ y[n:2 * n] - y[2 * n + 1])

    def rhs(t, y):
        f = force(y)
        return np.concatenate([y[n:2 * n], -A @ y[:n] - B @ y[n:2 * n] - Mphi * f,
                               [y[2 * n + 1], f / m]])

    def end(t, y):
        return force(y) if t > 1e-9 else 1.0
    end.terminal = True
    end.direction = -1
    y0 = np.zeros(2 * n + 2)
    y0[2 * n + 1] = -rigid          # particle at rest: relative velocity -omega a
    ivp = solve_ivp(rhs, (0.0, 0.1), y0, method="DOP853", rtol=1e-12, atol=1e-14,
                    events=end)
    t_end = ivp.t_events[0][0]
    y_end = ivp.y_events[0][0]
    # steps * rtol of DOP853 for the state, hence for the impulse; the end of contact is
    # the event's root: its error in F over |F'| ~ F_max / t_e (a single force pulse).
    ivp_err = ivp.t.size * IVP_RTOL
    assert r.contact_duration == pytest.approx(t_end, rel=4 * ivp_err)
    assert r.impulse == pytest.approx(m * (y_end[2 * n + 1] + rigid), rel=ivp_err)
