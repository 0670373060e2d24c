"""Moments and shears by force summation (bladestrike.model.force_summation).

Held against: the curvature form on the non-rotating uniform beam, whose Ritz functions are
its exact modes (the two forms are then equal mode by mode: an identity); the completeness
of the modes (the static share of the modes left out vanishes as n grows); and the
consistent reactions at the clamp of the Hermite finite-element model of tests/fe_beam.py,
with tolerances from the convergence of both discretisations.
"""

import math

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.model.force_summation import (
    curvature_coefficients,
    moment_coefficients,
    root_shear_coefficients,
    root_static_weights,
)
from bladestrike.model.impact import ImpactModel
from bladestrike.model.modes import mode_shapes, mode_table
from bounds import EPS
from fe_beam import FEBeam, pulse_response
from test_blade import nrel5mw


def _scale(coef):
    # The coefficients' size per mode (rows: stations), for relative comparisons.
    return np.abs(coef).max(axis=0)


@pytest.mark.parametrize("n", [3, 12, 40])
def test_non_rotating_uniform_beam_force_summation_is_the_curvature(n):
    # At omega = 0 the cantilever functions are the beam's modes: m_k(x) = EI phi_k''(x)
    # exactly, up to the quadrature's round-off (a sum of ~80 n terms of size |m_k|).
    beam = Beam(length=2.0, E=2e11, I=3e-8, rho=4.0, hub_radius=0.7)
    sol = rotating_solution(beam, n, 0.0)
    x = np.linspace(0.0, beam.length, 17)
    fs, curv = moment_coefficients(sol, x), curvature_coefficients(sol, x)
    assert np.all(np.abs(fs - curv) <= 1e3 * n * EPS * _scale(curv))
    # The root row is the rotating solution's (its closed-form load integrals).
    assert np.allclose(sol.root_moment_coefficients, fs[0], rtol=0,
                       atol=1e3 * n * EPS * _scale(curv).max())
    # The shear: (EI phi'')'(0) = EI phi'''(0) / L^3 = -2 EI sigma b^3 / L^3 (stable form).
    b, sigma = mode_table(n)[0], mode_table(n)[1]
    exact = (-2.0 * beam.EI * sigma * b**3 / beam.length**3) @ sol.vectors
    assert np.allclose(root_shear_coefficients(sol), exact, rtol=0,
                       atol=1e3 * n * EPS * np.abs(exact).max())


def test_rotating_beam_moments_converge_faster_than_the_curvature():
    # The paper's beam at gamma ~ 20 rad/s: the first three modes' root moment per unit
    # modal amplitude against n, each form against its own value at n = 160. The force
    # summation converges like the frequencies (here ~n^-4.5), the curvature like n^-2; at
    # 160 modes the two agree to the curvature's own error (its n = 80 -> 160 change).
    def root(n, form):
        sol = rotating_solution(PAPER_BEAM, n, 20.0)
        c = sol.root_moment_coefficients if form == "force" else \
            curvature_coefficients(sol, [0.0])[0]
        return (c * np.sign(sol.tip_coefficients))[:3]

    ref = {form: root(160, form) for form in ("force", "curvature")}
    err = {form: [np.abs(root(n, form) / ref[form] - 1).max() for n in (10, 20, 40)]
           for form in ref}
    assert err["force"][2] < 1e-5 < err["curvature"][2]
    assert all(f < c / 20 for f, c in zip(err["force"], err["curvature"]))
    change = np.abs(root(80, "curvature") / ref["curvature"] - 1).max()
    assert np.abs(ref["curvature"] / ref["force"] - 1).max() <= 2 * change


@pytest.mark.parametrize("location", [0.5, 2.5, 5.0])
def test_static_share_of_the_modes_left_out_vanishes(location):
    # R(0, a) = a - p . V^T P1 -> 0 by completeness of the modes (sum_k phi_k(a) rho
    # phi_k(x) -> delta(x - a)); measured rate n^-2 (each doubling divides it by ~4).
    shares = []
    for n in (20, 40, 80):
        sol = rotating_solution(PAPER_BEAM, n, 5.0)
        p = mode_shapes(n, np.array([location / PAPER_BEAM.length]))[0][:, 0] @ sol.vectors
        shares.append(abs(location - p @ root_static_weights(sol)))
    assert shares[1] < shares[0] / 3 and shares[2] < shares[1] / 3
    assert shares[2] < 1e-3 * PAPER_BEAM.length


