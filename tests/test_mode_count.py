"""modes = "auto": the converged number of modes (bladestrike.strikes.mode_count and
bladestrike.campaign.mode_count), its record in the Parquet metadata and the summary, and
its refusals."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from bladestrike.campaign import read_campaign, run_campaign
from bladestrike.campaign.mode_count import PILOT_ROWS, compared_columns, resolve_modes
from bladestrike.campaign.rows import compute_rows
from bladestrike.commands.cli import main
from bladestrike.risk.summary import campaign_summary, format_summary
from bladestrike.scene.parsing import parse_scene
from bladestrike.strikes.mode_count import AUTO_MODES, converged_modes

SCENE = """
[model]
impact = "pulse"
modes = {modes}
{extra}
[rotor]
omega = 5.0
[window]
duration = 1.0
[strikes]
count = 200
seed = 4
time = 0.0
location = {{ dist = "uniform", low = 2.0, high = 5.0 }}
mass = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = 0.0
[outputs]
columns = ["impulse", "max_tip_deflection", "max_root_moment", "time_of_max"]
"""


def _scene(modes='"auto"', extra=""):
    return parse_scene(SCENE.format(modes=modes, extra=extra))


def test_doubling_picks_the_first_count_within_the_tolerance():
    # y(n) = 1 + 1 / n^2: change(n) = (3 / 4) n^-2 / (1 + n^-2 / 4), the first n of the
    # ladder below 1e-3 is 40 (change(20) = 1.87e-3, change(40) = 4.7e-4).
    seen = []

    def evaluate(n):
        seen.append(n)
        return {"y": np.array([1.0 + 1.0 / n**2, 2.0 + 2.0 / n**2])}

    n, record = converged_modes(evaluate, 1e-3)
    assert n == 40 and seen == [10, 20, 40, 80]
    expected = {str(m): 0.75 / m**2 / (1 + 0.25 / m**2) for m in (10, 20, 40)}
    assert record["changes"] == pytest.approx(expected, rel=1e-12)
    assert record["reached"] == record["changes"]["40"] <= 1e-3 < record["changes"]["20"]


def test_a_count_that_never_converges_is_refused_with_the_changes():
    with pytest.raises(ValueError, match=r"did not converge to mode_tolerance = 0.001 by 160 "
                                         r"modes \(relative changes 10 -> 20: 0.5"):
        converged_modes(lambda n: {"y": np.array([float(n)])}, 1e-3)


def test_the_scene_count_is_the_smallest_converged_one_on_its_pilot():
    scene = _scene()
    resolved = resolve_modes(scene)
    n = resolved.model.modes
    record = resolved.mode_record
    assert n in AUTO_MODES and record["chosen"] == n and record["tolerance"] == 1e-3
    assert record["pilot_rows"] == PILOT_ROWS and record["columns"] == [
        "impulse", "max_tip_deflection", "max_root_moment"]           # not the time
    assert len(resolved.model.damping) == n

    def change(a, b):
        # The test of strikes.mode_count, recomputed from fixed-count scenes.
        ra, rb = (compute_rows(_scene(str(m)), scene.seed, 0, PILOT_ROWS) for m in (a, b))
        return max(np.max(np.abs(ra[c] - rb[c])) / np.max(np.abs(rb[c]))
                   for c in compared_columns(scene))

    assert change(n, 2 * n) == pytest.approx(record["reached"], rel=1e-12)
    assert change(n, 2 * n) <= 1e-3
    if n > AUTO_MODES[0]:
        assert change(n // 2, n) > 1e-3                            # the smallest such n
    # A given record (a Dask worker's) gives the same scene without a pilot.
    again = resolve_modes(scene, json.dumps(record))
    assert again.model == resolved.model and again.mode_record == record


def test_an_auto_campaign_is_the_fixed_count_campaign_and_records_its_choice(tmp_path):
    auto = run_campaign(_scene(), tmp_path / "auto")
    n = auto["modes"]
    fixed = run_campaign(_scene(str(n)), tmp_path / "fixed")
    assert fixed["mode_count"] is None
    a, b = read_campaign(tmp_path / "auto"), read_campaign(tmp_path / "fixed")
    assert a.equals(b)
    meta = pq.read_schema(next((tmp_path / "auto").glob("*.parquet"))).metadata
    modal = json.loads(meta[b"bladestrike.modal_model"])
    assert modal["modes"] == n and modal["mode_count"] == auto["mode_count"]
    s = campaign_summary(tmp_path / "auto")
    assert s["mode_count"]["chosen"] == n
    assert f'modes = "auto": {n} modes' in format_summary(s)
    assert "mode_count" not in campaign_summary(tmp_path / "fixed")


@pytest.mark.parametrize("extra, modes, message", [
    ('mode_tolerance = 0.0', '"auto"', r"mode_tolerance must be a number in \(0, 0.1\]"),
    ('mode_tolerance = 0.2', '"auto"', r"mode_tolerance must be a number in \(0, 0.1\]"),
    ('mode_tolerance = 1e-3', '20', 'mode_tolerance applies to modes = "auto" only'),
    ('damping = [0.01, 0.02]', '"auto"', "damping must be one ratio with modes"),
    ('', '"Auto"', 'modes must be an integer in \\[1, 200\\] or "auto"'),
])
def test_bad_auto_settings_are_refused(extra, modes, message):
    with pytest.raises(ValueError, match=message):
        _scene(modes, extra)


def test_the_rigid_impact_is_refused_and_nothing_is_written(tmp_path, capsys):
    text = SCENE.format(modes='"auto"', extra="").replace('impact = "pulse"',
                                                          'impact = "restitution"')
    path = tmp_path / "rigid.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert 'modes = "auto" needs an impact model whose results converge' in err
    assert "restitution" in err and not (tmp_path / "out").exists()
    assert main(["strike", "--omega", "5", "--location", "4", "--mass", "0.1",
                 "--restitution", "0", "--modes", "auto"]) == 2
    assert "--modes = \"auto\" needs" in capsys.readouterr().err


def test_strike_modes_auto_on_the_command_line(capsys):
    code = main(["strike", "--omega", "5", "--location", "4", "--mass", "0.1",
                 "--restitution", "0", "--impact", "pulse", "--window", "1", "--modes",
                 "auto", "--json"])
    doc = json.loads(capsys.readouterr().out)
    n = doc["mode_count"]["chosen"]
    assert code == 0 and len(doc["frequencies_hz"]) == n
    assert doc["mode_count"]["reached"] <= 1e-3 and doc["mode_count"]["pilot_rows"] == 1
