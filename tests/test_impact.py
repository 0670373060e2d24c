"""The restitution impact (paper eqs. 10-18) against a direct linear solve and closed-form
limits."""

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.model.modes import mode_shapes
from bounds import EPS
from reference import mode_row, post_impact_state


def _after(sol, location, r):
    # Post-impact modal velocity qdot+ = V etadot0 and impact-point velocity after impact.
    qdot = sol.vectors @ r["modal"][0, 1]
    phi = mode_shapes(sol.n, np.array([location / sol.beam.length]))[0, :, 0]
    rigid = sol.omega * (sol.beam.hub_radius + location) if sol.direction == "chordwise" else 0.0
    return qdot, rigid + phi @ qdot


@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
@pytest.mark.parametrize("location,mass,e,vm", [(5.0, 0.1, 1.0, 0.0), (3.3, 2.0, 0.3, -4.0),
                                                (0.7, 0.01, 0.0, 1.5), (4.2, 40.0, 0.8, -20.0)])
def test_restitution_with_moving_beam_and_particle(direction, location, mass, e, vm, rng):
    beam = Beam(length=5.0, E=7e10, I=1.333e-8, rho=1.2, hub_radius=0.8)
    sol = rotating_solution(beam, 9, 6.0, direction)
    q0 = rng.normal(scale=1e-2, size=9)
    qdot0 = rng.normal(scale=0.5, size=9)
    r = strike_many(sol, location, mass, e, vm, state=np.array([[q0, qdot0]]), modal=True)
    ref = post_impact_state(sol.quad, sol.stiffness, sol.omega, location, mass, e, direction,
                            q0, qdot0, vm)
    n = sol.n
    vb = ref["beam_velocity"]
    phi = ref["phi"]
    rigid = vb - phi @ qdot0
    # v_b = omega (r + a) + phi . qdot: n-term sums on both sides, and the engine's phi
    # (stable form) within a few eps of the mpmath one.
    scale_v = abs(rigid) + np.abs(phi) @ np.abs(qdot0)
    assert r["beam_velocity"][0] == pytest.approx(vb, abs=(2 * n + 4) * EPS * scale_v)
    if vb <= vm:
        assert r["impulse"][0] == 0.0
        return
    # J = m (1 + e) (v_b - v_m) / (1 + m G): the approach speed carries the error above
    # (relative to v_b - v_m), G n eps, a few roundings more; the reference's (n + 2)
    # system is solved to kappa (n + 2) eps of its solution's norm.
    x = np.concatenate([ref["qdot"], [ref["particle_velocity"], ref["impulse"]]])
    solve = ref["condition"] * (n + 2) * EPS * np.linalg.norm(x)
    rel_j = ((2 * n + 4) * EPS * scale_v + EPS * abs(vm)) / (vb - vm) + (n + 8) * EPS
    J = ref["impulse"]
    assert r["impulse"][0] == pytest.approx(J, abs=rel_j * J + solve)
    assert r["particle_velocity"][0] == pytest.approx(
        ref["particle_velocity"], abs=rel_j * J / mass + solve + EPS *
        abs(ref["particle_velocity"]))
    qdot, vb_after = _after(sol, location, r)
    # qdot+ = qdot - J M^-1 phi, formed in the modes: V V^T M = I to 3 n eps ||V||^2 ||M||.
    M = sol.quad.M
    ortho = 3 * n * EPS * np.linalg.norm(sol.vectors, 2) ** 2 * np.linalg.norm(M, 2)
    kick = J * np.linalg.norm(np.linalg.solve(M, phi))
    np.testing.assert_allclose(qdot, ref["qdot"], rtol=0,
                               atol=ortho * (np.linalg.norm(qdot0) + kick) + rel_j * kick + solve)
    np.testing.assert_allclose(sol.vectors @ r["modal"][0, 0], q0, rtol=0,
                               atol=ortho * np.linalg.norm(q0))
    # eq. 10: e = (v_m+ - v_b+) / (v_b - v_m), v_b+ = rigid + phi . qdot+ (n-term sum).
    num = (abs(r["particle_velocity"][0]) + abs(rigid) + np.abs(phi) @ np.abs(qdot)) * 4 * n * EPS
    assert (r["particle_velocity"][0] - vb_after) / (vb - vm) == pytest.approx(
        e, abs=num / (vb - vm) + rel_j)
    # eq. 15: J = m (v_m+ - v_m), v_m+ = v_m + J / m: two roundings of size |v_m| + |J / m|.
    assert r["impulse"][0] == pytest.approx(
        mass * (r["particle_velocity"][0] - vm), abs=4 * EPS * mass * (abs(vm) + J / mass))
    # eq. 14: M (qdot+ - qdot) = -J phi(a), to the orthonormality of the modes.
    np.testing.assert_allclose(M @ (qdot - qdot0), -r["impulse"][0] * phi, rtol=0,
                               atol=np.linalg.norm(M, 2) * ortho * (np.linalg.norm(qdot0) + kick)
                               + (4 + n) * EPS * J * np.abs(phi).max())


