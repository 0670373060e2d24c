"""Rare exceedance probabilities (bladestrike.risk.probability, .subset, .importance): each
method against a linear limit state of normal inputs with a known probability, the coverage of
the intervals over many seeds there, a union of two disjoint regions, Au & Beck's per-run cov
against the spread of repeated runs, against crude Monte Carlo on a scene at P ~ 1e-3, and
against OpenTURNS' SubsetSampling on the same scene. Seeds are stated; statistical tolerances
are 3 standard deviations of the estimators (their own cov) unless derived otherwise."""

import functools
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from scipy import stats

from bladestrike.campaign import read_probability, run_campaign
from bladestrike.campaign.rows import outputs_at
from bladestrike.commands.cli import main
from bladestrike.risk.importance import Mixture, fit_shifts, importance_sampling
from bladestrike.risk.probability import _Model, crude_mc, parse_event, scene_probability
from bladestrike.risk.sensitivity import random_inputs
from bladestrike.risk.subset import subset_run, subset_simulation
from bladestrike.scene.parsing import parse_scene
from bladestrike.scene.sampling import PARAMETERS


class Linear:
    """y = a . z with |a| = 1 over d standard normal inputs: P(y > beta) = Phi(-beta).
    ``union``: y = max(a . z - beta, -a . z - beta) / beta and the event y > 0, two disjoint
    half-spaces of probability Phi(-beta) each on opposite sides."""

    def __init__(self, d=3, union=None):
        self.d = d
        self.a = np.arange(1.0, d + 1.0) / np.linalg.norm(np.arange(1.0, d + 1.0))
        self.union = union
        self.parts = 1 if union is None else 2
        self.evaluations = 0

    def __call__(self, z, level=0, run=0):
        self.evaluations += z.shape[0]
        y = z @ self.a
        if self.union is None:
            return y
        self.margins = np.array([y - self.union, -y - self.union]) / self.union
        return self.margins.max(axis=0)


SUBSET = functools.partial(subset_simulation, pilot=10)
SIZE = {SUBSET: 1000, importance_sampling: 2000, crude_mc: 2000}


def _run(method, beta, seed, target_cov=0.1, max_strikes=10**7, model=None):
    model = model or Linear()
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    size = SIZE.get(method, 1000)
    return method(model, beta, rng, size, target_cov, max_strikes), model


@pytest.mark.parametrize("method, beta", [(crude_mc, 3.09), (SUBSET, 3.09), (SUBSET, 4.75),
                                          (importance_sampling, 3.09),
                                          (importance_sampling, 4.75)])
def test_linear_limit_state_within_three_of_its_own_standard_deviations(method, beta):
    r, model = _run(method, beta, 7)
    exact = stats.norm.sf(beta)
    assert r["target_reached"] and r["cov"] <= 0.15
    assert abs(r["probability"] - exact) <= 3.0 * r["cov"] * r["probability"], (r, exact)
    assert r["lo"] <= r["probability"] <= r["hi"]


def test_subset_levels_fall_by_p0_and_end_at_the_event():
    r, _ = _run(SUBSET, 4.75, 3)
    levels = r["levels"]
    assert levels[-1]["threshold"] == 4.75
    assert all(abs(lv["conditional_probability"] - 0.1) < 0.02 for lv in levels[:-1])
    assert np.all(np.diff([lv["threshold"] for lv in levels]) > 0)


def test_subset_per_run_cov_against_the_spread_of_independent_runs():
    # 40 single runs at P = 1e-4: their relative standard deviation against the mean of
    # Au & Beck's cov (the interval of fewer than two runs). It is an approximation (the
    # chains' correlation estimated from the same chains, the levels taken as independent);
    # with 40 runs the sample std is itself uncertain by ~11 %: a factor of 1.6 either way.
    model = Linear()
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(100)))
    runs = [subset_run(model, stats.norm.isf(1e-4), rng, 1000, 10**9, r) for r in range(40)]
    estimates = np.array([r[0] for r in runs])
    spread = np.std(estimates, ddof=1) / np.mean(estimates)
    assert 1 / 1.6 <= spread / np.mean([r[1] for r in runs]) <= 1.6
    assert abs(np.mean(estimates) - 1e-4) <= 3 * spread * 1e-4 / math.sqrt(40)


