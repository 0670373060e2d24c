"""One strike of any scene from the command line (`strike --scene`), its time series
(`--series`, StrikeResult.series) and its picture (`--plot`): the scene's beam, model, rotor
and window against the same strike through the Python API, flags that override, the
series against the certified maxima, bad input refused with nothing written."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from bladestrike import rotating_solution, strike
from bladestrike.commands.cli import main
from bladestrike.scene.parsing import load_beam
from bladestrike.validation import SERIES_SAMPLES_PER_PERIOD

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "campaigns" / "bench.toml"            # uniform beam, omega 5.0, window 5 s
BIRD = ROOT / "campaigns" / "birdstrike.toml"        # pulse, 20 modes, omega drawn at random
NREL = ROOT / "campaigns" / "nrel5mw_birdstrike.toml"  # a blade, pulse, 80 modes
STRIKE = ["--location", "4.0", "--mass", "0.1", "--restitution", "0.5"]


def _json(capsys, *argv):
    assert main(["strike", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_scene_gives_its_beam_model_rotor_and_window(capsys):
    got = _json(capsys, "--scene", str(BIRD), "--omega", "27.0", *STRIKE)
    beam, model = load_beam(BIRD)
    r = strike(rotating_solution(beam, model.modes, 27.0, model.direction), 4.0, 0.1, 0.5,
               time=1.0, window=2.0, options=model)               # the scene's [window]
    assert r.contact_duration > 0 and model.impact.kind == "pulse"     # its pulse model
    for key in ("impulse", "energy", "max_tip_deflection", "time_of_max", "max_root_moment"):
        assert got[key] == getattr(r, key), key
    assert len(got["frequencies_hz"]) == model.modes == 20
    bench = _json(capsys, "--scene", str(BENCH), *STRIKE)          # [rotor].omega = 5.0
    assert bench == _json(capsys, "--omega", "5.0", *STRIKE)       # the paper's beam, 7 modes


def test_flags_given_override_the_scene(capsys):
    got = _json(capsys, "--scene", str(BIRD), "--omega", "27.0", "--modes", "7",
                "--impact", "restitution", "--window", "0.5", *STRIKE)
    beam, _ = load_beam(BIRD)
    r = strike(rotating_solution(beam, 7, 27.0), 4.0, 0.1, 0.5, time=1.0, window=0.5)
    assert len(got["frequencies_hz"]) == 7
    assert got["max_tip_deflection"] == r.max_tip_deflection
    assert got["impulse"] == r.impulse
    # A flag set to the default value still overrides: 7 modes is the default.
    assert len(_json(capsys, "--scene", str(NREL), "--modes", "7", *STRIKE[:2],
                     "--mass", "0.085", "--restitution", "0.0")["frequencies_hz"]) == 7


def test_series_resolves_the_fastest_mode_and_stays_under_the_certified_maxima(tmp_path,
                                                                                 capsys):
    csv = tmp_path / "s.csv"
    assert main(["strike", "--omega", "5.0", *STRIKE, "--series", str(csv), "--json"]) == 0
    capsys.readouterr()
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    sol = rotating_solution(load_beam(BENCH)[0], 7, 5.0)
    r = strike(sol, 4.0, 0.1, 0.5, time=1.0, window=5.0)
    s = r.series()
    assert np.array_equal(data, np.column_stack([s["t"], s["tip_deflection"],
                                                 s["root_moment"]]))    # %.17g round trips
    period = 2 * math.pi / sol.frequencies[-1]
    assert np.diff(s["t"]).max() <= period / SERIES_SAMPLES_PER_PERIOD * (1 + 1e-12)
    assert s["t"][0] == r.time and s["t"][-1] == pytest.approx(r.time + r.window, rel=1e-15)
    assert np.array_equal(s["tip_deflection"], r.tip_deflection(s["t"]))
    # The certificate: no value of |y| exceeds M (1 + rtol) (plus round-off); and at 20
    # samples a period of the fastest mode the samples come within cos(pi / 20) of it.
    for key, peak in (("tip_deflection", r.max_tip_deflection),
                      ("root_moment", r.max_root_moment)):
        top = np.abs(s[key]).max()
        assert top <= peak * (1 + 1e-6) * (1 + 1e-12)
        assert top >= math.cos(math.pi / SERIES_SAMPLES_PER_PERIOD) * peak


def test_plot_draws_a_png(tmp_path, capsys):
    png = tmp_path / "s.png"
    assert main(["strike", "--scene", str(BIRD), "--omega", "27.0", *STRIKE, "--plot",
                 str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, named", [
    (["--scene", "no-such-scene.toml"], "no-such-scene.toml"),
    (["--scene", str(BIRD)], "--omega"),                      # drawn at random: say which
    (["--scene", str(NREL), "--length", "60"], "--length"),   # a blade has its own
    (["--omega", "5", "--series", "{tmp}/missing/s.csv"], "--series"),
    (["--omega", "5", "--plot", "{tmp}/missing/s.png"], "--plot"),
    (["--omega", "5", "--series", "{tmp}"], "--series"),       # a directory
    (["--spin-up", "5", "2", "--series", "{tmp}/s.csv"], "--series"),
])
def test_bad_input_is_refused_and_nothing_written(tmp_path, capsys, argv, named):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(["strike", *argv, *STRIKE]) == 2
    assert named in capsys.readouterr().err
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]


def test_series_argument_checked():
    r = strike(rotating_solution(load_beam(BENCH)[0], 3, 5.0), 4.0, 0.1, 0.5, window=0.2)
    with pytest.raises(ValueError, match="samples_per_period"):
        r.series(1)
    assert r.series(2)["t"].size == math.ceil(0.2 * r.solution.frequencies[-1] / math.pi) + 1
