"""Campaign statistics: moments and quantiles against pandas on the rows read independently,
exceedance probabilities, the Wilson score interval against its defining score equation,
and the `summary` command."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy import optimize, stats

from bladestrike.campaign import run_campaign
from bladestrike.commands.cli import main
from bladestrike.risk.statistics import rqmc_interval, wilson_interval
from bladestrike.risk.summary import summarize
from bladestrike.scene.parsing import parse_scene
from bounds import EPS

OUTPUTS = ["impulse", "max_tip_deflection", "time_of_max"]
N = 6000
QUANTILE_KEYS = {"q1": 0.01, "q5": 0.05, "q50": 0.5, "q95": 0.95, "q99": 0.99, "q99.9": 0.999}
UNITS = {"impulse": "N s", "max_tip_deflection": "m", "time_of_max": "s"}
Z95 = stats.norm.ppf(0.975)
THRESHOLD_KEYS = {"column", "value", "exceedances", "probability", "std_error", "ci95_low",
                  "ci95_high"}

SCENE = f"""
[model]
modes = 3

[rotor]
omega = 5.0

[window]
duration = 0.5

[strikes]
count = {N}
seed = 31
time        = {{ dist = "uniform", low = 0.0, high = 10.0 }}
location    = {{ dist = "uniform", low = 0.5, high = 5.0 }}
mass        = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}

[outputs]
columns = {json.dumps(OUTPUTS)}
"""


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("summary") / "run"
    run_campaign(parse_scene(SCENE), out, chunk_size=2500)
    # Read independently of bladestrike: a pyarrow dataset via pandas (ignores _ files).
    df = pd.read_parquet(out).sort_values("strike_id", ignore_index=True)
    assert len(df) == N
    return out, df


def wilson_reference(k, n, level=0.95):
    """Wilson (1927) interval from its definition: the p0 with |k/n - p0| <= z sqrt(p0 (1 - p0)
    / n), i.e. the roots in [0, 1] of f(p0) = (k/n - p0)^2 - z^2 p0 (1 - p0) / n, found
    numerically on either side of k/n."""
    z = stats.norm.ppf(0.5 + level / 2)
    ph = k / n

    def f(p0):
        return (ph - p0) ** 2 - z * z * p0 * (1 - p0) / n
    lo = 0.0 if k == 0 else optimize.brentq(f, 0.0, ph, xtol=1e-18, rtol=1e-15)
    hi = 1.0 if k == n else optimize.brentq(f, ph, 1.0, xtol=1e-18, rtol=1e-15)
    return lo, hi


def wilson_root_tolerance(k, n, root, level=0.95):
    """How far a root of the score equation may move with f's rounding: f is evaluated to
    ~8 eps of its terms' size S = (k/n)^2 + p0^2 + z^2 p0 / n, so p0 to 8 eps S / |f'(p0)|,
    plus brentq's own rtol 1e-15."""
    z = stats.norm.ppf(0.5 + level / 2)
    ph = k / n
    size = ph * ph + root * root + z * z * root / n
    slope = abs(-2 * (ph - root) - z * z * (1 - 2 * root) / n)
    return 8 * EPS * size / slope + 1e-15 * root


# ---------------------------------------------------------------- summarize

def test_moments_and_quantiles_match_pandas(campaign):
    _, df = campaign
    s = summarize(df)
    assert s["strikes"] == N
    assert list(s["columns"]) == OUTPUTS  # outputs only, not the inputs
    for c in OUTPUTS:
        x = df[c]
        st = s["columns"][c]
        assert st["unit"] == UNITS[c] and st["count"] == N
        # Sums of N positive values in another order: N eps relative at worst; the
        # two-pass variance adds its squares the same way (2 N eps on the std).
        assert st["mean"] == pytest.approx(x.mean(), rel=N * EPS)
        assert st["std"] == pytest.approx(x.std(ddof=1), rel=2 * N * EPS)
        assert set(st) == {"unit", "count", "mean", "std", *QUANTILE_KEYS}
        for key, q in QUANTILE_KEYS.items():
            # Linear interpolation between order statistics: a few roundings.
            assert st[key] == pytest.approx(x.quantile(q), rel=4 * EPS), key


@pytest.mark.parametrize("column,q", [("max_tip_deflection", 0.9), ("impulse", 0.5),
                                      ("time_of_max", 0.999)])
def test_exceedance_probability(campaign, column, q):
    _, df = campaign
    x = df[column].to_numpy()
    v = float(np.quantile(x, q))
    (t,) = summarize(df, [(column, v)])["thresholds"]
    p = float((x > v).mean())
    assert set(t) == THRESHOLD_KEYS
    assert t["column"] == column and t["value"] == v
    assert t["exceedances"] == int((x > v).sum())
    assert t["probability"] == p
    assert t["std_error"] == pytest.approx(math.sqrt(p * (1 - p) / N), rel=4 * EPS)
    k = t["exceedances"]
    lo, hi = wilson_reference(k, N)
    assert t["ci95_low"] == pytest.approx(lo, abs=wilson_root_tolerance(k, N, lo) + 8 * EPS * lo)
    assert t["ci95_high"] == pytest.approx(hi, abs=wilson_root_tolerance(k, N, hi) + 8 * EPS * hi)
    assert t["ci95_low"] < p < t["ci95_high"]


