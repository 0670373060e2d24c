"""The soft-body force-pulse impact against direct integration and closed forms.

References (tests/reference.py): ``pulse_strike``, scipy solve_ivp (DOP853, rtol 1e-12)
of M q'' + C q' + K q = -phi F(t) in the Ritz coordinates with the reference's own M,
K(omega) and textbook phi(a) (modal damping from scipy.linalg.eigh), continued freely after
the pulse; the response to a point impulse as the pulse shrinks; the cylinder's volume.
"""

import math

import numpy as np
import pytest

from bladestrike import PAPER_BEAM, Beam, rotating_solution, sequence_many, strike, strike_many
from bladestrike.kernels.pulse import projectile_length
from bladestrike.model.impact import ImpactModel
from bounds import EPS
from bounds import PEAK_RTOL as RTOL
from reference import modal_matrices, mode_row, pulse_strike

#: DOP853's relative tolerance in reference.pulse_strike.
IVP_RTOL = 1e-12


def _pulse_reference(sol, location, impulse, shape, width, window, q0=None, qdot0=None,
                     zeta=0.0):
    return pulse_strike(sol.beam, sol.n, sol.omega, sol.direction, location, impulse, shape,
                        width, window, q0, qdot0, zeta)


@pytest.mark.parametrize("shape", ["rect", "half-sine"])
@pytest.mark.parametrize("direction,vm,moving,zeta", [("chordwise", 0.0, False, 0.0),
                                                      ("flapwise", -8.0, True, 0.0),
                                                      ("chordwise", 0.0, False, 0.05),
                                                      ("flapwise", -8.0, True, 0.3)])
def test_pulse_strike_against_solve_ivp(shape, direction, vm, moving, zeta):
    sol = rotating_solution(Beam(hub_radius=0.3), 8, 5.0, direction)
    n = sol.n
    q0 = qdot0 = state = None
    if moving:
        rng = np.random.default_rng(2)
        q0 = rng.normal(scale=1e-3, size=n) / np.arange(1, n + 1) ** 2
        qdot0 = rng.normal(scale=5e-2, size=n) / np.arange(1, n + 1)
        state = np.array([q0, qdot0])
    location, mass, e, width, window = 4.1, 0.2, 0.1, 4e-3, 1.2
    r = strike(sol, location, mass, e, time=0.0, window=window, particle_velocity=vm,
               state=state, impact=ImpactModel("pulse", pulse_shape=shape, pulse_duration=width),
               peak_rtol=1e-10, damping=zeta)
    approach = (5.0 * (0.3 + location) if direction == "chordwise" else 0.0)
    if moving:
        approach += mode_row(n, location / 5.0) @ qdot0
    # The approach speed is omega (r + a) + phi(a) . qdot: a sum of n products (n eps).
    assert r.beam_velocity == pytest.approx(approach, rel=4 * n * EPS)
    # The impulse is prescribed: m (1 + e) (v_b - v_m), a few roundings more.
    assert r.impulse == pytest.approx(mass * (1 + e) * (approach - vm), rel=4 * n * EPS + 4 * EPS)
    assert r.contact_duration == width
    ref = _pulse_reference(sol, location, r.impulse, shape, width, window, q0, qdot0, zeta)
    # DOP853: global error <= steps * rtol relative (local errors not amplified by this
    # stable linear system); the engine's peaks are certified to peak_rtol.
    ivp_err = ref["steps"] * IVP_RTOL
    assert r.energy == pytest.approx(ref["energy"], rel=2 * ivp_err)     # quadratic
    assert r.max_tip_deflection == pytest.approx(ref["maxima"][0], rel=ivp_err + 1e-10)
    assert r.max_root_moment == pytest.approx(ref["maxima"][1], rel=ivp_err + 1e-10)
    t = np.linspace(0.0, width, 9)[1:-1]
    during = ref["coef"][1] @ ref["phase1"].sol(t)[:n] - ref["shares"][1] * np.array(
        [ref["force"](v) for v in t])
    np.testing.assert_allclose(r.root_moment(t), during, rtol=0,
                               atol=ivp_err * ref["maxima"][1])


