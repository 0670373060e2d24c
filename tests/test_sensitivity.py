"""Sobol' indices (bladestrike.risk.sensitivity): the estimators against the Ishigami function's
analytic indices and against SALib on the same points; the `sensitivity` command."""

import json
import math
import warnings

import numpy as np
import pytest

from bladestrike.commands.cli import main
from bladestrike.risk.sensitivity import (
    bootstrap_intervals,
    centred,
    cross_matrices,
    saltelli_matrices,
    sobol_indices,
)
from bounds import EPS

A_ISHIGAMI, B_ISHIGAMI = 7.0, 0.1


def ishigami(x):
    # x in [0, 1)^3 mapped to [-pi, pi)^3.
    z = np.pi * (2.0 * x - 1.0)
    return np.sin(z[..., 0]) + A_ISHIGAMI * np.sin(z[..., 1]) ** 2 \
        + B_ISHIGAMI * z[..., 2] ** 4 * np.sin(z[..., 0])


def ishigami_indices():
    # Closed forms (Ishigami & Homma 1990; Saltelli et al., Global Sensitivity Analysis:
    # The Primer, 2008, sec. 4.9): V1 = (1 + b pi^4 / 5)^2 / 2, V2 = a^2 / 8,
    # V13 = b^2 pi^8 (1/18 - 1/50), V = V1 + V2 + V13.
    a, b = A_ISHIGAMI, B_ISHIGAMI
    v1 = 0.5 * (1.0 + b * math.pi**4 / 5.0) ** 2
    v2 = a * a / 8.0
    v13 = b * b * math.pi**8 * (1.0 / 18.0 - 1.0 / 50.0)
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def _ishigami_run(n, seed):
    rng = np.random.default_rng(seed)
    a, b = saltelli_matrices(3, n, rng)
    ab = cross_matrices(a, b)
    return (*centred(ishigami(a), ishigami(b), ishigami(ab)), rng)


def test_ishigami_indices_within_their_bootstrap_intervals():
    # n = 2^14 (81,920 evaluations), seed 3. The estimators' sampling error is what the
    # bootstrap measures: each analytic index must lie within 4 bootstrap standard errors
    # (se = interval width / 3.92) of its estimate, plus 2e-3 for the bootstrap's own
    # error in estimating a percentile interval from 400 resamples.
    f_a, f_b, f_ab, rng = _ishigami_run(2**14, 3)
    first, total = sobol_indices(f_a, f_b, f_ab)
    first_ci, total_ci = bootstrap_intervals(f_a, f_b, f_ab, 400, rng)
    s1, st = ishigami_indices()
    for est, ci, exact in ((first, first_ci, s1), (total, total_ci, st)):
        se = (ci[:, 1] - ci[:, 0]) / 3.92
        assert np.all(np.abs(est - exact) <= 4.0 * se + 2e-3), (est, exact, se)
        assert np.all(ci[:, 0] <= est) and np.all(est <= ci[:, 1])


def test_the_estimators_are_salibs_on_the_same_points():
    # SALib's sobol.analyze without second-order indices uses the same two estimators
    # (Saltelli 2010 first order, Jansen total); on the same outputs, in its layout
    # (per base point: A, AB_1 .. AB_d, B), they agree to round-off: sums of n terms
    # (n eps relative) over a variance SALib takes after standardising Y.
    from SALib.analyze import sobol

    n = 2**12
    f_a, f_b, f_ab, _ = _ishigami_run(n, 5)
    y = np.column_stack([f_a, f_ab.T, f_b]).ravel()
    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[0, 1]] * 3}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = sobol.analyze(problem, y, calc_second_order=False, num_resamples=10, seed=1)
    first, total = sobol_indices(f_a, f_b, f_ab)
    np.testing.assert_allclose(first, ref["S1"], rtol=0, atol=64 * n * EPS)
    np.testing.assert_allclose(total, ref["ST"], rtol=0, atol=64 * n * EPS)


def test_cross_matrices_take_one_column_from_b():
    rng = np.random.default_rng(0)
    a, b = rng.random((5, 3)), rng.random((5, 3))
    ab = cross_matrices(a, b)
    for i in range(3):
        expect = a.copy()
        expect[:, i] = b[:, i]
        assert np.array_equal(ab[i], expect)


SCENE = """
[model]
modes = 3
[rotor]
omega = 5.0
[window]
duration = 0.2
[strikes]
count = 10
seed = 4
time = 1.0
location = { dist = "uniform", low = 0.5, high = 5.0 }
mass = { dist = "lognormal", median = 0.1, sigma = 0.5 }
restitution = 0.5
[outputs]
columns = ["impulse"]
"""


def test_sensitivity_command_json(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    plot = tmp_path / "s.png"
    assert main(["sensitivity", str(path), "--output", "max_tip_deflection", "--strikes", "256",
                 "--bootstrap", "200", "--json", "--plot", str(plot)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["output"] == "max_tip_deflection" and s["evaluations"] == 256 * 4
    assert set(s["inputs"]) == {"location", "mass"}       # the constants are not inputs
    for v in s["inputs"].values():
        assert v["first_order_ci"][0] <= v["first_order"] <= v["first_order_ci"][1]
        assert v["total_ci"][0] <= v["total"] <= v["total_ci"][1]
    assert plot.stat().st_size > 0


@pytest.mark.parametrize("args, message", [
    (["--output", "max_tip_deflection", "--strikes", "300"], "--strikes must be a power of two"),
    (["--output", "tip"], "output must be one of"),
    (["--output", "impulse", "--bootstrap", "5"], "--bootstrap must be an integer in"),
])
def test_sensitivity_command_refuses_bad_input(tmp_path, capsys, args, message):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    assert main(["sensitivity", str(path), *args]) == 2
    assert message in capsys.readouterr().err


def test_a_flock_scene_is_refused(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SCENE + '[flock]\ncount = 2\narrival = { dist = "uniform", low = 0.0, '
                            'high = 0.1 }\n')
    assert main(["sensitivity", str(path), "--output", "impulse", "--strikes", "64"]) == 2
    assert "[flock]" in capsys.readouterr().err


def test_indices_do_not_move_with_a_shift_of_the_output():
    # Centring makes the estimates shift-invariant: an output 1e4 larger by a constant
    # gives the same indices up to the rounding of the shifted values (1e4 eps relative
    # to the output's spread, ~1e-12 here; 1e-9 allowed).
    a, b = saltelli_matrices(3, 2**10, np.random.default_rng(9))
    ab = cross_matrices(a, b)
    base = sobol_indices(*centred(ishigami(a), ishigami(b), ishigami(ab)))
    moved = sobol_indices(*centred(ishigami(a) + 1e4, ishigami(b) + 1e4, ishigami(ab) + 1e4))
    np.testing.assert_allclose(moved, base, rtol=0, atol=1e-9)
