"""The campaign driver: scene -> seeded samples -> kernel -> Parquet chunks, resumable.

Output directory layout (a Parquet dataset; pyarrow and pandas ignore ``_`` files):

    _campaign.json          manifest: scene digest, seed, strikes, chunk size, columns
    part-000000.parquet     strikes [0, K)
    part-000001.parquet     strikes [K, 2K) ...
    _SUCCESS                written when every chunk exists

Each chunk is written to a temporary name and renamed when complete, so a chunk file
under its final name is always whole. ``resume=True`` keeps the chunks that exist and
computes the missing ones: since a strike's values depend only on the seed and its index
(:mod:`bladestrike.sampling`), a resumed run ends with exactly the rows of an
uninterrupted one.
"""

import json
import math
import sys
import time
from concurrent.futures import ThreadPoolExecutor
import numpy as np

from . import __version__
from .outputs import COLUMNS, STRIKE_COLUMNS
from .rotating import rotating_solution
from .sampling import BLOCK, draw, draw_flock
from .scene import seed_value, strike_count
from .store import Store
from .strike import sequence_many, strike_many

#: Default strikes per chunk file (a multiple of the random block size).
DEFAULT_CHUNK = 8 * BLOCK
MANIFEST = "_campaign.json"
SUCCESS = "_SUCCESS"
INPUT_COLUMNS = ("strike_id", "time", "location", "mass", "restitution", "omega")


def chunk_name(index):
    return f"part-{index:06d}.parquet"


def _solution(scene, omega):
    return rotating_solution(scene.beam, scene.modes, float(omega), scene.direction)


def _speed_groups(omega):
    # (speed, row selection) per distinct rotor speed.
    if not omega.size:
        return []
    if np.all(omega == omega[0]):
        return [(omega[0], slice(None))]
    speeds, inverse = np.unique(omega, return_inverse=True)
    return [(w, np.flatnonzero(inverse == g)) for g, w in enumerate(speeds)]


def compute_rows(scene, seed, start, stop):
    """Columns (dict of arrays) of rows ``start .. stop - 1``: inputs and requested outputs.

    A row is a strike, or for a sequence scene (:attr:`Scene.sequence`) a realization; a
    scene with ``strike_table`` also gets the key ``"_strikes"``: the per-strike columns
    of :data:`bladestrike.outputs.STRIKE_COLUMNS`.
    """
    p = draw(scene.distributions, seed, start, stop)
    n = stop - start
    cols = {"strike_id": np.arange(start, stop, dtype=np.int64)}
    cols.update({k: p[k] for k in INPUT_COLUMNS[1:]})
    out = {c: np.empty(n, dtype=COLUMNS[c].dtype) for c in scene.columns}
    if scene.sequence:
        _sequence_rows(scene, seed, start, stop, p, cols, out)
        return cols
    for omega, idx in _speed_groups(p["omega"]):
        r = strike_many(_solution(scene, omega), p["location"][idx], p["mass"][idx],
                        p["restitution"][idx], scene.particle_velocity, window=scene.window,
                        peak_rtol=scene.peak_rtol, peaks=scene.peaks,
                        linear_limit=scene.linear_limit, impact=scene.impact,
                        damping=scene.damping)
        _times_to_absolute(r, p["time"][idx])
        for c in scene.columns:
            out[c][idx] = r[c]
    cols.update(out)
    return cols


def _times_to_absolute(r, time):
    r["time_of_max"] = time + r.pop("time_of_max_tip")
    r["time_of_max_root_moment"] = time + r.pop("time_of_max_root")