@pytest.mark.parametrize("zeta", [0.0, 1e-6, 0.02])
def test_half_sine_at_exact_resonance_has_no_cancellation(zeta):
    # T = pi / omega_3 (damped frequency): the forced mode is at resonance, where the
    # textbook form [sin wt - (w/Omega) sin Omega t] / (Omega^2 - w^2) is 0/0.
    sol = rotating_solution(PAPER_BEAM, 5, 5.0)
    width = math.pi / (sol.frequencies[2] * math.sqrt(1 - zeta**2))
    model = ImpactModel("pulse", pulse_shape="half-sine", pulse_duration=width)
    r = strike(sol, 5.0, 0.1, 0.0, time=0.0, window=0.5, impact=model, damping=zeta)
    ref = _pulse_reference(sol, 5.0, r.impulse, "half-sine", width, 0.5, zeta=zeta)
    ivp_err = ref["steps"] * IVP_RTOL       # as in test_pulse_strike_against_solve_ivp
    assert r.energy == pytest.approx(ref["energy"], rel=2 * ivp_err)
    assert r.max_root_moment == pytest.approx(ref["maxima"][1], rel=ivp_err + RTOL)


def test_short_pulse_tends_to_a_point_impulse():
    # As T -> 0 the beam receives the impulse J at a at once: etadot = -p J, eta = 0, whose
    # energy is 1/2 J^2 |p|^2; the error is O((Omega_max T)^2).
    sol = rotating_solution(PAPER_BEAM, 7, 5.0)
    # |p|^2 = G = phi^T M^-1 phi, from the reference matrices. The half-sine's spectrum
    # gives E / E_impulse = 1 - c (Omega T)^2 + ..., c = 1/4 - 2/pi^2 < 1 per mode.
    phi = mode_row(7, 0.8)
    g = float(phi @ np.linalg.solve(modal_matrices(PAPER_BEAM, 7).M, phi))
    for width in (1e-5, 1e-6):
        r = strike(sol, 4.0, 0.1, 0.0, time=0.0,
                   impact=ImpactModel("pulse", pulse_duration=width))
        energy = 0.5 * r.impulse**2 * g
        assert r.energy == pytest.approx(energy, rel=(sol.frequencies[-1] * width) ** 2)


def test_default_duration_is_the_substitute_bird_over_the_approach_speed():
    m, rho = 1.8, 950.0
    length = projectile_length(m, rho, 2.0)
    diameter = length / 2.0
    assert rho * math.pi * diameter**2 / 4 * length == pytest.approx(m, rel=1e-14)
    sol = rotating_solution(PAPER_BEAM, 5, 5.0)
    r = strike_many(sol, 4.0, m, 0.0, impact="pulse")
    assert r["contact_duration"][0] == pytest.approx(length / (5.0 * 4.0), rel=1e-14)


def test_pulse_model_converges_in_modes():
    # The paper's case (a = 5 m, m = 0.1 kg, omega = 5 rad/s), bird-like e = 0, pulse of
    # the default duration (3.2 ms here). Half-sine (the default): 40 and 80 modes agree to
    # 1e-3, the convergence docs/impact-models.md claims (measured 3.9e-4 for the root
    # moment). Rect: the tip converges as fast (to
    # 1e-4), the root moment slowly (measured 4.6e-3), since the rectangle's force spectrum
    # falls only like 1/Omega.
    out = {}
    for shape in ("half-sine", "rect"):
        for n in (40, 80):
            sol = rotating_solution(PAPER_BEAM, n, 5.0)
            out[shape, n] = strike_many(sol, 5.0, 0.1, 0.0,
                                        impact=ImpactModel("pulse", pulse_shape=shape))
    for key in ("impulse", "max_tip_deflection", "max_root_moment"):
        assert out["half-sine", 80][key][0] == pytest.approx(out["half-sine", 40][key][0],
                                                            rel=1e-3)
    assert out["rect", 80]["max_tip_deflection"][0] == pytest.approx(
        out["rect", 40]["max_tip_deflection"][0], rel=1e-4)
    assert out["rect", 80]["max_root_moment"][0] == pytest.approx(
        out["rect", 40]["max_root_moment"][0], rel=1e-2)


def test_pulse_refusals_and_no_approach():
    with pytest.raises(ValueError, match="pulse_shape must be one of rect, half-sine"):
        ImpactModel("pulse", pulse_shape="triangle")
    with pytest.raises(ValueError, match=r"pulse_duration must be > 0 \[s\]"):
        ImpactModel("pulse", pulse_duration=0.0)
    sol = rotating_solution(PAPER_BEAM, 5, 5.0, "flapwise")
    r = strike_many(sol, 4.0, 0.1, 0.5, 2.0, impact="pulse")      # particle moving away
    assert r["impulse"][0] == 0.0 and r["contact_duration"][0] == 0.0


