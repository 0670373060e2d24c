"""Campaign scenes: a valid scene parses to what its text says; bad ones are refused with a
ValueError naming the offending key."""

import hashlib
from pathlib import Path

import pytest

from bladestrike.outputs import COLUMNS, SPAN_SEARCHES
from bladestrike.scene.parsing import load_scene, parse_scene

#: TOML literals per section; ``scene_text`` writes them out, with changes applied.
BASE = {
    "beam": {"length": "5.0", "hub_radius": "0.5", "rho": "1.2"},
    "model": {"modes": "3", "direction": '"chordwise"', "peak_rtol": "1e-7"},
    "rotor": {"omega": "5.0"},
    "window": {"duration": "0.5"},
    "strikes": {
        "count": "2000",
        "seed": "11",
        "time": '{ dist = "uniform", low = 0.0, high = 10.0 }',
        "location": '{ dist = "beta", a = 2.0, b = 1.5, low = 0.5, high = 5.0 }',
        "mass": '{ dist = "lognormal", median = 0.1, sigma = 0.5 }',
        "restitution": '{ dist = "empirical", values = [0.2, 0.5, 0.9], weights = [1, 2, 1] }',
        "particle_velocity": "-1.5",
    },
    "outputs": {"columns": '["impulse", "max_tip_deflection", "time_of_max"]'},
}


def scene_text(changes=None):
    """The base scene with ``{"section.key": literal or None (delete)}`` applied."""
    secs = {s: dict(kv) for s, kv in BASE.items()}
    for path, literal in (changes or {}).items():
        sec, key = path.split(".")
        if literal is None:
            secs[sec].pop(key)
        else:
            secs.setdefault(sec, {})[key] = literal
    return "".join(f"[{s}]\n" + "".join(f"{k} = {v}\n" for k, v in kv.items()) + "\n"
                   for s, kv in secs.items())


def test_valid_scene():
    text = "# a comment kept verbatim\n" + scene_text()
    s = parse_scene(text)
    assert s.text == text
    assert s.digest == hashlib.sha256(text.encode()).hexdigest()
    assert (s.beam.length, s.beam.hub_radius, s.beam.rho) == (5.0, 0.5, 1.2)
    assert (s.model.modes, s.model.direction, s.model.impact.kind, s.model.peak_rtol) == (
        3, "chordwise", "restitution", 1e-7)
    assert (s.window, s.count, s.seed, s.particle_velocity) == (0.5, 2000, 11, -1.5)
    d = s.distributions
    assert d["omega"].dist == "constant" and d["omega"].p == {"value": 5.0}
    assert d["time"].dist == "uniform" and d["time"].p == {"low": 0.0, "high": 10.0}
    assert d["location"].p == {"a": 2.0, "b": 1.5, "low": 0.5, "high": 5.0}
    assert d["mass"].dist == "lognormal" and d["mass"].p == {"median": 0.1, "sigma": 0.5}
    assert d["restitution"].p == {"values": (0.2, 0.5, 0.9), "weights": (1.0, 2.0, 1.0)}
    assert s.columns == ("impulse", "max_tip_deflection", "time_of_max")
    assert s.peaks == ("tip",)


def test_defaults_and_peaks():
    s = parse_scene(scene_text({"beam.length": None, "beam.hub_radius": None, "beam.rho": None,
                                "model.modes": None, "model.direction": None,
                                "model.peak_rtol": None, "strikes.particle_velocity": None,
                                "outputs.columns": '["energy", "max_root_moment"]'}))
    # README: defaults are the paper's Table 1, 7 modes, chordwise, peak_rtol 1e-6, v_m = 0.
    assert (s.beam.length, s.beam.E, s.beam.I, s.beam.rho, s.beam.hub_radius) == (
        5.0, 7e10, 1.333e-8, 1.2, 0.0)
    assert (s.model.modes, s.model.direction, s.model.peak_rtol, s.particle_velocity) == (
        7, "chordwise", 1e-6, 0.0)
    assert s.peaks == ("root",)
    assert parse_scene(scene_text({"outputs.columns": '["impulse"]'})).peaks == ()


