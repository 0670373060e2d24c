"""The soft-body force-pulse impact against direct integration and closed forms.

References: scipy solve_ivp (DOP853, rtol 1e-12) of the rotating-mode equations
eta'' + Omega^2 eta = -p F(t) with the prescribed pulse, continued freely after it; the
response to a point impulse as the pulse shrinks; the cylinder's volume.
"""

import math

import numpy as np
import pytest
from reference import dense_max_abs
from scipy.integrate import solve_ivp

from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike, strike_many
from bladestrike.impact_model import ImpactModel
from bladestrike.modes import mode_shapes
from bladestrike.kernels.pulse import projectile_length


def _force(shape, impulse, width):
    if shape == "rect":
        return lambda t: impulse / width if t <= width else 0.0
    return lambda t: (math.pi * impulse / (2 * width) * math.sin(math.pi * t / width)
                      if t <= width else 0.0)


def _pulse_reference(sol, location, impulse, shape, width, window, q0=None, qdot0=None,
                     zeta=0.0):
    n = sol.n
    p = mode_shapes(n, np.array([location / sol.beam.length]))[0][:, 0] @ sol.vectors
    W = sol.frequencies
    f = _force(shape, impulse, width)
    eta0 = np.zeros(n) if q0 is None else sol.vectors.T @ sol.quad.M @ q0
    etad0 = np.zeros(n) if qdot0 is None else sol.vectors.T @ sol.quad.M @ qdot0
    opts = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-15, "dense_output": True}
    D = 2.0 * zeta * W                     # modal damping: eta'' + 2 zeta W eta' + W^2 eta
    ph1 = solve_ivp(lambda t, y: np.concatenate([y[n:], -W**2 * y[:n] - D * y[n:] - p * f(t)]),
                    (0.0, width), np.concatenate([eta0, etad0]), **opts)
    ph2 = solve_ivp(lambda _, y: np.concatenate([y[n:], -W**2 * y[:n] - D * y[n:]]),
                    (width, window), ph1.y[:, -1], **opts)
    coef = np.vstack([sol.tip_coefficients, sol.root_moment_coefficients])
    maxima = []
    for row in coef:
        best = 0.0
        for seg, lo, hi in ((ph1, 0.0, width), (ph2, width, window)):
            value, _ = dense_max_abs(lambda t, seg=seg, lo=lo, row=row:
                                     row @ seg.sol(lo + np.atleast_1d(t))[:n], hi - lo, 40001)
            best = max(best, value)
        maxima.append(best)
    end = ph1.y[:, -1]
    return {"maxima": maxima, "energy": 0.5 * np.sum(end[n:] ** 2 + (W * end[:n]) ** 2),
            "phase1": ph1, "coef": coef}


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
        approach += mode_shapes(n, np.array([location / 5.0]))[0][:, 0] @ qdot0
    assert r.beam_velocity == pytest.approx(approach, rel=1e-13)
    # The impulse is prescribed: m (1 + e) (v_b - v_m).
    assert r.impulse == pytest.approx(mass * (1 + e) * (approach - vm), rel=1e-14)
    assert r.contact_duration == width
    ref = _pulse_reference(sol, location, r.impulse, shape, width, window, q0, qdot0, zeta)
    # DOP853 at rtol 1e-12 and the bounded optimiser on its dense output: 1e-8.
    assert r.energy == pytest.approx(ref["energy"], rel=1e-9)
    assert r.max_tip_deflection == pytest.approx(ref["maxima"][0], rel=1e-8)
    assert r.max_root_moment == pytest.approx(ref["maxima"][1], rel=1e-8)
    t = np.linspace(0.0, width, 9)[1:-1]
    np.testing.assert_allclose(r.root_moment(t), ref["coef"][1] @ ref["phase1"].sol(t)[:n],
                               rtol=0, atol=1e-8 * ref["maxima"][1])


@pytest.mark.parametrize("zeta", [0.0, 1e-6, 0.02])
def test_half_sine_at_exact_resonance_has_no_cancellation(zeta):
    # T = pi / omega_3 (damped frequency): the forced mode is at resonance, where the
    # textbook form [sin wt - (w/Omega) sin Omega t] / (Omega^2 - w^2) is 0/0.
    sol = rotating_solution(PAPER_BEAM, 5, 5.0)
    width = math.pi / (sol.frequencies[2] * math.sqrt(1 - zeta**2))
    model = ImpactModel("pulse", pulse_shape="half-sine", pulse_duration=width)
    r = strike(sol, 5.0, 0.1, 0.0, time=0.0, window=0.5, impact=model, damping=zeta)
    ref = _pulse_reference(sol, 5.0, r.impulse, "half-sine", width, 0.5, zeta=zeta)
    assert r.energy == pytest.approx(ref["energy"], rel=1e-9)
    assert r.max_root_moment == pytest.approx(ref["maxima"][1], rel=1e-8)


def test_short_pulse_tends_to_a_point_impulse():
    # As T -> 0 the beam receives the impulse J at a at once: etadot = -p J, eta = 0, whose
    # energy is 1/2 J^2 |p|^2; the error is O((Omega_max T)^2).
    sol = rotating_solution(PAPER_BEAM, 7, 5.0)
    p = mode_shapes(7, np.array([0.8]))[0][:, 0] @ sol.vectors
    for width in (1e-5, 1e-6):
        r = strike(sol, 4.0, 0.1, 0.0, time=0.0,
                   impact=ImpactModel("pulse", pulse_duration=width))
        energy = 0.5 * r.impulse**2 * float(p @ p)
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
    # 1e-3 (measured 3.9e-4 for the root moment). Rect: the tip converges as fast (to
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
    from bladestrike.scene import parse_scene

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
    assert scene.impact == ImpactModel("pulse", pulse_shape="rect", pulse_duration=0.002)
    with pytest.raises(ValueError, match=r"\[model\]\.pulse_shape must be one of rect"):
        parse_scene(text.format(shape="square"))


@pytest.mark.parametrize("flags,message", [
    (["--impact", "contact", "--restitution", "0"], "restitution must be in [0.001, 1]"),
    (["--impact", "contact", "--contact-stiffness", "0"], "contact_stiffness must be > 0"),
    (["--impact", "pulse", "--pulse-duration", "-1"], "pulse_duration must be > 0 [s]"),
])
def test_cli_refuses_bad_impact_parameters(capsys, flags, message):
    from bladestrike.cli import main

    base = ["strike", "--omega", "5", "--location", "5", "--mass", "0.1"]
    if "--restitution" not in flags:
        base += ["--restitution", "0.5"]
    assert main(base + flags) == 2
    out, err = capsys.readouterr()
    assert message in err and out == ""


def test_cli_refuses_an_unknown_impact_model(capsys):
    from bladestrike.cli import main

    with pytest.raises(SystemExit) as info:
        main(["strike", "--omega", "5", "--location", "5", "--mass", "0.1",
              "--restitution", "0.5", "--impact", "spring"])
    assert info.value.code == 2
    assert "invalid choice: 'spring'" in capsys.readouterr().err


def test_cli_pulse_strike_prints_its_duration(capsys):
    from bladestrike.cli import main

    assert main(["strike", "--omega", "5", "--location", "5", "--mass", "0.1",
                 "--restitution", "0", "--impact", "pulse", "--pulse-shape", "rect"]) == 0
    out = capsys.readouterr().out
    # Default duration: the 0.1 kg substitute bird's length (81 mm) over 25 m/s.
    assert "rect pulse of 0.00324944 s" in out
