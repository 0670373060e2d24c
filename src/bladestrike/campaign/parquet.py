"""A campaign directory's files: the Parquet schema, chunks written atomically, readers.

Layout (a Parquet dataset; pyarrow and pandas ignore ``_`` files):

    _campaign.json                manifest: scene digest, seed, strikes, chunk size, columns,
                                  version, and the UTC times the run started and finished
    part-000000.parquet           rows [0, K)
    part-000001.parquet           rows [K, 2K) ...
    _strikes-part-000000.parquet  the per-strike table of a sequence campaign (optional)
    _SUCCESS                      written when every chunk exists

Every column's dtype, unit and meaning come from :mod:`bladestrike.outputs`; the scene,
seed, version and modal model are in each file's metadata. A chunk is written under a
temporary name and moved to its final one (:mod:`.store`), the per-strike table first, so a
chunk whose main file exists is whole.
"""

import json
import os
import time

import numpy as np

from .. import validation
from .._version import __version__
from ..outputs import COLUMNS, INPUT_COLUMNS, STRIKE_COLUMNS
from .rows import _solution, compute_rows
from .store import Store

MANIFEST = "_campaign.json"
SUCCESS = "_SUCCESS"


def chunk_name(index):
    """File name of chunk ``index``."""
    return f"part-{index:06d}.parquet"


def chunk_name_strikes(index):
    """Per-strike table of chunk ``index`` (``_`` keeps it out of the Parquet dataset)."""
    return f"_strikes-{chunk_name(index)}"


def chunk_rows(index, chunk_size, strikes):
    return min(chunk_size, strikes - index * chunk_size)


def arrow_fields(columns, names):
    """pyarrow fields of the columns ``names`` of a registry (dtype, unit, description)."""
    import pyarrow as pa

    return [pa.field(name, pa.from_numpy_dtype(np.dtype(columns[name].dtype)), nullable=False,
                     metadata={"unit": columns[name].unit,
                               "description": columns[name].description})
            for name in names]


def strike_schema():
    """The Parquet schema of a sequence campaign's per-strike table."""
    import pyarrow as pa

    return pa.schema(arrow_fields(STRIKE_COLUMNS, tuple(STRIKE_COLUMNS)))


def arrow_schema(scene, seed, strikes):
    """The Parquet schema: every column with its dtype, unit and meaning, plus provenance."""
    import pyarrow as pa

    fields = arrow_fields(COLUMNS, INPUT_COLUMNS + scene.columns)
    omega = scene.distributions["omega"]
    model = scene.model
    modal = {"modes": model.modes, "direction": model.direction, **model.impact.describe(),
             "omega": omega.describe(), "damping": list(model.damping)}
    if scene.sequence:
        modal["recontact"] = None if model.recontact is None else {
            "angle": model.recontact.angle, "max_contacts": model.recontact.max_contacts}
        modal["flock"] = None if scene.flock is None else scene.flock.describe()
    if scene.mode_record is not None:
        modal["mode_count"] = scene.mode_record
    if omega.is_constant:
        modal["frequencies_hz"] = _solution(scene, omega.p["value"]).frequencies_hz.tolist()
    meta = {"bladestrike.version": __version__, "bladestrike.scene": scene.text,
            "bladestrike.seed": str(seed), "bladestrike.strikes": str(strikes),
            "bladestrike.sampler": scene.sampler,
            "bladestrike.exposure": json.dumps(None if scene.exposure is None
                                               else scene.exposure.describe()),
            "bladestrike.modal_model": json.dumps(modal)}
    return pa.schema(fields, metadata=meta)


def chunk_table(scene, seed, strikes, chunk_size, index, schema, drawn=None):
    """The pyarrow Tables of chunk ``index``: its rows' inputs and requested outputs, and
    the per-strike table (None unless the scene asks for it). ``drawn``: the chunk's
    parameters, if already drawn (:func:`bladestrike.campaign.rows.compute_rows`)."""
    import pyarrow as pa

    start = index * chunk_size
    cols = compute_rows(scene, seed, start, start + chunk_rows(index, chunk_size, strikes),
                        drawn)
    table = pa.Table.from_arrays([arrow_column(cols[f.name], f.type) for f in schema],
                                 schema=schema)
    if "_strikes" not in cols:
        return table, None
    per = strike_schema().with_metadata(schema.metadata)
    return table, pa.Table.from_arrays([arrow_column(cols["_strikes"][f.name], f.type)
                                        for f in per], schema=per)


