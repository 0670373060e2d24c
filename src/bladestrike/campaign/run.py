"""The campaign runner: validate, lay out the directory, compute the missing chunks, write.

``resume=True`` keeps the chunks that exist and computes the missing ones: since a row
depends only on the seed and its index (:mod:`bladestrike.scene.sampling`), a resumed run ends
with exactly the rows of an uninterrupted one. Locally, one writer thread compresses and
writes chunk c while chunk c + 1 is computed; on a Dask cluster each chunk is a task
(:mod:`.distributed`).
"""

import json
import shutil
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from datetime import UTC, datetime

from .._version import __version__
from ..scene.parsing import seed_value, strike_count
from ..scene.sampling import BLOCK
from .mode_count import resolve_modes
from .parquet import (
    MANIFEST,
    SUCCESS,
    arrow_schema,
    chunk_name,
    chunk_rows,
    chunk_table,
    write_chunk,
)
from .rows import draw_rows
from .store import Store

#: Default strikes per chunk file (a multiple of the random block size).
DEFAULT_CHUNK = 8 * BLOCK
#: Manifest keys that record when and by which version a run was made, not what it
#: computes: a resume may differ in them.
PROVENANCE_KEYS = ("version", "started", "finished")


def _progress(total, done, enabled):
    # Strikes done, strikes/s and time left on a terminal; silent otherwise.
    from tqdm import tqdm

    # A terminal may report a size of 0 x 0 (tqdm then hides the bar): fall back to 80 x 24.
    size = shutil.get_terminal_size((80, 24))
    return tqdm(total=total, initial=done, unit=" strikes", file=sys.stderr,
                disable=not (enabled and sys.stderr.isatty()), ncols=size.columns,
                nrows=size.lines,
                bar_format="{n:,} / {total:,} strikes |{bar}| {rate_fmt}, {remaining} left")


