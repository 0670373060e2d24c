"""Campaigns: Parquet schema and provenance, values against the single-strike API and the
closed-form restitution impulse, determinism across chunking, threads and strike counts,
refusals, and resume after a real SIGKILL or a damaged chunk.

Scenes are small (3 modes, 0.5 s window) so that the whole file runs in seconds. The kill
test holds the run's writer after a given chunk (BLADESTRIKE_TEST_PAUSE_AFTER_CHUNK, read by
bladestrike.campaign.parquet.write_chunk), so the kill lands part-way on any machine.
"""

import importlib.metadata
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from bladestrike import Beam, rotating_solution, strike
from bladestrike.campaign import read_campaign, run_campaign
from bladestrike.commands.cli import main
from bladestrike.model.impact import ImpactModel
from bladestrike.outputs import COLUMNS
from bladestrike.scene.parsing import load_scene, parse_scene
from bladestrike.scene.sampling import draw
from bounds import EPS
from limits import SUBPROCESS_TIMEOUT
from reference import cantilever_root_mp

INPUTS = ["strike_id", "time", "location", "mass", "restitution", "omega"]
ALL_OUTPUTS = ["beam_velocity", "particle_velocity", "impulse", "energy", "max_tip_deflection",
               "time_of_max", "max_root_moment", "time_of_max_root_moment"]
#: Units from the README / outputs contract, written out here (SI; "1" = dimensionless).
UNITS = {"strike_id": "1", "time": "s", "location": "m", "mass": "kg", "restitution": "1",
         "omega": "rad/s", "beam_velocity": "m/s", "particle_velocity": "m/s",
         "impulse": "N s", "energy": "J", "max_tip_deflection": "m", "time_of_max": "s",
         "max_root_moment": "N m", "time_of_max_root_moment": "s"}

HUB, OMEGA, MODES, WINDOW = 0.5, 5.0, 3, 0.5


def scene_text(columns=ALL_OUTPUTS, count=10000, seed=11, modes=MODES, window=WINDOW,
               omega=f"{OMEGA}", extra=""):
    return f"""# test scene
[beam]
hub_radius = {HUB}

[model]
modes = {modes}

[rotor]
omega = {omega}

[window]
duration = {window}

[strikes]
count = {count}
seed = {seed}
time        = {{ dist = "uniform", low = 0.0, high = 10.0 }}
location    = {{ dist = "uniform", low = 0.5, high = 5.0 }}
mass        = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}
{extra}
[outputs]
columns = {json.dumps(list(columns))}
"""


def write_scene(path, **kw):
    path.write_text(scene_text(**kw))
    return path


