"""Campaign chunks on a Dask distributed cluster (``bladestrike run --scheduler``).

Each missing chunk is one task. A task parses the scene (once per worker process), draws
the chunk's strikes from their block streams, computes them and writes the chunk under its
final name atomically, exactly as a local run does; it returns only a few numbers. So the
rows are those of a local run whatever the number of workers, a task that is run twice
(its worker died after writing) rewrites the same bytes, and a task whose worker dies
before writing is run again elsewhere by the scheduler. Every worker must reach the output
directory: a shared path or a URL of a file system pyarrow opens (:mod:`.store`).

Threads: a worker runs its tasks one at a time with ``worker_threads`` numba threads
(default 1), so that N single-threaded workers use N cores and do not oversubscribe them.
Compiled kernels load from numba's on-disk cache on a worker's first task and stay loaded
for every later one.
"""

import functools
import json
import os
import time

#: Seconds to wait for a scheduler or a LocalCluster to come up.
CONNECT_TIMEOUT = 60


def parse_scheduler(text):
    """``local`` / ``local:N`` -> ("local", N); anything else -> ("address", text).

    Raises
    ------
    ValueError
        For ``local:N`` with N not a positive integer, or an empty address.
    """
    text = str(text).strip()
    if text == "local":
        return "local", os.cpu_count() or 1
    if text.startswith("local:"):
        count = text[len("local:"):]
        if not count.isdigit() or int(count) < 1:
            raise ValueError(f"scheduler local:N needs N a positive integer (workers), "
                             f"got {text!r}")
        return "local", int(count)
    if not text:
        raise ValueError("scheduler must be local, local:N or a scheduler address "
                         "(e.g. tcp://host:8786)")
    return "address", text


@functools.lru_cache(maxsize=8)
def _scene_and_schema(text, base, seed, strikes, mode_record):
    # Parsed once per worker process and campaign, not once per chunk; base: the directory
    # of the scene's relative file paths (a blade table); mode_record: the JSON of the mode
    # count that the client chose for modes = "auto" (None otherwise).
    from ..scene.parsing import parse_scene
    from .mode_count import resolve_modes
    from .parquet import arrow_schema

    scene = resolve_modes(parse_scene(text, base), mode_record)
    return scene, arrow_schema(scene, seed, strikes)


#: Set on a worker process by its first task.
_FIRST = {"done": False}


def chunk_task(scene_text, base, seed, strikes, chunk_size, index, url, threads,
               mode_record=None):
    """Compute and write one chunk on a worker; returns what it cost.

    ``base`` is the scene's :attr:`~bladestrike.scene.Scene.base` (where a blade table's
    relative path is read from: the workers must see that file too); ``mode_record`` the
    JSON of the client's choice of the mode count (``modes = "auto"``), so that no worker
    runs the pilot again.

    Returns
    -------
    dict
        ``index, rows, seconds, pid, first`` (whether it was the first task of its
        process, which loads the kernels), ``threads`` (numba threads it ran on).
    """
    import numba

    from .parquet import chunk_table, write_chunk
    from .store import Store

    t0 = time.perf_counter()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    scene, schema = _scene_and_schema(scene_text, base, seed, strikes, mode_record)
    table = chunk_table(scene, seed, strikes, chunk_size, index, schema)
    rows = write_chunk(Store(url), table, index)
    first = not _FIRST["done"]
    _FIRST["done"] = True
    return {"index": index, "rows": rows, "seconds": time.perf_counter() - t0,
            "pid": os.getpid(), "first": first, "threads": numba.get_num_threads()}


def connect(scheduler):
    """A Dask Client for ``scheduler`` (and the LocalCluster it started, or None)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("scheduler needs dask.distributed: pip install -e \".[distributed]\"")\
            from None
    kind, arg = parse_scheduler(scheduler)
    if kind == "local":
        cluster = LocalCluster(n_workers=arg, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        return Client(cluster, timeout=CONNECT_TIMEOUT), cluster
    try:
        return Client(arg, timeout=CONNECT_TIMEOUT), None
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"scheduler {arg}: cannot reach the Dask scheduler: {exc}") from None


def run_chunks(client, scene_text, base, seed, strikes, chunk_size, url, todo, threads,
               report, mode_record=None):
    """Run ``chunk_task`` for every chunk index in ``todo`` on the client's cluster.

    ``report`` is called with each task's result as it completes; ``mode_record`` is the
    resolved scene's :attr:`~bladestrike.scene.Scene.mode_record` (a dict, or None).
    """
    from dask.distributed import as_completed

    record = None if mode_record is None else json.dumps(mode_record)
    futures = [client.submit(chunk_task, scene_text, base, seed, strikes, chunk_size, c, url,
                             threads, record, key=f"bladestrike-chunk-{c}-{seed}", pure=False)
               for c in todo]
    for future in as_completed(futures):
        report(future.result())