def _sequence_rows(scene, seed, start, stop, p, cols, out):
    # Realizations: their strikes (one at the realization's time, or a flock), the
    # sequence kernel per rotor speed, and the per-strike table when asked for.
    n = stop - start
    if scene.flock is None:
        starts = np.arange(n + 1, dtype=np.int64)
        strikes = {"arrival": np.zeros(n), "location": p["location"], "mass": p["mass"],
                   "restitution": p["restitution"]}
    else:
        starts, strikes = draw_flock(scene.flock, scene.distributions, seed, start, stop)
    counts = np.diff(starts)
    if scene.flock is not None:
        # A row's location, mass and restitution are its first strike's (NaN without one).
        struck = counts > 0
        for k in ("location", "mass", "restitution"):
            cols[k] = np.full(n, np.nan)
            cols[k][struck] = strikes[k][starts[:-1][struck]]
    owner = np.repeat(np.arange(n), counts)
    per = {k: np.empty(starts[-1]) for k in ("beam_velocity", "impulse", "particle_velocity")}
    per["contacts"] = np.empty(starts[-1], dtype=np.int64)
    for omega, idx in _speed_groups(p["omega"]):
        rows = np.arange(n)[idx]
        sel = np.flatnonzero(np.isin(owner, rows)) if not isinstance(idx, slice) \
            else slice(None)
        sub = np.concatenate([[0], np.cumsum(counts[rows])]).astype(np.int64)
        r = sequence_many(_solution(scene, omega), sub, strikes["arrival"][sel],
                          strikes["location"][sel], strikes["mass"][sel],
                          strikes["restitution"][sel], scene.particle_velocity,
                          window=scene.window, peak_rtol=scene.peak_rtol, peaks=scene.peaks,
                          recontact=scene.recontact, linear_limit=scene.linear_limit,
                          impact=scene.impact, damping=scene.damping)
        _times_to_absolute(r, p["time"][idx])
        for c in scene.columns:
            out[c][idx] = r[c]
        for k, v in r["per_strike"].items():
            per[k][sel] = v
    cols.update(out)
    if scene.strike_table:
        cols["_strikes"] = {
            "strike_id": (owner + start).astype(np.int64),
            "strike": np.arange(starts[-1], dtype=np.int64) - starts[owner],
            "time": p["time"][owner] + strikes["arrival"],
            "location": strikes["location"], "mass": strikes["mass"],
            "restitution": strikes["restitution"], **per}


def _fields(columns, names):
    import pyarrow as pa

    return [pa.field(name, pa.from_numpy_dtype(np.dtype(columns[name].dtype)), nullable=False,
                     metadata={"unit": columns[name].unit,
                               "description": columns[name].description})
            for name in names]


def strike_schema():
    """The Parquet schema of a sequence campaign's per-strike table."""
    import pyarrow as pa

    return pa.schema(_fields(STRIKE_COLUMNS, tuple(STRIKE_COLUMNS)))


def arrow_schema(scene, seed, strikes):
    """The Parquet schema: every column with its dtype, unit and meaning, plus provenance."""
    import pyarrow as pa

    fields = _fields(COLUMNS, INPUT_COLUMNS + scene.columns)
    omega = scene.distributions["omega"]
    modal = {"modes": scene.modes, "direction": scene.direction, **scene.impact.describe(),
             "omega": omega.describe(), "damping": list(scene.damping)}
    if scene.sequence:
        modal["recontact"] = None if scene.recontact is None else {
            "angle": scene.recontact.angle, "max_contacts": scene.recontact.max_contacts}
        modal["flock"] = None if scene.flock is None else scene.flock.describe()
    if omega.is_constant:
        modal["frequencies_hz"] = _solution(scene, omega.p["value"]).frequencies_hz.tolist()
    meta = {"bladestrike.version": __version__, "bladestrike.scene": scene.text,
            "bladestrike.seed": str(seed), "bladestrike.strikes": str(strikes),
            "bladestrike.modal_model": json.dumps(modal)}
    return pa.schema(fields, metadata=meta)


