"""Sequence campaigns: flocks of strikes per realization, re-contact, the per-strike table.

Rows are realizations; their values are held against the Python API on the same strikes,
the per-strike table against the rows (totals, counts), the counts against their
distribution, and a resumed run against an uninterrupted one.
"""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from bladestrike import PAPER_BEAM, rotating_solution
from bladestrike.campaign import read_campaign, read_strikes, run_campaign
from bladestrike.commands.cli import main
from bladestrike.scene.parsing import parse_scene
from bladestrike.scene.sampling import draw, draw_flock
from bladestrike.strikes.sequence import sequence_many
from bounds import EPS

COLUMNS = ["strikes", "contacts", "impulse", "particle_velocity", "max_tip_deflection",
           "time_of_max", "recontact_truncated", "energy"]


def flock_text(count='{ dist = "poisson", mean = 2.5 }', arrival="{ dist = \"uniform\", low = "
               "0.0, high = 0.2 }", recontact="true", rows=600, table="true", extra=""):
    return f"""
[model]
modes = 5
recontact = {recontact}
damping = 0.01
{extra}
[rotor]
omega = 5.0

[window]
duration = 0.3

[strikes]
count = {rows}
seed = 5
time        = {{ dist = "uniform", low = 0.0, high = 10.0 }}
location    = {{ dist = "uniform", low = 2.0, high = 5.0 }}
mass        = {{ dist = "lognormal", median = 0.1, sigma = 0.8 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}

[flock]
count = {count}
arrival = {arrival}

[outputs]
columns = {COLUMNS!r}
strike_table = {table}
""".replace("'", '"')


@pytest.fixture(scope="module")
def flock_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("flock") / "run"
    scene = parse_scene(flock_text())
    run_campaign(scene, out, chunk_size=250)
    return scene, out, read_campaign(out), read_strikes(out)


def test_rows_are_realizations_computed_as_the_api_computes_them(flock_run):
    scene, out, df, per = flock_run
    assert len(df) == 600 and list(df["strike_id"]) == list(range(600))
    p = draw(scene.distributions, scene.seed, 0, 600)
    starts, st = draw_flock(scene.flock, scene.distributions, scene.seed, 0, 600)
    sol = rotating_solution(PAPER_BEAM, 5, 5.0)
    r = sequence_many(sol, starts, st["arrival"], st["location"], st["mass"],
                      st["restitution"], window=0.3, recontact=True, damping=0.01)
    np.testing.assert_array_equal(df["strikes"], np.diff(starts))
    np.testing.assert_array_equal(df["contacts"], r["contacts"])
    # The campaign runs sequence_many on the same draws: equal up to the one addition of
    # the row's time (1 ulp of the absolute time, rtol 4 eps).
    for col in ("impulse", "energy", "max_tip_deflection", "particle_velocity"):
        np.testing.assert_allclose(df[col], r[col], rtol=4 * EPS, atol=0, err_msg=col)
    np.testing.assert_allclose(df["time_of_max"], p["time"] + r["time_of_max"], rtol=4 * EPS)
    np.testing.assert_array_equal(df["recontact_truncated"], r["recontact_truncated"])
    # The first strike's inputs describe the row; empty realizations have NaN there.
    empty = df["strikes"] == 0
    assert df.loc[empty, "location"].isna().all()
    assert (df.loc[empty, "impulse"] == 0).all() and (df.loc[empty, "contacts"] == 0).all()
    assert (df.loc[empty, "max_tip_deflection"] == 0).all()
    first = starts[:-1][~empty.to_numpy()]
    np.testing.assert_array_equal(df.loc[~empty, "location"], st["location"][first])


def test_strike_table_adds_up_to_the_rows(flock_run):
    scene, out, df, per = flock_run
    assert len(per) == df["strikes"].sum()
    g = per.groupby("strike_id")
    # The row's total is the per-strike impulses summed in another order: (k - 1) eps
    # relative for k positive terms; empty rows are exactly 0 on both sides.
    np.testing.assert_allclose(g["impulse"].sum().reindex(df["strike_id"], fill_value=0.0),
                               df["impulse"], rtol=df["strikes"].max() * EPS, atol=0)
    np.testing.assert_array_equal(g["contacts"].sum().reindex(df["strike_id"], fill_value=0),
                                  df["contacts"])
    # Arrivals sorted within each realization, inside its window; numbered from 0.
    merged = per.merge(df[["strike_id", "time"]], on="strike_id", suffixes=("", "_row"))
    offset = merged["time"] - merged["time_row"]
    assert offset.between(0.0, 0.2).all()
    assert (per.groupby("strike_id")["time"].diff().dropna() >= 0).all()
    assert (per.groupby("strike_id")["strike"].diff().dropna() == 1).all()
    # A strike on a beam already moving sees its velocity: beam_velocity differs from the
    # rigid omega (r + a) for the later strikes of a realization, not for the first.
    rigid = 5.0 * per["location"]
    firsts = per["strike"] == 0
    # omega (r + a) with r = 0: one rounding each side.
    np.testing.assert_allclose(per.loc[firsts, "beam_velocity"], rigid[firsts], rtol=2 * EPS)
    assert (np.abs(per.loc[~firsts, "beam_velocity"] - rigid[~firsts]) > 1e-6).mean() > 0.9