@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("location", [0.5, 2.5, 5.0])
def test_mass_limits_eqs_17_18(e, location):
    sol = rotating_solution(PAPER_BEAM, 7, 5.0)
    v = 5.0 * location
    phi = mode_row(7, location / 5.0)                   # mpmath textbook modes
    g = phi @ phi / PAPER_BEAM.mass                     # sum phi_i(a)^2 / (rho L)
    tiny = strike_many(sol, location, 1e-12, e)
    huge = strike_many(sol, location, 1e12, e)
    # v_m+ = (1 + e) v / (1 + m G) exactly, so the limits hold to m G (m -> 0) and to
    # 1 / (m G) (m -> inf), plus the rounding of G (8 n eps).
    rnd = 8 * 7 * EPS
    # eq. 17: m -> 0: v_m+ = (1 + e) omega (r + a); m -> inf: v_m+ = 0
    assert tiny["particle_velocity"][0] == pytest.approx((1 + e) * v, rel=1e-12 * g + rnd)
    assert abs(huge["particle_velocity"][0]) <= (1 + e) * v / (1e12 * g) * (1 + rnd)
    # eq. 18: m -> 0: J = 0 (J / m -> (1 + e) v); m -> inf: J = rho L omega (r + a) (1 + e) / sum
    # phi^2
    assert tiny["impulse"][0] / 1e-12 == pytest.approx((1 + e) * v, rel=1e-12 * g + rnd)
    assert huge["impulse"][0] == pytest.approx((1 + e) * v / g, rel=1 / (1e12 * g) + rnd)


def test_seven_mode_tip_inverse_mass_is_28_over_rho_l():
    # docs/impact-models.md: at the tip phi_i(L)^2 = 4, so with 7 modes G = 28 / (rho L).
    sol = rotating_solution(PAPER_BEAM, 7, 5.0)
    r = strike_many(sol, 5.0, 1e12, 1.0)
    g = 28 / PAPER_BEAM.mass
    # J = (1 + e) v / (G + 1 / m): 1 / (m G) from the limit, 8 n eps of rounding in G.
    assert r["impulse"][0] == pytest.approx(2 * 25.0 / g, rel=1 / (1e12 * g) + 8 * 7 * EPS)


def test_e_zero_particle_moves_with_the_point():
    sol = rotating_solution(PAPER_BEAM, 7, 5.0)
    r = strike_many(sol, 4.0, 0.3, 0.0, modal=True)
    qdot, vb_after = _after(sol, 4.0, r)
    # v_b+ re-formed here from V etadot and phi: n-term sums of size |rigid| + |phi| |qdot|.
    phi = mode_shapes(7, np.array([0.8]))[0, :, 0]
    scale = 5.0 * 4.0 + np.abs(phi) @ np.abs(qdot)
    assert r["particle_velocity"][0] == pytest.approx(vb_after, abs=8 * 7 * EPS * scale)


def test_no_approach_no_impact():
    sol = rotating_solution(PAPER_BEAM, 7, 0.0)
    r = strike(sol, 4.0, 0.3, 1.0)
    assert r.impulse == 0.0 and r.max_tip_deflection == 0.0 and r.energy == 0.0
    moving_away = strike_many(rotating_solution(PAPER_BEAM, 7, 5.0), 4.0, 0.3, 1.0, 30.0)
    assert moving_away["impulse"][0] == 0.0
    assert moving_away["particle_velocity"][0] == 30.0


def test_root_impact_gives_no_response():
    # a = 0 and r = 0: the point does not move, nothing happens and nothing is NaN.
    r = strike(rotating_solution(PAPER_BEAM, 20, 5.0), 0.0, 0.1, 1.0)
    values = [r.impulse, r.particle_velocity, r.energy, r.max_tip_deflection, r.max_root_moment,
              r.time_of_max]
    assert np.all(np.isfinite(values))
    assert r.impulse == 0.0 and r.energy == 0.0 and r.max_tip_deflection == 0.0
    # a = 0 with r > 0: phi(0) = 0, the root point is rigid (G = 0), the particle bounces off
    # it as off an infinite mass, v_m+ = (1 + e) omega r, and the beam is not excited.
    beam = Beam(hub_radius=0.5)
    r = strike(rotating_solution(beam, 20, 5.0), 0.0, 0.1, 1.0)
    # G = 0 exactly (phi(0) = 0): a few roundings of (1 + e) omega r.
    assert r.particle_velocity == pytest.approx(2 * 5.0 * 0.5, rel=4 * EPS)
    assert r.impulse == pytest.approx(0.1 * 2 * 2.5, rel=4 * EPS)
    assert r.max_tip_deflection == 0.0 and r.energy == 0.0
