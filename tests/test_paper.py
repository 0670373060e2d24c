"""`bladestrike paper`: every figure written, its numbers checked against closed forms.

The tables of Figs. 2-8 are held against the references' own computation of the paper's
strike (reference.restitution_free_response: own quadrature of the mpmath modes, the
impact as a linear solve, scipy's eigendecomposition, numpy sin); Figs. 6 and 9-11 against
the closed forms of eqs. 16-18.
"""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from bladestrike import PAPER_BEAM
from bladestrike.commands.cli import main
from bladestrike.commands.paper import SCENES_DIR, load_figure_scene
from bounds import EPS, eigen_pair_errors, free_response_bound
from bounds import PEAK_RTOL as RTOL
from reference import modal_matrices, mode_row, restitution_free_response, textbook_modes

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: The tables are written with float_format "%.10g": half a unit of the 10th significant
#: digit is at most 5e-10 of the value.
CSV_RTOL = 5e-10
#: The paper's case: Table 1 beam, 7 modes, t_I = 1 s, m = 0.1 kg, e = 1, a = 5 m, omega = 5.
N, T_I = 7, 1.0


def _reference(omega, location, mass=0.1, restitution=1.0):
    return restitution_free_response(PAPER_BEAM, N, omega, location, mass, restitution)


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["paper", "--out", str(out)]) == 0
    return out


