"""Campaign statistics in bounded memory (risk/scan.py): exact order statistics and numpy's
quantiles over the whole column, moments within a few N eps of a two-pass evaluation,
exact counts, the same floats from any grouping of the files (a Dask cluster's), chunk
files that disagree refused by name, and the lazy readers."""

import json
import math
import re

import numpy as np
import pandas as pd
import pyarrow.compute as pc
import pytest

from bladestrike.campaign import read_campaign, run_campaign
from bladestrike.campaign.parquet import campaign_files
from bladestrike.commands.cli import main
from bladestrike.kernels.column_sums import (
    CLASSIFY,
    GATHER,
    OUT_COUNT,
    OUT_HIGH,
    OUT_LOW,
    OUT_M2,
    OUT_MEAN,
    OUT_NAN,
    OUT_SIZE,
    bin_and_gather,
    column_sums,
)
from bladestrike.risk import scan as scan_module
from bladestrike.risk.scan import (
    TAIL,
    FileSource,
    FrameSource,
    ScanSpec,
    key_values,
    linear_quantiles,
    scan,
    sortable_keys,
)
from bladestrike.risk.summary import QUANTILES, campaign_summary, load_summary, summarize
from bladestrike.scene.parsing import parse_scene
from bounds import EPS

Q = (0.0, 0.001, 0.01, 0.05, 0.25, 0.5, 0.95, 0.99, 0.999, 1.0)

SCENE = """
[model]
modes = 3
[rotor]
omega = 5.0
[window]
duration = 0.3
[strikes]
count = {count}
seed = {seed}
time = 0.0
location = {{ dist = "uniform", low = 0.5, high = 5.0 }}
mass = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}
[outputs]
columns = ["impulse", "max_tip_deflection", "linear_validity_exceeded"]
"""


def _frame(x):
    return pd.DataFrame({"strike_id": np.arange(x.size), "a": x})


def _scan(x, **spec):
    return scan(FrameSource(_frame(x)), ScanSpec(kinds={"a": "f"}, **spec)).columns["a"]


def test_column_sums_kernel_against_exact_sums():
    # Against math.fsum (exactly rounded sums): Neumaier's compensated sums are within a
    # few eps of exact; the counts, extremes and key bins against numpy.
    rng = np.random.default_rng(1)
    x = np.concatenate([1e6 + rng.normal(size=40_000), [np.nan] * 7, -rng.lognormal(
        size=1000), [0.0, -0.0, 5e-324]])
    rng.shuffle(x)
    shift = float(x[np.isfinite(x)][0])
    v = np.array([-1.0, 0.0, 1e6])
    exceed = np.zeros(3, dtype=np.int64)
    hist = np.zeros(1 << 20, dtype=np.int64)
    out = np.empty(OUT_SIZE)
    column_sums(x, x.view(np.uint64), shift, 44, v, exceed, hist, out)
    f = x[~np.isnan(x)]
    y = [float(t) - shift for t in f]
    mean = math.fsum(y) / len(y)
    m2 = math.fsum((t - mean) ** 2 for t in y)
    assert out[OUT_COUNT] == f.size and out[OUT_NAN] == 7
    assert (out[OUT_LOW], out[OUT_HIGH]) == (f.min(), f.max())
    assert out[OUT_MEAN] == pytest.approx(mean, rel=4 * EPS, abs=4 * EPS * abs(shift))
    assert out[OUT_M2] == pytest.approx(m2, rel=8 * EPS)
    assert exceed.tolist() == [int((f > t).sum()) for t in v]
    assert np.array_equal(hist, np.bincount((sortable_keys(f) >> np.uint64(44)).astype(
        np.int64), minlength=1 << 20))


