"""The command line: JSON contracts, tables, and refusal of bad input (exit 2, no traceback)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from bladestrike import PAPER_BEAM
from bladestrike.commands.cli import main
from bounds import EPS, eigenvalue_error_bound, free_response_bound, harmonic_rounding
from bounds import PEAK_RTOL as RTOL
from reference import (
    contact_strike,
    dense_max_abs,
    harmonic_max_abs,
    modal_matrices,
    mode_row,
    restitution_free_response,
    root_moment_row,
    stiffness,
)

#: The paper's beam with its 7 modes (the CLI's defaults).
N = 7

#: The keys of the command line's contract (docs/cli.md), copied from it (not from the code).
STRIKE_KEYS = ["frequencies_hz", "beam_velocity", "particle_velocity", "impulse", "energy",
               "max_tip_deflection", "time_of_max", "max_root_moment"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_modes_json(capsys):
    code, out, _ = run(capsys, "modes", "--omega", "1", "5", "10", "--json")
    assert code == 0
    doc = json.loads(out)
    assert list(doc) == ["omega", "frequencies_hz"]
    assert doc["omega"] == [1.0, 5.0, 10.0]
    assert np.shape(doc["frequencies_hz"]) == (3, 7)
    # Against scipy's eigh of the reference's own matrices (own quadrature of the mpmath
    # modes): the engine within eigenvalue_error_bound, scipy's plain solve within
    # 3 n eps lambda_max; the frequency's relative error is half the eigenvalue's.
    from scipy.linalg import eigh

    mats = modal_matrices(PAPER_BEAM, N)
    for omega, got in zip(doc["omega"], doc["frequencies_hz"]):
        lam = eigh(stiffness(mats, omega, "chordwise"), mats.M, eigvals_only=True)
        rtol = 0.5 * (eigenvalue_error_bound(lam) + 3 * N * EPS * lam.max()) / lam + 2 * EPS
        assert np.all(np.abs(np.asarray(got) / (np.sqrt(lam) / (2 * np.pi)) - 1) <= rtol)


def test_modes_table(capsys):
    code, out, _ = run(capsys, "modes", "--omega", "0", "5", "--modes", "3", "--direction",
                       "flapwise")
    assert code == 0
    assert "mode 3" in out and "flapwise" in out
    # gamma = 0: f_1 = b_1^2 / (2 pi T), T = sqrt(rho L^4 / EI)
    f1 = 1.8751040687119611**2 / (2 * np.pi * PAPER_BEAM.time_scale)
    assert f"{f1:.6g}" in out


def _strike_json(capsys, *argv):
    code, out, err = run(capsys, "strike", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def _check_maxima(doc, ref, window, time, omega, location, direction="chordwise", zeta=0.0):
    # Maxima of the reference's free response: undamped, reference.harmonic_max_abs (every
    # interval that can hold the maximum is searched); damped, dense_max_abs. Certified:
    # M in [max / (1 + RTOL) - noise, max], up to free_response_bound between the two
    # eigen-solutions; the time within sqrt(2 delta y / |y''|) of an isolated maximum.
    rows = {"max_tip_deflection": mode_row(N, 1.0),
            "max_root_moment": root_moment_row(ref.mats, omega, direction, location)[0]}
    for key, row in rows.items():
        if zeta == 0.0:
            b = (row @ ref.vectors) * ref.etadot / ref.freq
            best, at = harmonic_max_abs(np.zeros(N), b, ref.freq, window, per_period=64)
        else:
            best, at = dense_max_abs(lambda t, row=row: ref.deflection(row[None, :], t)[0],
                                     window, int(window * ref.freq.max() / np.pi * 100) + 1001)
        slack = free_response_bound(ref, row, window)[0] + harmonic_rounding(
            np.zeros(N), (row @ ref.vectors) * ref.etadot / ref.freq, ref.freq, window)
        assert best / (1 + RTOL) - slack <= doc[key] <= best + slack, key
        if key == "max_tip_deflection" and 0 < at < window:
            h = 1e-4
            y = np.abs(ref.deflection(row[None, :], [at - h, at, at + h])[0])
            curvature = abs(y[0] - 2 * y[1] + y[2]) / h**2
            assert doc["time_of_max"] == pytest.approx(
                time + at, abs=np.sqrt(2 * (RTOL * best + slack) / curvature) + 1e-9)


def test_strike_json_contract_and_values(capsys):
    doc = _strike_json(capsys, "--omega", "5", "--location", "5", "--mass", "0.1",
                       "--restitution", "1")
    assert list(doc) == STRIKE_KEYS
    # Paper eq. 16 with 7 modes at the tip: sum phi_i(L)^2 = 28, rho L = 6 kg; G is a sum
    # of n terms (8 n eps allowed for it and the few operations after).
    v = 5.0 * 5.0
    rel = 8 * N * EPS
    assert doc["beam_velocity"] == pytest.approx(v, rel=2 * EPS)
    assert doc["particle_velocity"] == pytest.approx(2 * v / (1 + 0.1 * 28 / 6), rel=rel)
    assert doc["impulse"] == pytest.approx(0.1 * doc["particle_velocity"], rel=rel)
    # E = 1/2 J^2 G for a beam at rest, G = 28 / 6.
    assert doc["energy"] == pytest.approx(0.5 * doc["impulse"] ** 2 * 28 / 6, rel=rel)
    ref = restitution_free_response(PAPER_BEAM, N, 5.0, 5.0, 0.1, 1.0)
    _check_maxima(doc, ref, 5.0, 1.0, 5.0, 5.0)
    assert len(doc["frequencies_hz"]) == 7


def test_strike_flapwise_moving_particle(capsys):
    # Flapwise: no rigid speed, v_b = 0; the particle meets the beam at -10 m/s:
    # J = m (1 + e) (v_b - v_m) / (1 + m G), v_m+ = v_m + J / m (eqs. 14-16).
    doc = _strike_json(capsys, "--omega", "5", "--location", "5", "--mass", "0.5",
                       "--restitution", "0.5", "--time", "0", "--window", "0.5",
                       "--direction", "flapwise", "--particle-velocity", "-10")
    J = 0.5 * 1.5 * 10.0 / (1 + 0.5 * 28 / 6)
    rel = 8 * N * EPS
    assert doc["beam_velocity"] == 0.0
    assert doc["impulse"] == pytest.approx(J, rel=rel)
    assert doc["particle_velocity"] == pytest.approx(-10.0 + J / 0.5, rel=rel)
    ref = restitution_free_response(PAPER_BEAM, N, 5.0, 5.0, 0.5, 0.5, "flapwise", -10.0)
    _check_maxima(doc, ref, 0.5, 0.0, 5.0, 5.0, "flapwise")


def test_strike_with_damping(capsys):
    # --damping: every mode at zeta = 0.02; the impulse is the undamped one (the beam is at
    # rest), the maxima those of the damped reference response.
    doc = _strike_json(capsys, "--omega", "5", "--location", "4", "--mass", "0.3",
                       "--restitution", "0.7", "--time", "0", "--window", "0.5",
                       "--damping", "0.02")
    ref = restitution_free_response(PAPER_BEAM, N, 5.0, 4.0, 0.3, 0.7, zeta=0.02)
    assert doc["impulse"] == pytest.approx(ref.impulse, rel=ref.state["condition"] * 9 * EPS
                                           + 8 * N * EPS)
    _check_maxima(doc, ref, 0.5, 0.0, 5.0, 4.0, zeta=0.02)


def test_strike_contact_model(capsys):
    # --impact contact: against reference.contact_strike (DOP853 in the Ritz coordinates,
    # the reference's own matrices and dashpot); DOP853's global error <= steps * rtol.
    doc = _strike_json(capsys, "--omega", "5", "--location", "5", "--mass", "0.5",
                       "--restitution", "0.5", "--time", "0", "--window", "0.5",
                       "--impact", "contact", "--contact-stiffness", "2e5")
    ref = contact_strike(PAPER_BEAM, N, 5.0, "chordwise", 5.0, 0.5, 0.5, 2e5, 0.5)
    ivp_err = ref["steps"] * 1e-12
    assert doc["impulse"] == pytest.approx(ref["impulse"], rel=ivp_err)
    assert doc["energy"] == pytest.approx(ref["energy"], rel=2 * ivp_err)
    (tip, _), (root, _) = ref["maxima"]
    assert doc["max_tip_deflection"] == pytest.approx(tip, rel=ivp_err + RTOL)
    assert doc["max_root_moment"] == pytest.approx(root, rel=ivp_err + RTOL)


def test_strike_recontact_angle_and_contact_cap(capsys):
    # --recontact-angle 0.1 and --max-contacts 2 against the ivp reference with the same
    # limits (tolerances as tests/test_sequence.py's SEQUENCE_RTOL and SEQUENCE_TIME_TOL).
    from ivp_sequence import simulate

    argv = ("--omega", "5", "--location", "5", "--mass", "0.5", "--restitution", "0.5",
            "--time", "0", "--window", "0.5", "--recontact")
    strikes = [{"time": 0.0, "location": 5.0, "mass": 0.5, "restitution": 0.5}]
    for extra, kw in ((("--recontact-angle", "0.1"), {"angle": 0.1}),
                      (("--max-contacts", "2"), {"max_contacts": 2})):
        doc = _strike_json(capsys, *argv, *extra)
        ref = simulate(PAPER_BEAM, N, 5.0, strikes, 0.5, **kw)
        assert doc["contacts"] == len(ref["contact_times"])
        np.testing.assert_allclose(doc["contact_times"], ref["contact_times"], rtol=0,
                                   atol=1e-7)
        assert doc["impulse"] == pytest.approx(ref["impulse"], rel=1e-6)
        assert doc["max_tip_deflection"] == pytest.approx(ref["max_tip_deflection"],
                                                          rel=1e-6 + RTOL)
    assert doc["contacts"] == 2


def test_strike_table(capsys):
    code, out, _ = run(capsys, "strike", "--omega", "5", "--location", "3", "--mass", "0.2",
                       "--restitution", "0.5", "--window", "2", "--time", "0.5")
    assert code == 0
    for key in STRIKE_KEYS[1:]:
        assert key in out
    assert "N s" in out and "number of modes" in out


BAD = [
    (["modes", "--omega", "-1"], "omega"),
    (["modes", "--omega", "nan"], "omega"),
    (["modes", "--omega", "1", "--length", "0"], "length"),
    (["modes", "--omega", "1", "--E=-7e10"], "E"),
    (["modes", "--omega", "1", "--I", "inf"], "I"),
    (["modes", "--omega", "1", "--rho", "0"], "rho"),
    (["modes", "--omega", "1", "--hub-radius", "nan"], "hub_radius"),
    (["modes", "--omega", "1", "--modes", "0"], "modes"),
    (["modes", "--omega", "1", "--modes", "1000"], "modes"),
    (["modes", "--omega", "1", "--modes", "2.5"], "--modes"),
    (["modes", "--omega", "1", "--direction", "sideways"], "--direction"),
    (["modes", "--omega", "3", "--hub-radius", "-100", "--direction", "flapwise"],
     "positive definite"),
    (["strike", "--omega", "5", "--location", "5.5", "--mass", "0.1", "--restitution", "1"],
     "location"),
    (["strike", "--omega", "5", "--location", "-0.1", "--mass", "0.1", "--restitution", "1"],
     "location"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0", "--restitution", "1"], "mass"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "-1", "--restitution", "1"], "mass"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0.1", "--restitution", "1.01"],
     "restitution"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0.1", "--restitution", "-0.5"],
     "restitution"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0.1", "--restitution", "1",
      "--time", "-1"], "time"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0.1", "--restitution", "1",
      "--window", "0"], "window"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0.1", "--restitution", "1",
      "--particle-velocity", "inf"], "particle_velocity"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "0.1", "--restitution", "1",
      "--peak-rtol", "0.5"], "peak_rtol"),
    (["strike", "--omega", "5", "--location", "5", "--mass", "abc", "--restitution", "1"],
     "--mass"),
    (["strike", "--location", "5", "--mass", "0.1", "--restitution", "1"],
     "one of --omega, --spin-up or --ramp is required"),
]


@pytest.mark.parametrize("argv,name", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_refused(capsys, argv, name):
    # argparse's own errors (a flag's type, a choice) exit 2 through SystemExit; the
    # parameter checks return 2.
    if name.startswith("--"):
        with pytest.raises(SystemExit) as info:
            main(argv)
        code = info.value.code
    else:
        code = main(argv)
    assert code == 2
    out, err = capsys.readouterr()
    if name.startswith("--") or " " in name:
        assert name in err
    else:  # the message names the parameter (as its flag) and its range
        assert f"error: --{name.replace('_', '-')} must" in err
    assert "Traceback" not in err and out == ""


def test_argparse_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["strike", "--omega", "5"])
    assert info.value.code == 2


def test_python_m_entry_point_and_exit_status():
    ok = subprocess.run([sys.executable, "-m", "bladestrike", "modes", "--omega", "2", "--json"],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and "frequencies_hz" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "bladestrike", "strike", "--omega", "5",
                          "--location", "9", "--mass", "0.1", "--restitution", "1"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2
    assert "location must be in [0, 5]" in bad.stderr and "Traceback" not in bad.stderr
