"""Drift guard: the current campaigns and command line give the rows and JSON that the code wrote
before the "One house" restructuring (tests/data/golden/, written from commit ee67202). This
guards behaviour against refactoring; it is not physical validation. The root moment's two
columns (max_root_moment, time_of_max_root_moment, and the command line's max_root_moment)
were written again when the root moment became a force summation
(bladestrike.model.force_summation, checked against the finite-element reactions in
tests/test_force_summation.py): a change of definition, not of the search, by up to 3.4 %
on these 7- and 12-mode rotating beams, the curvature form's own Ritz error there. Every
other column is still the one written from ee67202.

Integer and boolean columns are compared exactly. The float columns other than the maxima
were bit for bit the same until the eigenfunction values at the impact point came from a
recurrence over the modes (kernels/modes.py): they moved there by at most the sum of the two
evaluations' error bounds, (8 (i + 1) + 16) u and 2 b_i u times the size of the stable
form's terms (<= 5; tests/test_modes.py holds both), below 2e-13 for the <= 12 modes of
these scenes. The impulse, velocities, energy and contact duration are smooth functions of
those values (rational ones of p = V^T phi for a rigid impact), so they are compared to
PERTURBED times their column's largest magnitude: 50 times that change.

The maxima of the free response and their times are returned by the certified peak search
only to its tolerance: a faster search (the low-mode screen) may land on another point of
the same peak, or on another peak as high. Their comparison follows from the search's certificate
(kernels/peak.py): a returned
maximum M is within e0 (at most noise / 2) of a value |y| takes and max|y| <= M (1 + rtol)
+ noise, noise = ROUNDOFF_FACTOR n eps sum_k R_k. Two certified values M_old, M_new of one
maximum therefore differ by at most

    |M_new - M_old| <= rtol max|y| + 2 noise <= (rtol (1 + rtol) + 2 ROUNDOFF_FACTOR n eps K) M_old

with K a bound on sum_k R_k / M: NOISE_RATIO, checked below on the strikes of the
single-impact scenes (the flock's segments are free responses of the same strikes). Times
are compared only where the two maxima agree to ISOLATED: then both searches polished the
same peak (two distinct peaks of these sums of modes do not agree to 1e-9), and Newton's
stopping rule leaves each time within sqrt(4 eps |y / y''|) of the critical point, far below
TIME_TOLERANCE. Elsewhere the times may be seconds apart (nearly equal peaks) and are not
compared.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bladestrike import strike_many
from bladestrike.campaign import read_campaign, read_strikes, run_campaign
from bladestrike.campaign.rows import _solution
from bladestrike.scene.parsing import load_scene
from bladestrike.strikes.free_response import output_coefficients, solution_spectrum
from bladestrike.validation import DEFAULT_MODES
from bounds import PEAK_RTOL, ROUNDOFF_FACTOR
from limits import SUBPROCESS_TIMEOUT

GOLDEN = Path(__file__).parent / "data" / "golden"
SCENES = ("restitution", "contact", "pulse", "flock")
#: The peak columns and the column of each one's time.
PEAKS = {"max_tip_deflection": "time_of_max", "max_root_moment": "time_of_max_root_moment"}
#: Largest sum of modal amplitudes over the maximum, sum_k R_k / M, of a golden strike
#: (measured at most 2.9: test_the_noise_ratio_holds_for_the_golden_strikes).
NOISE_RATIO = 10.0
#: Maxima this close (relative) are the same peak: their times are compared.
ISOLATED = 1e-9
#: Times of the same peak agree to this [s].
TIME_TOLERANCE = 1e-6
#: The other float columns agree to this, relative to their largest magnitude (module
#: docstring: the eigenfunction values at the impact point moved by < 2e-13).
PERTURBED = 1e-11
EPS = np.finfo(float).eps


def peak_tolerance(rtol, modes):
    """Relative tolerance of two certified maxima of one response (module docstring)."""
    return rtol * (1.0 + rtol) + 2.0 * ROUNDOFF_FACTOR * modes * EPS * NOISE_RATIO


def assert_peaks_certified(got, expected, rtol, modes):
    """The peak columns within the certificate's tolerance, their times where isolated."""
    tol = peak_tolerance(rtol, modes)
    for peak, time in PEAKS.items():
        if peak not in expected:
            continue
        new, old = np.asarray(got[peak], dtype=float), np.asarray(expected[peak], dtype=float)
        assert np.all(np.abs(new - old) <= tol * np.abs(old)), peak
        same = np.abs(new - old) <= ISOLATED * np.abs(old)
        if time in expected:
            t_new = np.asarray(got[time], dtype=float)[same]
            t_old = np.asarray(expected[time], dtype=float)[same]
            assert np.all(np.abs(t_new - t_old) <= TIME_TOLERANCE), time