def run(out, text=None, **kw):
    run_campaign(parse_scene(text or scene_text()), out, **kw)
    return read_campaign(out)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of the default scene (10000 strikes, chunks of 3000)."""
    out = tmp_path_factory.mktemp("ref") / "run"
    return run(out, chunk_size=3000), out


# ---------------------------------------------------------------- schema and provenance

def test_columns_dtypes_units_and_provenance(tmp_path):
    cols = ["time_of_max", "impulse", "max_tip_deflection"]  # not the declaration order
    text = scene_text(columns=cols, count=5000)
    out = tmp_path / "run"
    info = run_campaign(parse_scene(text), out, chunk_size=2000)
    assert info["strikes"] == 5000 and info["chunks"] == 3 and info["computed"] == 3
    files = sorted(out.glob("part-*.parquet"))
    assert [f.name for f in files] == ["part-000000.parquet", "part-000001.parquet",
                                       "part-000002.parquet"]
    expected_freq = rotating_solution(Beam(hub_radius=HUB), MODES, OMEGA).frequencies_hz
    for f in files:
        schema = pq.read_schema(f)
        assert schema.names == INPUTS + cols
        assert [str(t) for t in schema.types] == ["int64"] + ["double"] * (len(schema) - 1)
        for field in schema:
            assert field.metadata[b"unit"].decode() == UNITS[field.name]
            assert field.metadata[b"unit"].decode() == COLUMNS[field.name].unit
        meta = {k.decode(): v.decode() for k, v in schema.metadata.items()
                if k.startswith(b"bladestrike.")}
        assert meta["bladestrike.scene"] == text
        assert meta["bladestrike.seed"] == "11"
        assert meta["bladestrike.strikes"] == "5000"
        assert meta["bladestrike.version"] == importlib.metadata.version("bladestrike")
        modal = json.loads(meta["bladestrike.modal_model"])
        assert modal["modes"] == MODES
        np.testing.assert_array_equal(modal["frequencies_hz"], expected_freq)
    df = read_campaign(out)
    assert list(df.columns) == INPUTS + cols
    assert df["strike_id"].dtype == np.int64
    np.testing.assert_array_equal(df["strike_id"], np.arange(5000))
    # The independent reader (pyarrow dataset, ignoring _ files) sees the same rows.
    direct = pd.read_parquet(out).sort_values("strike_id", ignore_index=True)
    pd.testing.assert_frame_equal(direct, df)
    assert (out / "_SUCCESS").exists()
    manifest = json.loads((out / "_campaign.json").read_text())
    assert manifest["seed"] == 11 and manifest["strikes"] == 5000
    assert manifest["chunk_size"] == 2000 and manifest["columns"] == cols


def test_only_requested_outputs_are_written(tmp_path, reference):
    ref, _ = reference
    df = run(tmp_path / "run", scene_text(columns=["impulse"]), chunk_size=3000)
    assert list(df.columns) == INPUTS + ["impulse"]
    assert pq.read_schema(tmp_path / "run" / "part-000000.parquet").names == INPUTS + ["impulse"]
    pd.testing.assert_frame_equal(df, ref[INPUTS + ["impulse"]])


# ---------------------------------------------------------------- values

def test_inputs_are_the_seeded_draws(reference):
    df, _ = reference
    p = draw(parse_scene(scene_text()).distributions, 11, 0, 10000)
    for name in INPUTS[1:]:
        np.testing.assert_array_equal(df[name].to_numpy(), p[name])


def test_rows_equal_the_single_strike_api(reference):
    df, _ = reference
    sol = rotating_solution(Beam(hub_radius=HUB), MODES, OMEGA)
    for i in (0, 1, 2999, 3000, 8191, 8192, 9999):  # chunk and random-block boundaries
        row = df.iloc[i]
        assert row["strike_id"] == i
        r = strike(sol, row["location"], row["mass"], row["restitution"], time=row["time"],
                   window=WINDOW)
        for col in ALL_OUTPUTS:
            np.testing.assert_allclose(row[col], getattr(r, col), rtol=1e-12, atol=0,
                                       err_msg=f"row {i} {col}")
        assert row["time"] <= row["time_of_max"] <= row["time"] + WINDOW


def test_impulse_closed_form(reference):
    df, _ = reference
    beam = Beam(hub_radius=HUB)
    a, m, e = (df[k].to_numpy() for k in ("location", "mass", "restitution"))
    # phi_i(a) by the textbook form in double precision (numpy, b_i from mpmath): it loses
    # ~exp(b_n) eps to cancellation (b_3 = 7.85: 2.6e3 eps), harmless at 3 modes.
    b = np.array([float(cantilever_root_mp(i)) for i in range(1, MODES + 1)])[:, None]
    z = b * a[None, :] / beam.length
    sigma = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
    phi = np.cosh(z) - np.cos(z) - sigma * (np.sinh(z) - np.sin(z))   # int phi^2 dxi = 1
    G = (phi**2).sum(axis=0) / (beam.rho * beam.length)    # point inverse mass, beam at rest
    v = OMEGA * (HUB + a)
    J = m * (1 + e) * v / (1 + m * G)
    # G relative: 2 x the cancellation of phi plus the engine's M = rho L I to n eps.
    rtol = 4 * float(np.exp(b.max())) * EPS + 8 * MODES * EPS
    np.testing.assert_allclose(df["beam_velocity"], v, rtol=2 * EPS)
    np.testing.assert_allclose(df["impulse"], J, rtol=rtol)
    np.testing.assert_allclose(df["particle_velocity"], J / m, rtol=rtol)
    assert np.all(df["energy"] > 0) and np.all(df["max_tip_deflection"] > 0)


SCENE_VARIANTS = {
    # A distribution of rotor speed: each row's solution is the one at its own omega.
    "omega distribution": ({"omega": '{ dist = "uniform", low = 3.0, high = 6.0 }'},
                           "chordwise", 0.0, None),
    # Flapwise bending with a particle moving at -4 m/s along it.
    "flapwise moving particle": ({"extra": "particle_velocity = -4.0\n",
                                  "model_extra": 'direction = "flapwise"\n'},
                                 "flapwise", -4.0, None),
    # The soft-body pulse, half-sine of the default duration.
    "pulse": ({"model_extra": 'impact = "pulse"\n'}, "chordwise", 0.0, ImpactModel("pulse")),
}


@pytest.mark.parametrize("variant", sorted(SCENE_VARIANTS))
def test_rows_of_scene_variants_equal_the_single_strike_api(tmp_path, variant):
    # Row by row, the campaign computes what strike() computes from the row's inputs (the
    # same kernels on the same inputs; rtol 1e-12 leaves room for a reordered sum only).
    kw, direction, vm, impact = SCENE_VARIANTS[variant]
    kw = dict(kw)
    model_extra = kw.pop("model_extra", "")
    text = scene_text(count=40, **kw).replace("[model]\n", "[model]\n" + model_extra)
    df = run(tmp_path / "run", text)
    assert len(df) == 40
    if variant == "omega distribution":
        assert df["omega"].between(3.0, 6.0).all() and df["omega"].nunique() == 40
    for row in df.itertuples():
        sol = rotating_solution(Beam(hub_radius=HUB), MODES, row.omega, direction)
        extra = {"impact": impact} if impact is not None else {}
        r = strike(sol, row.location, row.mass, row.restitution, time=row.time,
                   window=WINDOW, particle_velocity=vm, **extra)
        for col in ALL_OUTPUTS:
            np.testing.assert_allclose(getattr(row, col), getattr(r, col), rtol=1e-12,
                                       atol=0, err_msg=f"{variant} row {row.strike_id} {col}")


# ---------------------------------------------------------------- determinism

@pytest.mark.parametrize("chunk", [1000, 65536])
def test_rows_do_not_depend_on_chunk_size(tmp_path, reference, chunk):
    ref, _ = reference  # chunk size 3000
    pd.testing.assert_frame_equal(run(tmp_path / "run", chunk_size=chunk), ref)


def test_rows_do_not_depend_on_thread_count(tmp_path, reference):
    ref, _ = reference
    default = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        one = run(tmp_path / "run", chunk_size=3000)
    finally:
        numba.set_num_threads(default)
    pd.testing.assert_frame_equal(one, ref)


def test_fewer_strikes_give_the_first_rows(tmp_path, reference):
    ref, _ = reference
    few = run(tmp_path / "run", strikes=5000, chunk_size=2000)
    assert len(few) == 5000
    pd.testing.assert_frame_equal(few, ref.iloc[:5000])


def test_seed_override_equals_scene_seed(tmp_path, reference):
    ref, _ = reference
    other = run(tmp_path / "a", scene_text(seed=99), chunk_size=3000)
    overridden = run(tmp_path / "b", scene_text(seed=11), seed=99, chunk_size=3000)
    pd.testing.assert_frame_equal(other, overridden)
    assert not np.any(other["location"].to_numpy() == ref["location"].to_numpy())


# ---------------------------------------------------------------- refusals

def snapshot(d):
    return {p.name: (p.stat().st_mtime_ns, p.stat().st_size) for p in Path(d).iterdir()}


def test_non_empty_out_refused_without_resume(tmp_path, capsys):
    scene = write_scene(tmp_path / "s.toml", count=2000)
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="^out .* exists and is not empty"):
        run_campaign(load_scene(scene), out)
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    # A finished campaign is also refused without --resume.
    done = tmp_path / "done"
    assert main(["run", str(scene), "--out", str(done), "--quiet"]) == 0
    before = snapshot(done)
    assert main(["run", str(scene), "--out", str(done), "--quiet"]) == 2
    assert snapshot(done) == before


@pytest.mark.parametrize("kw,key", [
    ({"seed": 12}, "seed"),
    ({"strikes": 3000}, "strikes"),
    ({"chunk_size": 500}, "chunk_size"),
    ({"text": scene_text(count=2000, seed=11, window=0.6)}, "scene"),
    ({"text": scene_text(count=2000, seed=11, columns=["impulse"])}, "scene"),
])
def test_resume_of_a_different_campaign_refused(tmp_path, kw, key):
    out = tmp_path / "run"
    run_campaign(parse_scene(scene_text(count=2000)), out, chunk_size=1000)
    before = snapshot(out)
    text = kw.pop("text", scene_text(count=2000))
    with pytest.raises(ValueError) as info:
        run_campaign(parse_scene(text), out, resume=True, **kw)
    assert key in str(info.value)
    assert snapshot(out) == before


@pytest.mark.parametrize("argv_extra,scene_kw", [
    ([], {"extra": 'particle_velocity = "fast"'}),                       # bad scene value
    ([], {"columns": ["impulse", "colour"]}),                            # unknown column
    (["--strikes", "0"], {}),
    (["--chunk-size", "0"], {}),
    (["--seed", "-1"], {}),
])
def test_bad_run_via_cli_exits_2_and_creates_nothing(tmp_path, capsys, argv_extra, scene_kw):
    scene = write_scene(tmp_path / "s.toml", count=2000, **scene_kw)
    out = tmp_path / "run"
    assert main(["run", str(scene), "--out", str(out), "--quiet", *argv_extra]) == 2
    out_s, err = capsys.readouterr()
    assert err.startswith("bladestrike: error:") and "Traceback" not in err and out_s == ""
    assert not out.exists()


def test_missing_scene_file_via_cli(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(tmp_path / "nope.toml"), "--out", str(out)]) == 2
    assert "nope.toml" in capsys.readouterr().err
    assert not out.exists()


def test_unstable_speed_in_omega_distribution_refused_before_writing(tmp_path, capsys):
    # README: a hub radius and speed for which K(omega) is not positive definite is refused,
    # "and nothing written". Flapwise with r = -100 m is unstable above ~0.7 rad/s (the
    # `modes` command refuses omega = 3 for it, test_cli); here the speed is a distribution
    # reaching 3 rad/s. K is affine in omega^2, so checking the top of a bounded support
    # suffices.
    scene = write_scene(tmp_path / "s.toml", count=2000,
                        omega='{ dist = "uniform", low = 0.0, high = 3.0 }',
                        extra='particle_velocity = -10.0')
    text = scene.read_text().replace("hub_radius = 0.5", "hub_radius = -100.0").replace(
        "[model]\n", '[model]\ndirection = "flapwise"\n')
    scene.write_text(text)
    out = tmp_path / "run"
    assert main(["run", str(scene), "--out", str(out), "--quiet"]) == 2
    assert "positive definite" in capsys.readouterr().err
    assert not out.exists()


# ---------------------------------------------------------------- resume

KILL_STRIKES, KILL_CHUNK = 10000, 500
KILL_CHUNKS = KILL_STRIKES // KILL_CHUNK
#: The test hook that holds a run's writer after chunk K (K:SECONDS).
PAUSE = "BLADESTRIKE_TEST_PAUSE_AFTER_CHUNK"


def kill_scene_text():
    return scene_text(columns=["impulse", "max_tip_deflection", "time_of_max"],
                      count=KILL_STRIKES, seed=5, modes=MODES, window=WINDOW)


@pytest.fixture(scope="module")
def kill_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("kill_ref") / "run"
    return run(out, kill_scene_text(), chunk_size=KILL_CHUNK)


def assert_clean_and_equal(out, ref):
    df = read_campaign(out)
    assert len(df) == len(ref)
    assert df["strike_id"].is_unique
    pd.testing.assert_frame_equal(df, ref)
    assert (out / "_SUCCESS").exists()
    names = [p.name for p in out.iterdir()]
    assert not [n for n in names if n.endswith(".part") or n.startswith(".")], names


@pytest.mark.parametrize("kill_after", [2, 12])
def test_resume_after_sigkill(tmp_path, kill_reference, kill_after):
    scene = tmp_path / "s.toml"
    scene.write_text(kill_scene_text())
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "bladestrike", "run", str(scene), "--out", str(out),
           "--chunk-size", str(KILL_CHUNK), "--strikes", str(KILL_STRIKES), "--quiet"]
    # The writer is held for 600 s after chunk kill_after - 1: at most kill_after chunks
    # exist while the run lives, so the kill lands before its last chunk by construction.
    env = {**os.environ, PAUSE: f"{kill_after - 1}:600"}
    killed = False
    with open(tmp_path / "stderr.txt", "w") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, cwd=tmp_path,
                                env=env)
        try:
            # A guard against a hung run only (no chunk in 10 minutes), not a timing claim.
            deadline = time.monotonic() + 600
            while len(list(out.glob("part-*.parquet"))) < kill_after:
                assert proc.poll() is None, f"run ended before the kill: {proc.returncode}"
                assert time.monotonic() < deadline, "no chunks within 600 s: hung"
                time.sleep(0.002)
            os.kill(proc.pid, signal.SIGKILL)
            killed = True
        finally:
            if not killed:
                proc.kill()
            rc = proc.wait(timeout=60)
    assert rc == -signal.SIGKILL, (tmp_path / "stderr.txt").read_text()
    assert not (out / "_SUCCESS").exists()
    kept = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("part-*.parquet")}
    assert len(kept) == kill_after          # the writer was held after chunk kill_after - 1
    info = run_campaign(load_scene(scene), out, resume=True)  # chunk size from the manifest
    assert info["computed"] == KILL_CHUNKS - len(kept)
    for name, ident in kept.items():  # complete chunks are kept, not rewritten
        p = out / name
        assert (p.stat().st_ino, p.stat().st_mtime_ns) == ident
    assert_clean_and_equal(out, kill_reference)


def test_resume_after_damaged_chunks(tmp_path, capsys):
    scene = write_scene(tmp_path / "s.toml", columns=["impulse", "max_tip_deflection"],
                        count=10000)
    ref_out, out = tmp_path / "ref", tmp_path / "run"
    assert main(["run", str(scene), "--out", str(ref_out), "--chunk-size", "2000",
                 "--quiet"]) == 0
    ref = read_campaign(ref_out)
    assert main(["run", str(scene), "--out", str(out), "--chunk-size", "2000", "--quiet"]) == 0
    # What a crash (or a crash and a bad disk) can leave behind:
    (out / "_SUCCESS").unlink()
    (out / ".part-000001.parquet.abc123.part").write_bytes(b"PAR1 half a chunk")  # stale temp
    (out / "part-000001.parquet").write_bytes(os.urandom(3000))                  # garbage
    p2 = out / "part-000002.parquet"
    p2.write_bytes(p2.read_bytes()[: p2.stat().st_size // 2])                    # truncated
    (out / "part-000003.parquet").write_bytes(b"")                               # empty
    (out / "part-000004.parquet").unlink()                                       # missing
    kept = (out / "part-000000.parquet").stat().st_mtime_ns
    assert main(["run", str(scene), "--out", str(out), "--resume", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    assert (out / "part-000000.parquet").stat().st_mtime_ns == kept
    df = read_campaign(out)
    assert df["strike_id"].is_unique and len(df) == 10000
    pd.testing.assert_frame_equal(df, ref)
    assert (out / "_SUCCESS").exists()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


def test_resume_of_a_complete_campaign_computes_nothing(tmp_path, reference):
    ref, ref_out = reference
    out = tmp_path / "run"
    run_campaign(parse_scene(scene_text()), out, chunk_size=3000)
    before = snapshot(out)
    info = run_campaign(parse_scene(scene_text()), out, resume=True)
    assert info["computed"] == 0 and info["chunks"] == 4
    assert {k: v for k, v in snapshot(out).items() if k != "_SUCCESS"} == {
        k: v for k, v in before.items() if k != "_SUCCESS"}
    pd.testing.assert_frame_equal(read_campaign(out), ref)


# ---------------------------------------------------------------- progress display

def _run_on_pty(argv):
    # Run a command with stdout/stderr on a pseudo-terminal; return everything it printed.
    import pty
    import select

    master, slave = pty.openpty()
    proc = subprocess.Popen(argv, stdout=slave, stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    deadline = time.monotonic() + SUBPROCESS_TIMEOUT
    try:
        while True:
            # A read only once the terminal has output: a child that hangs fails the test
            # at the deadline instead of blocking the read for ever.
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([master], [], [], left)[0]:
                proc.kill()
                raise AssertionError(f"{argv} printed nothing for {SUBPROCESS_TIMEOUT} s")
            try:
                data = os.read(master, 4096)
            except OSError:  # EIO once the child has closed the terminal
                break
            if not data:
                break
            chunks.append(data)
    finally:
        os.close(master)
    assert proc.wait(timeout=SUBPROCESS_TIMEOUT) == 0
    return b"".join(chunks).decode()


def test_progress_on_a_terminal_only(tmp_path):
    scene = write_scene(tmp_path / "s.toml", count=30000)
    base = [sys.executable, "-m", "bladestrike", "run", str(scene), "--chunk-size", "2000"]
    shown = _run_on_pty(base + ["--out", str(tmp_path / "a")])
    # Updates are rewritten in place (carriage returns) and end at the total.
    assert "30,000 / 30,000 strikes" in shown and "strikes/s" in shown and "left" in shown
    assert "\r" in shown
    quiet = _run_on_pty(base + ["--out", str(tmp_path / "b"), "--quiet"])
    assert quiet == ""
    piped = subprocess.run(base + ["--out", str(tmp_path / "c")], capture_output=True,
                           text=True, timeout=120)
    assert piped.returncode == 0 and piped.stderr == "" and "/ 30,000 strikes" not in piped.stdout
