"""The contact-spring impact model against direct integration, closed forms and limits.

References: scipy solve_ivp (DOP853, rtol 1e-12, an event on the contact force) on the
(n+1)-degree-of-freedom contact equations written out in the rotating modes, continued by
DOP853 on the free equations; the damped oscillator's force-zero condition solved by
brentq; the restitution model as the contact stiffness grows without bound.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from reference import dense_max_abs
from scipy.optimize import brentq

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.kernels.contact import contact_damping_ratio, kelvin_voigt_restitution
from bladestrike.impact_model import ImpactModel
from bladestrike.modes import mode_shapes


def _oscillator_restitution(zeta):
    # m = k = 1: x'' + 2 zeta x' + x = 0 from x = 0, x' = 1, until x + 2 zeta x' = 0.
    def x_xd(t):
        if zeta < 1:
            w = math.sqrt(1 - zeta**2)
            x = math.exp(-zeta * t) * math.sin(w * t) / w
            xd = math.exp(-zeta * t) * (math.cos(w * t) - zeta / w * math.sin(w * t))
        elif zeta == 1:
            x = t * math.exp(-t)
            xd = (1 - t) * math.exp(-t)
        else:
            W = math.sqrt(zeta**2 - 1)
            x = (math.exp((-zeta + W) * t) - math.exp((-zeta - W) * t)) / (2 * W)
            xd = ((-zeta + W) * math.exp((-zeta + W) * t)
                  + (zeta + W) * math.exp((-zeta - W) * t)) / (2 * W)
        return x, xd

    def force(t):
        x, xd = x_xd(t)
        return x + 2 * zeta * xd

    # The force is positive from 0+ until its first zero; bracket it by stepping.
    t, dt = 1e-9, 1e-3
    while force(t + dt) > 0:
        t += dt
    te = brentq(force, t, t + dt, xtol=1e-15, rtol=1e-15)
    return -x_xd(te)[1]


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.3, 1 / math.sqrt(2), 0.95, 1.0, 1.5, 16.0])
def test_rigid_wall_restitution_against_the_oscillator(zeta):
    if zeta == 0.0:
        assert kelvin_voigt_restitution(0.0) == 1.0
        return
    assert kelvin_voigt_restitution(zeta) == pytest.approx(_oscillator_restitution(zeta),
                                                           rel=1e-10)


@pytest.mark.parametrize("e", [1e-3, 0.01, math.exp(-2), 0.5, 0.9, 0.999999, 1.0])
def test_damping_ratio_inverts_the_restitution(e):
    assert kelvin_voigt_restitution(contact_damping_ratio(e)) == pytest.approx(e, rel=1e-12)


def _contact_reference(sol, location, mass, e, k, window, particle_velocity=0.0, q0=None,
                       qdot0=None):
    """solve_ivp of the contact phase and the free phase after it, in rotating modes."""
    n = sol.n
    beam = sol.beam
    p = mode_shapes(n, np.array([location / beam.length]))[0][:, 0] @ sol.vectors
    W = sol.frequencies
    c = 2 * contact_damping_ratio(e) * math.sqrt(k * mass)
    eta0 = np.zeros(n) if q0 is None else sol.vectors.T @ sol.quad.M @ q0
    etad0 = np.zeros(n) if qdot0 is None else sol.vectors.T @ sol.quad.M @ qdot0
    rigid = sol.omega * (beam.hub_radius + location) if sol.direction == "chordwise" else 0.0

    def force(y):
        return k * (p @ y[:n] - y[n]) + c * (p @ y[n + 1:2 * n + 1] - y[2 * n + 1])

    def rhs(_, y):
        f = force(y)
        return np.concatenate([y[n + 1:], -W**2 * y[:n] - p * f, [f / mass]])

    def end(_, y):
        return force(y)
    end.terminal, end.direction = True, -1
    y0 = np.concatenate([eta0, [p @ eta0], etad0, [particle_velocity - rigid]])
    first = solve_ivp(rhs, (0.0, 1e-12), y0, method="DOP853", rtol=1e-13, atol=1e-16)
    ph1 = solve_ivp(rhs, (1e-12, window), first.y[:, -1], method="DOP853", rtol=1e-12,
                    atol=1e-15, events=end, dense_output=True)
    te = ph1.t_events[0][0]
    ye = ph1.y_events[0][0]
    ph2 = solve_ivp(lambda _, y: np.concatenate([y[n:], -W**2 * y[:n]]), (te, window),
                    np.concatenate([ye[:n], ye[n + 1:2 * n + 1]]), method="DOP853",
                    rtol=1e-12, atol=1e-15, dense_output=True)
    coef = np.vstack([sol.tip_coefficients, sol.root_moment_coefficients])
    maxima = []
    for row in coef:
        best, tbest = 0.0, 0.0
        for seg, lo, hi in ((ph1, 1e-12, te), (ph2, te, window)):
            value, at = dense_max_abs(lambda t, seg=seg, lo=lo, row=row:
                                      row @ seg.sol(lo + np.atleast_1d(t))[:n], hi - lo, 40001)
            if value > best:
                best, tbest = value, lo + at
        maxima.append((best, tbest))
    return {"duration": te, "impulse": mass * (ye[2 * n + 1] - y0[2 * n + 1]),
            "eta": ye[:n], "etadot": ye[n + 1:2 * n + 1], "maxima": maxima,
            "phase1": ph1, "coef": coef}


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
    # The end of contact to 1e-9 of its duration (the event location's tolerance), the
    # impulse and the post-contact modal energy to 1e-9 (DOP853 at rtol 1e-12 over the
    # stiff contact phase).
    assert r.contact_duration == pytest.approx(ref["duration"], rel=1e-9)
    assert r.impulse == pytest.approx(ref["impulse"], rel=1e-9)
    energy = 0.5 * np.sum(ref["etadot"] ** 2 + (sol.frequencies * ref["eta"]) ** 2)
    assert r.energy == pytest.approx(energy, rel=1e-9)
    assert r.particle_velocity == pytest.approx(vm + ref["impulse"] / mass, rel=1e-9)
    # Maxima against 40,000 samples per phase refined by a bounded optimiser on DOP853's
    # dense output (its interpolant is good to ~1e-9 here).
    (tip, _), (root, _) = ref["maxima"]
    assert r.max_tip_deflection == pytest.approx(tip, rel=1e-8)
    assert r.max_root_moment == pytest.approx(root, rel=1e-8)
    # Histories during the contact and after it.
    t = np.linspace(0.0, ref["duration"], 7)[1:-1]
    np.testing.assert_allclose(r.tip_deflection(t), ref["coef"][0] @ ref["phase1"].sol(t)[:n],
                               rtol=0, atol=1e-8 * tip)


def test_rigid_limit_is_the_restitution_model_with_the_two_body_restitution():
    # As k_c grows the contact outlasts no beam period, so the beam acts at the point as a
    # free mass 1/G: the relative motion is a damped oscillator of reduced mass
    # mu = 1 / (1/m + G), with damping ratio zeta sqrt(1 + m G), whose rigid-wall
    # restitution e_eff gives the restitution model's impulse with e = e_eff.
    sol = rotating_solution(PAPER_BEAM, 5, 5.0)
    location, mass, e = 4.2, 0.3, 0.6
    p = mode_shapes(5, np.array([location / 5.0]))[0][:, 0] @ sol.vectors
    g = float(p @ p)
    e_eff = kelvin_voigt_restitution(contact_damping_ratio(e) * math.sqrt(1 + mass * g))
    rigid = strike(sol, location, mass, e_eff, time=0.0)
    gaps = []
    for k in (1e6, 1e8, 1e10):
        r = strike(sol, location, mass, e, time=0.0,
                   impact=ImpactModel("contact", contact_stiffness=k))
        gaps.append(abs(r.impulse / rigid.impulse - 1))
        assert r.contact_duration < 10 * math.pi * math.sqrt(mass / k)
    # The gap falls like 1/k_c, the square of the contact time relative to the beam's
    # periods (measured 6.8e-4, 6.8e-6, 6.8e-8).
    assert gaps[2] < 1e-6 and gaps[1] < 0.02 * gaps[0] and gaps[2] < 0.02 * gaps[1]
    r = strike(sol, location, mass, e, time=0.0,
               impact=ImpactModel("contact", contact_stiffness=1e10))
    assert r.max_tip_deflection == pytest.approx(rigid.max_tip_deflection, rel=1e-6)


def test_elastic_contact_conserves_energy_relative_to_the_rigid_point():
    # e = 1: no dashpot; at the end of contact the spring is unloaded (F = 0 = k delta), so
    # the particle's kinetic energy relative to the rigid point motion before contact is
    # the beam's vibration energy plus the particle's relative kinetic energy after.
    sol = rotating_solution(PAPER_BEAM, 10, 5.0)
    r = strike(sol, 3.7, 0.2, 1.0, impact=ImpactModel("contact", contact_stiffness=2e5))
    v0 = 0.0 - 5.0 * 3.7
    v1 = r.particle_velocity - 5.0 * 3.7
    assert 0.5 * 0.2 * v0**2 == pytest.approx(0.5 * 0.2 * v1**2 + r.energy, rel=1e-11)


def test_contact_model_converges_in_modes():
    # The paper's case (omega = 5 rad/s, a = 5 m, m = 0.1 kg, e = 1) at the default
    # k_c = 1e5 N/m: 40 and 80 modes agree to 1e-3 (measured 2.9e-4, 2.7e-4, 2.7e-4), where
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
    from bladestrike.scene import parse_scene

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