def test_all_figures_written(figures):
    for k in range(2, 12):
        name = f"fig{k:02d}"
        assert (figures / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
        assert len(pd.read_csv(figures / f"{name}.csv")) > 0
    assert not list(figures.glob("*.part")) and not list(figures.glob(".*"))


def test_fig09_particle_velocity_closed_form(figures):
    # Eq. 16 with the beam at rest: v_m+ = (1 + e) omega a / (1 + m/(rho L) sum phi_i(a)^2),
    # at the tip sum phi_i(L)^2 = 4 n = 28, rho L = 6 kg.
    t = pd.read_csv(figures / "fig09.csv")
    expected = 2 * 25.0 / (1 + t["mass"] * 28 / 6.0)
    # The engine's G rounds over n modes (8 n eps allowed), the table to CSV_RTOL.
    np.testing.assert_allclose(t["particle_velocity"], expected, rtol=CSV_RTOL + 8 * N * EPS)


def test_fig10_tends_to_large_mass_limit(figures):
    # Max tip deflection grows with m and levels off (paper, Fig. 10): its value at the
    # largest mass equals the m -> inf impulse of eq. 18 times the response per unit impulse.
    t = pd.read_csv(figures / "fig10.csv")
    assert np.all(np.diff(t["max_tip_deflection"]) > 0)
    # The response is J times the unit-impulse response; each maximum is certified within
    # RTOL of the true one, and each table value rounded to CSV_RTOL.
    per_impulse = t["max_tip_deflection"] / t["impulse"]
    np.testing.assert_allclose(per_impulse, per_impulse.iloc[0], rtol=2 * RTOL + 4 * CSV_RTOL)
    j_inf = 6.0 * 25.0 * 2 / 28.0
    assert t["impulse"].iloc[-1] == pytest.approx(j_inf / (1 + 6.0 / (28 * 100.0)),
                                                  rel=CSV_RTOL + 8 * N * EPS)


def test_fig11_linear_in_restitution(figures):
    # v_m+ and the response are proportional to (1 + e) (eq. 16 and linearity).
    # Certified maxima (RTOL each) and table rounding; the velocity only the rounding.
    t = pd.read_csv(figures / "fig11.csv")
    for col, rtol in (("particle_velocity", 4 * CSV_RTOL + 8 * N * EPS),
                      ("max_tip_deflection", 2 * RTOL + 4 * CSV_RTOL)):
        np.testing.assert_allclose(t[col] / (1 + t["restitution"]),
                                   t[col].iloc[0], rtol=rtol)


def _check_history(table, parameter, **fixed):
    # Tip deflection tables: 0 before t_I, the reference's free response after it.
    tip_row = mode_row(N, 1.0)[None, :]
    for value, g in table.groupby(parameter):
        ref = _reference(**{parameter: value, **fixed})
        before = g["time"] < T_I
        assert np.all(g.loc[before, "tip_deflection"] == 0.0)
        tau = g.loc[~before, "time"].to_numpy() - T_I
        expected = ref.deflection(tip_row, tau)[0]
        bound = free_response_bound(ref, tip_row, tau.max())[0]
        got = g.loc[~before, "tip_deflection"].to_numpy()
        assert np.all(np.abs(got - expected) <= CSV_RTOL * np.abs(expected) + bound)


def test_fig02_history_against_the_reference(figures):
    t = pd.read_csv(figures / "fig02.csv")
    _check_history(t, "omega", location=5.0)
    # The stiffening of Fig. 2: larger peaks at higher speed.
    peaks = t.groupby("omega")["tip_deflection"].apply(lambda s: s.abs().max())
    assert peaks.is_monotonic_increasing


def test_fig05_history_against_the_reference(figures):
    _check_history(pd.read_csv(figures / "fig05.csv"), "location", omega=5.0)


def _check_spectrum(table, parameter, **fixed):
    # Energy per mode: 1/2 etadot_k^2 with etadot = V^T M qdot+ (scipy's modes). A mode's
    # energy moves with its eigenvector by <= 2 angle_k sqrt(e_k E) + angle_k^2 E, and with
    # the state solve by 2 kappa (n + 2) eps; frequencies by their relative error.
    for value, g in table.groupby(parameter):
        ref = _reference(**{parameter: value, **fixed})
        rel_freq, angle = eigen_pair_errors(ref)
        e, total = ref.modal_energy, ref.energy
        bound = (2 * angle * np.sqrt(e * total) + angle**2 * total
                 + 2 * ref.state["condition"] * (N + 2) * EPS * e)
        g = g.sort_values("mode")
        np.testing.assert_array_equal(g["mode"], np.arange(1, N + 1))
        np.testing.assert_allclose(g["frequency_hz"], ref.freq / (2 * np.pi),
                                   rtol=CSV_RTOL + rel_freq.max())
        assert np.all(np.abs(g["energy"] - e) <= CSV_RTOL * e + bound)
        # The ratio e_k / sum e: both parts within their bounds (the sum within sum bound).
        ratio_bound = (CSV_RTOL * e + bound) / total + e / total * bound.sum() / total
        assert np.all(np.abs(g["energy_ratio"] - e / total) <= ratio_bound + CSV_RTOL * e / total)


def test_fig03_modal_energies_against_the_reference(figures):
    _check_spectrum(pd.read_csv(figures / "fig03.csv"), "omega", location=5.0)


def test_fig07_energy_ratios_against_the_reference(figures):
    _check_spectrum(pd.read_csv(figures / "fig07.csv"), "location", omega=5.0)


def _check_shapes(table, parameter, **fixed):
    for (value, time), g in table.groupby([parameter, "time"]):
        ref = _reference(**{parameter: value, **fixed})
        xi = tuple(g["x"].to_numpy() / PAPER_BEAM.length)
        rows = textbook_modes(N, xi)[0].T                      # (points, n)
        expected = ref.deflection(rows, time - T_I)[:, 0]
        bound = free_response_bound(ref, rows, time - T_I)
        got = g["deflection"].to_numpy()
        assert np.all(np.abs(got - expected) <= CSV_RTOL * np.abs(expected) + bound)


def test_fig04_shapes_against_the_reference(figures):
    _check_shapes(pd.read_csv(figures / "fig04.csv"), "omega", location=5.0)


def test_fig08_shapes_against_the_reference(figures):
    _check_shapes(pd.read_csv(figures / "fig08.csv"), "location", omega=5.0)


def test_fig06_energy_against_the_closed_form(figures):
    # Beam at rest: J = m (1 + e) omega a / (1 + m G(a)), E = 1/2 J^2 G(a) with
    # G = phi(a)^T M^-1 phi(a) (reference matrices and mpmath modes). Both sides are within
    # a few n eps of exact: the CSV rounding dominates.
    t = pd.read_csv(figures / "fig06.csv")
    a = t["location"].to_numpy()
    M = modal_matrices(PAPER_BEAM, N).M
    phi = textbook_modes(N, tuple(a / PAPER_BEAM.length))[0]               # (n, points)
    G = np.einsum("ip,ip->p", phi, np.linalg.solve(M, phi))
    J = 0.1 * 2 * 5.0 * a / (1 + 0.1 * G)
    E = 0.5 * J**2 * G
    assert np.all(np.abs(t["energy"] - E) <= (CSV_RTOL + 8 * N * EPS) * E)


def test_key_numbers(figures):
    doc = json.loads((figures / "key_numbers.json").read_text())
    assert set(doc["frequencies_hz"]) == {"1", "5", "10"}
    # JSON keeps every digit: only the engine's rounding of G (8 n eps).
    assert doc["vs_restitution"][-1]["particle_velocity"] == pytest.approx(
        2 * 25.0 / (1 + 0.1 * 28 / 6), rel=8 * N * EPS)


def test_bad_scene_refused_nothing_written(tmp_path, capsys):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    shutil.copy(SCENES_DIR / "fig02.toml", scenes / "fig02.toml")
    text = (SCENES_DIR / "fig09.toml").read_text().replace("[plot]", "[plot]\ncolour = 3")
    (scenes / "fig09.toml").write_text(text)
    out = tmp_path / "out"
    assert main(["paper", "--out", str(out), "--scenes", str(scenes)]) == 2
    err = capsys.readouterr().err
    assert "[plot].colour" in err and "fig09.toml" in err
    assert not out.exists()


@pytest.mark.parametrize("edit,name", [
    (("mass = 0.1", "mass = -0.1"), "[strike].mass"),
    (("restitution = 1.0", "restitution = 1.5"), "[strike].restitution"),
    (("location = 5.0", "location = 7.0"), "[strike].location"),
    (("modes = 7", "modes = 0"), "modes"),
    (('direction = "chordwise"', 'direction = "up"'), "[model].direction"),
    (('impact = "restitution"', 'impact = "glue"'), "[model].impact"),
])
def test_bad_scene_values(tmp_path, edit, name):
    text = (SCENES_DIR / "fig04.toml").read_text()
    assert edit[0] in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(edit[0], edit[1]))
    with pytest.raises(ValueError, match=name.replace("[", r"\[").replace("]", r"\]")):
        load_figure_scene(path)