def test_poisson_counts_follow_their_distribution(flock_run):
    scene, out, df, per = flock_run
    counts = np.bincount(df["strikes"], minlength=12)[:12]
    expected = stats.poisson(2.5).pmf(np.arange(12)) * len(df)
    expected[-1] += stats.poisson(2.5).sf(11) * len(df)
    keep = expected > 5
    chi2 = ((counts[keep] - expected[keep]) ** 2 / expected[keep]).sum()
    assert stats.chi2(keep.sum() - 1).sf(chi2) > 1e-3


def test_resume_gives_the_same_rows_and_strikes(flock_run, tmp_path):
    scene, out, df, per = flock_run
    part = tmp_path / "part"
    run_campaign(scene, part, chunk_size=250)
    (part / "part-000001.parquet").unlink()
    (part / "_strikes-part-000002.parquet").unlink()
    (part / "part-000002.parquet").unlink()
    (part / "_SUCCESS").unlink()
    run_campaign(scene, part, resume=True)
    pd.testing.assert_frame_equal(read_campaign(part), df)
    pd.testing.assert_frame_equal(read_strikes(part), per)


def test_chunking_does_not_change_a_realization(flock_run, tmp_path):
    scene, out, df, per = flock_run
    other = tmp_path / "other"
    run_campaign(scene, other, chunk_size=7 * 41)
    pd.testing.assert_frame_equal(read_campaign(other), df)
    pd.testing.assert_frame_equal(read_strikes(other), per)


def test_fixed_count_without_recontact_and_no_table(tmp_path):
    out = tmp_path / "run"
    text = flock_text(count="3", recontact="false", table="false", rows=200)
    run_campaign(parse_scene(text), out)
    df = read_campaign(out)
    assert (df["strikes"] == 3).all() and (df["contacts"] <= 3).all()
    assert not df["recontact_truncated"].any()
    with pytest.raises(ValueError, match="per-strike table"):
        read_strikes(out)


@pytest.mark.parametrize("change,match", [
    ({"count": "-1"}, r"\[flock\].count must be an integer in \[0, 1000\]"),
    ({"count": '{ dist = "poisson", mean = 500.0 }'}, r"\[flock\].count.mean"),
    ({"count": '{ dist = "binomial", n = 3 }'}, r"\[flock\].count.dist"),
    ({"arrival": '{ dist = "uniform", low = 0.0, high = 0.3 }'}, r"\[flock\].arrival"),
    ({"arrival": "-0.1"}, r"\[flock\].arrival"),
    ({"recontact": '"yes"'}, r"\[model\].recontact must be true or false"),
    ({"extra": "recontact_angle = 3.0"}, r"\[model\].recontact_angle must be in \(0, pi/2\]"),
    ({"extra": "max_contacts = 0"}, r"\[model\].max_contacts"),
    ({"extra": 'impact = "pulse"'}, r"\[model\].recontact must be false with impact = 'pulse'"),
    ({"table": "1"}, r"\[outputs\].strike_table"),
])
def test_bad_flock_scenes_are_refused(tmp_path, change, match, capsys):
    text = flock_text(**change)
    with pytest.raises(ValueError, match=match):
        parse_scene(text)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_summary_counts_realizations(flock_run, tmp_path):
    from bladestrike.risk.summary import campaign_summary, format_summary

    scene, out, df, per = flock_run
    s = campaign_summary(out, ["max_tip_deflection=0.5"])
    assert s["rows"] == "realizations" and s["strikes"] == len(df)
    assert s["columns"]["contacts"]["mean"] == pytest.approx(df["contacts"].mean())
    assert s["thresholds"][0]["exceedances"] == int((df["max_tip_deflection"] > 0.5).sum())
    assert format_summary(s).startswith(f"{len(df):,} realizations")
    plain = tmp_path / "plain"
    run_campaign(parse_scene(flock_text(table="false", rows=50).replace(
        "recontact = true", "recontact = false").split("[flock]")[0]
        + '[outputs]\ncolumns = ["impulse"]\n'), plain)
    assert campaign_summary(plain)["rows"] == "strikes"