def test_pulse_scene_keys_and_refusal():
    from bladestrike.scene.parsing import parse_scene

    text = """
[model]
modes = 4
impact = "pulse"
pulse_shape = "{shape}"
pulse_duration = 0.002
[rotor]
omega = 5.0
[window]
duration = 0.5
[strikes]
count = 10
seed = 1
time = 0.0
location = 4.0
mass = 0.1
restitution = 0.0
[outputs]
columns = ["impulse", "contact_duration"]
"""
    scene = parse_scene(text.format(shape="rect"))
    assert scene.model.impact == ImpactModel("pulse", pulse_shape="rect", pulse_duration=0.002)
    with pytest.raises(ValueError, match=r"\[model\]\.pulse_shape must be one of rect"):
        parse_scene(text.format(shape="square"))


@pytest.mark.parametrize("flags,message", [
    (["--impact", "contact", "--restitution", "0"], "restitution must be in [0.001, 1]"),
    (["--impact", "contact", "--contact-stiffness", "0"], "--contact-stiffness must be > 0"),
    (["--impact", "pulse", "--pulse-duration", "-1"], "--pulse-duration must be > 0 [s]"),
])
def test_cli_refuses_bad_impact_parameters(capsys, flags, message):
    from bladestrike.commands.cli import main

    base = ["strike", "--omega", "5", "--location", "5", "--mass", "0.1"]
    if "--restitution" not in flags:
        base += ["--restitution", "0.5"]
    assert main(base + flags) == 2
    out, err = capsys.readouterr()
    assert message in err and out == ""


def test_cli_refuses_an_unknown_impact_model(capsys):
    from bladestrike.commands.cli import main

    with pytest.raises(SystemExit) as info:
        main(["strike", "--omega", "5", "--location", "5", "--mass", "0.1",
              "--restitution", "0.5", "--impact", "spring"])
    assert info.value.code == 2
    assert "invalid choice: 'spring'" in capsys.readouterr().err


def test_cli_pulse_strike_prints_its_duration(capsys):
    from bladestrike.commands.cli import main

    assert main(["strike", "--omega", "5", "--location", "5", "--mass", "0.1",
                 "--restitution", "0", "--impact", "pulse", "--pulse-shape", "rect"]) == 0
    out = capsys.readouterr().out
    # Default duration: the 0.1 kg substitute bird's length (81 mm) over 25 m/s.
    assert "rect pulse of 0.00324944 s" in out


@pytest.mark.parametrize("n, zeta, window", [(3, 0.0, 2.0), (20, 0.0, 1.0), (20, 0.05, 1.0),
                                             (40, 0.0, 0.05), (7, 0.3, 3.0)])
def test_the_pruning_bounds_hold(n, zeta, window):
    # kernels/pulse.py skips a pulse's maximum where its bound is below half the free
    # phase's floor: the bound must hold over the pulse (dense samples of the pulse's own
    # closed form) and the floor must be below the free phase's certified maximum.
    from bladestrike.kernels.batch import static_shares
    from bladestrike.kernels.layouts import PULSE_RECT
    from bladestrike.kernels.pulse import (
        FLOOR_SAMPLES,
        _free_floor,
        _peak_force,
        _phase_bound,
        phase_search,
        pulse_phase,
    )
    from bladestrike.strikes.free_response import output_coefficients, output_statics

    sol = rotating_solution(PAPER_BEAM, n, 5.0)
    coef = output_coefficients(sol)
    statics = output_statics(sol)
    rng = np.random.default_rng(n)
    floors = []
    for a, m, e in zip(rng.uniform(0.2, 5.0, 12), rng.lognormal(np.log(0.1), 1.0, 12),
                       rng.uniform(0.0, 1.0, 12)):
        r = strike(sol, a, m, e, impact="pulse", window=window, damping=zeta)
        series, (spec, p, shape, width, impulse, eta0, etadot0) = r.phase
        end = min(width, window)
        state, maxima = np.empty((2, n)), np.empty((2, 2))
        shares = np.empty(2)
        static_shares(statics, p, a, shares)
        pulse_phase(spec, p, shape, width, impulse, eta0, etadot0, coef, shares, window,
                    np.ones(2, dtype=bool), 0.0, phase_search(n, RTOL), state, maxima)
        tau = np.linspace(0.0, end, 4001)
        dense = np.empty((2, tau.size))
        series(spec, p, shape, width, impulse, eta0, etadot0, coef, shares, tau, dense)
        force = _peak_force(shape, impulse, width)
        for o, peak in ((0, r.max_tip_deflection), (1, r.max_root_moment)):
            quasi = force if shape == PULSE_RECT else 2.0 * force
            bound = _phase_bound(spec, p, coef[o], shares[o], force, impulse,
                                 min(end, 0.5 * width), quasi, eta0, etadot0)
            assert np.abs(dense[o]).max() <= bound * (1 + 1e-12)
            floor = _free_floor(spec, coef[o], state, window - end, np.empty(FLOOR_SAMPLES))
            assert floor <= peak * (1 + 1e-6) * (1 + 1e-12)
            floors.append(floor)
    # Not vacuous: the floors are values the free response takes, positive.
    assert min(floors) > 0