def test_lognormal_mass_and_beta_restitution_accepted():
    # Supports inside the physical ranges: lognormal > 0 for the open mass range; beta on [0, 1].
    s = parse_scene(scene_text({"strikes.restitution": '{ dist = "beta", a = 2, b = 2 }',
                                "strikes.location": "5.0", "strikes.time": "0"}))
    assert s.distributions["restitution"].support() == (0.0, 1.0)


BAD = [
    # unknown keys, in each section and at the top level
    ({"beam.colour": '"red"'}, "[beam].colour"),
    ({"model.damping_matrix": "0.1"}, "[model].damping_matrix"),
    ({"model.damping": "1.5"}, "[model].damping"),
    ({"model.damping": "[0.1, 0.2]"}, "[model].damping"),
    ({"rotor.speed": "5"}, "[rotor].speed"),
    ({"window.start": "0"}, "[window].start"),
    ({"strikes.speed": "3"}, "[strikes].speed"),
    ({"outputs.format": '"csv"'}, "[outputs].format"),
    ({"foo.bar": "1"}, "foo"),
    ({"strikes.mass": '{ dist = "uniform", low = 0.1, high = 1, mode = 0.5 }'},
     "[strikes].mass.mode"),
    # unknown distribution name
    ({"strikes.mass": '{ dist = "gamma" }'}, "[strikes].mass.dist"),
    # supports outside the physical range, unbounded distributions for bounded parameters
    ({"strikes.restitution": '{ dist = "uniform", low = 0, high = 1.2 }'},
     "[strikes].restitution"),
    ({"strikes.restitution": '{ dist = "normal", mean = 0.5, std = 0.1 }'},
     "[strikes].restitution"),
    ({"strikes.location": '{ dist = "uniform", low = 0, high = 6 }'}, "[strikes].location"),
    ({"strikes.location": '{ dist = "lognormal", median = 1, sigma = 0.1 }'},
     "[strikes].location"),
    ({"beam.length": "4.0", "strikes.location": "4.5"}, "[strikes].location"),
    ({"strikes.mass": '{ dist = "uniform", low = -1, high = 1 }'}, "[strikes].mass"),
    ({"strikes.mass": "0"}, "[strikes].mass"),
    ({"strikes.mass": '{ dist = "constant", value = 0.0 }'}, "[strikes].mass"),
    ({"strikes.mass": '{ dist = "empirical", values = [0.1, -0.2] }'}, "[strikes].mass"),
    ({"strikes.time": '{ dist = "normal", mean = 5, std = 1 }'}, "[strikes].time"),
    ({"rotor.omega": '{ dist = "uniform", low = -1, high = 5 }'}, "[rotor].omega"),
    ({"rotor.omega": '{ dist = "normal", mean = 5, std = 1 }'}, "[rotor].omega"),
    # invalid parameters of a distribution
    ({"strikes.time": '{ dist = "uniform", low = 3, high = 3 }'}, "[strikes].time"),
    ({"strikes.time": '{ dist = "uniform", low = 0 }'}, "[strikes].time"),
    ({"strikes.mass": '{ dist = "lognormal", median = 0.1, sigma = 0 }'}, "[strikes].mass.sigma"),
    ({"strikes.time": '{ dist = "truncnormal", mean = 1, std = -1, low = 0, high = 2 }'},
     "[strikes].time.std"),
    ({"strikes.restitution": '{ dist = "empirical", values = [0.2, 0.5], weights = [1] }'},
     "[strikes].restitution.weights"),
    ({"strikes.restitution": '{ dist = "empirical", values = [0.2, 0.5], weights = [1, -1] }'},
     "[strikes].restitution.weights"),
    ({"strikes.restitution": '{ dist = "empirical", values = [] }'},
     "[strikes].restitution.values"),
    ({"strikes.time": "nan"}, "[strikes].time"),
    ({"strikes.time": "true"}, "[strikes].time"),
    ({"strikes.particle_velocity": "inf"}, "[strikes].particle_velocity"),
    # missing required keys
    ({"window.duration": None}, "[window].duration"),
    ({"strikes.seed": None}, "[strikes].seed"),
    ({"strikes.count": None}, "[strikes].count"),
    ({"strikes.mass": None}, "[strikes].mass"),
    ({"rotor.omega": None}, "[rotor].omega"),
    ({"outputs.columns": None}, "[outputs].columns"),
    # bad values of the scalar keys
    ({"window.duration": "0"}, "[window].duration"),
    ({"strikes.count": "0"}, "[strikes].count"),
    ({"strikes.count": "2.5"}, "[strikes].count"),
    ({"strikes.count": "true"}, "[strikes].count"),
    ({"strikes.count": "-3"}, "[strikes].count"),
    ({"strikes.seed": "-1"}, "[strikes].seed"),
    ({"strikes.seed": "1.0"}, "[strikes].seed"),
    ({"model.direction": '"sideways"'}, "[model].direction"),
    ({"model.impact": '"spring"'}, "[model].impact"),
    # output columns
    ({"outputs.columns": '["impulse", "colour"]'}, "[outputs].columns"),
    ({"outputs.columns": '["impulse", "energy", "impulse"]'}, "[outputs].columns"),
    ({"outputs.columns": "[]"}, "[outputs].columns"),
    ({"outputs.columns": '["strike_id"]'}, "[outputs].columns"),
]


