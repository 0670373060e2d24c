"""The contact-spring impact model against direct integration, closed forms and limits.

References (tests/reference.py): ``contact_strike``, scipy solve_ivp (DOP853, rtol 1e-12,
an event on the contact force) of the (n+1)-degree-of-freedom contact equations in the Ritz
coordinates with the reference's own M, K(omega), textbook phi(a) and dashpot
(``wall_damping_ratio``), continued by DOP853 on the free equations; ``wall_restitution``,
the damped oscillator's force-zero condition solved by brentq on its closed form in mpmath;
the restitution model as the contact stiffness grows without bound.
"""

import math

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.kernels.contact import contact_damping_ratio, kelvin_voigt_restitution
from bladestrike.model.impact import ImpactModel
from bladestrike.model.modes import mode_shapes
from bounds import EPS
from bounds import PEAK_RTOL as RTOL
from reference import (
    contact_strike,
    modal_matrices,
    mode_row,
    wall_damping_ratio,
    wall_restitution,
)

#: DOP853's relative tolerance in reference.contact_strike.
IVP_RTOL = 1e-12


def _restitution_error(e):
    # The engine's e = exp(-g), g = |ln e| formed with a few roundings (a relative 4 eps of
    # g), then exp (1 ulp); the mpmath reference is exact to 1/2 ulp: eps (4 g + 2).
    return EPS * (4 * abs(math.log(e)) + 2)


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.3, 1 / math.sqrt(2), 0.95, 1.0, 1.5, 16.0])
def test_rigid_wall_restitution_against_the_oscillator(zeta):
    if zeta == 0.0:
        assert kelvin_voigt_restitution(0.0) == 1.0
        return
    e = wall_restitution(zeta)
    assert kelvin_voigt_restitution(zeta) == pytest.approx(e, rel=_restitution_error(e))


def _log_slope(e):
    # |d ln e / d ln zeta| at the reference's zeta(e), by a central difference (a scale for
    # the bounds, not a tested value).
    z = wall_damping_ratio(e)
    up, down = wall_restitution(z * (1 + 1e-6)), wall_restitution(z * (1 - 1e-6))
    return abs(math.log(up / down)) / 2e-6


@pytest.mark.parametrize("e", [1e-3, 0.01, math.exp(-2), 0.5, 0.9, 0.999999, 1.0])
def test_damping_ratio_inverts_the_restitution(e):
    if e == 1.0:
        assert contact_damping_ratio(1.0) == 0.0
        return
    # The engine bisects ln(zeta) to 1e-15: e moves by slope * 1e-15 relative, plus the
    # rounding of e(zeta).
    got = kelvin_voigt_restitution(contact_damping_ratio(e))
    assert got == pytest.approx(e, rel=_log_slope(e) * 1e-15 + _restitution_error(e))


@pytest.mark.parametrize("e", [1e-3, 0.01, math.exp(-2), 0.5, 0.9, 0.999999])
def test_damping_ratio_against_the_wall_reference(e):
    # The engine's map against the reference's brentq on the mpmath oscillator (both
    # solve ln(zeta) to ~1e-15): the rounding of e(zeta) becomes an error in zeta of
    # d ln zeta = d ln e / slope, which is large where e -> 1 (zeta -> 0).
    rel = 2 * _restitution_error(e) / _log_slope(e) + 3e-15
    assert contact_damping_ratio(e) == pytest.approx(wall_damping_ratio(e), rel=rel)


def _contact_reference(sol, location, mass, e, k, window, particle_velocity=0.0, q0=None,
                       qdot0=None):
    return contact_strike(sol.beam, sol.n, sol.omega, sol.direction, location, mass, e, k,
                          window, particle_velocity, q0, qdot0)


CASES = [
    # (direction, n, hub, location, mass, e, k, particle velocity, moving beam)
    ("chordwise", 7, 0.0, 5.0, 0.1, 1.0, 1e5, 0.0, False),
    ("chordwise", 7, 0.5, 3.1, 0.4, 0.5, 1e5, 0.0, True),
    ("chordwise", 12, 0.0, 4.0, 0.05, 0.05, 3e4, 1.0, False),
    ("flapwise", 7, 0.0, 4.5, 0.2, 0.8, 1e6, -6.0, True),
]