def assert_columns_close(got, expected):
    """The same columns; floats within PERTURBED of their column's scale (NaN where NaN),
    the others exactly."""
    assert list(got.columns) == list(expected.columns)
    for name in expected.columns:
        new, old = got[name].to_numpy(), expected[name].to_numpy()
        if old.dtype.kind != "f":
            np.testing.assert_array_equal(new, old, err_msg=name)
            continue
        assert np.array_equal(np.isnan(new), np.isnan(old)), name
        scale = np.nanmax(np.abs(old), initial=0.0)
        assert np.nanmax(np.abs(new - old), initial=0.0) <= PERTURBED * scale, name


def assert_values_close(got, expected):
    """JSON values: floats within PERTURBED of their own magnitude, the rest equal."""
    if isinstance(expected, dict):
        assert set(got) == set(expected)
        for key in expected:
            assert_values_close(got[key], expected[key])
    elif isinstance(expected, list):
        assert len(got) == len(expected)
        for a, b in zip(got, expected):
            assert_values_close(a, b)
    elif isinstance(expected, float):
        assert abs(got - expected) <= PERTURBED * abs(expected), (got, expected)
    else:
        assert got == expected


@pytest.mark.parametrize("name", SCENES)
def test_campaign_rows_are_those_written_before(name, tmp_path):
    out = tmp_path / name
    scene = load_scene(GOLDEN / f"{name}.toml")
    run_campaign(scene, out, chunk_size=512)
    got = read_campaign(out)
    expected = pd.read_parquet(GOLDEN / f"{name}.parquet")
    searched = [c for c in expected.columns if c in PEAKS or c in PEAKS.values()]
    assert_columns_close(got.drop(columns=searched), expected.drop(columns=searched))
    assert_peaks_certified(got, expected, scene.model.peak_rtol, scene.model.modes)
    if name == "flock":
        assert_columns_close(read_strikes(out),
                             pd.read_parquet(GOLDEN / "flock_strikes.parquet"))


@pytest.mark.parametrize("name", ["restitution", "contact", "pulse"])
def test_the_noise_ratio_holds_for_the_golden_strikes(name):
    # sum_k R_k / M from each strike's free response (its modal state after impact).
    scene = load_scene(GOLDEN / f"{name}.toml")
    rows = pd.read_parquet(GOLDEN / f"{name}.parquet")
    for omega in np.unique(rows["omega"]):
        sel = rows[rows["omega"] == omega]
        solution = _solution(scene, omega)
        eta, etadot = strike_many(solution, sel["location"].values, sel["mass"].values,
                                  sel["restitution"].values, scene.particle_velocity,
                                  window=scene.window, modal=True, impact=scene.model.impact,
                                  damping=scene.model.damping)["modal"].transpose(1, 0, 2)
        spec = solution_spectrum(solution, scene.model.damping)
        for coef, peak in zip(output_coefficients(solution), PEAKS):
            radius = np.hypot(coef * eta, coef * (etadot + spec[1] * eta) / spec[2]).sum(1)
            assert np.all(radius <= NOISE_RATIO * sel[peak].values), (omega, peak)


@pytest.mark.parametrize("case", json.loads((GOLDEN / "cli.json").read_text()),
                         ids=lambda c: " ".join(c["args"][:1] + c["args"][-3:-1]))
def test_command_line_json_is_that_written_before(case):
    done = subprocess.run([sys.executable, "-m", "bladestrike", *case["args"]],
                          capture_output=True, text=True, check=True, timeout=SUBPROCESS_TIMEOUT)
    got = json.loads(done.stdout)
    expected = case["json"]
    searched = set(PEAKS) | set(PEAKS.values())
    assert_values_close({k: v for k, v in got.items() if k not in searched},
                        {k: v for k, v in expected.items() if k not in searched})
    if "max_tip_deflection" in expected:
        args = case["args"]
        modes = int(args[args.index("--modes") + 1]) if "--modes" in args else DEFAULT_MODES
        assert_peaks_certified(got, expected, PEAK_RTOL, modes)