def test_exceedance_is_strict_and_nondegenerate_at_zero(campaign):
    _, df = campaign
    top = float(df["max_tip_deflection"].max())
    (t,) = summarize(df, [("max_tip_deflection", top)])["thresholds"]  # X > max: none
    assert t["exceedances"] == 0 and t["probability"] == 0.0 and t["std_error"] == 0.0
    assert t["ci95_low"] == 0.0
    assert t["ci95_high"] == pytest.approx(Z95**2 / (N + Z95**2), rel=8 * EPS)   # k = 0


# ---------------------------------------------------------------- Wilson interval

@pytest.mark.parametrize("k,n", [(0, 1), (1, 1), (3, 10), (50, 1000), (999, 1000),
                                 (0, 10**7), (123456, 1000000)])
def test_wilson_is_the_score_interval_closed_form(k, n):
    # (p + z^2 / 2n +- z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n): no continuity
    # correction (scipy's "wilson", not "wilsoncc").
    p, z = k / n, Z95
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo, hi = wilson_interval(k, n)
    # The same closed form written out: a few roundings of its terms (<= 1 + z^2 / n).
    tol = 16 * EPS * (1 + z * z / n)
    assert lo == pytest.approx(max(0.0, centre - half), abs=tol)
    assert hi == pytest.approx(min(1.0, centre + half), abs=tol)
    assert type(lo) is float and type(hi) is float


@pytest.mark.parametrize("k,n", [(3, 10), (1, 2), (50, 1000), (999, 1000), (7, 20000),
                                 (123456, 1000000)])
def test_wilson_against_score_equation(k, n):
    lo, hi = wilson_interval(k, n)
    rlo, rhi = wilson_reference(k, n)
    # The closed form's own rounding is a few eps of its terms (added as 8 eps of the root).
    assert lo == pytest.approx(rlo, abs=wilson_root_tolerance(k, n, rlo) + 8 * EPS * rlo)
    assert hi == pytest.approx(rhi, abs=wilson_root_tolerance(k, n, rhi) + 8 * EPS * rhi)
    assert 0.0 < lo < k / n < hi < 1.0


@pytest.mark.parametrize("n", [1, 10, 1000])
def test_wilson_at_k_zero_and_k_n(n):
    # Closed forms of the roots: k = 0 gives [0, z^2 / (n + z^2)], k = n gives [n / (n + z^2), 1].
    z2 = stats.norm.ppf(0.975) ** 2
    lo, hi = wilson_interval(0, n)
    assert lo == pytest.approx(0.0, abs=16 * EPS) and lo >= 0.0
    assert hi == pytest.approx(z2 / (n + z2), rel=16 * EPS) and hi < 1.0
    lo, hi = wilson_interval(n, n)
    assert lo == pytest.approx(n / (n + z2), rel=16 * EPS) and lo > 0.0
    assert hi == pytest.approx(1.0, abs=16 * EPS) and hi <= 1.0


def test_wilson_coverage():
    n, p = 200, 0.05
    covers = np.array([wilson_interval(k, n)[0] <= p <= wilson_interval(k, n)[1]
                       for k in range(n + 1)])
    exact = stats.binom.pmf(np.arange(n + 1), n, p)[covers].sum()
    assert 0.93 <= exact <= 0.97
    k = np.random.default_rng(20261213).binomial(n, p, size=2000)
    assert 0.93 <= covers[k].mean() <= 0.97


# ---------------------------------------------------------------- command line