def test_pruned_and_searched_pulses_give_the_same_window_maxima():
    # The batch prunes, a sequence does not: one strike each way, the same maxima.
    sol = rotating_solution(PAPER_BEAM, 12, 5.0)
    a = np.linspace(0.3, 5.0, 40)
    batch = strike_many(sol, a, 0.1, 0.3, impact="pulse", window=1.0)
    for i in range(a.size):
        seq = sequence_many(sol, [0, 1], 0.0, a[i], 0.1, 0.3, impact="pulse", window=1.0,
                            recontact=False)
        for key in ("max_tip_deflection", "max_root_moment"):
            # Two certified values of one maximum: within 2 rtol of each other.
            assert seq[key][0] == pytest.approx(batch[key][i], rel=2 * RTOL), (i, key)


@pytest.mark.parametrize("n, zeta, shape_name, moving", [(3, 0.0, "half-sine", False),
                                                         (20, 0.0, "half-sine", False),
                                                         (20, 0.0, "rect", True),
                                                         (40, 0.05, "half-sine", True),
                                                         (7, 0.3, "rect", False)])
def test_pulse_phase_maxima_are_certified_against_dense_samples(n, zeta, shape_name, moving):
    # The pulse phase's maximum, searched as a sum of n + 1 phasors (kernels/pulse.py,
    # _decompose), against 20,001 samples of the direct closed form (pulse_series, the
    # E-function form: no common code with the decomposition): no sample beats the
    # certified M (1 + rtol), and M is a value the output takes at its returned time.
    from bladestrike.kernels.batch import static_shares
    from bladestrike.kernels.free_response import spectrum
    from bladestrike.kernels.layouts import PULSE_HALF_SINE, PULSE_RECT
    from bladestrike.kernels.pulse import phase_search, pulse_phase, pulse_series, pulse_width
    from bladestrike.strikes.free_response import output_coefficients, output_statics

    sol = rotating_solution(PAPER_BEAM, n, 5.0)
    spec = spectrum(sol.frequencies, np.full(n, zeta))
    shape = PULSE_RECT if shape_name == "rect" else PULSE_HALF_SINE
    coef, statics = output_coefficients(sol), output_statics(sol)
    rng = np.random.default_rng(n + 1)
    shares, state, maxima = np.empty(2), np.empty((2, n)), np.empty((2, 2))
    search = phase_search(n, RTOL)
    strikes = list(zip(rng.uniform(0.1, 5.0, 16), rng.lognormal(np.log(0.1), 1.0, 16)))
    # A root moment whose largest value the former search (16 samples a period of the
    # fastest mode, golden section around the best) missed by 0.36 %: two peaks.
    strikes.append((3.9850591488023257, 0.06520525820976297))
    for a, m in strikes:
        p = sol.shape_coefficients([a])[0]
        # A beam at rest, or one already vibrating (a state of its own modes).
        eta0 = rng.normal(0, 1e-3, n) / np.arange(1, n + 1) ** 2 if moving else np.zeros(n)
        etadot0 = eta0 * sol.frequencies if moving else np.zeros(n)
        impulse = m * 5.0 * a
        width = pulse_width(0.0, m, 950.0, 2.0, 5.0 * a)
        static_shares(statics, p, a, shares)
        pulse_phase(spec, p, shape, width, impulse, eta0, etadot0, coef, shares, 10.0,
                    np.ones(2, dtype=bool), 0.0, search, state, maxima)
        tau = np.linspace(0.0, width, 20001)
        dense = np.empty((2, tau.size))
        pulse_series(spec, p, shape, width, impulse, eta0, etadot0, coef, shares, tau, dense)
        at = np.empty((2, 1))
        for o in range(2):
            peak, t_peak = maxima[o]
            assert np.abs(dense[o]).max() <= peak * (1 + RTOL) * (1 + 1e-12), (a, m, o)
            pulse_series(spec, p, shape, width, impulse, eta0, etadot0, coef, shares,
                         np.array([t_peak]), at)
            assert abs(at[o, 0]) == pytest.approx(peak, rel=1e-10)