@pytest.mark.parametrize("case", ["random", "on the edges", "constant"])
def test_bin_and_gather_kernel_against_numpy(case):
    rng = np.random.default_rng(2)
    x = {"random": rng.lognormal(size=20_000),
         "on the edges": np.concatenate([np.linspace(-3.0, 2.0, 61), rng.uniform(-3, 2, 999)]),
         "constant": np.full(500, 0.7)}[case]
    x = np.concatenate([x, [np.nan]])
    finite = x[~np.isnan(x)]
    edges = np.histogram_bin_edges(finite, bins=60)
    todo = np.zeros(1 << 20, dtype=np.uint8)
    keys = sortable_keys(finite) >> np.uint64(44)
    todo[keys[::7]] |= GATHER
    todo[keys] |= CLASSIFY                        # every value classified: all of numpy's
    gathered = np.empty(x.size)
    hist = np.zeros(60, dtype=np.int64)
    m = bin_and_gather(x, x.view(np.uint64), 44, todo, gathered, hist, edges)
    assert np.array_equal(hist, np.histogram(finite, bins=60)[0])
    assert np.array_equal(gathered[:m], finite[(todo[keys] & GATHER) > 0])


@pytest.mark.parametrize("case", ["lognormal", "on the edges", "crowded", "negative"])
def test_the_figure_histogram_is_numpys(case):
    # Key bins inside a figure bin counted from the first pass, those across an edge value
    # by value: together numpy.histogram's counts.
    rng = np.random.default_rng(4)
    x = {"lognormal": rng.lognormal(size=50_000),
         "on the edges": np.concatenate([np.linspace(0.0, 6.0, 61), rng.uniform(0, 6, 5000)]),
         "crowded": 1.0 + rng.integers(0, 300, size=20_000) * 1e-6,
         "negative": -rng.lognormal(size=20_000, sigma=3.0)}[case]
    ranks = lambda n: np.arange(0, n, 101)  # noqa: E731
    st = scan(FrameSource(_frame(x)), ScanSpec(kinds={"a": "f"}, thresholds={},
                                                curve_ranks=ranks, plotted=("a",))).columns["a"]
    assert np.array_equal(st["figure_hist"], np.histogram(x, bins=60)[0])


def test_sortable_keys_order_the_floats_and_invert():
    x = np.array([-np.inf, -1e300, -1.0, -5e-324, -0.0, 0.0, 5e-324, 1e-300, 1.0, 2.0,
                  np.nextafter(2.0, 3.0), 1e300, np.inf])
    keys = sortable_keys(x)
    assert np.all(keys[1:] > keys[:-1])
    assert np.array_equal(key_values(keys).view(np.uint64), x.view(np.uint64))


