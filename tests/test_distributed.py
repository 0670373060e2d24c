"""Campaigns on a Dask LocalCluster: the same rows and files as a local run, whatever the
workers; a worker killed part-way; resume; output to a URL; one numba thread per worker.
"""

import filecmp
import os
import signal
import threading
import time

import pytest

from bladestrike.campaign import read_campaign, run_campaign
from bladestrike.commands.cli import main
from bladestrike.scene.parsing import parse_scene
from limits import WAIT_TIMEOUT

distributed = pytest.importorskip("dask.distributed")

SCENE = """
[model]
modes = 5
[rotor]
omega = 5.0
[window]
duration = {window}
[strikes]
count = {count}
seed = 77
time = {{ dist = "uniform", low = 0.0, high = 10.0 }}
location = {{ dist = "uniform", low = 0.5, high = 5.0 }}
mass = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}
[outputs]
columns = ["impulse", "max_tip_deflection", "time_of_max", "linear_validity_exceeded"]
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as c:
        yield c


def _chunks(d):
    return sorted(n for n in os.listdir(d) if n.startswith("part-"))


def _same_files(a, b):
    assert _chunks(a) == _chunks(b)
    return all(filecmp.cmp(a / n, b / n, shallow=False) for n in _chunks(a))


def test_local_cluster_rows_and_files_equal_a_local_run(tmp_path, cluster):
    scene = parse_scene(SCENE.format(window=0.5, count=20000))
    run_campaign(scene, tmp_path / "here", chunk_size=3000)
    info = run_campaign(scene, tmp_path / "dask", chunk_size=3000,
                        scheduler=cluster.scheduler_address)
    assert _same_files(tmp_path / "here", tmp_path / "dask")     # byte for byte
    assert read_campaign(tmp_path / "dask").equals(read_campaign(tmp_path / "here"))
    tasks = info["tasks"]
    assert sorted(t["index"] for t in tasks) == list(range(7))
    assert all(t["threads"] == 1 for t in tasks)                # no oversubscription
    assert len({t["pid"] for t in tasks}) <= 2
    # Each worker process loads the kernels once: at most one "first" task per process.
    assert sum(t["first"] for t in tasks) <= len({t["pid"] for t in tasks})


PAUSE = "BLADESTRIKE_TEST_PAUSE_AFTER_CHUNK"


def test_killed_worker_still_gives_every_row_once(tmp_path, cluster):
    scene = parse_scene(SCENE.format(window=0.5, count=20000))
    ref = tmp_path / "ref"
    run_campaign(scene, ref, chunk_size=2000)
    out = tmp_path / "dask"
    client = distributed.Client(cluster.scheduler_address)
    pids = client.run(os.getpid)
    victim = sorted(pids)[0]
    killed = {}

    def killer():
        # Kill one worker process (SIGKILL) once 3 of the 10 chunks are written. The worker
        # that writes chunk 2 is held 10 s after it (the test hook of campaign.parquet), so
        # the campaign cannot complete within 10 s of that chunk, however fast the machine:
        # the kill, 10 ms after the third chunk, lands part-way.
        deadline = time.monotonic() + WAIT_TIMEOUT
        while len([n for n in os.listdir(out) if n.startswith("part-")]) < 3 \
                if out.exists() else True:
            if time.monotonic() > deadline:      # the campaign died or hangs: give up
                killed["timed_out"] = True
                return
            time.sleep(0.01)
        killed["chunks_then"] = len(_chunks(out))
        killed["complete_then"] = (out / "_SUCCESS").exists()
        os.kill(pids[victim], signal.SIGKILL)

    client.run(os.environ.__setitem__, PAUSE, "2:10")
    t = threading.Thread(target=killer)
    t.start()
    try:
        run_campaign(scene, out, chunk_size=2000, scheduler=cluster.scheduler_address)
    finally:
        t.join(timeout=WAIT_TIMEOUT)
        client.run(os.environ.pop, PAUSE, None)     # the cluster serves the next tests
        client.close()
    assert not t.is_alive() and "timed_out" not in killed
    assert not killed["complete_then"] and killed["chunks_then"] < 10   # part-way
    assert _same_files(ref, out)
    df = read_campaign(out)
    assert df["strike_id"].is_unique and len(df) == 20000
    assert df.equals(read_campaign(ref))


def test_resume_on_the_cluster_recomputes_only_the_missing_chunks(tmp_path, cluster):
    scene = parse_scene(SCENE.format(window=0.5, count=20000))
    out = tmp_path / "run"
    run_campaign(scene, out, chunk_size=3000)
    ref = read_campaign(out)
    kept = {n: (out / n).stat().st_mtime_ns for n in _chunks(out)}
    for n in ("part-000002.parquet", "part-000005.parquet", "_SUCCESS"):
        (out / n).unlink()
    info = run_campaign(scene, out, resume=True, scheduler=cluster.scheduler_address)
    assert info["computed"] == 2 and sorted(t["index"] for t in info["tasks"]) == [2, 5]
    assert all((out / n).stat().st_mtime_ns == m for n, m in kept.items()
               if n not in ("part-000002.parquet", "part-000005.parquet"))
    assert read_campaign(out).equals(ref) and (out / "_SUCCESS").exists()


def test_output_to_a_file_url(tmp_path, cluster):
    scene = parse_scene(SCENE.format(window=0.5, count=7000))
    run_campaign(scene, tmp_path / "plain", chunk_size=2000)
    url = (tmp_path / "url").as_uri()                          # file:///...
    run_campaign(scene, url, chunk_size=2000, scheduler=cluster.scheduler_address)
    assert _same_files(tmp_path / "plain", tmp_path / "url")
    assert read_campaign(url).equals(read_campaign(tmp_path / "plain"))


def test_cli_local_cluster_and_refusals(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(window=0.5, count=5000))
    assert main(["run", str(scene), "--out", str(tmp_path / "a"), "--quiet",
                 "--scheduler", "local:2", "--chunk-size", "2000"]) == 0
    assert main(["run", str(scene), "--out", str(tmp_path / "b"), "--quiet",
                 "--chunk-size", "2000"]) == 0
    assert _same_files(tmp_path / "a", tmp_path / "b")
    capsys.readouterr()
    assert main(["run", str(scene), "--out", str(tmp_path / "c"), "--scheduler",
                 "local:0"]) == 2
    assert "local:N needs N a positive integer" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
    assert main(["run", str(scene), "--out", str(tmp_path / "d"), "--worker-threads",
                 "0"]) == 2
    assert "--worker-threads must be an integer >= 1" in capsys.readouterr().err


def test_output_to_an_fsspec_url_pyarrow_does_not_know(tmp_path):
    # memory:// is fsspec's, opened through pyarrow's FSSpecHandler (in this process only,
    # so a local run: workers would not share it).
    scene = parse_scene(SCENE.format(window=0.5, count=5000))
    run_campaign(scene, tmp_path / "plain", chunk_size=2000)
    run_campaign(scene, "memory://bladestrike-test/run", chunk_size=2000)
    assert read_campaign("memory://bladestrike-test/run").equals(
        read_campaign(tmp_path / "plain"))
    with pytest.raises(ValueError, match="neither pyarrow nor fsspec can open it"):
        run_campaign(scene, "nosuchscheme://x/y")


def test_unreachable_scheduler_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    from bladestrike.campaign import distributed as dist

    monkeypatch.setattr(dist, "CONNECT_TIMEOUT", 2)
    scene = parse_scene(SCENE.format(window=0.5, count=1000))
    with pytest.raises(ValueError, match=r"scheduler tcp://127.0.0.1:9: cannot reach"):
        run_campaign(scene, tmp_path / "x", scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "x").exists()


def test_flock_campaign_with_strike_table_on_the_cluster(tmp_path, cluster):
    # Sequence rows (re-contact, Poisson flocks) and the per-strike table are the same files
    # on the cluster as here.
    from bladestrike.campaign import read_strikes

    text = SCENE.format(window=0.3, count=1500).replace(
        "[model]\nmodes = 5", "[model]\nmodes = 5\nrecontact = true\ndamping = 0.01").replace(
        "[outputs]", '[flock]\ncount = { dist = "poisson", mean = 2.0 }\n'
        'arrival = { dist = "uniform", low = 0.0, high = 0.1 }\n[outputs]\nstrike_table = true')
    scene = parse_scene(text)
    assert scene.flock is not None and scene.strike_table and scene.model.recontact is not None
    run_campaign(scene, tmp_path / "here", chunk_size=400)
    run_campaign(scene, tmp_path / "dask", chunk_size=400, scheduler=cluster.scheduler_address)
    assert _same_files(tmp_path / "here", tmp_path / "dask")
    strikes = sorted(n for n in os.listdir(tmp_path / "here") if n.startswith("_strikes-"))
    assert len(strikes) == 4
    assert all(filecmp.cmp(tmp_path / "here" / n, tmp_path / "dask" / n, shallow=False)
               for n in strikes)
    assert read_strikes(tmp_path / "dask").equals(read_strikes(tmp_path / "here"))
