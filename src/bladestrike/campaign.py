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
from pathlib import Path

import numpy as np

from . import __version__
from .atomic import atomic_path
from .outputs import COLUMNS
from .rotating import rotating_solution
from .sampling import BLOCK, draw
from .scene import seed_value, strike_count
from .strike import strike_many

#: Default strikes per chunk file (a multiple of the random block size).
DEFAULT_CHUNK = 8 * BLOCK
MANIFEST = "_campaign.json"
SUCCESS = "_SUCCESS"
INPUT_COLUMNS = ("strike_id", "time", "location", "mass", "restitution", "omega")


def chunk_name(index):
    return f"part-{index:06d}.parquet"


def _solution(scene, omega):
    return rotating_solution(scene.beam, scene.modes, float(omega), scene.direction)


def compute_rows(scene, seed, start, stop):
    """Columns (dict of arrays) of strikes ``start .. stop - 1``: inputs and requested outputs."""
    p = draw(scene.distributions, seed, start, stop)
    n = stop - start
    cols = {"strike_id": np.arange(start, stop, dtype=np.int64)}
    cols.update({k: p[k] for k in INPUT_COLUMNS[1:]})
    out = {c: np.empty(n, dtype=COLUMNS[c].dtype) for c in scene.columns}
    if scene.distributions["omega"].is_constant:
        groups = [(p["omega"][0], slice(None))] if n else []
    else:
        speeds, inverse = np.unique(p["omega"], return_inverse=True)
        groups = [(w, np.flatnonzero(inverse == g)) for g, w in enumerate(speeds)]
    for omega, idx in groups:
        r = strike_many(_solution(scene, omega), p["location"][idx], p["mass"][idx],
                        p["restitution"][idx], scene.particle_velocity, window=scene.window,
                        peak_rtol=scene.peak_rtol, peaks=scene.peaks,
                        linear_limit=scene.linear_limit, impact=scene.impact)
        r["time_of_max"] = p["time"][idx] + r.pop("time_of_max_tip")
        r["time_of_max_root_moment"] = p["time"][idx] + r.pop("time_of_max_root")
        for c in scene.columns:
            out[c][idx] = r[c]
    cols.update(out)
    return cols


def arrow_schema(scene, seed, strikes):
    """The Parquet schema: every column with its dtype, unit and meaning, plus provenance."""
    import pyarrow as pa

    fields = []
    for name in INPUT_COLUMNS + scene.columns:
        col = COLUMNS[name]
        fields.append(pa.field(name, pa.from_numpy_dtype(np.dtype(col.dtype)), nullable=False,
                               metadata={"unit": col.unit, "description": col.description}))
    omega = scene.distributions["omega"]
    modal = {"modes": scene.modes, "direction": scene.direction, **scene.impact.describe(),
             "omega": omega.describe()}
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
                 progress=False):
    """Run (or resume) a campaign into the Parquet dataset directory ``out``.

    Parameters
    ----------
    scene : Scene
    out : path
        Output directory.
    strikes, seed : int, optional
        Override the scene's strike count and seed.
    chunk_size : int, optional
        Strikes per chunk file (default :data:`DEFAULT_CHUNK`, or the manifest's on resume).
    resume : bool
        Keep existing chunks of the same campaign and compute the missing ones.
    progress : bool
        Show progress on stderr when it is a terminal.

    Returns
    -------
    dict
        ``strikes``, ``chunks``, ``computed`` (chunks computed now), ``seconds``.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    strikes = strike_count("--strikes", scene.count if strikes is None else strikes)
    seed = seed_value("--seed", scene.seed if seed is None else seed)
    out = Path(out)
    manifest = {"scene_sha256": scene.digest, "seed": seed, "strikes": strikes,
                "columns": list(scene.columns), "version": __version__}
    old = _existing_manifest(out, resume)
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
    out.mkdir(parents=True, exist_ok=True)
    if not old:
        with atomic_path(out / MANIFEST) as tmp:
            tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    for stale in out.glob(".part-*"):
        stale.unlink()
    chunks = -(-strikes // chunk_size)
    todo = [c for c in range(chunks) if not _complete(out / chunk_name(c), c, chunk_size,
                                                      strikes, pq)]
    bar = Progress(strikes, progress)
    done = strikes - sum(min(chunk_size, strikes - c * chunk_size) for c in todo)
    bar.update(done)
    t0 = time.perf_counter()
    # One writer thread: chunk c is compressed and written while chunk c + 1 is computed
    # (the kernels and pyarrow both release the GIL). At most one write is pending.
    with ThreadPoolExecutor(max_workers=1) as writer:
        pending = None
        for c in todo:
            start, stop = c * chunk_size, min(strikes, (c + 1) * chunk_size)
            cols = compute_rows(scene, seed, start, stop)
            table = pa.Table.from_arrays([_arrow_column(cols[f.name], f.type) for f in schema],
                                         schema=schema)
            if pending is not None:
                done += pending.result()
                bar.update(done)
            pending = writer.submit(_write_chunk, table, out / chunk_name(c), stop - start)
        if pending is not None:
            done += pending.result()
    bar.update(done, final=True)
    (out / SUCCESS).touch()
    return {"strikes": strikes, "chunks": chunks, "computed": len(todo),
            "seconds": time.perf_counter() - t0}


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


def _write_chunk(table, path, rows):
    import pyarrow.parquet as pq

    # No dictionary encoding: every value of a Monte Carlo column is distinct, so the
    # dictionary attempt only costs time (it made writing 3.5x slower) and space. Snappy
    # writes about 1.6x faster than zstd for 4 % larger files of these random doubles.
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="snappy", use_dictionary=False)
    return rows


def _existing_manifest(out, resume):
    if not out.exists():
        return None
    if not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a directory")
    path = out / MANIFEST
    if not resume:
        if any(out.iterdir()):
            raise ValueError(f"--out {out} exists and is not empty; pass --resume to continue "
                             f"that campaign, or choose another directory")
        return None
    if not path.exists():
        if any(out.iterdir()):
            raise ValueError(f"cannot resume {out}: it has no {MANIFEST} (not a campaign)")
        return None
    return json.loads(path.read_text())


def _complete(path, index, chunk_size, strikes, pq):
    if not path.exists():
        return False
    expected = min(chunk_size, strikes - index * chunk_size)
    try:
        return pq.read_metadata(path).num_rows == expected
    except (OSError, ValueError):
        return False


def read_campaign(out):
    """The rows of a campaign directory as a pandas DataFrame, sorted by strike_id."""
    import pandas as pd

    out = Path(out)
    if not (out / MANIFEST).exists():
        raise ValueError(f"{out} is not a campaign directory (no {MANIFEST})")
    files = sorted(out.glob("part-*.parquet"))
    if not files:
        raise ValueError(f"{out} holds no chunk files yet")
    df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    return df.sort_values("strike_id", ignore_index=True)


def is_complete(out):
    return (Path(out) / SUCCESS).exists()


__all__ = ["run_campaign", "read_campaign", "compute_rows", "arrow_schema", "DEFAULT_CHUNK",
           "is_complete"]
