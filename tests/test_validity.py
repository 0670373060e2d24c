"""Where the linear model stops being valid, the code says so.

- A strike whose maximum tip deflection exceeds a fraction of L (default 10 %) is flagged:
  a warning from :func:`strike` and ``bladestrike strike``, a boolean campaign column.
  The flag is held against the maximum of a dense numpy evaluation of the closed form.
- A speed or hub radius at which K(omega) is not positive definite is refused.
"""

import json
import warnings

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.integrate import quad

from bladestrike import Beam, LinearValidityWarning, rotating_solution, strike, strike_many
from bladestrike.campaign import read_campaign, run_campaign
from bladestrike.commands.cli import main
from bladestrike.risk.summary import campaign_summary, format_summary
from bladestrike.scene.parsing import parse_scene
from reference import cantilever_root_mp

L = 5.0


def scene(columns, limit=None, count=600):
    model = "modes = 3" + ("" if limit is None else f"\nlinear_limit = {limit}")
    return f"""
[beam]
hub_radius = 0.5
[model]
{model}
[rotor]
omega = 5.0
[window]
duration = 0.5
[strikes]
count = {count}
seed = 3
time = 0.0
location = {{ dist = "uniform", low = 0.5, high = 5.0 }}
mass = {{ dist = "lognormal", median = 0.1, sigma = 1.0 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}
[outputs]
columns = {json.dumps(columns)}
"""


def dense_tip_max(sol, modal, window, samples=20001):
    # max |tip(t)| of the closed form from each strike's modal state, numpy, dense grid.
    t = np.linspace(0.0, window, samples)
    w = sol.frequencies
    eta = (modal[:, 0, :, None] * np.cos(w[:, None] * t)
           + modal[:, 1, :, None] / w[:, None] * np.sin(w[:, None] * t))
    return np.abs(np.einsum("k,skt->st", sol.tip_coefficients, eta)).max(axis=1)


def test_strike_warns_above_the_limit_and_not_below():
    beam = Beam(hub_radius=0.0)
    # The paper's case, 7 modes, tip impact, m = 0.1 kg, e = 1: at omega = 5 rad/s the tip
    # swings to about 0.63 m (12.5 % of L); at omega = 1 rad/s to about 0.14 m.
    with pytest.warns(LinearValidityWarning, match=r"% of L = 5 m, above the linear-validity"):
        hot = strike(rotating_solution(beam, 7, 5.0), 5.0, 0.1, 1.0)
    assert hot.linear_validity_exceeded and hot.max_tip_deflection > 0.1 * L
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cold = strike(rotating_solution(beam, 7, 1.0), 5.0, 0.1, 1.0)
        assert not cold.linear_validity_exceeded and cold.max_tip_deflection < 0.1 * L
        # A larger limit silences the warning; the flag follows the limit given.
        calm = strike(rotating_solution(beam, 7, 5.0), 5.0, 0.1, 1.0, linear_limit=0.2)
    assert not calm.linear_validity_exceeded
    assert calm.max_tip_deflection == hot.max_tip_deflection


@pytest.mark.parametrize("limit", [0.0, -0.1, 1.5, float("nan"), "0.1"])
def test_bad_linear_limit_is_refused(limit):
    sol = rotating_solution(Beam(), 3, 5.0)
    with pytest.raises(ValueError, match=r"linear_limit must be in \(0, 1\]"):
        strike(sol, 5.0, 0.1, 1.0, linear_limit=limit)


def test_cli_prints_one_warning_line_and_keeps_the_json_clean(capsys):
    code = main(["strike", "--omega", "5", "--location", "5", "--mass", "0.1",
                 "--restitution", "1", "--json"])
    out, err = capsys.readouterr()
    assert code == 0
    doc = json.loads(out)                       # stdout is still only the JSON contract
    assert doc["max_tip_deflection"] > 0.5
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bladestrike: warning: max tip deflection")
    code = main(["strike", "--omega", "1", "--location", "5", "--mass", "0.1",
                 "--restitution", "1"])
    assert code == 0 and capsys.readouterr().err == ""
    code = main(["strike", "--omega", "5", "--location", "5", "--mass", "0.1",
                 "--restitution", "1", "--linear-limit", "2"])
    out, err = capsys.readouterr()
    assert code == 2 and "--linear-limit must be in (0, 1]" in err and out == ""