@pytest.mark.parametrize("method", [SUBSET, importance_sampling])
def test_intervals_cover_over_many_seeds(method):
    # 100 seeds at P = 1e-4, target cov 0.2. Were the true coverage 95 %, fewer than 88 of
    # 100 intervals holding the truth has probability 0.0015 (binomial), so 88 is the bound.
    # The mean reported cov within 30 % of the estimates' scatter (itself uncertain by 7 %
    # with 100 seeds) and the mean within 3 standard errors of the truth.
    exact = 1e-4
    rs = [_run(method, stats.norm.isf(exact), 1000 + seed, target_cov=0.2)[0]
          for seed in range(100)]
    est = np.array([r["probability"] for r in rs])
    inside = sum(r["lo"] <= exact <= r["hi"] for r in rs)
    scatter = est.std(ddof=1) / est.mean()
    assert inside >= 88, inside
    assert abs(np.mean([r["cov"] for r in rs]) / scatter - 1.0) <= 0.3
    assert abs(est.mean() / exact - 1.0) <= 3.0 * scatter / 10.0


@pytest.mark.parametrize("method", [SUBSET, importance_sampling])
def test_a_union_of_two_disjoint_regions(method):
    # P = 2 Phi(-beta), the regions on opposite sides of the origin. Over 20 seeds the mean
    # estimate within 3 standard errors (from the estimates' scatter) of the truth: one
    # shifted normal, or chains held in one region, would give half. The importance
    # density keeps a component on each side.
    beta = stats.norm.isf(1e-4)
    rs = [_run(method, 0.0, 11 + seed, model=Linear(union=beta))[0] for seed in range(20)]
    est = np.array([r["probability"] for r in rs])
    assert abs(est.mean() - 2e-4) <= 3.0 * est.std(ddof=1) / math.sqrt(est.size), est
    if method is importance_sampling:
        for r in rs:
            shifts = np.array(r["density"]["shifts"])
            assert sorted(np.sign(shifts @ Linear().a)) == [-1.0, 1.0], r["density"]


def test_the_subset_interval_is_stein_two_stage_t_over_the_runs():
    # The documented interval, recomputed from the runs the result lists: the mean of R runs,
    # s0 the pilot's standard deviation, t with pilot - 1 degrees of freedom; R from the
    # pilot alone, R = max(pilot, ceil((s0 / (mean0 target))^2)).
    r, _ = _run(functools.partial(subset_simulation, pilot=6), 4.0, 21, target_cov=0.15)
    p = np.array([run["probability"] for run in r["runs"]])
    s0, pilot = p[:6].std(ddof=1), 6
    assert r["interval"] == "replicate-t" and r["pilot_replicates"] == pilot
    assert len(p) == r["replicates"] == max(pilot, math.ceil((s0 / (p[:6].mean() * 0.15)) ** 2))
    half = stats.t.ppf(0.975, pilot - 1) * s0 / math.sqrt(len(p))
    assert r["probability"] == pytest.approx(p.mean(), rel=1e-14)
    assert (r["lo"], r["hi"]) == pytest.approx((p.mean() - half, p.mean() + half), rel=1e-12)
    assert r["cov"] == pytest.approx(s0 / math.sqrt(len(p)) / p.mean(), rel=1e-12)


def test_a_budget_cut_leaves_the_cut_run_out_and_below_two_gives_the_per_level_interval():
    # About 3,600 strikes a run here: 4,000 finish one run, 12,000 three (the fourth cut).
    r, model = _run(SUBSET, 3.09, 5, max_strikes=4000)
    assert r["interval"] == "per-level" and not r["target_reached"]
    assert model.evaluations <= 4000
    r, model = _run(SUBSET, 3.09, 5, max_strikes=12000)
    assert r["interval"] == "replicate-t" and not r["target_reached"]
    assert all(run["finished"] for run in r["runs"]) and r["pilot_replicates"] == r["replicates"]
    assert 2 <= r["replicates"] < 8 and model.evaluations <= 12000


