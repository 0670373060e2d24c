"""Where a strike's time goes, end to end, for the standard benchmark scene (campaigns/bench.toml).

Every stage is run on its own, over the same strikes, on one thread, and timed in turns
(each round runs every stage once, so that a change of the machine's load reaches all of
them alike; median of ``--repeats`` rounds); the table gives microseconds per strike and
each stage's share of their sum:

* sampling: :func:`bladestrike.scene.sampling.draw` of the strike parameters;
* setup, impact: the kernels :func:`bladestrike.kernels.batch.setup_strikes` and
  :func:`bladestrike.kernels.restitution.restitution_strikes`;
* finish without peaks: :func:`bladestrike.kernels.batch.finish_strikes` asked for no
  maximum (the vibration energy and the free response's initial conditions);
* the tip maximum: ``finish_strikes`` asked for the tip maximum with the location table
  (:mod:`bladestrike.strikes.location_table`, filled before the timing: a campaign fills it once,
  in its first chunk; its fill time is printed apart), less the row before; the strikes
  whose bound the table cannot certify take the full search inside it (their share is
  printed);
* the full certified peak search, for comparison (batches below the table's size, and
  the table's fallbacks): ``finish_strikes`` asked for the tip maximum without the table,
  less the same without peaks. Its stages can only be timed by replay: :func:`_replay`
  runs the kernel's own helpers (:mod:`bladestrike.kernels.peak`) over the same strikes up
  to a stage, starting every strike from its final maximum (the least work the search can
  do), and each stage is the difference of two replays: the low-mode screen (radii, the
  choice of the coarse level, the coarse samples of the slow modes), the fine screen
  (samples of every mode where the coarse bound can beat the maximum, Bernstein and
  Hermite bounds), the Newton polish of the stored candidates, and the kernel's
  ``_resolve`` in place of Newton alone (its call, Taylor ball and refinement). The rest
  of the kernel's ``_peak_search`` called on its own over the strikes (its bookkeeping,
  the work done before its running best reaches the maximum, the last polish) is the row
  "search, other", and ``finish_strikes``' search less that, the per-strike set-up of
  ``window_peak`` (the free response extended back to the impact, its amplitudes);
* the Python layer of :func:`bladestrike.strike_many` (validation, allocation, threads):
  its wall time on one thread, asked for no maximum, less the kernels it runs;
* Parquet: building the chunk's Arrow table from the columns (encoding) and writing it
  with the campaign's options (snappy, no dictionary).

Then: the replay's counters (which coarse level, points sampled, candidates); the
in-process campaign (:func:`bladestrike.campaign.run_campaign`, one numba thread) against
the sum; whether the campaign's writer thread hides the writing (2 threads, default-size
chunks); and the Parquet codecs (none, snappy, lz4, zstd at levels 1, 3, 9; statistics of
strike_id only, as the campaign writes, and snappy with those of every column) on one
chunk: write time, file size, both as ratios to snappy (the campaign's codec), and whether
the rows read back identical.

    python benchmarks/profile_bench.py [--strikes 32768] [--repeats 7] [--codec-repeats 5]
        [--overlap-chunks 4] [--repeats-overlap 3]
"""

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from bladestrike import rotating_solution, strike_many
from bladestrike.campaign import run_campaign
from bladestrike.campaign.parquet import arrow_column, arrow_schema, chunk_table, write_chunk
from bladestrike.campaign.rows import compute_rows
from bladestrike.campaign.run import DEFAULT_CHUNK
from bladestrike.campaign.store import Store
from bladestrike.commands.bench import machine
from bladestrike.kernels import layouts, peak
from bladestrike.kernels.batch import finish_strikes, setup_strikes
from bladestrike.kernels.location_table import table_peak
from bladestrike.kernels.peak import workspace
from bladestrike.kernels.restitution import restitution_strikes
from bladestrike.model.modes import mode_table
from bladestrike.scene.parsing import load_scene
from bladestrike.scene.sampling import draw
from bladestrike.strikes import location_table
from bladestrike.strikes.free_response import model_array as _model
from bladestrike.strikes.free_response import output_coefficients, solution_spectrum
from bladestrike.strikes.threads import on_threads

