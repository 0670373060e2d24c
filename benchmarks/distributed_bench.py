"""Campaign on a Dask LocalCluster against a local run: per-chunk overhead and speed-up.

The benchmark scene (campaigns/bench.toml), 1,000,000 strikes in chunks of 65,536, written
to temporary directories. Prints, all from this one run:

* a local run in this process with 1 numba thread and with all of them;
* LocalCluster with 1 and with 2 single-threaded workers (cluster start-up timed apart);
* the per-chunk overhead of a Dask task (1 worker against the local 1-thread run), the
  first task's extra time on each worker (loading the kernels from numba's cache), and the
  speed-up from 1 to 2 workers.

    python benchmarks/distributed_bench.py [--strikes 1000000]
"""

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numba
from dask.distributed import Client, LocalCluster

from bladestrike.campaign import run_campaign
from bladestrike.scene.parsing import load_scene

SCENE = Path(__file__).resolve().parents[1] / "campaigns" / "bench.toml"


def timed(fn):
    t = time.perf_counter()
    result = fn()
    return time.perf_counter() - t, result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--strikes", type=int, default=1_000_000)
    args = ap.parse_args()
    scene = load_scene(SCENE)
    n = args.strikes
    print(f"{os.cpu_count()} cores; {n:,} strikes of {SCENE.name} in chunks of 65,536; "
          f"{time.strftime('%Y-%m-%d')}")
    with tempfile.TemporaryDirectory() as tmp:
        run_campaign(scene, f"{tmp}/warm", strikes=20000)            # kernels loaded
        threads = numba.get_num_threads()
        numba.set_num_threads(1)
        t_one, _ = timed(lambda: run_campaign(scene, f"{tmp}/one", strikes=n))
        numba.set_num_threads(threads)
        t_all, info = timed(lambda: run_campaign(scene, f"{tmp}/all", strikes=n))
        chunks = info["chunks"]
        rows = [("local, 1 numba thread", t_one), (f"local, {threads} numba threads", t_all)]
        dask = {}
        for workers in (1, 2):
            t_start, (cluster, client) = timed(lambda w=workers: (
                c := LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                  dashboard_address=":0"), Client(c)))
            t_run, res = timed(lambda w=workers, at=cluster.scheduler_address: run_campaign(
                scene, f"{tmp}/dask{w}", strikes=n, scheduler=at))
            client.close()
            cluster.close()
            dask[workers] = (t_run, res["tasks"])
            rows.append((f"LocalCluster, {workers} worker(s) x 1 thread (start-up "
                         f"{t_start:.2f} s apart)", t_run))
        print("\n| run | wall [s] | strikes/s |\n|---|---:|---:|")
        for name, t in rows:
            print(f"| {name} | {t:.2f} | {n / t:,.0f} |")
        t1, tasks1 = dask[1]
        firsts = [t["seconds"] for t in tasks1 if t["first"]]
        others = [t["seconds"] for t in tasks1 if not t["first"]]
        print(f"\nper-chunk overhead of a Dask task (1 worker vs local 1 thread): "
              f"{(t1 - t_one) / chunks * 1e3:.1f} ms per chunk of 65,536 "
              f"({(t1 - t_one) / t_one * 100:.1f} % of the run)")
        print(f"first task on the worker: {firsts[0]:.3f} s; later tasks: median "
              f"{statistics.median(others):.3f} s (kernels load once per worker)")
        print(f"speed-up from 1 to 2 workers: {t1 / dask[2][0]:.2f}x; "
              f"2 workers vs local {threads} threads: {t_all / dask[2][0]:.2f}x")


if __name__ == "__main__":
    main()