def test_fitted_spreads_stay_within_their_bounds():
    # Elite points 0.05 wide in the first input and 1.5 wide in the second: the spreads are
    # held at 0.75 and 1 (importance.py: the variance of the weights stays finite).
    rng = np.random.default_rng(2)
    z = np.column_stack([3.0 + 0.05 * rng.standard_normal(500), 1.5 * rng.standard_normal(500)])
    q = fit_shifts(z, np.ones(500))
    assert q.sds.tolist() == [[0.75, 1.0]] and len(q.weights) == 1


def test_defensive_mixture_bounds_the_weight_and_is_a_density():
    # w = phi / q <= 1 / alpha everywhere, and E_q[phi / q] = 1 (phi a density), by MC.
    q = Mixture([[3.0, 0.0], [-2.0, 1.0]], [0.7, 0.3], [[0.8, 1.0], [1.0, 0.75]])
    rng = np.random.default_rng(0)
    z = q.sample(rng, 200000)
    w = q.ratio(z)
    assert w.max() <= 10.0 * (1 + 1e-12)
    assert abs(w.mean() - 1.0) < 5 * w.std() / math.sqrt(w.size)   # E_q[phi / q] = 1


SCENE = """
[model]
modes = 5
[rotor]
omega = 5.0
[window]
duration = 0.3
[strikes]
count = 10
seed = 17
time = 0.0
location = { dist = "uniform", low = 0.5, high = 5.0 }
mass = { dist = "lognormal", median = 0.1, sigma = 0.5 }
restitution = { dist = "uniform", low = 0.0, high = 1.0 }
[outputs]
columns = ["impulse"]
"""


@pytest.fixture(scope="module")
def scene():
    return parse_scene(SCENE)


def _agree(a, b):
    # Two independent estimates: their difference within 3 combined standard deviations.
    sd = math.hypot(a["cov"] * a["probability"], b["cov"] * b["probability"])
    return abs(a["probability"] - b["probability"]) <= 3.0 * sd


def test_subset_and_importance_against_crude_mc_on_a_scene(scene):
    # P(impulse > VALUE) ~ 1e-3 for this scene (VALUE its 0.999 quantile from a pilot run).
    mc = scene_probability(scene, "impulse>10.0", "mc", target_cov=0.1, seed=1, size=20000)
    assert 3e-4 < mc["probability"] < 3e-3 and mc["cov"] <= 0.1
    for method in ("subset", "importance"):
        r = scene_probability(scene, "impulse>10.0", method, target_cov=0.1, seed=2)
        assert r["evaluations"] < mc["evaluations"] and _agree(r, mc), (method, r, mc)


def test_a_union_event_on_a_scene_against_crude_mc(scene):
    # Heavy birds (impulse) or light particles rebounding fast (particle speed): the union's
    # crude estimate from the rows of a campaign-style evaluation of both columns, or'ed here.
    event = "impulse>10.0|particle_velocity>43.0"
    model = _Model(scene, (("impulse", 0.0), ("particle_velocity", 0.0)))
    rng = np.random.default_rng(4)
    z = rng.standard_normal((200000, model.d))
    out = outputs_at(model.scene, model.inputs(z))
    hits = (out["impulse"] > 10.0) | (out["particle_velocity"] > 43.0)
    p = hits.mean()
    assert 0.3 * p < (out["impulse"] > 10.0).mean() < 0.9 * p      # both parts count
    ref = {"probability": p, "cov": math.sqrt((1 - p) / (p * hits.size))}
    for method in ("subset", "importance"):
        r = scene_probability(scene, event, method, target_cov=0.1, seed=2)
        assert r["event"] == "impulse>10|particle_velocity>43" and _agree(r, ref), (method, r, ref)


