"""Bad input, generated: command lines, campaign scenes and figure scenes, valid and mutated
(wrong types, tables or arrays where numbers go, NaN, infinities, out-of-range and extreme
values, unknown keys).

Each must either be accepted -- and then run with finite outputs -- or be refused: a scene
with a ValueError naming its key (``[section].key``), the command line with exit status 2,
one ``bladestrike: error:`` line naming a flag and no traceback (docs/cli.md). The
command line runs in-process (``cli.main``), so any other exception, and any numpy warning
(pytest turns warnings into errors), fails the test. Examples are derandomized (the same
ones every run); valid ones run on short windows with few modes, so that the file takes
well under a minute.
"""

import contextlib
import io
import json
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bladestrike import validation
from bladestrike.commands.cli import main
from bladestrike.commands.paper import compute_table, load_figure_scene
from bladestrike.kernels.peak import GRID_PER_PERIOD
from bladestrike.scene.parsing import parse_scene

#: Examples per test. BLADESTRIKE_FUZZ=N explores N random (not derandomized) examples
#: per test instead: how the defects fixed here were found.
EXPLORE = int(os.environ.get("BLADESTRIKE_FUZZ", "0"))


def _fuzz(examples):
    return settings(max_examples=EXPLORE or examples, derandomize=not EXPLORE, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


FUZZ = _fuzz(150)

#: Values put where a number (or anything else) is expected, as command-line tokens.
BAD_TOKENS = ["nan", "inf", "-inf", "-1", "0", "1e308", "-1e308", "1e-300", "1e-320", "abc",
              "", "2.5", "1e12", "9" * 400, "0x10", "true"]

#: Values put where a number (or anything else) is expected, as TOML literals.
BAD_LITERALS = ["{ value = 0.01 }", "[1, 2]", "[]", '"abc"', '""', "true", "nan", "inf",
                "-inf", "-1", "0", "1e308", "-1e308", "1e-300", "2.5", "3",
                "9223372036854775807", "1979-05-27", "[[1.0]]", '["impulse"]',
                '{ dist = "lognormal", median = 1.0, sigma = 1000.0 }',
                '{ dist = "uniform", low = 0.0, high = 1e308 }',
                '{ dist = "normal", mean = 0.0, std = 1e300 }',
                '{ dist = "empirical", values = [1e308, 1] }',
                '{ dist = "poisson", mean = 5.0 }', '{ dist = "constant" }']
#: Values that are often valid, so that mutated scenes are also accepted and run.
GOOD_LITERALS = ["0.3", "1", "2.0", "4", "0.02", "1e-3", '"flapwise"', '"contact"',
                 '"pulse"', "false", "true", '{ dist = "uniform", low = 0.1, high = 0.9 }']
LITERALS = st.one_of(st.sampled_from(BAD_LITERALS), st.sampled_from(GOOD_LITERALS))


def test_the_window_limit_reads_the_kernels_grid():
    # validation states the grid density without importing the kernels; they must agree.
    assert validation.GRID_PER_PERIOD == GRID_PER_PERIOD


# --------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------

#: A valid strike command line, flag -> token (few modes, a short window).
STRIKE = {"--omega": "5", "--location": "4", "--mass": "0.1", "--restitution": "0.5",
          "--window": "0.05", "--modes": "3"}
#: Every other flag of strike (and modes) with a valid token.
OPTIONAL = {"--time": "0.5", "--particle-velocity": "-2", "--peak-rtol": "1e-7",
            "--impact": "contact", "--contact-stiffness": "2e5", "--pulse-shape": "rect",
            "--pulse-duration": "0.002", "--linear-limit": "0.2", "--damping": "0.01",
            "--recontact-angle": "0.1", "--max-contacts": "5", "--length": "4.5",
            "--E": "6e10", "--I": "2e-8", "--rho": "1.5", "--hub-radius": "0.3",
            "--direction": "flapwise"}
SWITCHES = ("--recontact", "--json")
IMPACTS = ("restitution", "contact", "pulse")


def _run(argv):
    # (exit status, stdout, stderr) of the command line run in-process.
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def _numbers(value):
    # Every number in a JSON document (booleans are not numbers).
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, list):
        for v in value:
            yield from _numbers(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield value


def _check_cli(argv):
    code, out, err = _run(argv)
    assert "Traceback" not in err, (argv, err)
    if code == 0:
        if "--json" in argv:
            numbers = list(_numbers(json.loads(out)))
            assert numbers and all(math.isfinite(x) for x in numbers), (argv, out)
        return "ok"
    assert code == 2, (argv, code, err)
    errors = [ln for ln in err.splitlines() if ln.startswith("bladestrike: error:")]
    assert len(errors) == 1 and out == "", (argv, err, out)
    # The message names a flag (argparse's and ours) or, for the positional, omega.
    assert re.search(r"--[A-Za-z]", errors[0]) or "the following arguments" in errors[0], \
        (argv, errors[0])
    return "refused"


@st.composite
def strike_lines(draw):
    flags = dict(STRIKE)
    for flag in draw(st.lists(st.sampled_from(sorted(OPTIONAL)), max_size=4, unique=True)):
        flags[flag] = OPTIONAL[flag]
    if "--impact" in flags:
        flags["--impact"] = draw(st.sampled_from(IMPACTS))
    switches = draw(st.lists(st.sampled_from(SWITCHES), unique=True))
    for flag in draw(st.lists(st.sampled_from(sorted(flags)), max_size=2, unique=True)):
        flags[flag] = draw(st.sampled_from(BAD_TOKENS + [OPTIONAL.get(flag, STRIKE.get(flag))]))
    if draw(st.booleans()) and len(flags) > 4:
        del flags[draw(st.sampled_from(sorted(flags)))]
    argv = ["strike"]
    for flag, token in flags.items():
        argv += [f"{flag}={token}"]          # "=": a token starting with "-" is a value
    return argv + switches + (["--json"] if "--json" not in switches else [])


@FUZZ
@given(argv=strike_lines())
def test_strike_command_lines(argv):
    event(_check_cli(argv))


@_fuzz(60)
@given(omega=st.lists(st.sampled_from(BAD_TOKENS + ["0", "5", "100"]), min_size=1, max_size=3),
       beam=st.dictionaries(st.sampled_from(["--length", "--E", "--I", "--rho", "--hub-radius",
                                             "--modes"]),
                            st.sampled_from(BAD_TOKENS + ["2", "1e-6", "1e6"]), max_size=2))
def test_modes_command_lines(omega, beam):
    argv = ["modes", "--json"] + [f"{k}={v}" for k, v in beam.items()]
    argv += ["--omega"] + [f"{w}" if not w.startswith("-") else f" {w}" for w in omega]
    event(_check_cli(argv))


def test_the_fuzzed_defects_stay_fixed():
    # The cases found before the bounds (issue "One house", 9): each is refused naming its
    # flag and range, at once.
    base = ["strike", "--omega", "5", "--location", "4", "--mass", "0.1", "--restitution",
            "0.5"]
    for argv, flag in [(base + ["--length", "1e-300"], "--length"),           # was 1/0
                       (["modes", "--omega", "5", "--length", "1e308"], "--length"),  # overflow
                       (base + ["--window", "1e12"], "--window"),             # ran for days
                       (["modes", "--omega", "1e200"], "--omega"),            # eigh failed
                       (base[:2] + ["1e100"] + base[3:], "--omega"),          # never ended
                       (base + ["--E", "1e300"], "--E"),                      # never ended
                       (base + ["--hub-radius", "1e300"], "--hub-radius"),    # never ended
                       (base + ["--particle-velocity=-1e300"], "--particle-velocity"),  # inf
                       (base[:6] + ["1e307", "--restitution", "0.5", "--impact", "pulse"],
                        "--mass"),                                            # inf impulse
                       (base[:6] + ["1e13", "--restitution", "0.5", "--impact", "contact"],
                        "--mass")]:                                           # never ended
        code, out, err = _run(argv)
        assert code == 2 and f"bladestrike: error: {flag} " in err and "[" in err, (argv, err)


# --------------------------------------------------------------------------------------
# Campaign scenes
# --------------------------------------------------------------------------------------

#: A valid scene, section -> key -> TOML literal (3 modes, a short window, 16 strikes).
SCENE = {
    "beam": {"length": "5.0", "E": "7e10", "I": "1.333e-8", "rho": "1.2", "hub_radius": "0.2"},
    "model": {"modes": "3", "direction": '"chordwise"', "impact": '"restitution"',
              "peak_rtol": "1e-6", "linear_limit": "0.1", "damping": "0.01"},
    "rotor": {"omega": '{ dist = "uniform", low = 2.0, high = 6.0 }'},
    "window": {"duration": "0.05"},
    "strikes": {"count": "16", "seed": "3", "time": "0.5",
                "location": '{ dist = "uniform", low = 1.0, high = 5.0 }',
                "mass": '{ dist = "lognormal", median = 0.1, sigma = 0.5 }',
                "restitution": "0.5", "particle_velocity": "0.0"},
    "outputs": {"columns": '["impulse", "energy", "max_tip_deflection", "max_root_moment"]'},
}
#: Keys a mutation may add (valid values; the mutation may then spoil them).
EXTRA = {("model", "contact_stiffness"): "2e5", ("model", "pulse_shape"): '"rect"',
         ("model", "pulse_duration"): "0.002", ("model", "projectile_density"): "900.0",
         ("model", "projectile_aspect"): "2.0", ("model", "recontact"): "true",
         ("model", "recontact_angle"): "0.1", ("model", "max_contacts"): "5",
         ("flock", "count"): "2", ("flock", "arrival"): '{ dist = "uniform", low = 0.0, '
                                                        'high = 0.04 }',
         ("outputs", "strike_table"): "false"}
#: Keys a mutation may set: every key, and unknown ones.
KEYS = sorted({(s, k) for s, t in SCENE.items() for k in t} | set(EXTRA)
              | {("beam", "colour"), ("model", "speed"), ("nowhere", "key")})
SECTION = re.compile(r"\[(beam|model|rotor|window|strikes|flock|outputs)\]|\bscene\b")


def _toml(secs):
    return "".join(f"[{s}]\n" + "".join(f"{k} = {v}\n" for k, v in t.items()) + "\n"
                   for s, t in secs.items())


@st.composite
def scene_texts(draw):
    secs = {s: dict(t) for s, t in SCENE.items()}
    for sec, key in draw(st.lists(st.sampled_from(sorted(EXTRA)), max_size=3, unique=True)):
        secs.setdefault(sec, {})[key] = EXTRA[sec, key]
    if "flock" in secs and len(secs["flock"]) < 2:       # [flock] needs both keys
        secs["flock"] = {"count": EXTRA["flock", "count"],
                         "arrival": EXTRA["flock", "arrival"]}
    if secs["model"].get("impact") and draw(st.booleans()):
        secs["model"]["impact"] = draw(st.sampled_from(['"contact"', '"pulse"']))
    for sec, key in draw(st.lists(st.sampled_from(KEYS), max_size=2, unique=True)):
        if draw(st.integers(0, 9)) == 0:
            secs.get(sec, {}).pop(key, None)          # a missing key
        else:
            secs.setdefault(sec, {})[key] = draw(LITERALS)
    return _toml(secs)


def _run_scene(scene):
    # A tiny campaign of an accepted scene; its float columns must be finite.
    from bladestrike.campaign import read_campaign, run_campaign

    with tempfile.TemporaryDirectory() as tmp:
        run_campaign(scene, Path(tmp) / "run", strikes=min(scene.count, 16))
        df = read_campaign(Path(tmp) / "run")
    floats = df[[c for c in df.columns if df[c].dtype.kind == "f"]].to_numpy()
    # NaN only where a realization holds no strike (a flock's count may be 0).
    assert not np.isinf(floats).any()
    if scene.flock is None:
        assert not np.isnan(floats).any()


@FUZZ
@given(text=scene_texts())
def test_scene_files(text):
    try:
        scene = parse_scene(text)
    except ValueError as exc:
        assert SECTION.search(str(exc)), (text, str(exc))
        event("refused")
        return
    event("ok")
    _run_scene(scene)


def test_the_valid_scene_runs():
    _run_scene(parse_scene(_toml(SCENE)))


# --------------------------------------------------------------------------------------
# Figure scenes (bladestrike paper)
# --------------------------------------------------------------------------------------

FIGURE = {
    "figure": {"kind": '"sweep"', "title": '"fuzz"'},
    "beam": {"length": "5.0", "hub_radius": "0.1"},
    "model": {"modes": "3", "impact": '"contact"', "damping": "0.01"},
    "strike": {"time": "0.5", "location": "4.0", "mass": "0.1", "restitution": "0.5",
               "window": "0.05"},
    "sweep": {"parameter": '"omega"', "values": "[2.0, 5.0]"},
    "plot": {"outputs": '["impulse"]'},
}
FIGURE_KEYS = sorted({(s, k) for s, t in FIGURE.items() for k in t}
                     | {("sweep", "low"), ("sweep", "count"), ("plot", "t_end"),
                        ("model", "recontact"), ("strike", "omega"), ("figure", "colour")})
FIGURE_SECTION = re.compile(r"\[(figure|beam|model|strike|sweep|plot)\]|\bscene\b")


@_fuzz(100)
@given(kind=st.sampled_from(['"sweep"', '"history"', '"spectrum"', '"shapes"']),
       changes=st.lists(st.tuples(st.sampled_from(FIGURE_KEYS), LITERALS), max_size=2))
def test_figure_scenes(kind, changes):
    secs = {s: dict(t) for s, t in FIGURE.items()}
    secs["figure"]["kind"] = kind
    if kind != '"sweep"':
        secs["plot"] = {"history": {"t_end": "0.6", "samples": "11"},
                        "shapes": {"shape_times": "[0.6]", "samples": "11"},
                        "spectrum": {"ratio": "true"}}[kind.strip('"')]
    for (sec, key), literal in changes:
        secs.setdefault(sec, {})[key] = literal
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fig.toml"
        path.write_text(_toml(secs))
        try:
            scene = load_figure_scene(path)
        except ValueError as exc:
            assert str(path) in str(exc) and FIGURE_SECTION.search(str(exc)), (secs, str(exc))
            event("refused")
            return
    event("ok")
    table = compute_table(scene)
    numbers = table.select_dtypes("number").to_numpy()
    assert np.isfinite(numbers).all()