SCENE = Path(__file__).resolve().parents[1] / "campaigns" / "bench.toml"


@numba.njit(cache=False)
def _certified(spec, b, xi, duration, rtol, beta, peaks, floats):
    # Whether the location table certifies each strike's maximum
    # (kernels.location_table.table_peak).
    out = np.empty(b.shape[0], dtype=np.bool_)
    for i in range(b.shape[0]):
        out[i] = table_peak(spec, b[i], xi[i], duration, rtol, beta, peaks, floats)[0]
    return out


def round_robin(stages, repeats):
    """Median wall time [s] of each of ``stages`` (name -> function), timed in turns: each
    round calls every stage once, so that a change of the machine's load during the run
    reaches every stage alike. One untimed round first."""
    for fn in stages.values():
        fn()
    times = {name: [] for name in stages}
    for _ in range(repeats):
        for name, fn in stages.items():
            t = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t)
    return {name: statistics.median(v) for name, v in times.items()}


#: Replay stages (the ``stop`` argument of :func:`_replay`): each does the work of the ones
#: before it and its own.
COARSE, FINE, NEWTON, RESOLVE = 1, 2, 3, 4
#: Counters of the replay (``stats`` columns), per strike.
_LEVEL, _COARSE_POINTS, _FINE_POINTS, _CANDIDATES, _OPEN = range(5)


@numba.njit(cache=False)
def _newton(spec, h, duration, t0, u, floats, rot):
    # The Newton part of the kernel's _resolve for a candidate at t0 whose interpolant's
    # maximum is at u of the interval, its left end's amplitudes in the node rows: the
    # start rounded to 1 / 2^START_BITS and reached by table rotations, then _polish.
    n = spec.shape[1]
    bits = peak.START_BITS
    q = min((1 << bits) - 1, int(u * (1 << bits) + 0.5))
    for k in range(n):
        floats[peak._WORK_A, k] = floats[peak._NODE_A, k]
        floats[peak._WORK_B, k] = floats[peak._NODE_B, k]
        for i in range(1, bits + 1):
            if q & (1 << (bits - i)):
                floats[peak._WORK_A, k], floats[peak._WORK_B, k] = peak._rotate(
                    floats[peak._WORK_A, k], floats[peak._WORK_B, k], rot[i - 1, 0, k],
                    rot[i - 1, 1, k])
    return peak._polish(spec, floats, q * h / (1 << bits), max(-h, -t0),
                        min(2.0 * h, duration - t0), spec[0, n - 1])


@numba.njit(cache=False)
def _settle(spec, rtol, noise, hermite, sums, best, ncand, j0, h, duration, tables, work,
            stop, stats, i):
    # The stored candidates of a segment, against the final maximum ``best``: Newton only
    # (stop == NEWTON; the Taylor-ball test counts those left open) or the kernel's own
    # _resolve (Newton, ball, refinement).
    _, _, nodes, _, rot = tables
    floats, stack, _, candidates = work
    if stop >= RESOLVE:
        peak._resolve(spec, rtol, noise, hermite, sums, best, 0.0, True, ncand, j0, h,
                      duration, nodes, rot, floats, stack, candidates)
        return
    e0 = 0.5 * noise
    e1 = e0 * sums[1] / sums[0]
    e2 = e0 * sums[2] / sums[0]
    bar = best * (1.0 + rtol) + noise
    for c in range(ncand):
        if candidates[c, 1] <= bar:
            continue
        j = int(candidates[c, 0])
        t0 = (j0 + j) * h
        if not 0.0 < candidates[c, 2] < 1.0:
            stats[i, _OPEN] += 1
            continue
        peak._node_amplitudes(spec, nodes, j, floats, peak._NODE_A)
        y, yp, ypp, t, _ = _newton(spec, h, duration, t0, candidates[c, 2], floats, rot)
        r = max(abs(t), abs(h - t))
        c2 = abs(ypp) - e2
        if not (y * ypp < 0.0 and c2 > 0.0 and sums[3] * r <= 3.0 * c2
                and (abs(ypp) + e2) * r * r <= 2.0 * abs(y)
                and abs(y) + e0 + (abs(yp) + e1) * r <= bar):
            stats[i, _OPEN] += 1