@pytest.mark.parametrize("case", CASES)
def test_contact_strike_against_solve_ivp(case):
    direction, n, hub, location, mass, e, k, vm, moving = case
    sol = rotating_solution(Beam(hub_radius=hub), n, 5.0, direction)
    q0 = qdot0 = None
    state = None
    if moving:
        rng = np.random.default_rng(1)
        q0 = rng.normal(scale=1e-3, size=n) / np.arange(1, n + 1) ** 2
        qdot0 = rng.normal(scale=5e-2, size=n) / np.arange(1, n + 1)
        state = np.array([q0, qdot0])
    window = 1.5
    r = strike(sol, location, mass, e, time=0.0, window=window, particle_velocity=vm,
               state=state, impact=ImpactModel("contact", contact_stiffness=k), peak_rtol=1e-10)
    ref = _contact_reference(sol, location, mass, e, k, window, vm, q0, qdot0)
    # DOP853 holds each step's local error below rtol |y|, and this linear system (energy
    # conserving or dissipating) does not amplify it: the global error is at most
    # steps * rtol relative (ivp_err). The end of contact is solve_ivp's root of F on the
    # dense output: t_e moves by dF / |F'(t_e)|, with dF <= ivp_err max|F|.
    ivp_err = ref["steps"] * IVP_RTOL
    ph1 = ref["phase1"]
    te = ref["duration"]
    tt = np.linspace(1e-12, te, 2001)
    force = np.array([ref["force"](y) for y in ph1.sol(tt).T])
    slope = abs(ref["force"](ph1.sol(te)) - ref["force"](ph1.sol(te * (1 - 1e-6)))) / (te * 1e-6)
    assert r.contact_duration == pytest.approx(te, abs=ivp_err * np.abs(force).max() / slope)
    assert r.impulse == pytest.approx(ref["impulse"], rel=ivp_err)
    assert r.energy == pytest.approx(ref["energy"], rel=2 * ivp_err)     # quadratic
    assert r.particle_velocity == pytest.approx(vm + ref["impulse"] / mass,
                                                abs=ivp_err * abs(ref["impulse"] / mass))
    # Maxima against 40,000 samples per phase refined by a bounded optimiser on DOP853's
    # dense output: the reference's error ivp_err and the engine's peak_rtol.
    (tip, _), (root, _) = ref["maxima"]
    assert r.max_tip_deflection == pytest.approx(tip, rel=ivp_err + 1e-10)
    assert r.max_root_moment == pytest.approx(root, rel=ivp_err + 1e-10)
    # Histories during the contact and after it.
    t = np.linspace(0.0, te, 7)[1:-1]
    np.testing.assert_allclose(r.tip_deflection(t), ref["coef"][0] @ ph1.sol(t)[:n],
                               rtol=0, atol=ivp_err * tip)


def test_rigid_limit_is_the_restitution_model_with_the_two_body_restitution():
    # As k_c grows the contact outlasts no beam period, so the beam acts at the point as a
    # free mass 1/G: the relative motion is a damped oscillator of reduced mass
    # mu = 1 / (1/m + G), with damping ratio zeta sqrt(1 + m G), whose rigid-wall
    # restitution e_eff gives the restitution model's impulse with e = e_eff.
    sol = rotating_solution(PAPER_BEAM, 5, 5.0)
    location, mass, e = 4.2, 0.3, 0.6
    # G = phi^T M^-1 phi and the wall restitution from the references.
    phi = mode_row(5, location / 5.0)
    g = float(phi @ np.linalg.solve(modal_matrices(PAPER_BEAM, 5).M, phi))
    e_eff = wall_restitution(wall_damping_ratio(e) * math.sqrt(1 + mass * g))
    rigid = strike(sol, location, mass, e_eff, time=0.0)
    gaps, bounds = [], []
    for k in (1e6, 1e8, 1e10):
        r = strike(sol, location, mass, e, time=0.0,
                   impact=ImpactModel("contact", contact_stiffness=k))
        gaps.append(abs(r.impulse / rigid.impulse - 1))
        assert r.contact_duration < 10 * math.pi * math.sqrt(mass / k)
        # The beam moves during the contact by O(Omega t_c) of its modes' phase, so the
        # impulse departs from the rigid limit by O((Omega_max t_c)^2) (measured 6.8e-4,
        # 6.8e-6, 6.8e-8 against bounds 9.4e-2, 9.4e-4, 9.4e-6).
        bounds.append((sol.frequencies[-1] * r.contact_duration) ** 2)
        assert gaps[-1] <= bounds[-1]
    # ... and it falls like 1/k_c: 100x in k_c, 100x in the gap (>= 50x asserted, for the
    # next order of the expansion).
    assert gaps[1] < 0.02 * gaps[0] and gaps[2] < 0.02 * gaps[1]
    r = strike(sol, location, mass, e, time=0.0,
               impact=ImpactModel("contact", contact_stiffness=1e10))
    # Two certified peaks (RTOL each) and the same O((Omega_max t_c)^2) departure.
    assert r.max_tip_deflection == pytest.approx(rigid.max_tip_deflection,
                                                 rel=2 * RTOL + bounds[2])


