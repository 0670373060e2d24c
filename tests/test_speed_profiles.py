"""Speed profiles and strikes under a changing hub speed (eq. 9 with omega(t)).

Held against: scipy's PchipInterpolator (the table profile); scipy solve_ivp DOP853 at
rtol 1e-12 on the same modal equations, with the Ritz matrices and load integrals of
tests/reference.py (textbook modes in mpmath) for 7 modes and the engine's for 40; the
constant-speed path (a constant profile: bit for bit); the quasi-static deflection of a
slow spin-up; the closed and the numerical solution of the axial bar (tip_stretch).
Tolerances: the integrator's controlled error propagated by tests/bounds.py, the peak
search's rtol, and stated truncation bounds; none is a measured value.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import PchipInterpolator

import reference
from bladestrike import PAPER_BEAM, Beam, rotating_solution, strike_many
from bladestrike.campaign.rows import compute_rows
from bladestrike.commands.cli import main
from bladestrike.model.quadrature import quadratures
from bladestrike.model.rotating import critical_speed, stiffness_matrix
from bladestrike.model.speed_profiles import parse_profile, ramp, spin_up, table
from bladestrike.model.stretch import tip_stretch
from bladestrike.scene.parsing import parse_scene
from bladestrike.strikes.changing_speed import (
    integrated_strikes,
    profile_strike_many,
    system_arrays,
)
from bladestrike.strikes.options import StrikeOptions
from bounds import EPS, magnus_error_bound, output_norm

#: Relative accuracy of the DOP853 reference at rtol 1e-12 (its tolerance, with a factor
#: of 100 for the global accumulation over the few thousand steps of these windows).
IVP_RTOL = 1e-10


def test_table_is_scipy_pchip():
    t, w = [0.0, 1.0, 3.0, 4.0, 7.0, 8.0], [0.0, 2.0, 2.5, 1.0, 4.0, 4.2]
    x = np.linspace(0.0, 10.0, 2001)
    ref = PchipInterpolator(t, w)
    got = table(t, w).speed(x)
    inside = x <= 8.0
    # A cubic evaluated two ways: a few eps of the speeds (4.2 rad/s) and slopes.
    assert np.abs(got[0, inside] - ref(x[inside])).max() <= 64 * EPS * 4.2
    assert np.abs(got[1, inside] - ref(x[inside], 1)).max() <= 64 * EPS * 10.0
    assert np.all(got[0, ~inside] == 4.2) and np.all(got[1, ~inside] == 0.0)


def test_spin_up_and_ramp_formulas():
    p = spin_up(5.0, 20.0)
    t = np.array([0.0, 5.0, 10.0, 20.0, 30.0])
    w, wd = p.speed(t)
    expected = 5.0 / 20.0 * (t - 20.0 / (2 * math.pi) * np.sin(2 * math.pi * t / 20.0))
    expected[t >= 20.0] = 5.0
    assert np.allclose(w, expected, rtol=0, atol=8 * EPS * 5.0)
    assert wd[0] == 0.0 and wd[-1] == 0.0 and abs(wd[2] - 0.5) <= 4 * EPS
    r = ramp([0.0, 10.0, 20.0], [0.0, 5.0, 1.0])
    assert np.allclose(r.speed([5.0, 15.0, 25.0]), [[2.5, 3.0, 1.0], [0.5, -0.4, 0.0]])
    assert r.max_rate() == 0.5 and p.max_rate() == 0.5
    assert r.first_time_at(2.5, 100.0) == pytest.approx(5.0, abs=1e-12)


@pytest.mark.parametrize("value, message", [
    ({"profile": "ramp", "t": [0.0, 2.0, 1.0], "omega": [0, 1, 2]},
     r"\[rotor\].omega.t must be strictly increasing \[s\], got t\[2\] = 1.0"),
    ({"profile": "ramp", "t": [1.0, 2.0], "omega": [0, 1]}, r"\[rotor\].omega.t\[0\] must be 0"),
    ({"profile": "table", "t": [0.0, 2.0], "omega": [0, -1]},
     r"\[rotor\].omega.omega\[1\] must be >= 0 \[rad/s\]"),
    ({"profile": "table", "t": [0.0, 2.0], "omega": [0, float("nan")]},
     r"\[rotor\].omega.omega\[1\] must be finite"),
    ({"profile": "spin-up", "final": 5.0}, r"requires 'duration'"),
    ({"profile": "spin-up", "final": 5.0, "duration": 0.0},
     r"\[rotor\].omega.duration must be > 0 \[s\]"),
    ({"profile": "spin-up", "final": 5.0, "duration": 1.0, "x": 1}, r"unknown key"),
    ({"profile": "sine"}, r"\[rotor\].omega.profile must be one of spin-up, ramp, table"),
])
def test_profile_validation(value, message):
    with pytest.raises(ValueError, match=message):
        parse_profile("[rotor].omega", value)


def test_constant_profile_is_todays_path_bit_for_bit(rng):
    location = rng.uniform(0.5, 5.0, 50)
    mass = rng.uniform(0.01, 1.0, 50)
    time = rng.uniform(0.0, 10.0, 50)
    today = strike_many(rotating_solution(PAPER_BEAM, 7, 5.0), location, mass, 0.8,
                        time=time)
    held = profile_strike_many(PAPER_BEAM, 7, ramp([0.0, 10.0], [5.0, 5.0]), location, mass,
                               0.8, time=time, columns=("omega_at_impact",
                                                        "tip_before_impact"))
    for key, value in today.items():
        assert np.array_equal(held[key], value), key
    assert np.all(held["omega_at_impact"] == 5.0) and np.all(held["tip_before_impact"] == 0)


_SCENE = """
[beam]
EA = 3.111e7
[rotor]
omega = {omega}
[window]
duration = 1.0
[strikes]
count = 6
seed = 3
time = {time}
location = {{ dist = "uniform", low = 2.0, high = 5.0 }}
mass = 0.1
restitution = 1.0
[outputs]
columns = ["impulse", "max_tip_deflection", "omega_at_impact", "tip_before_impact", "tip_stretch"]
"""


def test_constant_profile_scene_gives_todays_rows():
    time = '{ dist = "uniform", low = 0.0, high = 4.0 }'
    plain = parse_scene(_SCENE.format(omega="5.0", time=time))
    held = parse_scene(_SCENE.format(
        omega='{ profile = "table", t = [0.0, 3.0], omega = [5.0, 5.0] }', time=time))
    assert held.profile is None
    a, b = compute_rows(plain, plain.seed, 0, 6), compute_rows(held, held.seed, 0, 6)
    for key in a:
        assert np.array_equal(a[key], b[key]), key


def test_strike_time_over_a_run_up_changes_the_rows():
    profile = '{ profile = "spin-up", final = 5.0, duration = 4.0 }'
    spread = parse_scene(_SCENE.format(omega=profile,
                                       time='{ dist = "uniform", low = 0.0, high = 4.0 }'))
    fixed = parse_scene(_SCENE.format(omega=profile, time="2.0"))
    a, b = compute_rows(spread, 3, 0, 6), compute_rows(fixed, 3, 0, 6)
    assert np.array_equal(a["omega"], spin_up(5.0, 4.0).speed(a["time"])[0])
    assert np.array_equal(a["omega_at_impact"], a["omega"])
    assert np.all(b["omega_at_impact"] == 2.5)
    assert len(set(np.round(a["impulse"] / a["location"], 12))) == 6
    assert not np.allclose(a["impulse"], b["impulse"])
    assert np.all(a["tip_before_impact"] != 0.0)
    assert np.array_equal(a["tip_stretch"], tip_stretch(spread.beam, a["omega"]))


def _reference_system(beam, n):
    mats = reference.modal_matrices(beam, n)
    G = reference.stiffness(mats, 1.0, "chordwise") - mats.KB
    rho_phi, rho_x_phi = reference.load_integrals(beam, n)
    return mats.M, mats.KB, G, beam.hub_radius * rho_phi + rho_x_phi, rho_phi, rho_x_phi


def _root_moment(beam, matrices, profile, ts, q):
    # The root moment by force summation under the profile (chordwise, uniform beam), from
    # the reference's solution q (n, len(ts)): M(0) = int x f - P1 . q'' - omega^2 (r P0 +
    # P1 - P1) . q with M q'' = -K(omega) q - omega_dot load and the Euler load
    # f = -omega_dot rho (r + x): int x f = -omega_dot rho L^2 (r / 2 + L / 3).
    M, KB, G, load, p0, p1 = matrices
    w, wd = profile.speed(ts)
    weights = np.linalg.solve(M, p1)
    r, L = beam.hub_radius, beam.length
    return (weights @ (KB @ q) + w**2 * (weights @ (G @ q)) - w**2 * r * (p0 @ q)
            + wd * (weights @ load - beam.rho * L**2 * (r / 2 + L / 3)))


def _compare(beam, n, profile, breaks, t_strike, window, location, mass, tol, matrices):
    # The engine's strike against DOP853 on the same equations, with the bound on the
    # integrator's error (tests/bounds.py) for each compared quantity.
    M, KB, G, load = matrices[:4]
    speed = lambda t: tuple(profile.speed(t))  # noqa: E731
    phi_tip = reference.mode_row(n, 1.0)
    phi_a = reference.mode_row(n, location / beam.length)
    ref = reference.profile_ivp(M, KB, G, load, speed, breaks, t_strike, window, phi_a,
                                beam.hub_radius + location, mass, 1.0)
    got = profile_strike_many(beam, n, profile, location, mass, 1.0, time=t_strike,
                              window=window, step_tol=tol, peak_rtol=1e-9,
                              columns=("tip_before_impact",))
    (mats, *_), static = system_arrays(beam, n, "chordwise")
    floor = profile.max_rate() * static
    # The scales of the two segments: the largest energy norm of the reference states.
    ts = np.linspace(t_strike, t_strike + window, 4001)
    y = ref.state(ts)

    def energy(q, v, t):
        w = profile.speed(t)[0]
        return math.sqrt(q @ (KB + w * w * G) @ q + v @ M @ v)

    post_scale = max(floor, max(energy(y[:n, j], y[n:, j], t) for j, t in enumerate(ts)))
    pre = magnus_error_bound(mats, profile, 0.0, t_strike, tol,
                             max(floor, energy(*ref.before, t_strike)) * (1 + 1e-6))
    omega_i = profile.speed(t_strike)[0]
    tip_coef = np.linalg.solve(np.linalg.cholesky(M), phi_tip)
    point = np.linalg.solve(np.linalg.cholesky(M), phi_a)
    assert abs(got["tip_before_impact"][0] - phi_tip @ ref.before[0]) <= \
        output_norm(mats, omega_i, tip_coef) * pre + IVP_RTOL * abs(phi_tip @ ref.before[0])
    # v_b = rigid + point . p': its error is at most |point| times the velocity error.
    assert abs(got["beam_velocity"][0] - ref.beam_velocity) <= \
        np.linalg.norm(point) * pre + IVP_RTOL * abs(ref.beam_velocity)
    # The impact maps velocity errors by I - k point point^T, k = m (1 + e) / (1 + m G).
    gain = mass * 2.0 / (1 + mass * point @ point)
    jump = max(1.0, abs(1.0 - gain * point @ point))
    post = magnus_error_bound(mats, profile, t_strike, t_strike + window, tol,
                              post_scale * (1 + 1e-6)) + jump * pre * \
        magnus_error_bound(mats, profile, t_strike, t_strike + window, 1.0, 1.0)
    tip = np.abs(phi_tip @ y[:n])
    j = int(np.argmax(tip))
    # The sampled reference maximum is low by at most h^2 max|y''| / 8 (h: the sampling).
    h = ts[1] - ts[0]
    curvature = np.abs(np.diff(phi_tip @ y[:n], 2)).max() / h**2
    top = max(output_norm(mats, profile.speed(t)[0], tip_coef) for t in ts[::200])
    err = abs(got["max_tip_deflection"][0] - tip[j])
    assert err <= top * post + 1e-9 * tip[j] + h**2 * curvature / 8 + IVP_RTOL * tip[j]
    # The root moment by force summation: its row depends on the speed, its constant on
    # the rate (exact in both); the row's energy-norm size bounds its error as for the tip.
    root = _root_moment(beam, matrices, profile, ts, y[:n])
    j = int(np.argmax(np.abs(root)))
    curvature = np.abs(np.diff(root, 2)).max() / h**2
    chol = np.linalg.cholesky(M)
    weights = np.linalg.solve(M, matrices[5])
    top = max(output_norm(mats, w, np.linalg.solve(chol, weights @ (KB + w * w * G)
                                                   - w * w * beam.hub_radius * matrices[4]))
              for w in profile.speed(ts[::200])[0])
    err = abs(got["max_root_moment"][0] - abs(root[j]))
    assert err <= top * post + 1e-9 * abs(root[j]) + h**2 * curvature / 8 + \
        IVP_RTOL * abs(root[j]), (err, got["max_root_moment"][0], root[j])
    return got, ref, pre, post


def test_spin_up_strike_matches_solve_ivp():
    profile = spin_up(5.0, 4.0)
    _compare(PAPER_BEAM, 7, profile, [4.0], 2.0, 1.0, 4.0, 0.1, 1e-6,
             _reference_system(PAPER_BEAM, 7))


def test_fast_ramp_with_jumps_matches_solve_ivp():
    # 0 to 5 rad/s in 0.5 s (omega_dot jumps at both knots), then down to 2 rad/s.
    profile = ramp([0.0, 0.5, 1.0, 1.3], [0.0, 5.0, 5.0, 2.0])
    _compare(PAPER_BEAM, 7, profile, [0.5, 1.0, 1.3], 0.8, 1.0, 5.0, 0.1, 1e-6,
             _reference_system(PAPER_BEAM, 7))


def test_forty_modes_match_solve_ivp():
    n = 40
    quad = quadratures(PAPER_BEAM, n)
    G = stiffness_matrix(quad, 1.0, "chordwise") - quad.KB
    profile = spin_up(5.0, 0.3)
    _compare(PAPER_BEAM, n, profile, [0.3], 0.15, 0.03, 5.0, 0.1, 1e-6,
             (quad.M, quad.KB, G, quad.rho_x_phi, quad.rho_phi, quad.rho_x_phi))


def test_integrator_on_a_constant_profile_is_todays_response():
    # Forced through the integrator, a constant speed has exact frozen steps: the maxima
    # agree with the constant-speed certified closed form to the two peak tolerances.
    profile = ramp([0.0, 1.0], [5.0, 5.0])
    loc = np.array([1.0, 3.0, 5.0])
    got, _ = integrated_strikes(PAPER_BEAM, 7, "chordwise", profile, loc, 0.1, 1.0, 0.0,
                                np.full(3, 1.0), 5.0,
                                StrikeOptions(peak_rtol=1e-9, step_tol=1e-6), ("tip", "root"))
    today = strike_many(rotating_solution(PAPER_BEAM, 7, 5.0), loc, 0.1, 1.0, time=1.0,
                        peak_rtol=1e-9)
    for key in ("beam_velocity", "impulse", "energy"):
        assert np.allclose(got[key], today[key], rtol=1e-12, atol=0), key
    for key in ("max_tip_deflection", "max_root_moment"):
        assert np.allclose(got[key], today[key], rtol=3e-9, atol=0), key


def test_slow_spin_up_is_quasi_static():
    # A 400 s spin-up: at t_I the deflection is the static one, -omega_dot q_s, with
    # K(omega) q_s = load, up to the first dynamic correction K^-1 M q_s'' (the adiabatic
    # expansion), bounded here by twice its size.
    beam, n = PAPER_BEAM, 7
    profile = spin_up(5.0, 400.0)
    quad = quadratures(beam, n)
    tip = reference.mode_row(n, 1.0)

    def static(t):
        w, wd = profile.speed(t)
        K = stiffness_matrix(quad, float(w), "chordwise")
        return -float(wd) * np.linalg.solve(K, quad.rho_x_phi)

    t_i, dt = 150.0, 1.0
    q = static(t_i)
    second = (static(t_i + dt) - 2 * q + static(t_i - dt)) / dt**2
    correction = tip @ np.linalg.solve(stiffness_matrix(quad, float(profile.speed(t_i)[0]),
                                                        "chordwise"), quad.M @ second)
    got = profile_strike_many(beam, n, profile, 5.0, 0.1, 1.0, time=t_i, window=0.1,
                              peaks=(), columns=("tip_before_impact",))
    assert abs(got["tip_before_impact"][0] - tip @ q) <= 2 * abs(correction) + 1e-3 * abs(tip @ q)


def test_indefinite_stiffness_is_refused_with_time_and_speed():
    beam = Beam(hub_radius=-3.0)
    critical = critical_speed(beam, 7)
    assert math.isfinite(critical)
    rotating_solution(beam, 7, 0.999 * critical)
    with pytest.raises(ValueError, match="not positive definite"):
        rotating_solution(beam, 7, 1.001 * critical)
    profile = ramp([0.0, 10.0], [0.0, 2.0 * critical])
    with pytest.raises(ValueError, match=rf"from t = 5(\.0+\d*)? s, where the profile .* "
                                         rf"reaches omega = {critical:.6g} rad/s"):
        profile_strike_many(beam, 7, profile, 5.0, 0.1, 1.0, time=8.0, window=1.0)
    # Below the critical speed until the end of the last window: accepted.
    profile_strike_many(beam, 7, ramp([0.0, 10.0], [0.0, 0.5 * critical]), 5.0, 0.1, 1.0,
                        time=1.0, window=0.2, peaks=())
    assert critical_speed(PAPER_BEAM, 7) == math.inf


def test_long_window_after_the_run_up_is_todays_free_response():
    # After a 2 s spin-up the speed is constant: a 40 s window is followed by exact frozen
    # steps, so it equals the constant-speed closed form from the same pre-impact state.
    beam, n = PAPER_BEAM, 7
    profile = spin_up(5.0, 2.0)
    got, tip_before = integrated_strikes(beam, n, "chordwise", profile, 5.0, 0.1, 1.0, 0.0,
                                         np.array([3.0]), 40.0,
                                         StrikeOptions(peak_rtol=1e-9, step_tol=1e-7), ("tip",))
    (mats, load, coef, cinv, *_), _ = system_arrays(beam, n, "chordwise")
    # The state at t_I again, to hand to the constant-speed path (q = C^-T p).
    from bladestrike.kernels.changing_speed import march
    at = np.empty((1, 2, n))
    control = np.array([1e-7, profile.max_rate() * system_arrays(beam, n, "chordwise")[1],
                        1e-9, 1e6, 40.0])
    march(mats, load, coef, profile.header, profile.pieces, 0.0, 3.0, np.zeros((2, n)),
          control, np.array([3.0]), at, np.zeros(2, dtype=np.bool_), np.empty((2, 2)))
    state = (cinv.T @ at[0].T).T
    today = strike_many(rotating_solution(beam, n, 5.0), 5.0, 0.1, 1.0, time=3.0,
                        window=40.0, state=state, peak_rtol=1e-9, peaks=("tip",))
    for key in ("beam_velocity", "impulse", "max_tip_deflection"):
        assert np.allclose(got[key], today[key], rtol=1e-8, atol=0), key


def test_tip_stretch_closed_forms():
    beam = Beam(EA=3.111e7, hub_radius=0.7)
    L, r = beam.length, beam.hub_radius
    omega = np.array([0.0, 1.0, 5.0, 50.0])
    x = omega * math.sqrt(beam.rho / beam.EA) * L
    first = beam.rho * omega**2 / beam.EA * (r * L**2 / 2 + L**3 / 3)
    got = tip_stretch(beam, omega)
    assert got[0] == 0.0
    # The series of the exact solution: u = first (1 + c x^2 + ...), |c| <= 5/12 < 1/2.
    assert np.all(np.abs(got[1:] / first[1:] - 1) <= 0.5 * x[1:] ** 2 + 1e-12)
    # At x = 1 against a shooting solution of EA u'' + rho w^2 u = -rho w^2 (r + s).
    w = 1.0 / (math.sqrt(beam.rho / beam.EA) * L)

    def rhs(s, y):
        return [y[1], -beam.rho * w * w * (y[0] + r + s) / beam.EA]

    a = solve_ivp(rhs, (0, L), [0, 0], method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
    hom = solve_ivp(lambda s, y: [y[1], -beam.rho * w * w * y[0] / beam.EA], (0, L), [0, 1],
                    method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]
    shoot = a[0] - a[1] / hom[1] * hom[0]
    assert abs(tip_stretch(beam, w) - shoot) <= 1e-9 * abs(shoot)
    with pytest.raises(ValueError, match="first axial frequency"):
        tip_stretch(beam, 2 * w)
    with pytest.raises(ValueError, match="EA"):
        tip_stretch(PAPER_BEAM, 1.0)


def test_scene_rules_of_a_profile():
    profile = '{ profile = "spin-up", final = 5.0, duration = 4.0 }'
    text = _SCENE.format(omega=profile, time="1.0")
    with pytest.raises(ValueError, match=r"\[model\].impact must be 'restitution'"):
        parse_scene(text + '[model]\nimpact = "contact"\n')
    with pytest.raises(ValueError, match=r"\[model\].damping must be 0"):
        parse_scene(text + "[model]\ndamping = 0.01\n")
    with pytest.raises(ValueError, match=r"\[model\].step_tol must be in"):
        parse_scene(text + "[model]\nstep_tol = 1.0\n")
    bad = _SCENE.format(omega='{ profile = "ramp", t = [0.0, 10.0], omega = [0.0, 200.0] }',
                        time="1.0").replace("EA = 3.111e7", "hub_radius = -3.0")
    with pytest.raises(ValueError, match=r"\[rotor\].omega: the stiffness matrix .* from t ="):
        parse_scene(bad)


def test_cli_spin_up(capsys):
    assert main(["strike", "--spin-up", "5", "4", "--location", "5", "--mass", "0.1",
                 "--restitution", "1", "--time", "2", "--window", "0.5", "--json"]) == 0
    values = json.loads(capsys.readouterr().out)
    assert values["omega_at_impact"] == 2.5 and values["tip_before_impact"] < 0.0
    assert main(["strike", "--ramp", "0", "0", "1", "--location", "5", "--mass", "0.1",
                 "--restitution", "1"]) == 2
    assert "--ramp takes pairs" in capsys.readouterr().err
    assert main(["strike", "--ramp", "0", "0", "1", "5", "--location", "5", "--mass", "0.1",
                 "--restitution", "1", "--impact", "contact"]) == 2