@numba.njit(cache=False)
def _replay(a, b, spec, duration, rtol, final, tables, work, stop, stats):
    # The kernel's _peak_search for every strike, replayed with its own helpers from the
    # strike's final maximum ``final`` (the least work the search can do), up to the
    # stage ``stop``: COARSE the low-mode screen (radii, level choice, segment amplitudes,
    # the coarse samples of the s slow modes); FINE also the fine samples of every mode
    # (the two coarse intervals at the best low-part sample, then the runs whose coarse
    # bound beats the final maximum, or the whole segment without a coarse level) and
    # their Bernstein and Hermite screen; NEWTON also Newton from each stored candidate;
    # RESOLVE the kernel's _resolve (Newton, Taylor ball, refinement) instead.
    head, grid, _, levels, _ = tables
    floats, _, samples, candidates = work
    n = spec.shape[1]
    h = head[1, 0]
    intervals = int(head[1, 1])
    g = int(head[1, 2])
    for i in range(a.shape[0]):
        ai = a[i]
        bi = b[i]
        sums = peak._radii(ai, bi, spec, floats)
        noise = peak.ROUNDOFF_FACTOR * n * peak._EPS * sums[0]
        hermite, _ = peak._allowance(spec, floats, n, h)
        lvl, stride, low, coarse_row, allowance = peak._choose_level(
            spec, floats, h, levels, int(head[1, 3]))
        stats[i, _LEVEL] = lvl
        best = final[i]
        thr = best * (1.0 + rtol) + noise - hermite
        bar = peak._below(best * (1.0 + rtol) + noise - allowance)
        for seg in range((intervals + g - 1) // g):
            j0 = seg * g
            m = min(g, intervals - j0)
            peak._segment_amplitudes(ai, bi, spec, head, seg, j0 * h, floats)
            blocks = 1
            if lvl >= 0:
                blocks = m // stride
                _, jc = peak._sample(spec, grid, coarse_row, low, floats, 0, blocks,
                                     stride * h, samples, 1, True)
                stats[i, _COARSE_POINTS] += blocks + 1
            if stop < FINE:
                continue
            # Runs of fine intervals sampled with every mode: (lo, hi) pairs.
            block = -1 if lvl >= 0 else 0
            ncand = 0
            while block < blocks:
                if lvl < 0:
                    lo = 0
                    hi = m
                elif block == -1:
                    lo = max(0, jc - 1) * stride
                    hi = min(blocks, jc + 1) * stride
                else:
                    block, end = peak._next_run(samples, block, blocks, bar, stride)
                    if end == block:
                        continue
                    lo = block * stride
                    hi = end * stride
                    block = end - 1
                peak._sample(spec, grid, 0, n, floats, lo, hi, h, samples, 0, False)
                stats[i, _FINE_POINTS] += hi - lo + 1
                j = lo
                while j < hi:
                    j, ncand, _, _ = peak._screen(samples, j, hi, h, thr, hermite, candidates,
                                                  ncand, -1)
                    if j < hi or ncand == peak.CANDIDATES:
                        # The list is full: settle it (the kernel does the same).
                        stats[i, _CANDIDATES] += ncand
                        if stop >= NEWTON:
                            _settle(spec, rtol, noise, hermite, sums, best, ncand, j0, h,
                                    duration, tables, work, stop, stats, i)
                        ncand = 0
                block += 1
            stats[i, _CANDIDATES] += ncand
            if stop >= NEWTON and ncand > 0:
                _settle(spec, rtol, noise, hermite, sums, best, ncand, j0, h, duration, tables,
                        work, stop, stats, i)


@numba.njit(cache=False)
def _searches(a, b, spec, duration, rtol, tables, work):
    # The kernel's own search (_peak_search) of every strike, without finish_strikes'
    # per-strike set-up (window_peak's extension back to the impact and amplitudes).
    for i in range(a.shape[0]):
        peak._peak_search(a[i], b[i], spec, duration, rtol, tables, work)


STAGES = {COARSE: "low-mode screen (radii, level choice, coarse samples of the slow modes)",
          FINE: "fine screen (samples of every mode where the coarse bound can beat the "
                "max, Bernstein and Hermite bounds)",
          NEWTON: "Newton polish of the candidates",
          RESOLVE: "refinement: the kernel's _resolve less Newton alone (its call, Taylor "
                   "ball, refinement)"}


def peak_stages(a, b, spec, duration, rtol, final):
    """The replay up to each stage as functions over all strikes (:func:`_replay`), and the
    array of its counters (one row per strike)."""
    tables = peak.peak_tables(spec, duration)
    work = peak.workspace(spec.shape[1], tables[0])
    stats = np.zeros((a.shape[0], 5))

    def run(stop):
        def fn():
            stats[:] = 0.0
            _replay(a, b, spec, duration, rtol, final, tables, work, stop, stats)
        return fn
    fns = {f"replay {stop}": run(stop) for stop in STAGES}
    fns["search alone"] = lambda: _searches(a, b, spec, duration, rtol, tables, work)
    return fns, stats, tables


#: (codec, level, statistics of every column): the campaign writes statistics of strike_id
#: only (campaign.parquet.write_chunk); one row shows what those of every column cost.
CODECS = (("none", None, False), ("snappy", None, False), ("snappy", None, True),
          ("lz4", None, False), ("zstd", 1, False), ("zstd", 3, False), ("zstd", 9, False))


def codec_table(table, tmp, repeats):
    """Writing one chunk's Arrow table with every codec of CODECS (no dictionary, as the
    campaign writes): best-of-``repeats`` time [s] timed in turns, file size [bytes], and
    whether the rows read back identical. Returns {label: (seconds, bytes, identical)}."""
    import pyarrow.parquet as pq

    label = {c: (c[0] if c[1] is None else f"{c[0]} (level {c[1]})")
             + (", statistics of every column" if c[2] else "") for c in CODECS}
    best = {c: float("inf") for c in CODECS}
    for r in range(repeats + 1):
        for c in CODECS:
            t = time.perf_counter()
            pq.write_table(table, f"{tmp}/codec.parquet", compression=c[0],
                           compression_level=c[1], use_dictionary=False,
                           write_statistics=True if c[2] else ["strike_id"])
            if r > 0:                                  # round 0: untimed
                best[c] = min(best[c], time.perf_counter() - t)
            if r == repeats:
                size = Path(f"{tmp}/codec.parquet").stat().st_size
                same = pq.read_table(f"{tmp}/codec.parquet").equals(table)
                best[c] = (best[c], size, same)
    return {label[c]: best[c] for c in CODECS}


def overlap(scene, chunks, repeats):
    """Whether the campaign's writer thread hides the writing: ``run_campaign`` of
    ``chunks`` default-size chunks on 2 threads against the same chunks computed without
    writing and their writing alone (best of ``repeats``, timed in turns)."""
    numba.set_num_threads(2)
    count = chunks * DEFAULT_CHUNK
    schema = arrow_schema(scene, scene.seed, count)
    with tempfile.TemporaryDirectory() as tmp:
        store = Store(tmp)
        runs = iter(range(1 << 30))
        made = [chunk_table(scene, scene.seed, count, DEFAULT_CHUNK, c, schema)
                for c in range(chunks)]
        t = round_robin({
            "run": lambda: run_campaign(scene, f"{tmp}/run{next(runs)}", strikes=count),
            "compute": lambda: [chunk_table(scene, scene.seed, count, DEFAULT_CHUNK, c, schema)
                                for c in range(chunks)],
            "write": lambda: [write_chunk(store, made[c], c) for c in range(chunks)]},
            repeats)
    numba.set_num_threads(1)
    hidden = (t["compute"] + t["write"] - t["run"]) / t["write"]
    print(f"\nwriter overlap, 2 threads, {chunks} chunks of {DEFAULT_CHUNK:,}: run_campaign "
          f"{t['run']:.3f} s ({count / t['run']:,.0f} strikes/s); the chunks computed without "
          f"writing {t['compute']:.3f} s; written alone (snappy) {t['write']:.3f} s "
          f"({t['write'] / t['compute']:.1%} of computing): the run hides {hidden:.0%} of the "
          f"writing (100 %: all of it; negative: the run's own costs exceed it)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--strikes", type=int, default=2 * location_table.MIN_STRIKES)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--codec-repeats", type=int, default=5)
    ap.add_argument("--overlap-chunks", type=int, default=4)
    ap.add_argument("--repeats-overlap", type=int, default=3)
    args = ap.parse_args()
    import pyarrow as pa

    numba.set_num_threads(1)
    scene = load_scene(SCENE)
    count = args.strikes
    info = machine()
    print(f"{info['date']}, {info['cpu']} ({info['platform']}), {info['cores']} cores, "
          f"1 numba thread, Python {info['python']}, numba {info['numba']}; "
          f"load average {os.getloadavg()[0]:.2f}; {count:,} strikes of {SCENE.name} "
          f"({scene.model.modes} modes, {scene.window:g} s window)")
    p = draw(scene.distributions, scene.seed, 0, count)
    sol = rotating_solution(scene.beam, scene.model.modes, p["omega"][0], scene.model.direction)
    n = sol.n
    spec = solution_spectrum(sol)
    coef = output_coefficients(sol)
    rtol = scene.model.peak_rtol
    strikes = np.empty((layouts.STRIKE_ROWS, count))
    strikes[layouts.STRIKE_LOCATION] = p["location"]
    strikes[layouts.STRIKE_MASS] = p["mass"]
    strikes[layouts.STRIKE_RESTITUTION] = p["restitution"]
    strikes[layouts.STRIKE_VELOCITY] = scene.particle_velocity
    rows = np.empty((layouts.OUT_STRIKE_ROWS, count))
    buf = {"p": np.empty((count, n)), "g": np.empty(count), "ydot": np.empty(count),
           "before": np.empty((count, 2, n)), "after": np.empty((count, 2, n))}
    tables = peak.peak_tables(spec, scene.window)

    def setup():
        setup_strikes(0, count, _model(sol), np.ascontiguousarray(sol.vectors),
                      np.ascontiguousarray(sol.quad.M), mode_table(n), strikes,
                      np.zeros((0, 2, n)), buf["p"], buf["g"], buf["ydot"], buf["before"], rows)

    def impact():
        restitution_strikes(0, count, np.empty(0), spec, coef, scene.window,
                            np.ones(2, dtype=bool), strikes, buf["p"], buf["g"], buf["ydot"],
                            buf["before"], buf["after"], np.empty((0, 2, 2)), rows)

    no_table = location_table.no_table(n)

    def finish(want, rest=no_table):
        finish_strikes(0, count, spec, coef, scene.window, rtol, np.array(want),
                       buf["after"], np.empty((0, 2, 2)), rows, np.empty((0, 2, n)), tables,
                       rest)

    setup()
    impact()
    xi = strikes[layouts.STRIKE_LOCATION] / sol.beam.length
    t0 = time.perf_counter()
    rest = location_table.location_table(sol, spec, coef, scene.window, rtol,
                                         np.array([True, False]), xi, tables, on_threads)
    fill = time.perf_counter() - t0
    finish([True, False])
    final = rows[layouts.OUT_MAX_TIP].copy()
    # The tip's amplitudes: a beam at rest before a rigid impact has eta(0) = 0, so a = 0.
    b = np.ascontiguousarray(buf["after"][:, 1] * coef[0] / spec[2])
    certified = _certified(spec, b, xi, scene.window, rtol, rest[1][0], rest[2][0],
                           workspace(n, tables[0])[0])
    replay, stats, _ = peak_stages(np.zeros_like(b), b, spec, scene.window, rtol, final)
    schema = arrow_schema(scene, scene.seed, count)
    cols = compute_rows(scene, scene.seed, 0, count)
    # Chunks large enough for the location table.
    chunk = max(location_table.MIN_STRIKES, count // 4)

    def encode():
        return (pa.Table.from_arrays([arrow_column(cols[f.name], f.type) for f in schema],
                                     schema=schema), None)

    def chunks_only():
        for c in range(-(-count // chunk)):
            chunk_table(scene, scene.seed, count, chunk, c, schema)

    with tempfile.TemporaryDirectory() as tmp:
        store = Store(tmp)
        table = encode()
        runs = iter(range(1 << 30))
        stages = {
            "sampling (draw)": lambda: draw(scene.distributions, scene.seed, 0, count),
            "setup (modal impulse direction, G)": setup,
            "impact (restitution)": impact,
            "finish without peaks (energy, initial conditions)": lambda: finish([False, False]),
            "finish with the tip peak (table)": lambda: finish([True, False], rest),
            "finish with the tip peak": lambda: finish([True, False]),
            **replay,
            "strike_many (no peak)": lambda: strike_many(
                sol, p["location"], p["mass"], p["restitution"], window=scene.window,
                peak_rtol=rtol, peaks=()),
            "Parquet: Arrow table of the chunk": encode,
            "Parquet: encode and write (snappy)": lambda: write_chunk(store, table, 0),
            "chunks": chunks_only,
            "run_campaign": lambda: run_campaign(scene, f"{tmp}/run{next(runs)}", strikes=count,
                                                 chunk_size=chunk)}
        t = round_robin(stages, args.repeats)
        codecs = codec_table(encode()[0], tmp, args.codec_repeats)
        big = compute_rows(scene, scene.seed, 0, DEFAULT_CHUNK)
        big_table = pa.Table.from_arrays([arrow_column(big[f.name], f.type) for f in schema],
                                         schema=schema)
        big_codecs = codec_table(big_table, tmp, args.codec_repeats)
    finish_none = t["finish without peaks (energy, initial conditions)"]
    search = t.pop("finish with the tip peak") - finish_none
    tabled = t.pop("finish with the tip peak (table)") - finish_none
    kernels = (finish_none + t["setup (modal impulse direction, G)"]
               + t["impact (restitution)"])
    run = t.pop("run_campaign")
    computed = t.pop("chunks")
    python = t.pop("strike_many (no peak)") - kernels
    parquet = {k: t.pop(k) for k in list(t) if k.startswith("Parquet")}
    # The full search's stages by replay, apart from the campaign's path below.
    full = {}
    previous = 0.0
    for stop, name in STAGES.items():
        cumulative = t.pop(f"replay {stop}")
        full[name] = cumulative - previous
        previous = cumulative
    alone = t.pop("search alone")
    full["search, other (bookkeeping; work before the running best reaches the max; "
         "the last Newton)"] = alone - previous
    full["set-up of each search in finish_strikes (window_peak: extension back to the "
         "impact, amplitudes)"] = search - alone
    t["Python layer of strike_many (validation, allocation)"] = python
    t["tip maximum from the location table (fallbacks to the full search included)"] = tabled
    t.update(parquet)
    total = sum(t.values())
    print("\n| stage | µs/strike | share |\n|---|---:|---:|")
    for name in t:
        print(f"| {name} | {t[name] / count * 1e6:.3f} | {t[name] / total:.1%} |")
    print(f"| **sum** | **{total / count * 1e6:.3f}** | 100% |")
    print(f"\nlocation table: {location_table.INTERVALS:,} intervals, filled at the nodes of "
          f"these strikes in {fill:.3f} s on {numba.get_num_threads()} thread(s) (once per "
          f"campaign: {fill / count * 1e6:.3f} µs per strike of this batch); it certifies "
          f"{certified.mean():.2%} of the strikes, the others take the full search")
    print(f"\nthe full certified search, for comparison: {search / count * 1e6:.3f} µs/strike "
          f"({search / tabled:.1f}x the table's)")
    print("| stage of the full search | µs/strike | share of it |\n|---|---:|---:|")
    for name in full:
        print(f"| {name} | {full[name] / count * 1e6:.3f} | {full[name] / search:.1%} |")
    coarse = stats[:, _LEVEL] >= 0
    print(f"\nreplay counters per strike (mean): low-mode screen used by {coarse.mean():.1%} "
          f"of the strikes; coarse points {stats[:, _COARSE_POINTS].mean():.1f}, fine points "
          f"sampled with every mode {stats[:, _FINE_POINTS].mean():.1f} of "
          f"{int(tables[0][1, 1]) + 1} in the window, candidates "
          f"{stats[:, _CANDIDATES].mean():.2f}, left open by Newton {stats[:, _OPEN].mean():.2f}")
    m = min(count, 2000)
    real = np.mean([peak.peak_abs(np.zeros(n), b[i], spec, scene.window, rtol)[2]
                    for i in range(m)])
    replayed = stats[:m, _COARSE_POINTS] + stats[:m, _FINE_POINTS]
    print(f"evaluations of the kernel's own search (peak_abs, first {m:,} strikes): "
          f"{real:.1f} per strike, against {replayed.mean():.1f} sampled points in the "
          f"replay from the final maximum (the replay's Newton evaluations not counted)")
    levels = tables[3]
    for lvl in np.unique(stats[coarse, _LEVEL]).astype(int):
        print(f"  level {lvl}: stride {levels[lvl, 0]}, {levels[lvl, 1]} slow modes, "
              f"{np.mean(stats[:, _LEVEL] == lvl):.1%} of the strikes")
    write = parquet["Parquet: encode and write (snappy)"]
    print(f"\nrun_campaign in process, 1 thread, {-(-count // chunk)} chunks of {chunk:,}: "
          f"{run / count * 1e6:.3f} µs/strike ({count / run:,.0f} strikes/s); the same chunks "
          f"computed without writing {computed / count * 1e6:.3f} µs/strike; writing alone "
          f"{write / count * 1e6:.3f} µs/strike: the run hides "
          f"{(computed + write - run) / write:.0%} of the writing behind computing")
    overlap(scene, args.overlap_chunks, args.repeats_overlap)
    for rows_, result in ((count, codecs), (DEFAULT_CHUNK, big_codecs)):
        ref = result["snappy"]
        print(f"\nParquet codecs, one chunk of {rows_:,} rows ({len(schema)} columns), "
              f"no dictionary, best of {args.codec_repeats}, ratios to snappy (the default)")
        print("| codec | encode+write [ms] | time / snappy | µs/strike | size [MB] | "
              "size / snappy | rows read back identical |\n|---|---:|---:|---:|---:|---:|---|")
        for name, (sec, size, same) in result.items():
            print(f"| {name} | {sec * 1e3:.2f} | {sec / ref[0]:.2f} | "
                  f"{sec / rows_ * 1e6:.3f} | {size / 1e6:.3f} | {size / ref[1]:.3f} | "
                  f"{'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