def arrow_column(values, arrow_type):
    """A numpy column as a pyarrow Array of ``arrow_type``, without a copy where it can."""
    # Zero-copy wrap. (pyarrow.array() would import pandas, a third of a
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
    # Column statistics (min, max) only for strike_id (the row or realization), which a
    # reader's filter can use to skip chunks: computing them for every column cost a fifth
    # of the writing (65,536 bench rows: 238 against 185 ns a row, best of 15).
    table, per = tables
    for t, name in ((per, chunk_name_strikes(index)), (table, chunk_name(index))):
        if t is not None:
            store.write_table(t, name, compression="snappy", use_dictionary=False,
                              write_statistics=["strike_id"])
    _test_pause(index)
    return table.num_rows


def _test_pause(index):
    # Test hook, unset in use: BLADESTRIKE_TEST_PAUSE_AFTER_CHUNK = "K[:SECONDS]" holds the
    # writer SECONDS (default 60) after chunk K is written, so that a test can kill a run
    # part-way however fast the machine (tests/test_campaign.py, tests/test_distributed.py).
    spec = os.environ.get("BLADESTRIKE_TEST_PAUSE_AFTER_CHUNK")
    if spec:
        chunk, _, seconds = spec.partition(":")
        if index == int(chunk):
            time.sleep(float(seconds or 60))


