"""``bladestrike bench``: its reference against an independent optimiser, and its tables.

One quick run (a few seconds) serves every table test. What is asserted are the claims
the tables support: the kernel's maxima are within their certified tolerance of the
reference, the sampled baselines are not, and solve_ivp's error follows its tolerance.
No timing is asserted.
"""

import contextlib
import io
import json

import numpy as np
import pytest

from bladestrike.commands.bench import reference_peaks
from bladestrike.commands.cli import main
from bounds import EPS, ROUNDOFF_FACTOR, harmonic_rounding
from reference import dense_max_abs

#: The quick bench compiles and runs every table's kernels in its fixture (152 s from an
#: empty numba cache on 2 cores, 2026-12-24): longer than the suite's default limit.
pytestmark = pytest.mark.timeout(1800)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        code = main(["bench", "--quick", "--json", "--out", str(out)])
    assert code == 0
    return json.loads(stdout.getvalue()), out


@pytest.mark.parametrize("seed", range(4))
def test_reference_peaks_against_bounded_optimiser(seed):
    rng = np.random.default_rng(seed)
    n = 6
    freq = np.sort(rng.uniform(1.0, 80.0, n))
    a = rng.normal(size=(3, n)) / freq
    b = rng.normal(size=(3, n)) / freq
    peak, tau = reference_peaks(a, b, freq, 3.0)
    for i in range(3):
        def f(t, i=i):
            x = np.outer(np.atleast_1d(t), freq)
            return np.cos(x) @ a[i] + np.sin(x) @ b[i]

        # 400 samples per fastest period then a bounded optimiser. Both are values of f
        # near the same maximum, up to the rounding of two evaluations
        # (bounds.harmonic_rounding) and the optimiser's own resolution: scipy's bounded
        # method stops at dt = sqrt(eps) |u| + xatol / 3 in the bracket offset u <= 2 h
        # (bounded here by sqrt(eps) 3 s + xatol), which costs C dt^2 / 2 of value
        # (C = sum R_k Omega_k^2); Newton's point is the better one.
        ref, t_ref = dense_max_abs(f, 3.0, int(3.0 * freq.max() / (2 * np.pi) * 400) + 1001)
        slack = harmonic_rounding(a[i], b[i], freq, 3.0)
        curvature = float(np.sum(np.hypot(a[i], b[i]) * freq**2))
        dt = np.sqrt(np.finfo(float).eps) * 3.0 + 1e-13
        assert ref - slack <= peak[i] <= ref + curvature * dt**2 / 2 + slack
        assert abs(f(tau[i])[0]) == pytest.approx(peak[i], abs=slack)


def _certified_slack(result, rtol, output):
    # The certificate, max / (1 + rtol) - noise <= M <= max (kernels/peak.py), relative to
    # the maximum: rtol / (1 + rtol), the search's noise ROUNDOFF_FACTOR n eps sum_k R_k,
    # and the rounding of the search's and the reference's evaluations, eps (Omega_max T +
    # 2 + 2 n) sum_k R_k each (bounds.harmonic_rounding); sum_k R_k / M is at most the
    # bench's amplitude_ratio of the output (the largest over its strikes).
    n, ratio = result["modes_of_scene"], result["amplitude_ratio"][output]
    rounding = result["fastest"] * result["window"] + 2 + 2 * n
    return rtol / (1 + rtol) + (ROUNDOFF_FACTOR * n + 2 * rounding) * EPS * ratio


def test_kernel_maxima_within_their_certified_tolerance(quick):
    result, _ = quick
    for row in result["tolerance"]:
        rtol = row["peak_rtol"]
        assert row["err_max_tip_deflection"] <= _certified_slack(result, rtol, "tip")
        assert row["err_max_root_moment"] <= _certified_slack(result, rtol, "root")
    # The time of an isolated interior maximum is Newton's root of y' = 0, to round-off
    # (kernels/peak.py); 1e-6 s allows the rounding of times up to ~1e10 s and is far below
    # the distance between two peaks (a period of mode 7: 13 ms), which a wrong peak would
    # show. Not derived from a bound for near-ties between peaks within rtol.
    tight = [r for r in result["tolerance"] if r["peak_rtol"] <= 1e-6]
    assert tight and all(r["err_time_of_max"] < 1e-6 for r in tight)


def test_sampled_baselines_are_coarser_than_the_kernel(quick):
    result, _ = quick
    errs = [r["err_max_tip_deflection"] for r in result["numpy"]]
    assert errs == sorted(errs, reverse=True)       # more samples, smaller error
    # By its certificate the kernel's row at the tightest rtol (1e-8) is within that rtol
    # (round-off allowed, as above), which is below 1e-2 of the best sampled baseline's
    # error (48 samples per period, parabola-refined: 7.3e-6 measured, an O(h^4) error).
    best = min(result["tolerance"], key=lambda r: r["peak_rtol"])
    assert best["err_max_tip_deflection"] <= _certified_slack(result, best["peak_rtol"], "tip")
    assert best["peak_rtol"] < 1e-2 * min(errs)


def test_solve_ivp_error_follows_its_tolerance(quick):
    # Global error of a step-size-controlled integrator on this conservative system: at
    # most steps x rtol; three orders of magnitude (1e3 steps or fewer over the quick
    # window) above each rtol are allowed.
    rows = {(r["method"], r["rtol"]): r for r in quick[0]["solve_ivp"]}
    assert rows[("DOP853", 1e-9)]["err_max_tip_deflection"] < 1e-6
    assert rows[("RK45", 1e-6)]["err_max_tip_deflection"] < 1e-3
    assert rows[("Radau", 1e-3)]["err_max_tip_deflection"] < 1e-1


def test_mode_rows_and_files(quick):
    result, out = quick
    modes = [r["modes"] for r in result["modes"]]
    assert modes == sorted(modes) and result["modes"][0]["change_impulse"] is None
    assert all(r["change_impulse"] > 0 for r in result["modes"][1:])
    assert any("does not converge" in note for note in result["notes"])
    assert sorted(p.name for p in out.iterdir()) == ["bench.json", "bench.md",
                                                     "error_vs_time.png"]
    assert json.loads((out / "bench.json").read_text())["tolerance"] == result["tolerance"]
    assert (out / "error_vs_time.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_bench_input(tmp_path, capsys):
    assert main(["bench", "--strikes", "0"]) == 2
    assert "--strikes must be an integer in [1" in capsys.readouterr().err
    scene = tmp_path / "s.toml"
    scene.write_text("""[rotor]
omega = { dist = "uniform", low = 1.0, high = 5.0 }
[window]
duration = 1.0
[strikes]
count = 10
seed = 1
time = 0.0
location = 5.0
mass = 0.1
restitution = 1.0
[outputs]
columns = ["impulse"]
""")
    assert main(["bench", "--scene", str(scene), "--out", str(tmp_path / "o")]) == 2
    assert "constant [rotor].omega" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_converging_models_table(quick):
    rows = quick[0]["converging"]
    for kind in ("contact", "pulse"):
        mine = [r for r in rows if r["impact"] == kind]
        assert [r["modes"] for r in mine][-1] == 80 and mine[-1]["err_impulse"] is None
        errs = [r["err_max_tip_deflection"] for r in mine[:-1]]
        assert errs == sorted(errs, reverse=True)          # more modes, closer to 80
    # The pulse's impulse is prescribed, m (1 + e) v: the same for every mode count.
    assert all(r["err_impulse"] == 0.0 for r in rows if r["impact"] == "pulse"
               and r["err_impulse"] is not None)