def test_subset_against_openturns_subset_sampling_on_the_same_scene(scene):
    # P(impulse > 14.5) = 3.45e-5 +- 0.42e-5 for this scene (crude MC, 2e6 strikes, seeds
    # 0-4, measured 2026-12-16); OpenTURNS with 4000 points a level, seed 11.
    import openturns as ot
    model = _Model(scene, (("impulse", 14.5),))
    ot.RandomGenerator.SetSeed(11)
    f = ot.PythonFunction(model.d, 1, func_sample=lambda z: model(np.array(z))[:, None])
    y = ot.CompositeRandomVector(f, ot.RandomVector(ot.Normal(model.d)))
    algo = ot.SubsetSampling(ot.ThresholdEvent(y, ot.Greater(), 14.5))
    algo.setMaximumOuterSampling(40)        # 40 x 100 points a level, 100 a call
    algo.setBlockSize(100)
    algo.run()
    res = algo.getResult()
    ref = {"probability": res.getProbabilityEstimate(), "cov": res.getCoefficientOfVariation()}
    r = scene_probability(scene, "impulse>14.5", "subset", target_cov=0.15, seed=3)
    assert 1e-6 < r["probability"] < 1e-4
    assert _agree(r, ref), (r, ref)


def test_probability_command_json(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    assert main(["probability", str(path), "--event", "impulse>10.0", "--method", "importance",
                 "--level-size", "2000", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert {"probability", "cov", "ci95_low", "ci95_high", "evaluations", "method",
            "levels", "interval", "replicates", "target_reached", "density"} <= set(r)
    assert r["method"] == "importance" and r["cov"] <= 0.1 and r["interval"] == "normal"
    assert r["replicates"] >= 2000 and r["target_reached"]


@pytest.mark.parametrize("event, message", [
    ("impulse", "event must be COLUMN>VALUE"), ("tip>1", "event column must be one of"),
    ("impulse>x", "event value must be a number"), ("impulse>inf", "event value must be finite"),
    ("impulse>1|impulse>2", "a union names each column once"),
    ("impulse>1|energy>1|max_tip_deflection>1|max_root_moment>1|particle_velocity>1",
     "a union of at most 4 conditions"), ("impulse>1|", "event must be COLUMN>VALUE"),
])
def test_bad_events_are_refused(event, message):
    with pytest.raises(ValueError, match=message):
        parse_event(event)


def test_bad_options_are_refused_with_their_flags(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    assert main(["probability", str(path), "--event", "impulse>7", "--target-cov", "0"]) == 2
    assert "--target-cov must be in" in capsys.readouterr().err
    assert main(["probability", str(path), "--event", "impulse>7", "--max-strikes", "5"]) == 2
    assert "--max-strikes must be an integer in" in capsys.readouterr().err
    assert main(["probability", str(path), "--event", "impulse>7", "--pilot-runs", "1"]) == 2
    assert "--pilot-runs must be an integer in [2, 1000]" in capsys.readouterr().err
    assert main(["probability", str(path), "--event", "impulse>7|impulse>8"]) == 2
    assert "a union names each column once" in capsys.readouterr().err


def test_probability_with_an_exposure_gives_rates(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(SCENE + "[exposure]\nstrike_rate = 1e-3\nhours = 2e4\n")
    assert main(["probability", str(path), "--event", "impulse>10.0", "--method", "importance",
                 "--level-size", "2000", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["rate_per_hour"] == pytest.approx(1e-3 * r["probability"], rel=1e-15)
    assert r["probability_over_exposure"] == pytest.approx(
        stats.poisson.sf(0, 1e-3 * r["probability"] * 2e4), rel=1e-14)


# ---------------------------------------------------------------- --out: rows and resume

OUT_EVENT = "impulse>10.0"
#: 1000 points a level, 4 pilot runs and chunks of at least 2000 rows: a subset run on
#: SCENE evaluates about 15,000 strikes, written as about 7 chunks.
OUT_OPTIONS = {"size": 1000, "seed": 5, "chunk_size": 2000, "pilot_runs": 4}


def _probability(scene, out, method="subset", **options):
    return scene_probability(scene, OUT_EVENT, method, out=out, **{**OUT_OPTIONS, **options})


@pytest.fixture(scope="module")
def recorded(scene, tmp_path_factory):
    # Each method's uninterrupted run with --out, and the same run without it.
    runs = {}
    for method in ("subset", "importance", "mc"):
        out = tmp_path_factory.mktemp(method) / "run"
        r = _probability(scene, out, method)
        plain = scene_probability(scene, OUT_EVENT, method, size=OUT_OPTIONS["size"],
                                  seed=OUT_OPTIONS["seed"], pilot_runs=OUT_OPTIONS["pilot_runs"])
        rows, stored = read_probability(out)
        runs[method] = out, r, plain, rows, stored
    return runs


@pytest.mark.parametrize("method", ["subset", "importance", "mc"])
def test_out_holds_every_evaluated_strike_and_the_result(scene, recorded, method):
    out, r, plain, rows, stored = recorded[method]
    assert r == plain == stored                  # writing changes nothing in the result
    assert len(rows) == r["evaluations"]
    assert np.array_equal(rows["strike_id"], np.arange(len(rows)))
    names = random_inputs(scene)
    assert [c for c in rows.columns if c.startswith("z_")] == [f"z_{n}" for n in names]
    # The physical inputs are the inverse CDFs of Phi(z); constants are the scene's.
    for name in names:
        dist = scene.distributions[name]
        assert np.array_equal(rows[name], dist.ppf(stats.norm.cdf(rows[f"z_{name}"])))
    assert np.all(rows["time"] == 0.0) and np.all(rows["omega"] == 5.0)
    # The stored outputs are the strikes' own, recomputed here from their inputs.
    pick = rows.iloc[:: max(1, len(rows) // 200)]
    again = outputs_at(parse_scene(SCENE), {k: pick[k].to_numpy() for k in PARAMETERS})
    assert np.array_equal(again["impulse"], pick["impulse"])
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith("part-")) == [
        "_SUCCESS", "_probability.json", "_result.json"]


def test_out_levels_of_subset_simulation(recorded):
    _, r, _, rows, _ = recorded["subset"]
    size = OUT_OPTIONS["size"]
    for _, g in rows.groupby("run"):
        assert (g["level"] == 0).sum() == size          # the run's standard normal points
        # Every chain evaluates a candidate a step: N - N p0 candidates a later level.
        assert np.all(g.groupby("level").size().iloc[1:] == size - size // 10)
        assert np.all(np.diff(g["level"]) >= 0)         # levels in evaluation order
    last = rows[rows["run"] == rows["run"].max()]
    assert last["level"].max() == len(r["levels"]) - 1
    # Level j >= 1 holds chain candidates; those above level j - 1's threshold were kept.
    b0 = r["levels"][0]["threshold"]
    level0 = last[last["level"] == 0]["impulse"].to_numpy()
    assert (level0 > b0).mean() == r["levels"][0]["conditional_probability"]


def test_out_rows_give_the_crude_estimate(recorded):
    _, r, _, rows, _ = recorded["mc"]
    value = float(OUT_EVENT.partition(">")[2])
    assert np.all(rows["level"] == 0) and np.all(rows["run"] == 0)
    assert r["probability"] == (rows["impulse"] > value).sum() / len(rows)


def test_out_rows_give_the_importance_estimate(recorded):
    # P = mean(1[y > VALUE] phi(z) / q(z)) over the estimate's points (level m), q the
    # density of the result: alpha phi(z) + (1 - alpha) sum_k pi_k N(z; mu_k, diag(s_k^2)),
    # here from scipy's normal densities.
    _, r, _, rows, _ = recorded["importance"]
    value = float(OUT_EVENT.partition(">")[2])
    m = len(r["levels"])
    assert sorted(rows["level"].unique()) == list(range(m + 1))
    est = rows[rows["level"] == m]
    z = est[[c for c in rows.columns if c.startswith("z_")]].to_numpy()
    d = r["density"]
    mu, s, pi = np.array(d["shifts"]), np.array(d["spreads"]), np.array(d["weights"])
    q = d["defensive"] * stats.multivariate_normal(np.zeros(z.shape[1])).pdf(z)
    for k in range(len(pi)):
        q += (1 - d["defensive"]) * pi[k] * stats.multivariate_normal(mu[k], s[k] ** 2).pdf(z)
    terms = (est["impulse"].to_numpy() > value) * stats.multivariate_normal(
        np.zeros(z.shape[1])).pdf(z) / q
    assert r["probability"] == pytest.approx(terms.mean(), rel=64 * np.finfo(float).eps)


class Interrupted(Exception):
    pass


@pytest.mark.parametrize("method, after", [("subset", 0), ("subset", 4), ("importance", 0)])
def test_out_resumes_to_the_uninterrupted_rows_and_result(scene, recorded, tmp_path,
                                                          monkeypatch, method, after):
    # The run is stopped right after chunk ``after`` is written, then resumed.
    from bladestrike.campaign import evaluations

    write = evaluations.write_chunk

    def stop_after(store, tables, index):
        rows = write(store, tables, index)
        if index == after:
            raise Interrupted
        return rows

    out = tmp_path / "run"
    monkeypatch.setattr(evaluations, "write_chunk", stop_after)
    with pytest.raises(Interrupted):
        _probability(scene, out, method)
    monkeypatch.setattr(evaluations, "write_chunk", write)
    kept = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("part-*")}
    assert len(kept) == after + 1 and not (out / "_SUCCESS").exists()
    assert read_probability(out)[1] is None
    r = _probability(scene, out, method, resume=True)
    _, ref, _, ref_rows, _ = recorded[method]
    rows, stored = read_probability(out)
    assert r == ref == stored
    pd.testing.assert_frame_equal(rows, ref_rows)
    for name, ident in kept.items():                  # stored chunks read back, not rewritten
        p = out / name
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == ident


@pytest.mark.parametrize("method", ["subset", "importance"])
def test_out_of_a_union_holds_both_columns_and_resumes(scene, tmp_path, monkeypatch, method):
    # Every condition's column is recorded; a run stopped after its second chunk resumes to
    # the same rows and result.
    from bladestrike.campaign import evaluations

    event = "impulse>10.0|particle_velocity>43.0"
    options = {"size": 1000, "seed": 9, "chunk_size": 4000, "pilot_runs": 2,
               "target_cov": 0.5}
    ref = scene_probability(scene, event, method, out=tmp_path / "ref", **options)
    rows, stored = read_probability(tmp_path / "ref")
    assert stored == ref and len(rows) == ref["evaluations"]
    assert {"impulse", "particle_velocity"} <= set(rows.columns)
    write = evaluations.write_chunk

    def stop_after(store, tables, index):
        out = write(store, tables, index)
        if index == 1:
            raise Interrupted
        return out

    monkeypatch.setattr(evaluations, "write_chunk", stop_after)
    with pytest.raises(Interrupted):
        scene_probability(scene, event, method, out=tmp_path / "run", **options)
    monkeypatch.setattr(evaluations, "write_chunk", write)
    again = scene_probability(scene, event, method, out=tmp_path / "run", resume=True,
                              **options)
    assert again == ref
    pd.testing.assert_frame_equal(read_probability(tmp_path / "run")[0], rows)


def test_out_resumes_after_sigkill(recorded, tmp_path):
    # The writer is held for 600 s after chunk 1 (the campaign's test hook), so the kill
    # lands with 2 chunks written on any machine; the command line resumes the run.
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "bladestrike", "probability", str(path), "--event", OUT_EVENT,
           "--level-size", str(OUT_OPTIONS["size"]), "--seed", str(OUT_OPTIONS["seed"]),
           "--pilot-runs", str(OUT_OPTIONS["pilot_runs"]),
           "--chunk-size", str(OUT_OPTIONS["chunk_size"]), "--out", str(out), "--json"]
    env = {**os.environ, "BLADESTRIKE_TEST_PAUSE_AFTER_CHUNK": "1:600"}
    with open(tmp_path / "stderr.txt", "w") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, env=env)
        try:
            deadline = time.monotonic() + 600   # a guard against a hung run, not a timing claim
            while len(list(out.glob("part-*.parquet"))) < 2:
                assert proc.poll() is None, (tmp_path / "stderr.txt").read_text()
                assert time.monotonic() < deadline, "no chunks within 600 s: hung"
                time.sleep(0.002)
        finally:
            proc.kill()
            proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "_SUCCESS").exists()
    done = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    _, ref, _, ref_rows, _ = recorded["subset"]
    rows, stored = read_probability(out)
    assert json.loads(done.stdout) == ref == stored
    pd.testing.assert_frame_equal(rows, ref_rows)


@pytest.mark.parametrize("flags, message", [
    (["--seed", "6"], "its seed is 5, this run's is 6"),
    (["--method", "importance"], "its method is 'subset', this run's is 'importance'"),
    (["--event", "impulse>11"], "its event is 'impulse>10.0', this run's is 'impulse>11.0'"),
    (["--level-size", "3000"], "its level_size is 1000, this run's is 3000"),
    (["--pilot-runs", "5"], "its --pilot-runs is 4, this run's is 5"),
])
def test_out_refuses_to_resume_another_run(recorded, tmp_path, capsys, flags, message):
    out = recorded["subset"][0]
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    base = {"--event": OUT_EVENT, "--level-size": "1000", "--seed": "5", "--pilot-runs": "4"}
    base.update(dict(zip(flags[::2], flags[1::2])))
    before = sorted(p.name for p in out.iterdir())
    argv = ["probability", str(path), "--out", str(out), "--resume"]
    assert main(argv + [x for kv in base.items() for x in kv]) == 2
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == before


def test_out_refuses_another_scene_a_campaign_and_a_full_directory(recorded, tmp_path, capsys):
    out = recorded["subset"][0]
    other = tmp_path / "other.toml"
    other.write_text(SCENE.replace("seed = 17", "seed = 18"))
    argv = ["--event", OUT_EVENT, "--level-size", "1000", "--seed", "5", "--pilot-runs", "4"]
    assert main(["probability", str(other), "--out", str(out), "--resume"] + argv) == 2
    assert "its scene_sha256 is" in capsys.readouterr().err
    assert main(["probability", str(other), "--out", str(out)] + argv) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "not empty" in err and "--resume" in err
    campaign = tmp_path / "campaign"
    run_campaign(parse_scene(SCENE), campaign)
    assert main(["probability", str(other), "--out", str(campaign), "--resume"] + argv) == 2
    assert "no _probability.json (not a probability run)" in capsys.readouterr().err
    assert main(["probability", str(other), "--resume"] + argv) == 2
    assert "--out is required" in capsys.readouterr().err


def test_out_refuses_a_chunk_that_is_not_this_runs(scene, recorded, tmp_path):
    import pyarrow.parquet as pq

    src = recorded["subset"][0]
    out = tmp_path / "run"
    shutil.copytree(src, out)
    table = pq.read_table(out / "part-000001.parquet")
    z = table["z_mass"].to_numpy().copy()
    z[7] += 1e-12
    i = table.schema.get_field_index("z_mass")
    pq.write_table(table.set_column(i, table.schema.field(i), pa.array(z)),
                   out / "part-000001.parquet")
    with pytest.raises(ValueError, match="part-000001.parquet does not hold this run's"):
        _probability(scene, out, resume=True)
