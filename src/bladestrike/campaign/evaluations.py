"""The strikes a probability run evaluates, as Parquet chunks; resume by replay.

Layout of a ``bladestrike probability ... --out DIR`` directory (a Parquet dataset, as a
campaign's; pyarrow and pandas ignore ``_`` files):

    _probability.json     manifest: scene digest, event, method, seed, target cov, most
                          strikes, level size, chunk size, columns, version, UTC times
    part-000000.parquet   the first evaluated strikes, in evaluation order
    part-000001.parquet   ...
    _result.json          the probability JSON (as ``--json`` prints it), once the run ended
    _SUCCESS              written last

A row is one evaluated strike, its columns :data:`bladestrike.outputs.PROBABILITY_COLUMNS`
and the event's output columns (one per condition of a union). A chunk holds whole batches
of the method (the points of one call of the model), at least ``chunk_size`` rows but the
last; it is written
atomically by :func:`bladestrike.campaign.parquet.write_chunk`, so a chunk under its
final name is whole, and chunks are written in order.

Resume. The methods are deterministic given the seed, and what they carry from one batch
to the next (the random generator's state, the chains' points and outputs, the levels, the
cross-entropy density, the running sums) is a function of the seed and the outputs of the
batches before. A resumed run therefore starts the method again from the seed, and each
batch whose rows are stored is read back instead of computed (its points checked equal
to the stored ones, bit for bit) until the stored chunks are used up; from there it
computes and writes as an uninterrupted run does. The rows, the chunks and the JSON are
those of an uninterrupted run, and a resume repeats only the method's own arithmetic
(numpy, small beside the strikes).
"""

import json

import numpy as np

from .._version import __version__
from ..outputs import COLUMNS, PROBABILITY_COLUMNS
from .parquet import arrow_column, arrow_fields, chunk_name, write_chunk
from .run import DEFAULT_CHUNK, begin_run, check_same_run, end_run, existing_manifest
from .store import Store

MANIFEST = "_probability.json"
RESULT = "_result.json"


def _schema(scene, names, columns, identity):
    import pyarrow as pa

    fixed = [c for c in PROBABILITY_COLUMNS
             if not c.startswith("z_") or c[2:] in names]
    meta = {"bladestrike.version": __version__, "bladestrike.scene": scene.text,
            **{f"bladestrike.{k}": str(v) for k, v in identity.items()}}
    return pa.schema(arrow_fields(PROBABILITY_COLUMNS, fixed)
                     + arrow_fields(COLUMNS, columns), metadata=meta)


