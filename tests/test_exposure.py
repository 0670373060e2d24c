"""Exposure: exceedance frequencies per hour and over an exposure (bladestrike.scene.exposure),
against scipy.stats' Poisson distribution and a simulation of Poisson strike arrivals."""

import json

import numpy as np
import pytest
from scipy import stats

from bladestrike.campaign import run_campaign
from bladestrike.commands.cli import main
from bladestrike.scene.exposure import Exposure, parse_exposure
from bladestrike.scene.parsing import parse_scene
from bounds import EPS
from test_summary import SCENE


@pytest.mark.parametrize("rate, hours, p", [(2.5e-4, 1e5, 0.01), (3.0, 2.0, 0.4),
                                            (1e-3, 1.0, 1e-9), (10.0, 1e4, 1.0)])
def test_rates_are_the_thinned_poisson_process(rate, hours, p):
    r = Exposure(rate, hours).rates(p, 0.5 * p, min(1.0, 2.0 * p))
    assert r["rate_per_hour"] == pytest.approx(rate * p, rel=EPS)
    # scipy's survival function P(N >= 1) of a Poisson count of mean rate p hours: its own
    # evaluation, good to a few eps (also for means ~1e-12, where 1 - exp(-x) would cancel).
    for key, q in (("probability_over_exposure", p), ("probability_over_exposure_ci95_low",
                                                      0.5 * p),
                   ("probability_over_exposure_ci95_high", min(1.0, 2.0 * p))):
        assert r[key] == pytest.approx(stats.poisson.sf(0, rate * q * hours), rel=8 * EPS), key
    assert r["rate_ci95_low"] <= r["rate_per_hour"] <= r["rate_ci95_high"]


def test_probability_over_exposure_against_simulated_arrivals():
    # Histories of H hours: Poisson(lambda H) strikes, each exceeding with probability p.
    # Seed 8; 200,000 histories: the fraction with an exceedance has standard deviation
    # sqrt(P (1 - P) / 200,000) ~ 1.1e-3 at P ~ 0.5; 5 sigma allowed.
    rate, hours, p, n = 0.02, 50.0, 0.7, 200_000
    rng = np.random.default_rng(8)
    strikes = rng.poisson(rate * hours, n)
    exceeded = rng.binomial(strikes, p) > 0
    want = Exposure(rate, hours).rates(p, p, p)["probability_over_exposure"]
    sigma = np.sqrt(want * (1 - want) / n)
    assert abs(exceeded.mean() - want) <= 5 * sigma


def test_without_hours_only_the_frequency():
    r = Exposure(4.0).rates(0.25, 0.2, 0.3)
    assert set(r) == {"rate_per_hour", "rate_ci95_low", "rate_ci95_high"}


@pytest.mark.parametrize("table, match", [
    ({}, r"\[exposure\]\.strike_rate is required"),
    ({"strike_rate": -1.0}, r"\[exposure\]\.strike_rate must be > 0 \[1/h\]"),
    ({"strike_rate": 1.0, "hours": 0.0}, r"\[exposure\]\.hours must be > 0 \[h\]"),
    ({"strike_rate": 1.0, "hours": "long"}, r"\[exposure\]\.hours"),
    ({"strike_rate": 1.0, "per": "flight"}, r"\[exposure\].*per"),
])
def test_bad_exposure_is_refused_naming_the_key(table, match):
    with pytest.raises(ValueError, match=match):
        parse_exposure(table)


def test_a_campaign_with_an_exposure_reports_rates(tmp_path, capsys):
    text = SCENE + "\n[exposure]\nstrike_rate = 2.5e-4\nhours = 1.0e5\n"
    run_campaign(parse_scene(text), tmp_path / "c", strikes=3000)
    assert main(["summary", str(tmp_path / "c"), "--threshold", "impulse=0.2", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    (t,) = s["thresholds"]
    assert s["exposure"] == {"strike_rate": 2.5e-4, "hours": 1.0e5}
    assert t["rate_per_hour"] == pytest.approx(2.5e-4 * t["probability"], rel=EPS)
    assert t["probability_over_exposure_ci95_low"] <= t["probability_over_exposure"] \
        <= t["probability_over_exposure_ci95_high"]
    assert main(["summary", str(tmp_path / "c"), "--threshold", "impulse=0.2"]) == 0
    text_out = capsys.readouterr().out
    assert "exceedances per hour" in text_out and "P(at least one in 100000 h)" in text_out