def _fe(beam_or_blade, elements, direction):
    if isinstance(beam_or_blade, Beam):
        b = beam_or_blade
        return FEBeam(length=b.length, E=b.E, I=b.I, rho=b.rho, hub_radius=b.hub_radius,
                      n_elements=elements)
    table = (beam_or_blade.stations("span"), beam_or_blade.stations("rho"),
             beam_or_blade.bending_stiffness(direction))
    return FEBeam(table=table, hub_radius=beam_or_blade.hub_radius, n_elements=elements)


def _engine(beam, n, omega, direction, location, mass, width, window):
    # A flapwise point has no rigid speed: the particle comes at it at 10 m/s.
    sol = rotating_solution(beam, n, omega, direction)
    r = strike_many(sol, location, mass, 0.0, -10.0 if direction == "flapwise" else 0.0,
                    window=window, peaks=("tip", "root", "shear"),
                    impact=ImpactModel("pulse", pulse_duration=width), peak_rtol=1e-9)
    return {k: float(r[k][0]) for k in ("impulse", "max_tip_deflection", "max_root_moment",
                                        "max_root_shear")}


CASES = [
    # beam, omega [rad/s], direction, location [m], mass [kg], pulse [s], window [s], n,
    # elements
    (Beam(hub_radius=0.5), 5.0, "chordwise", 4.0, 0.1, 4e-3, 2.0, 40, 160),
    (Beam(hub_radius=0.5), 8.0, "flapwise", 3.0, 0.3, 2e-3, 1.0, 40, 160),
    ("nrel5mw", 1.2671, "chordwise", 45.0, 1.85, 2e-3, 1.0, 80, 200),
]


@pytest.mark.parametrize("case", CASES, ids=["uniform-chordwise", "uniform-flapwise", "nrel"])
def test_pulse_root_moment_and_shear_against_fe_reactions(case):
    # One half-sine pulse; the FE model's consistent root reactions with its modes below
    # 3 kHz (fe_beam.pulse_response). The tolerance is the sum of the two discretisations'
    # changes over their last halving (n / 2 -> n modes, elements / 2 -> elements), each an
    # upper bound of its own error where it converges monotonically at least at first order
    # (tests/test_blade_verification.py), plus the FE's modal cut-off: its change from
    # 1.5 kHz to 3 kHz.
    beam, omega, direction, location, mass, width, window, n, elements = case
    beam = nrel5mw() if beam == "nrel5mw" else beam
    ours = _engine(beam, n, omega, direction, location, mass, width, window)
    half = _engine(beam, n // 2, omega, direction, location, mass, width, window)
    fe = [pulse_response(_fe(beam, e, direction), omega, location, ours["impulse"], width,
                         window, direction, cutoff_hz=cut)
          for e, cut in ((elements, 3000.0), (elements // 2, 3000.0), (elements, 1500.0))]
    for key in ("max_tip_deflection", "max_root_moment", "max_root_shear"):
        bound = abs(ours[key] - half[key]) + abs(fe[0][key] - fe[1][key]) + abs(
            fe[0][key] - fe[2][key])
        assert abs(ours[key] - fe[0][key]) <= bound, (key, ours[key], fe[0][key], bound)
        # Not vacuous: the bound is a small share of the value (the shear, which weighs the
        # high modes most, converges slowest: 5 % of it on the blade).
        assert bound < 0.1 * ours[key], (key, bound, ours[key])


def test_pulse_phase_adds_the_static_share_of_the_modes_left_out():
    # During the pulse the moment is coef . eta - R F(t): at the pulse's middle, a strike
    # at the tip against the same sum with the share taken out by hand.
    sol = rotating_solution(PAPER_BEAM, 12, 5.0)
    width = 2e-2
    r = strike(sol, 4.5, 0.2, 0.0, window=0.5, impact=ImpactModel("pulse",
                                                                  pulse_duration=width))
    t = np.array([0.5 * width])
    series, (spec, p, shape, w, impulse, eta0, etadot0) = r.phase
    out = np.empty((1, 1))
    series(spec, p, shape, w, impulse, eta0, etadot0,
           np.ascontiguousarray(sol.root_moment_coefficients[None]), np.zeros(1), t, out)
    t = t + r.time                                         # the result's absolute time
    share = 4.5 - p @ root_static_weights(sol)
    force = math.pi * impulse / (2 * width)                      # sin(pi / 2) = 1
    assert r.root_moment(t)[0] == pytest.approx(out[0, 0] - share * force, rel=1e-12)
    assert abs(share * force) > 1e-4 * abs(out[0, 0])             # the share matters here