class Progress:
    """Strikes done, strikes/s and time left on a terminal; silent otherwise."""

    def __init__(self, total, enabled, stream=sys.stderr, every=0.5):
        self.total = total
        self.enabled = enabled and stream.isatty()
        self.stream = stream
        self.every = every
        self.start = time.perf_counter()
        self.last = -math.inf
        self.done0 = None

    def update(self, done, final=False):
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.done0 is None:
            self.done0, self.start = done, now
            return
        if not final and now - self.last < self.every:
            return
        self.last = now
        rate = (done - self.done0) / max(now - self.start, 1e-9)
        left = (self.total - done) / rate if rate > 0 else math.inf
        self.stream.write(f"\r{done:>14,} / {self.total:,} strikes  {rate:>12,.0f} strikes/s  "
                          f"{left:>7.0f} s left ")
        if final:
            self.stream.write("\n")
        self.stream.flush()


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
        LocalCluster of N worker processes (:mod:`bladestrike.distributed`).
    worker_threads : int
        Numba threads per Dask worker (default 1: one worker per core).

    Returns
    -------
    dict
        ``strikes``, ``chunks``, ``computed`` (chunks computed now), ``seconds``, and with
        a scheduler ``tasks`` (per chunk: worker pid, seconds, first task of its process).
    """
    strikes = strike_count("--strikes", scene.count if strikes is None else strikes)
    seed = seed_value("--seed", scene.seed if seed is None else seed)
    if isinstance(worker_threads, bool) or not isinstance(worker_threads, int) \
            or worker_threads < 1:
        raise ValueError(f"--worker-threads must be an integer >= 1, got {worker_threads!r}")
    store = Store(out)
    manifest = {"scene_sha256": scene.digest, "seed": seed, "strikes": strikes,
                "columns": list(scene.columns), "version": __version__}
    old = _existing_manifest(store, resume)
    if chunk_size is None:
        chunk_size = old["chunk_size"] if old else DEFAULT_CHUNK
    chunk_size = strike_count("--chunk-size", chunk_size)
    manifest["chunk_size"] = chunk_size
    if old:
        for key, value in manifest.items():
            if key != "version" and old.get(key) != value:
                raise ValueError(f"cannot resume {out}: its {key} is {old.get(key)!r}, this run's "
                                 f"is {value!r} (resume needs the same scene, seed, strikes and "
                                 f"chunk size)")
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
    store.mkdir()
    if not old:
        store.write_text(MANIFEST, json.dumps(manifest, indent=2) + "\n")
    for name in store.names():
        if name.startswith(".") and name.endswith(".part"):
            store.remove(name)
    chunks = -(-strikes // chunk_size)
    todo = [c for c in range(chunks)
            if store.parquet_rows(chunk_name(c)) != _chunk_rows(c, chunk_size, strikes)]
    bar = Progress(strikes, progress)
    done = strikes - sum(_chunk_rows(c, chunk_size, strikes) for c in todo)
    bar.update(done)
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
            bar.update(done)

        run_chunks(client, scene.text, seed, strikes, chunk_size, store.url, todo,
                   worker_threads, report)
        info["tasks"] = tasks
    bar.update(done, final=True)
    store.write_text(SUCCESS, "")
    return {"strikes": strikes, "chunks": chunks, "computed": len(todo),
            "seconds": time.perf_counter() - t0, **info}


def _chunk_rows(index, chunk_size, strikes):
    return min(chunk_size, strikes - index * chunk_size)


def chunk_name_strikes(index):
    """Per-strike table of chunk ``index`` (``_`` keeps it out of the Parquet dataset)."""
    return f"_strikes-{chunk_name(index)}"


def chunk_table(scene, seed, strikes, chunk_size, index, schema):
    """The pyarrow Tables of chunk ``index``: its rows' inputs and requested outputs, and
    the per-strike table (None unless the scene asks for it)."""
    import pyarrow as pa

    start = index * chunk_size
    cols = compute_rows(scene, seed, start, start + _chunk_rows(index, chunk_size, strikes))
    table = pa.Table.from_arrays([_arrow_column(cols[f.name], f.type) for f in schema],
                                 schema=schema)
    if "_strikes" not in cols:
        return table, None
    per = strike_schema().with_metadata(schema.metadata)
    return table, pa.Table.from_arrays([_arrow_column(cols["_strikes"][f.name], f.type)
                                        for f in per], schema=per)


def _run_here(scene, seed, strikes, chunk_size, todo, schema, store, bar, done):
    # One writer thread: chunk c is compressed and written while chunk c + 1 is computed
    # (the kernels and pyarrow both release the GIL). At most one write is pending.
    with ThreadPoolExecutor(max_workers=1) as writer:
        pending = None
        for c in todo:
            table = chunk_table(scene, seed, strikes, chunk_size, c, schema)
            if pending is not None:
                done += pending.result()
                bar.update(done)
            pending = writer.submit(write_chunk, store, table, c)
        if pending is not None:
            done += pending.result()
    return done


def _arrow_column(values, arrow_type):
    # Zero-copy wrap of a numpy column. (pyarrow.array() would import pandas, a third of a
    # second of start-up that a campaign does not need.)
    import pyarrow as pa

    if arrow_type == pa.bool_():
        # Arrow stores booleans as bits, least significant first.
        data = np.packbits(np.asarray(values, dtype=bool), bitorder="little")
        return pa.Array.from_buffers(arrow_type, len(values), [None, pa.py_buffer(data)])
    data = np.ascontiguousarray(values, dtype=arrow_type.to_pandas_dtype())
    return pa.Array.from_buffers(arrow_type, len(data), [None, pa.py_buffer(data)])


def write_chunk(store, tables, index):
    """Write chunk ``index`` (the pair of :func:`chunk_table`) atomically; returns its rows.

    The per-strike table is written first: a chunk whose main file exists is complete.
    """
    # No dictionary encoding: every value of a Monte Carlo column is distinct, so the
    # dictionary attempt only costs time (it made writing 3.5x slower) and space. Snappy
    # writes about 1.6x faster than zstd for 4 % larger files of these random doubles.
    table, per = tables
    options = {"compression": "snappy", "use_dictionary": False}
    if per is not None:
        store.write_table(per, chunk_name_strikes(index), **options)
    store.write_table(table, chunk_name(index), **options)
    return table.num_rows


def _existing_manifest(store, resume):
    kind = store.kind()
    if kind == "missing":
        return None
    if kind != "directory":
        raise ValueError(f"--out {store} exists and is not a directory")
    names = store.names()
    if not resume:
        if names:
            raise ValueError(f"--out {store} exists and is not empty; pass --resume to continue "
                             f"that campaign, or choose another directory")
        return None
    if MANIFEST not in names:
        if names:
            raise ValueError(f"cannot resume {store}: it has no {MANIFEST} (not a campaign)")
        return None
    return json.loads(store.read_text(MANIFEST))


def read_campaign(out):
    """The rows of a campaign directory (path or URL) as a pandas DataFrame, by strike_id."""
    import pyarrow as pa

    store = Store(out)
    names = store.names()
    if MANIFEST not in names:
        raise ValueError(f"{out} is not a campaign directory (no {MANIFEST})")
    files = [n for n in names if n.startswith("part-") and n.endswith(".parquet")]
    if not files:
        raise ValueError(f"{out} holds no chunk files yet")
    df = pa.concat_tables([store.read_table(f) for f in files]).to_pandas()
    return df.sort_values("strike_id", ignore_index=True)


def read_strikes(out):
    """The per-strike table of a sequence campaign (``strike_table = true``), by strike."""
    import pyarrow as pa

    store = Store(out)
    files = [n for n in store.names() if n.startswith("_strikes-part-")]
    if not files:
        raise ValueError(f"{out} holds no per-strike table (the scene needs [outputs] "
                         f"strike_table = true and a sequence campaign)")
    df = pa.concat_tables([store.read_table(f) for f in files]).to_pandas()
    return df.sort_values(["strike_id", "strike"], ignore_index=True)


def is_sequence(out):
    """Whether the campaign's rows are realizations of impact sequences (its modal model
    in the Parquet metadata records re-contact and flock settings)."""
    import pyarrow.parquet as pq

    store = Store(out)
    files = [n for n in store.names() if n.startswith("part-") and n.endswith(".parquet")]
    if not files:
        return False
    with store.fs.open_input_file(store.path(files[0])) as f:
        meta = pq.read_schema(f).metadata or {}
    return "recontact" in json.loads(meta.get(b"bladestrike.modal_model", b"{}"))


def is_complete(out):
    return Store(out).exists(SUCCESS)


__all__ = ["run_campaign", "read_campaign", "read_strikes", "compute_rows", "arrow_schema",
           "chunk_table", "write_chunk", "DEFAULT_CHUNK", "is_complete"]