def test_campaign_flag_column_against_dense_reference(tmp_path):
    limit = 0.004      # puts the flag threshold inside this scene's range of deflections
    sc = parse_scene(scene(["linear_validity_exceeded", "max_tip_deflection"], limit))
    run_campaign(sc, tmp_path / "c")
    df = read_campaign(tmp_path / "c")
    assert df["linear_validity_exceeded"].dtype == bool
    field = pq.read_schema(next((tmp_path / "c").glob("part-*.parquet"))).field(
        "linear_validity_exceeded")
    assert str(field.type) == "bool" and field.metadata[b"unit"] == b"1"
    sol = rotating_solution(sc.beam, 3, 5.0)
    modal = strike_many(sol, df["location"], df["mass"], df["restitution"], window=0.5,
                        modal=True)["modal"]
    ref = dense_tip_max(sol, modal, 0.5)
    # Dense sampling at ~1e4 samples per fastest period is low by < (2 pi / 1e4)^2 / 8 =
    # 5e-8 of the curvature scale, the flag's maximum is certified to the default peak rtol
    # 1e-6: strikes within 1e-5 (> 1e-6 + 5e-8) of the threshold are left out.
    clear = np.abs(ref / (limit * L) - 1.0) > 1e-5
    flags = df["linear_validity_exceeded"].to_numpy()
    assert 0.1 < flags.mean() < 0.9
    np.testing.assert_array_equal(flags[clear], ref[clear] > limit * L)
    # The flag alone (no deflection column asked for) gives the same rows.
    run_campaign(parse_scene(scene(["linear_validity_exceeded"], limit)), tmp_path / "f")
    np.testing.assert_array_equal(read_campaign(tmp_path / "f")["linear_validity_exceeded"],
                                  flags)
    # The summary reports the flagged fraction with its Wilson interval.
    s = campaign_summary(tmp_path / "c")
    st = s["columns"]["linear_validity_exceeded"]
    assert st["true"] == int(flags.sum()) and st["fraction"] == pytest.approx(flags.mean())
    assert st["ci95_low"] < st["fraction"] < st["ci95_high"]
    assert "linear_validity_exceeded: " in format_summary(s)


def test_scene_limit_default_and_refusal():
    assert parse_scene(scene(["impulse"])).model.linear_limit == 0.1
    with pytest.raises(ValueError, match=r"\[model\]\.linear_limit must be in \(0, 1\]"):
        parse_scene(scene(["impulse"], limit=0))


def _first_mode_slope(xi):
    # d phi_1 / d xi of the textbook cantilever mode (double precision is exact enough for
    # mode 1), with b_1 from mpmath.
    b = float(cantilever_root_mp(1))
    s = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
    return b * (np.sinh(b * xi) + np.sin(b * xi) - s * (np.cosh(b * xi) - np.cos(b * xi)))


@pytest.mark.parametrize("direction", ["chordwise", "flapwise"])
def test_stiffness_not_positive_definite_is_refused_at_the_closed_form_threshold(direction):
    # With one mode, K(omega) = EI b^4 / L^3 + omega^2 rho (r kg1 + L kg2) [- omega^2 rho L
    # chordwise], kg1 = int (1 - xi) phi'^2, kg2 = int (1 - xi^2) / 2 phi'^2 (scipy quad
    # of the textbook mode). It vanishes at a negative hub radius r*; just above r* the
    # beam is accepted, just below it is refused.
    beam0 = Beam()
    omega = 4.0
    kg1 = quad(lambda x: (1 - x) * _first_mode_slope(x) ** 2, 0, 1, epsabs=1e-14)[0]
    kg2 = quad(lambda x: 0.5 * (1 - x * x) * _first_mode_slope(x) ** 2, 0, 1, epsabs=1e-14)[0]
    b4 = float(cantilever_root_mp(1)) ** 4
    k0 = beam0.EI * b4 / L**3 + omega**2 * beam0.rho * L * kg2
    if direction == "chordwise":
        k0 -= omega**2 * beam0.rho * L
    r_star = -k0 / (omega**2 * beam0.rho * kg1)
    assert r_star < 0
    ok = rotating_solution(Beam(hub_radius=r_star * (1 - 1e-6)), 1, omega, direction)
    assert ok.frequencies[0] > 0
    with pytest.raises(ValueError, match=r"not positive definite at omega = 4 rad/s .*"
                                         r"hub_radius = -"):
        rotating_solution(Beam(hub_radius=r_star * (1 + 1e-6)), 1, omega, direction)
    # More modes only lower the smallest eigenvalue (Rayleigh quotient), so the 7-mode
    # model is refused there too.
    with pytest.raises(ValueError, match="not positive definite"):
        rotating_solution(Beam(hub_radius=r_star * (1 + 1e-6)), 7, omega, direction)