def test_summary_json(campaign, capsys):
    out, df = campaign
    assert main(["summary", str(out), "--json", "--threshold", "max_tip_deflection=0.1",
                 "--threshold", "impulse=0.2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"strikes", "sampler", "interval", "quantiles", "columns", "thresholds",
                        "complete", "rows"}
    assert doc["sampler"] == "random" and doc["interval"] == "wilson"
    assert doc["quantiles"] == "exact"
    assert doc["rows"] == "strikes"
    assert doc["complete"] is True
    assert doc["strikes"] == N and list(doc["columns"]) == OUTPUTS
    assert doc["columns"]["impulse"]["mean"] == pytest.approx(df["impulse"].mean(), rel=N * EPS)
    assert [t["column"] for t in doc["thresholds"]] == ["max_tip_deflection", "impulse"]
    for t, (c, v) in zip(doc["thresholds"], [("max_tip_deflection", 0.1), ("impulse", 0.2)]):
        assert set(t) == THRESHOLD_KEYS and t["value"] == v
        assert t["exceedances"] == int((df[c] > v).sum())
        assert t["probability"] == pytest.approx((df[c] > v).mean(), rel=EPS)   # k / N


def test_summary_table(campaign, capsys):
    out, _ = campaign
    assert main(["summary", str(out), "--threshold", "max_tip_deflection=0.1"]) == 0
    text = capsys.readouterr().out
    assert f"{N:,} strikes" in text and "P(max_tip_deflection > 0.1)" in text
    assert "Wilson" in text and all(c in text for c in OUTPUTS)


def test_summary_plot(campaign, tmp_path, capsys):
    out, _ = campaign
    png = tmp_path / "f.png"
    assert main(["summary", str(out), "--plot", str(png), "--threshold",
                 "max_tip_deflection=0.1"]) == 0
    capsys.readouterr()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["f.png"]  # no temp file left


@pytest.mark.parametrize("threshold", ["nosuch=1", "max_tip_deflection", "max_tip_deflection=",
                                       "max_tip_deflection=abc", "max_tip_deflection=nan",
                                       "max_tip_deflection=inf", "mass=0.1"])
def test_bad_threshold_exit_2(campaign, tmp_path, capsys, threshold):
    out, _ = campaign
    png = tmp_path / "f.png"
    assert main(["summary", str(out), "--threshold", threshold, "--plot", str(png)]) == 2
    o, err = capsys.readouterr()
    assert o == "" and "--threshold" in err and "Traceback" not in err
    assert not png.exists()


def test_summary_of_a_non_campaign_exit_2(tmp_path, capsys):
    assert main(["summary", str(tmp_path)]) == 2
    assert "campaign" in capsys.readouterr().err


def test_incomplete_campaign_is_flagged(campaign, tmp_path, capsys):
    # A campaign without its _SUCCESS marker (killed before the end) is summarised from
    # the rows it has, and the summary says so.
    import shutil

    out, _ = campaign
    copy = tmp_path / "partial"
    shutil.copytree(out, copy)
    (copy / "_SUCCESS").unlink()
    assert main(["summary", str(copy), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["complete"] is False
    assert main(["summary", str(copy)]) == 0
    assert "WARNING: the campaign is incomplete" in capsys.readouterr().out


# ---------------------------------------------------------------- randomised QMC


def test_rqmc_interval_is_the_student_t_interval():
    x = np.array([0.31, 0.29, 0.35, 0.30, 0.33])
    mean, se, (lo, hi) = rqmc_interval(x)
    ref = stats.t.interval(0.95, x.size - 1, loc=x.mean(), scale=stats.sem(x))
    assert mean == pytest.approx(x.mean(), rel=4 * EPS)
    assert se == pytest.approx(stats.sem(x), rel=8 * EPS)
    # The t quantile from two scipy paths (ppf here, interval there): a few roundings.
    assert (lo, hi) == pytest.approx(ref, rel=1e-12)
    assert all(math.isnan(v) for v in (rqmc_interval([0.3])[1], *rqmc_interval([0.3])[2]))


def test_quasi_random_summary_uses_the_complete_blocks_as_replicates():
    # 2.5 blocks: the two complete blocks are the replicates; the half block is not.
    from bladestrike.scene.sampling import BLOCK

    rng = np.random.default_rng(4)
    n = 5 * BLOCK // 2
    df = pd.DataFrame({"strike_id": np.arange(n), "impulse": rng.uniform(0.0, 1.0, n)})
    s = summarize(df, [("impulse", 0.7)], sampler="sobol")
    per_block = [(df["impulse"][b * BLOCK:(b + 1) * BLOCK] > 0.7).mean() for b in range(2)]
    (t,) = s["thresholds"]
    assert s["sampler"] == "sobol" and s["interval"] == "rqmc-t" and s["replicates"] == 2
    assert t["exceedances"] == int((df["impulse"] > 0.7).sum())
    assert t["probability"] == pytest.approx(np.mean(per_block), rel=4 * EPS)
    assert t["std_error"] == pytest.approx(stats.sem(per_block), rel=8 * EPS)
    assert t["ci95_low"] < t["probability"] < t["ci95_high"]
    assert summarize(df, [("impulse", 0.7)])["interval"] == "wilson"


def test_sobol_campaign_records_its_sampler_and_summary_says_so(tmp_path, capsys):
    text = SCENE.replace("[strikes]", '[strikes]\nsampler = "sobol"')
    run_campaign(parse_scene(text), tmp_path / "c", strikes=2 * 8192, progress=False)
    assert main(["summary", str(tmp_path / "c"), "--threshold", "impulse=0.1", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["sampler"] == "sobol" and s["replicates"] == 2 and s["strikes"] == 2 * 8192
    assert main(["summary", str(tmp_path / "c"), "--threshold", "impulse=0.1"]) == 0
    assert "randomised-QMC t interval" in capsys.readouterr().out