@pytest.mark.parametrize("changes,key", BAD, ids=[f"{k}:{list(c.items())[0][1]}" for c, k in BAD])
def test_bad_scene_refused_naming_the_key(changes, key):
    with pytest.raises(ValueError) as info:
        parse_scene(scene_text(changes))
    assert key in str(info.value)


def test_unknown_dist_name_with_its_parameters_names_the_dist():
    # A mistyped distribution name usually comes with its parameters; the message should
    # name [strikes].time.dist and the unknown name, not complain about the parameters.
    with pytest.raises(ValueError) as info:
        parse_scene(scene_text({"strikes.time": '{ dist = "gaussian", mean = 5, std = 1 }'}))
    msg = str(info.value)
    assert "[strikes].time.dist" in msg and "gaussian" in msg


@pytest.mark.parametrize("changes,key", [
    ({"model.modes": "0"}, "[model].modes"),
    ({"model.peak_rtol": "0.5"}, "[model].peak_rtol"),
    ({"beam.length": "-5"}, "[beam].length"),
    ({"beam.rho": "0"}, "[beam].rho"),
])
def test_beam_and_model_values_are_refused_naming_their_section(changes, key):
    # Every other scene message names its key as "[section].key"; a bad [beam] or [model]
    # value in a long scene file should be located the same way.
    with pytest.raises(ValueError) as info:
        parse_scene(scene_text(changes))
    assert key in str(info.value)


def test_not_toml_refused():
    with pytest.raises(ValueError, match="TOML"):
        parse_scene("[beam\nlength = 5")


def test_load_scene_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(scene_text({"strikes.mass": "0"}))
    with pytest.raises(ValueError) as info:
        load_scene(path)
    assert str(path) in str(info.value) and "[strikes].mass" in str(info.value)
    with pytest.raises(ValueError, match="cannot read scene"):
        load_scene(tmp_path / "missing.toml")
    good = tmp_path / "good.toml"
    good.write_text(scene_text())
    assert load_scene(good).text == good.read_text()


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[1] / "campaigns")
                                        .glob("*.toml")), ids=lambda p: p.name)
def test_shipped_campaign_scenes_are_valid_and_run(path, tmp_path):
    import warnings

    from bladestrike.campaign import read_campaign, run_campaign
    from bladestrike.model.blade import StructuralTwistWarning

    with warnings.catch_warnings():
        # A real blade's twist is not modelled, and its reader says so (tests/test_blade.py).
        warnings.simplefilter("ignore", StructuralTwistWarning)
        scene = load_scene(path)
    # Spanwise outputs search every station (about 0.5 s a strike at 40 modes): fewer rows.
    strikes = 6 if any(COLUMNS[c].search in SPAN_SEARCHES for c in scene.columns) else 300
    run_campaign(scene, tmp_path / "run", strikes=strikes)
    df = read_campaign(tmp_path / "run")
    assert len(df) == strikes and list(df.columns[6:]) == list(scene.columns)
    assert df[[c for c in scene.columns if df[c].dtype.kind == "f"]].notna().all().all()