@pytest.mark.parametrize("n", [*range(1, 25), 1000, 70001])
def test_quantiles_are_numpys_over_the_whole_column(n):
    rng = np.random.default_rng(n)
    x = rng.lognormal(size=n) * rng.choice([-1.0, 1.0], size=n)
    x[: n // 3] = np.round(x[: n // 3], 1)             # ties
    got = _scan(x, thresholds={}, quantiles=Q)["quantiles"]
    assert np.array_equal(got, np.quantile(x, Q))      # the same floats


def test_linear_quantiles_from_given_order_statistics():
    x = np.sort(np.random.default_rng(3).normal(size=101))
    assert np.array_equal(linear_quantiles(x.size, Q, lambda r: x[r]), np.quantile(x, Q))


@pytest.mark.parametrize("spread", [1e-9, 1e-13, 0.0])
def test_crowded_bins_are_refined_to_the_last_bit(monkeypatch, spread):
    # Values a few ulps apart share their leading 20, 40 and 60 key bits: with bins of at
    # most 4 values gathered, every level of refinement is taken.
    monkeypatch.setattr(scan_module, "GATHER_BIN", 4)
    rng = np.random.default_rng(7)
    x = 1.0 + rng.integers(0, 64, size=5000) * np.finfo(float).eps + rng.uniform(
        size=5000) * spread
    got = _scan(x, thresholds={}, quantiles=Q)["quantiles"]
    assert np.array_equal(got, np.quantile(x, Q))


def test_moments_keep_two_pass_accuracy_on_a_large_offset():
    # Mean 1e8, spread 1: a one-pass sum of squares would lose every digit of the variance.
    rng = np.random.default_rng(11)
    x = 1e8 + rng.normal(size=300_001)
    st = _scan(x, thresholds={})
    n = x.size
    assert st["mean"] == pytest.approx(np.mean(x), rel=4 * EPS)
    # Batch means and M2s merged (Chan et al.): O(log batches) roundings of each term,
    # against numpy's pairwise two-pass std: far below 1e-12 relative.
    assert st["std"] == pytest.approx(np.std(x, ddof=1), rel=1e-12)
    assert st["count"] == n and st["low"] == x.min() and st["high"] == x.max()


def test_counts_are_exact_and_nan_exceeds_nothing():
    rng = np.random.default_rng(5)
    x = rng.normal(size=200_000)
    x[::97] = np.nan
    v = (-1.0, 0.0, 0.5, 3.0)
    st = _scan(x, thresholds={"a": v}, quantiles=(0.5,))
    assert st["exceed"].tolist() == [int(np.sum(x > t)) for t in v]
    assert st["nan"] == int(np.isnan(x).sum())
    assert st["mean"] == pytest.approx(np.nanmean(x), rel=1e-12)    # of the finite values
    # The summary, as numpy would: NaN moments and quantiles, every row counted.
    df = _frame(x).rename(columns={"a": "impulse"})
    st = summarize(df)["columns"]["impulse"]
    assert st["count"] == x.size
    assert all(np.isnan(st[k]) for k in ("mean", "std", "q50", "q99.9"))


def test_curve_counts_are_exact_and_its_tail_the_values_themselves():
    rng = np.random.default_rng(9)
    x = rng.lognormal(size=150_000)
    ranks = lambda n: np.unique(np.linspace(0, n - 1, 400).round().astype(np.int64))  # noqa: E731
    st = scan(FrameSource(_frame(x)), ScanSpec(kinds={"a": "f"}, thresholds={},
                                                curve_ranks=ranks, plotted=("a",))).columns["a"]
    v, k = st["curve_v"], st["curve_k"]
    assert np.array_equal(k, x.size - np.searchsorted(np.sort(x), v, side="right"))
    # The points at the ranks among the TAIL largest are those order statistics exactly.
    r = ranks(x.size)
    assert np.isin(np.sort(x)[r[r >= x.size - TAIL]], v).all()
    assert np.array_equal(st["figure_hist"], np.histogram(x, bins=60)[0])
    assert np.array_equal(st["figure_edges"], np.histogram_bin_edges(x, bins=60))


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("scan") / "run"
    run_campaign(parse_scene(SCENE.format(count=9000, seed=3)), out, chunk_size=1000)
    return out


def test_any_grouping_of_the_files_gives_the_same_floats(campaign):
    files, schema, _ = campaign_files(campaign)
    spec = ScanSpec(kinds={"impulse": "f", "max_tip_deflection": "f"},
                    thresholds={"impulse": (1.0,)}, quantiles=QUANTILES,
                    curve_ranks=lambda n: np.arange(0, n, 7), plotted=("impulse",))
    one = scan(FileSource(campaign, files), spec)
    four = scan(FileSource(campaign, files, groups=4), spec)
    for c in spec.kinds:
        a, b = one.columns[c], four.columns[c]
        for key in ("mean", "std", "quantiles", "exceed", "low", "high"):
            assert np.array_equal(a[key], b[key]), (c, key)
    assert np.array_equal(one.columns["impulse"]["figure_hist"],
                          four.columns["impulse"]["figure_hist"])


def test_summary_of_the_files_is_that_of_the_rows_in_memory(campaign):
    df = pd.read_parquet(campaign).sort_values("strike_id", ignore_index=True)
    s = campaign_summary(campaign, ["impulse=1.0"])
    for c in ("impulse", "max_tip_deflection"):
        st = s["columns"][c]
        x = df[c].to_numpy()
        assert [st[f"q{100 * q:g}"] for q in QUANTILES] == np.quantile(x, QUANTILES).tolist()
        assert st["mean"] == pytest.approx(x.mean(), rel=4 * EPS)
        assert st["std"] == pytest.approx(x.std(ddof=1), rel=1e-12)
    assert s["thresholds"][0]["exceedances"] == int((df["impulse"] > 1.0).sum())
    assert s["columns"]["linear_validity_exceeded"]["true"] == int(
        df["linear_validity_exceeded"].sum())


def _copy(src, dst):
    dst.mkdir()
    for p in src.iterdir():
        (dst / p.name).write_bytes(p.read_bytes())
    return dst


def test_chunks_that_disagree_are_refused_by_name(campaign, tmp_path, capsys):
    bad = _copy(campaign, tmp_path / "truncated")
    p = bad / "part-000003.parquet"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    with pytest.raises(ValueError, match="part-000003.parquet"):
        campaign_summary(bad)
    other = tmp_path / "other"
    run_campaign(parse_scene(SCENE.format(count=9000, seed=4)), other, chunk_size=1000)
    mixed = _copy(campaign, tmp_path / "mixed")
    (mixed / "part-000005.parquet").write_bytes((other / "part-000005.parquet").read_bytes())
    with pytest.raises(ValueError, match="part-000005.parquet is not of the campaign"):
        read_campaign(mixed)
    gone = _copy(campaign, tmp_path / "gone")
    (gone / "part-000007.parquet").unlink()
    assert main(["summary", str(gone)]) == 2
    assert "part-000007.parquet is missing" in capsys.readouterr().err


def test_lazy_readers(campaign):
    df = read_campaign(campaign)
    scanner = read_campaign(campaign, columns=["strike_id", "impulse"],
                            filter=[("impulse", ">", 1.0)], engine="arrow")
    table = scanner.to_table()
    assert table.column_names == ["strike_id", "impulse"]
    assert pc.all(pc.greater(table["impulse"], 1.0)).as_py()
    want = df.loc[df["impulse"] > 1.0, ["strike_id", "impulse"]]
    got = table.to_pandas().sort_values("strike_id", ignore_index=True)
    pd.testing.assert_frame_equal(got, want.reset_index(drop=True))
    eager = read_campaign(campaign, columns=["strike_id", "impulse"],
                          filter=[("impulse", ">", 1.0)])
    pd.testing.assert_frame_equal(eager, want.reset_index(drop=True))
    with pytest.raises(ValueError, match="engine"):
        read_campaign(campaign, engine="polars")
    with pytest.raises(ValueError, match="columns"):
        read_campaign(campaign, columns=["nope"])


def test_dask_engine_and_summary_on_a_cluster(campaign, capsys):
    pytest.importorskip("dask.distributed")
    dd = read_campaign(campaign, columns=["strike_id", "impulse"], engine="dask")
    got = dd.compute().sort_values("strike_id", ignore_index=True)
    pd.testing.assert_frame_equal(got, read_campaign(campaign, columns=["strike_id",
                                                                        "impulse"]))
    assert main(["summary", str(campaign), "--json", "--threshold", "impulse=1.0"]) == 0
    here = json.loads(capsys.readouterr().out)
    assert main(["summary", str(campaign), "--json", "--threshold", "impulse=1.0",
                 "--scheduler", "local:2"]) == 0
    there = json.loads(capsys.readouterr().out)
    assert there == here                                   # the same floats


def test_report_on_a_cluster_is_the_same_page(campaign, tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    pages = []
    for extra in ([], ["--scheduler", "local:2"]):
        page = tmp_path / f"page{len(pages)}.html"
        assert main(["report", str(campaign), "--out", str(page), "--threshold",
                     "impulse=1.0", *extra]) == 0
        # Everything but the time the page was made.
        pages.append(re.sub(r"<tr><th>report made</th>.*?</tr>", "", page.read_text()))
    assert pages[0] == pages[1]


def test_figure_data_of_a_campaign_equal_those_of_its_rows(campaign):
    stats, _, _ = load_summary(campaign, figure=True)
    x = read_campaign(campaign)["impulse"].to_numpy()
    st = stats.columns["impulse"]
    assert np.array_equal(st["figure_hist"], np.histogram(x, bins=60)[0])
    assert np.array_equal(st["curve_k"], x.size - np.searchsorted(np.sort(x), st["curve_v"],
                                                                  side="right"))
