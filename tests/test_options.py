"""The strike options as one object (strikes/options.py): passing ``options=`` computes what
the same options given as keywords compute, bit for bit; a keyword beside it replaces its
option; bad options are refused by name; a scene's Model is one."""

from pathlib import Path

import numpy as np
import pytest

from bladestrike import (
    PAPER_BEAM,
    ImpactModel,
    Recontact,
    StrikeOptions,
    profile_strike_many,
    rotating_solution,
    sequence_many,
    spin_up,
    strike,
    strike_many,
)
from bladestrike.scene.parsing import load_scene

SOL = rotating_solution(PAPER_BEAM, 7, 5.0)
LOC = np.array([1.0, 3.5, 4.5])
KEYWORDS = {"peak_rtol": 1e-8, "linear_limit": 0.05,
            "impact": ImpactModel(kind="pulse", pulse_shape="half-sine"),
            "damping": (0.01, 0.02, 0.0, 0.0, 0.03, 0.0, 0.0)}


def _same(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


def test_options_give_the_keywords_results_bit_for_bit():
    by_keywords = strike_many(SOL, LOC, 0.1, 0.4, **KEYWORDS)
    _same(strike_many(SOL, LOC, 0.1, 0.4, options=StrikeOptions(**KEYWORDS)), by_keywords)
    seq = dict(KEYWORDS, impact="restitution")
    by_keywords = sequence_many(SOL, [0, 1, 3], [0.0, 0.0, 0.5], [3.0, 4.0, 4.8], 0.1, 0.5,
                                recontact=Recontact(max_contacts=4), **seq)
    by_options = sequence_many(SOL, [0, 1, 3], [0.0, 0.0, 0.5], [3.0, 4.0, 4.8], 0.1, 0.5,
                               options=StrikeOptions(recontact=Recontact(max_contacts=4),
                                                     **seq))
    _same({k: v for k, v in by_options.items() if k != "per_strike"},
          {k: v for k, v in by_keywords.items() if k != "per_strike"})
    _same(by_options["per_strike"], by_keywords["per_strike"])


def test_a_keyword_beside_options_replaces_that_option_alone():
    options = StrikeOptions(**KEYWORDS)
    got = strike_many(SOL, LOC, 0.1, 0.4, options=options, impact="restitution")
    _same(got, strike_many(SOL, LOC, 0.1, 0.4, **dict(KEYWORDS, impact="restitution")))
    assert options.impact.kind == "pulse"           # the object given is not changed
    r = strike(SOL, 4.0, 0.1, 0.4, options=options, damping=0.0)
    assert r.impact == options.impact and np.all(r.damping == 0.0)
    assert r.linear_limit == 0.05


def test_recontact_defaults():
    # sequence_many follows the particle unless told otherwise, or unless options say so.
    args = (SOL, [0, 1], 0.0, 2.5, 0.5, 0.0)
    assert sequence_many(*args)["contacts"][0] > 1
    assert sequence_many(*args, options=StrikeOptions())["contacts"][0] == 1
    assert sequence_many(*args, recontact=False)["contacts"][0] == 1
    assert strike(SOL, 2.5, 0.5, 0.0).contacts == 1
    assert strike(SOL, 2.5, 0.5, 0.0, options=StrikeOptions(recontact=True)).contacts > 1


@pytest.mark.parametrize("given, named", [
    ({"peak_rtol": 0.5}, "peak_rtol"), ({"linear_limit": 0.0}, "linear_limit"),
    ({"impact": "spring"}, "impact"), ({"recontact": 3}, "recontact"),
    ({"step_tol": 1.0}, "step_tol")])
def test_bad_options_are_refused_by_name(given, named):
    with pytest.raises(ValueError, match=named):
        StrikeOptions(**given)
    with pytest.raises(ValueError, match=named):
        strike(SOL, 4.0, 0.1, 0.5, **given) if named != "step_tol" \
            else profile_strike_many(PAPER_BEAM, 7, spin_up(5.0, 2.0), 4.0, 0.1, 0.5,
                                     time=1.0, **given)


def test_bad_damping_is_refused_against_the_mode_count():
    with pytest.raises(ValueError, match="damping"):
        strike_many(SOL, 4.0, 0.1, 0.5, options=StrikeOptions(damping=(0.01, 0.02)))
    with pytest.raises(ValueError, match="damping"):
        strike_many(SOL, 4.0, 0.1, 0.5, damping=1.5)


def test_merged_refuses_what_is_not_an_option():
    with pytest.raises(ValueError, match="options must be a StrikeOptions"):
        strike_many(SOL, 4.0, 0.1, 0.5, options={"peak_rtol": 1e-8})
    with pytest.raises(ValueError, match="unknown strike options"):
        StrikeOptions.merged(None, peak_tol=1e-8)


def test_a_changing_speed_takes_the_rigid_undamped_impact_alone():
    profile = spin_up(5.0, 2.0)
    for options, named in ((StrikeOptions(impact="pulse"), "impact"),
                           (StrikeOptions(damping=0.01), "damping"),
                           (StrikeOptions(recontact=True), "recontact")):
        with pytest.raises(ValueError, match=named):
            profile_strike_many(PAPER_BEAM, 7, profile, 4.0, 0.1, 0.5, time=1.0,
                                options=options)


def test_a_scenes_model_is_its_strike_options():
    # The golden pulse scene's [model]: 12 modes, a rectangular pulse of 2 ms.
    scene = load_scene(Path(__file__).parent / "data" / "golden" / "pulse.toml")
    assert isinstance(scene.model, StrikeOptions)
    sol = rotating_solution(PAPER_BEAM, 12, 5.0)
    _same(strike_many(sol, LOC, 0.1, 0.4, options=scene.model),
          strike_many(sol, LOC, 0.1, 0.4, impact=ImpactModel(
              kind="pulse", pulse_shape="rect", pulse_duration=0.002)))