def campaign_files(out):
    """The chunk files of a campaign directory, checked from their footers alone.

    Returns
    -------
    (list of str, pyarrow.Schema, dict)
        The chunk files' names in row order, their common schema and the manifest.

    Raises
    ------
    ValueError
        Naming the directory when it is not a campaign or holds no chunk yet, or the file
        that cannot be read, whose schema or scene differs from the first chunk's, whose
        row count is not its chunk's, or that is missing from a complete campaign.
    """
    import pyarrow.parquet as pq

    store = Store(out)
    names = store.names()
    if MANIFEST not in names:
        raise ValueError(f"{out} is not a campaign directory (no {MANIFEST})")
    manifest = json.loads(store.read_text(MANIFEST))
    files = [n for n in names if n.startswith("part-") and n.endswith(".parquet")]
    if not files:
        raise ValueError(f"{out} holds no chunk files yet")
    schema = None
    for name in files:
        try:
            with store.fs.open_input_file(store.path(name)) as f:
                meta = pq.read_metadata(f)
        except (OSError, ValueError) as exc:
            raise ValueError(f"{out}: {name} is not a readable Parquet file ({exc})") from None
        index = int(name[len("part-"):-len(".parquet")])
        expected = chunk_rows(index, manifest["chunk_size"], manifest["strikes"])
        if meta.num_rows != expected:
            raise ValueError(f"{out}: {name} holds {meta.num_rows} rows, its chunk "
                             f"{expected}")
        file_schema = meta.schema.to_arrow_schema()
        if schema is None:
            schema = file_schema
        elif not file_schema.equals(schema, check_metadata=True):
            raise ValueError(f"{out}: {name} is not of the campaign of {files[0]} (another "
                             f"scene, seed or column set)")
    if store.exists(SUCCESS):
        chunks = -(-manifest["strikes"] // manifest["chunk_size"])
        missing = sorted(set(map(chunk_name, range(chunks))) - set(files))
        if missing:
            raise ValueError(f"{out}: {missing[0]} is missing from the complete campaign")
    return files, schema, manifest


def read_campaign(out, columns=None, filter=None, engine="pandas"):
    """The rows of a campaign directory (path or URL).

    Parameters
    ----------
    out : str or path
        The campaign directory.
    columns : sequence of str, optional
        The columns to read (default: all).
    filter : list of tuple, optional
        Rows to keep, as ``[(column, op, value), ...]`` (all must hold; ``op`` one of
        ``==, !=, <, <=, >, >=, in, not in``), the form of
        :func:`pyarrow.parquet.filters_to_expression`.
    engine : {"pandas", "arrow", "dask"}
        ``"pandas"``: a DataFrame in memory, by strike_id (for campaigns that fit);
        ``"arrow"``: a lazy :class:`pyarrow.dataset.Scanner` over the chunk files (nothing
        is read until it is iterated: ``to_batches()``, ``count_rows()``, ``to_table()``);
        ``"dask"``: a lazy :mod:`dask.dataframe` with one partition per chunk file.

    Raises
    ------
    ValueError
        For a directory that is not a campaign or whose chunks disagree
        (:func:`campaign_files`), an unknown column or engine.
    """
    import pyarrow.parquet as pq

    validation.choice("engine", engine, ("pandas", "arrow", "dask"))
    files, schema, _ = campaign_files(out)
    if columns is not None:
        for c in columns:
            validation.choice("columns", c, schema.names)
        columns = list(columns)
    expression = None if not filter else pq.filters_to_expression(filter)
    store = Store(out)
    paths = [store.path(f) for f in files]
    if engine == "dask":
        import dask.dataframe as dd

        return dd.read_parquet(paths if "://" not in store.url else
                               [f"{store.url.rstrip('/')}/{f}" for f in files],
                               columns=columns, filters=filter or None)
    import pyarrow.dataset as ds

    scanner = ds.dataset(paths, schema=schema, format="parquet",
                         filesystem=store.fs).scanner(columns=columns, filter=expression)
    if engine == "arrow":
        return scanner
    df = scanner.to_table().to_pandas()
    return df.sort_values("strike_id", ignore_index=True) if "strike_id" in df else df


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


def _metadata(out):
    # The Parquet metadata of the campaign's first chunk ({} before any is written).
    import pyarrow.parquet as pq

    store = Store(out)
    files = [n for n in store.names() if n.startswith("part-") and n.endswith(".parquet")]
    if not files:
        return {}
    with store.fs.open_input_file(store.path(files[0])) as f:
        return pq.read_schema(f).metadata or {}


def campaign_provenance(out):
    """Where a campaign's rows come from: its manifest and its files' metadata.

    Returns
    -------
    dict
        ``manifest`` (the ``_campaign.json`` dict: scene digest, seed, strikes, chunk
        size, columns, version, and ``started`` / ``finished`` UTC times where recorded)
        and ``metadata`` (the Parquet metadata of its first chunk without the
        ``bladestrike.`` prefix: version, scene, seed, strikes, sampler, exposure,
        modal_model; empty before a chunk is written).
    """
    store = Store(out)
    if MANIFEST not in store.names():
        raise ValueError(f"{out} is not a campaign directory (no {MANIFEST})")
    meta = {k.decode().removeprefix("bladestrike."): v.decode()
            for k, v in _metadata(out).items() if k.startswith(b"bladestrike.")}
    return {"manifest": json.loads(store.read_text(MANIFEST)), "metadata": meta}


def campaign_mode_count(out):
    """How a campaign's mode count was chosen with ``modes = "auto"`` (the record of
    :func:`bladestrike.strikes.mode_count.converged_modes`), or None for a given count."""
    return json.loads(_metadata(out).get(b"bladestrike.modal_model", b"{}")).get("mode_count")


def is_sequence(out):
    """Whether the campaign's rows are realizations of impact sequences (its modal model
    in the Parquet metadata records re-contact and flock settings)."""
    return "recontact" in json.loads(_metadata(out).get(b"bladestrike.modal_model", b"{}"))


def campaign_exposure(out):
    """The campaign's :class:`bladestrike.scene.exposure.Exposure`, or None without one."""
    from ..scene.exposure import Exposure

    given = json.loads(_metadata(out).get(b"bladestrike.exposure", b"null"))
    return None if given is None else Exposure(**given)


def campaign_sampler(out):
    """The sampler that placed the campaign's random inputs (``"random"`` for campaigns
    written before samplers were recorded)."""
    return _metadata(out).get(b"bladestrike.sampler", b"random").decode()


def is_complete(out):
    return Store(out).exists(SUCCESS)