def run_campaign(scene, out, strikes=None, seed=None, chunk_size=None, resume=False,
                 progress=False, scheduler=None, worker_threads=1):
    """Run (or resume) a campaign into the Parquet dataset directory ``out``.

    Parameters
    ----------
    scene : Scene
    out : path or URL
        Output directory: a local path or a URL that pyarrow.fs opens (:mod:`.store`).
    strikes, seed : int, optional
        Override the scene's strike count and seed.
    chunk_size : int, optional
        Strikes per chunk file (default :data:`DEFAULT_CHUNK`, or the manifest's on resume).
    resume : bool
        Keep existing chunks of the same campaign and compute the missing ones.
    progress : bool
        Show progress on stderr when it is a terminal.
    scheduler : str, optional
        Run the chunks on a Dask cluster: a scheduler address, or ``local[:N]`` for a
        LocalCluster of N worker processes (:mod:`bladestrike.campaign.distributed`).
    worker_threads : int
        Numba threads per Dask worker (default 1: one worker per core).

    Returns
    -------
    dict
        ``strikes``, ``chunks``, ``computed`` (chunks computed now), ``seconds``, ``modes``
        (the count used) and ``mode_count`` (how ``modes = "auto"`` chose it, else None), and
        with a scheduler ``tasks`` (per chunk: worker pid, seconds, first task of its process).
    """
    strikes = strike_count("strikes", scene.count if strikes is None else strikes)
    seed = seed_value("seed", scene.seed if seed is None else seed)
    if isinstance(worker_threads, bool) or not isinstance(worker_threads, int) \
            or worker_threads < 1:
        raise ValueError(f"worker_threads must be an integer >= 1, got {worker_threads!r}")
    store = Store(out)
    manifest = {"scene_sha256": scene.digest, "seed": seed, "strikes": strikes,
                "columns": list(scene.columns), "version": __version__}
    old = existing_manifest(store, resume)
    if chunk_size is None:
        chunk_size = old["chunk_size"] if old else DEFAULT_CHUNK
    chunk_size = strike_count("chunk_size", chunk_size)
    manifest["chunk_size"] = chunk_size
    check_same_run(out, old, manifest, "the same scene, seed, strikes and chunk size")
    scene = resolve_modes(scene)              # after the refusals that cost nothing
    schema = arrow_schema(scene, seed, strikes)  # validates the speed before anything is written
    if scheduler is None:
        return _run(scene, seed, strikes, chunk_size, schema, store, old, manifest, progress)
    from .distributed import connect

    client, cluster = connect(scheduler)      # refused before anything is written
    try:
        return _run(scene, seed, strikes, chunk_size, schema, store, old, manifest, progress,
                    client, worker_threads)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _run(scene, seed, strikes, chunk_size, schema, store, old, manifest, progress,
         client=None, worker_threads=1):
    # The run proper, once everything has been validated: here, or on a Dask client.
    manifest = begin_run(store, old, manifest)
    chunks = -(-strikes // chunk_size)
    todo = [c for c in range(chunks)
            if store.parquet_rows(chunk_name(c)) != chunk_rows(c, chunk_size, strikes)]
    done = strikes - sum(chunk_rows(c, chunk_size, strikes) for c in todo)
    bar = _progress(strikes, done, progress)
    t0 = time.perf_counter()
    info = {}
    if client is None:
        done = _run_here(scene, seed, strikes, chunk_size, todo, schema, store, bar, done)
    else:
        from .distributed import run_chunks

        tasks = []

        def report(result):
            nonlocal done
            done += result["rows"]
            tasks.append(result)
            bar.update(result["rows"])

        run_chunks(client, scene.text, scene.base, seed, strikes, chunk_size, store.url, todo,
                   worker_threads, report, scene.mode_record)
        info["tasks"] = tasks
    bar.close()
    end_run(store, manifest, bool(todo))
    return {"strikes": strikes, "chunks": chunks, "computed": len(todo),
            "seconds": time.perf_counter() - t0, "modes": scene.model.modes,
            "mode_count": scene.mode_record, **info}


def _run_here(scene, seed, strikes, chunk_size, todo, schema, store, bar, done):
    # One writer thread: chunk c is compressed and written while chunk c + 1 is computed
    # (the kernels and pyarrow both release the GIL). At most one write is pending. One
    # sampling thread draws chunk c + 1's parameters while chunk c is computed (they
    # depend only on the scene, the seed and the rows).
    def drawn(c):
        start = c * chunk_size
        return draw_rows(scene, seed, start, start + chunk_rows(c, chunk_size, strikes))

    with ThreadPoolExecutor(max_workers=1) as writer, \
            ThreadPoolExecutor(max_workers=1) as sampler:
        pending = None
        upcoming = sampler.submit(drawn, todo[0]) if todo else None
        for i, c in enumerate(todo):
            params = upcoming.result()
            if i + 1 < len(todo):
                upcoming = sampler.submit(drawn, todo[i + 1])
            table = chunk_table(scene, seed, strikes, chunk_size, c, schema, params)
            if pending is not None:
                rows = pending.result()
                done += rows
                bar.update(rows)
            pending = writer.submit(write_chunk, store, table, c)
        if pending is not None:
            rows = pending.result()
            done += rows
            bar.update(rows)
    return done


def utc_now():
    """The time now, UTC, as ISO 8601 to the second (``2026-12-16T09:30:00+00:00``)."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def check_same_run(out, old, manifest, needs):
    """Refuse to resume ``out`` when its manifest ``old`` differs from this run's in a key
    other than :data:`PROVENANCE_KEYS`; ``needs`` says what a resume needs, for the message."""
    if not old:
        return
    for key, value in manifest.items():
        if key not in PROVENANCE_KEYS and old.get(key) != value:
            raise ValueError(f"cannot resume {out}: its {key} is {old.get(key)!r}, this run's "
                             f"is {value!r} (resume needs {needs})")


def begin_run(store, old, manifest, name=MANIFEST):
    """Make the directory, write a new run's manifest (with its start time) and remove the
    temporary files an interrupted write left; returns the manifest in force."""
    store.mkdir()
    if not old:
        manifest = {**manifest, "started": utc_now()}
        store.write_text(name, json.dumps(manifest, indent=2) + "\n")
    for part in store.names():
        if part.startswith(".") and part.endswith(".part"):
            store.remove(part)
    return old or manifest


def end_run(store, manifest, computed, name=MANIFEST):
    """Record the time the run finished in its manifest (unless it had finished before and
    nothing was ``computed`` now), then write ``_SUCCESS``."""
    if computed or "finished" not in manifest:
        store.write_text(name, json.dumps({**manifest, "finished": utc_now()}, indent=2)
                         + "\n")
    store.write_text(SUCCESS, "")


def existing_manifest(store, resume, name=MANIFEST, what="campaign"):
    """The manifest ``name`` of the run in ``store`` to resume, or None for a new run;
    refuses a directory that is not empty without ``resume``, or that holds no such run."""
    kind = store.kind()
    if kind == "missing":
        return None
    if kind != "directory":
        raise ValueError(f"out {store} exists and is not a directory")
    names = store.names()
    if not resume:
        if names:
            raise ValueError(f"out {store} exists and is not empty: resume that {what} "
                             f"(resume=True; on the command line --resume), or choose another "
                             f"directory")
        return None
    if name not in names:
        if names:
            raise ValueError(f"cannot resume {store}: it has no {name} (not a {what})")
        return None
    return json.loads(store.read_text(name))