def test_elastic_contact_conserves_energy_relative_to_the_rigid_point():
    # e = 1: no dashpot; at the end of contact the spring is unloaded (F = 0 = k delta), so
    # the particle's kinetic energy relative to the rigid point motion before contact is
    # the beam's vibration energy plus the particle's relative kinetic energy after.
    sol = rotating_solution(PAPER_BEAM, 10, 5.0)
    r = strike(sol, 3.7, 0.2, 1.0, impact=ImpactModel("contact", contact_stiffness=2e5))
    v0 = 0.0 - 5.0 * 3.7
    v1 = r.particle_velocity - 5.0 * 3.7
    # The contact phase is z(t) = Re W exp(s t) W^-1 z(0) with the eigenvectors W of its
    # 2N x 2N state matrix (N = n + 1): rounding of kappa(W) 2N eps. kappa(W) of the same
    # matrix, built here from the frequencies and p = V^T phi(a) (2.7e3).
    n, N, k, m = 10, 11, 2e5, 0.2
    p = mode_shapes(n, np.array([3.7 / 5.0]))[0][:, 0] @ sol.vectors
    A = np.zeros((2 * N, 2 * N))
    A[:N, N:] = np.eye(N)
    A[N:N + n, :n] = -np.diag(sol.frequencies**2) - k * np.outer(p, p)
    A[N:N + n, n] = k * p
    A[N + n, :n] = k * p / m
    A[N + n, n] = -k / m
    kappa = np.linalg.cond(np.linalg.eig(A)[1])
    assert 0.5 * m * v0**2 == pytest.approx(0.5 * m * v1**2 + r.energy,
                                            rel=kappa * 2 * N * EPS)


def test_contact_model_converges_in_modes():
    # The paper's case (omega = 5 rad/s, a = 5 m, m = 0.1 kg, e = 1) at the default
    # k_c = 1e5 N/m: 40 and 80 modes agree to 1e-3, the convergence the documentation
    # claims (docs/impact-models.md; measured 2.9e-4, 2.7e-4, 2.7e-4), where
    # the restitution model's impulse falls by 42 % between the same mode counts. With a
    # dashpot (e = 0.5) the force jumps to c v at first touch: impulse and tip still agree
    # to 1e-3 (measured 6.4e-4), the root moment, which weighs the high modes that the step
    # excites, only to 1e-2 (measured 8.2e-3).
    sols = {n: rotating_solution(PAPER_BEAM, n, 5.0) for n in (40, 80)}
    for e, root_tol in ((1.0, 1e-3), (0.5, 1e-2)):
        r40, r80 = (strike_many(sols[n], 5.0, 0.1, e, impact="contact") for n in (40, 80))
        for key, tol in (("impulse", 1e-3), ("max_tip_deflection", 1e-3),
                         ("max_root_moment", root_tol)):
            assert r80[key][0] == pytest.approx(r40[key][0], rel=tol)


def test_no_approach_no_contact_and_refusals():
    sol = rotating_solution(PAPER_BEAM, 7, 5.0, "flapwise")
    r = strike_many(sol, 5.0, 0.1, 0.5, 1.0, impact="contact")   # particle moving away
    assert r["impulse"][0] == 0.0 and r["contact_duration"][0] == 0.0
    with pytest.raises(ValueError, match=r"restitution must be in \[0.001, 1\]"):
        strike_many(sol, 5.0, 0.1, 0.0, impact="contact")
    with pytest.raises(ValueError, match=r"contact_stiffness must be > 0 \[N/m\]"):
        ImpactModel("contact", contact_stiffness=-1.0)
    with pytest.raises(ValueError, match="impact must be one of restitution, contact, pulse"):
        strike_many(sol, 5.0, 0.1, 0.5, impact="spring")


CONTACT_SCENE = """
[model]
modes = 5
impact = "contact"
contact_stiffness = 2e5
[rotor]
omega = 5.0
[window]
duration = 0.5
[strikes]
count = 40
seed = 9
time = 0.0
location = {{ dist = "uniform", low = 1.0, high = 5.0 }}
mass = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = {restitution}
[outputs]
columns = ["impulse", "contact_duration", "max_tip_deflection"]
"""


def test_contact_campaign_rows_equal_single_strikes(tmp_path):
    from bladestrike.campaign import read_campaign, run_campaign
    from bladestrike.scene.parsing import parse_scene

    scene = parse_scene(CONTACT_SCENE.format(
        restitution='{ dist = "uniform", low = 0.2, high = 1.0 }'))
    run_campaign(scene, tmp_path / "c")
    df = read_campaign(tmp_path / "c")
    sol = rotating_solution(Beam(), 5, 5.0)
    for row in df.itertuples():
        r = strike(sol, row.location, row.mass, row.restitution, time=0.0, window=0.5,
                   impact=ImpactModel("contact", contact_stiffness=2e5))
        assert row.impulse == r.impulse and row.contact_duration == r.contact_duration
        assert row.max_tip_deflection == r.max_tip_deflection
    assert (df["contact_duration"] > 0).all()
    with pytest.raises(ValueError, match=r"\[strikes\]\.restitution"):
        parse_scene(CONTACT_SCENE.format(
            restitution='{ dist = "uniform", low = 0.0, high = 1.0 }'))