class Evaluations:
    """The evaluated strikes of one probability run in a directory: written, or replayed.

    Parameters
    ----------
    out : path or URL
        The run's directory (:class:`bladestrike.campaign.store.Store`).
    scene : Scene
    names : sequence of str
        The scene's random inputs, in the order of the points' coordinates.
    columns : tuple of str
        The event's output columns.
    identity : dict
        What the run computes: ``event``, ``method``, ``seed``, ``target_cov``,
        ``max_strikes``, ``level_size``, ``pilot_runs`` (a resume needs them all equal).
    resume : bool
        Continue the run in ``out`` (else ``out`` must be missing or empty).
    chunk_size : int, optional
        Least rows per chunk (default :data:`bladestrike.campaign.DEFAULT_CHUNK`, or the
        run's on resume), in [1, 10^12].
    """

    def __init__(self, out, scene, names, columns, identity, resume=False, chunk_size=None):
        from ..scene.parsing import strike_count

        self.store = Store(out)
        self.names, self.columns = tuple(names), tuple(columns)
        manifest = {"scene_sha256": scene.digest, **identity}
        old = existing_manifest(self.store, resume, MANIFEST, "probability run")
        if chunk_size is None:
            chunk_size = old["chunk_size"] if old else DEFAULT_CHUNK
        self.chunk_size = strike_count("chunk_size", chunk_size)
        self.schema = _schema(scene, self.names, self.columns, identity)
        manifest.update(chunk_size=self.chunk_size, columns=self.schema.names,
                        version=__version__)
        check_same_run(out, old, manifest, "the same scene, event, method, seed, target cov, "
                       "most strikes, level size, pilot runs and chunk size")
        self.manifest = begin_run(self.store, old, manifest, MANIFEST)
        # Stored chunks: the whole ones from part-000000 on, up to the first missing one.
        self._stored = 0
        while self.store.parquet_rows(chunk_name(self._stored)) is not None:
            self._stored += 1
        self._chunk = 0          # next chunk to read back, then to write
        self._replay = None      # the chunk being read back: (columns, next row)
        self._buffer = []
        self._buffered = 0
        self.rows = 0

    def __call__(self, z, inputs, level, run, compute):
        """The event columns' values, {column: array (N,)}, at the points ``z`` (N, d) with
        physical ``inputs`` (one array (N,) per parameter): read back while stored rows
        remain, else ``compute()`` (that dict) and kept for the next chunk. ``level`` and
        ``run`` label the rows."""
        n = z.shape[0]
        cols = {"strike_id": np.arange(self.rows, self.rows + n, dtype=np.int64),
                "run": np.full(n, run, dtype=np.int64),
                "level": np.full(n, level, dtype=np.int64), **inputs,
                **{f"z_{name}": z[:, i] for i, name in enumerate(self.names)}}
        self.rows += n
        if self._chunk < self._stored:
            return self._read_back(cols, n)
        cols.update(compute())
        self._buffer.append(cols)
        self._buffered += n
        if self._buffered >= self.chunk_size:
            self._flush()
        return {c: cols[c] for c in self.columns}

    def _read_back(self, cols, n):
        if self._replay is None:
            table = self.store.read_table(chunk_name(self._chunk))
            self._replay = ({f: table[f].to_numpy() for f in table.column_names}, 0)
        stored, start = self._replay
        stop = start + n
        if stop > stored["strike_id"].size or any(
                not np.array_equal(stored[k][start:stop], v) for k, v in cols.items()):
            raise ValueError(f"cannot resume {self.store}: its chunk {chunk_name(self._chunk)} "
                             f"does not hold this run's strikes (written by another version?); "
                             f"choose another directory")
        self._replay = (stored, stop)
        if stop == stored["strike_id"].size:
            self._chunk += 1
            self._replay = None
        return {c: stored[c][start:stop] for c in self.columns}

    def _flush(self):
        import pyarrow as pa

        if not self._buffer:
            return
        cols = {k: np.concatenate([b[k] for b in self._buffer]) for k in self._buffer[0]}
        table = pa.Table.from_arrays([arrow_column(cols[f.name], f.type) for f in self.schema],
                                     schema=self.schema)
        write_chunk(self.store, (table, None), self._chunk)
        self._chunk += 1
        self._buffer, self._buffered = [], 0

    def finish(self, result):
        """Write the last chunk, the result JSON, the manifest's end time and ``_SUCCESS``."""
        if self._chunk < self._stored:
            raise ValueError(f"cannot resume {self.store}: it holds more strikes than this run "
                             f"evaluates; choose another directory")
        computed = self._chunk > self._stored or bool(self._buffer)
        self._flush()
        if computed or RESULT not in self.store.names():
            self.store.write_text(RESULT, json.dumps(result, indent=2) + "\n")
        end_run(self.store, self.manifest, computed, MANIFEST)


def read_probability(out):
    """The strikes a probability run evaluated, and its result.

    Parameters
    ----------
    out : path or URL
        A directory written by ``bladestrike probability ... --out`` (or
        :func:`bladestrike.risk.probability.scene_probability` with ``out``).

    Returns
    -------
    rows : pandas.DataFrame
        One row per evaluated strike, by ``strike_id`` (evaluation order): the columns of
        :data:`bladestrike.outputs.PROBABILITY_COLUMNS` (``z_NAME`` for the random inputs)
        and the event's output columns.
    result : dict or None
        The probability JSON, or None while the run is unfinished.
    """
    import pyarrow as pa

    store = Store(out)
    names = store.names()
    if MANIFEST not in names:
        raise ValueError(f"out {out} is not a probability run's directory (no {MANIFEST})")
    files = [n for n in names if n.startswith("part-") and n.endswith(".parquet")]
    if files:
        rows = pa.concat_tables([store.read_table(f) for f in files]).to_pandas()
        rows = rows.sort_values("strike_id", ignore_index=True)
    else:
        import pandas as pd

        rows = pd.DataFrame({f: [] for f in json.loads(store.read_text(MANIFEST))["columns"]})
    result = json.loads(store.read_text(RESULT)) if RESULT in names else None
    return rows, result
