"""Throughput and accuracy of the standard benchmark scene (campaigns/bench.toml).

Prints, measured in this one run on this machine:

* end to end: ``bladestrike run campaigns/bench.toml --strikes N`` as a user runs it
  (a new process, kernels loaded from the warm numba cache), strikes/s;
* the same strikes by the engine's kernel in this process (impact + certified peak
  search, no I/O; its first call, which fills the location table of
  :mod:`bladestrike.strikes.location_table` as a campaign's first chunk does, and its second),
  by a plain numpy implementation (impact in numpy; tip deflection on a dense grid of 12
  samples per period of the fastest mode, parabolic refinement of the best
  sample) and by scipy solve_ivp (DOP853, rtol 1e-9, on the same n-mode equations, maxima
  from its dense output), each with its strikes/s and its maximum relative error in
  max_tip_deflection against the reference of :func:`bladestrike.commands.bench.reference_peaks`
  (64 samples per fastest period, then Newton in every interval that could hold the max).
  The numpy and solve_ivp pieces are those of ``bladestrike bench``.

    python benchmarks/campaign_bench.py [--strikes 1000000] [--numpy 50000] [--ivp 20]
"""

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bladestrike import rotating_solution, strike_many
from bladestrike.commands.bench import ivp_peaks, numpy_baseline, reference_peaks
from bladestrike.scene.parsing import load_scene
from bladestrike.scene.sampling import draw
from bladestrike.strikes import location_table

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "campaigns" / "bench.toml"


def end_to_end(strikes):
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "bladestrike", "run", str(SCENE), "--quiet"]
        # The untimed run is one chunk large enough for the location table, so that every
        # kernel the timed command runs (the table's fill too) is in numba's cache.
        warm = str(location_table.MIN_STRIKES)
        subprocess.run(cmd + ["--out", f"{tmp}/warm", "--strikes", warm], check=True)
        t = time.perf_counter()
        subprocess.run(cmd + ["--out", f"{tmp}/run", "--strikes", str(strikes)], check=True)
        return strikes / (time.perf_counter() - t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--strikes", type=int, default=1_000_000)
    ap.add_argument("--numpy", type=int, default=50_000)
    ap.add_argument("--ivp", type=int, default=20)
    ap.add_argument("--reference", type=int, default=2000)
    args = ap.parse_args()
    scene = load_scene(SCENE)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}; scene {SCENE.name}: {scene.model.modes} modes, window "
          f"{scene.window:g} s, {time.strftime('%Y-%m-%d')}")
    e2e = end_to_end(args.strikes)

    p = draw(scene.distributions, scene.seed, 0, args.numpy)
    sol = rotating_solution(scene.beam, scene.model.modes, p["omega"][0], scene.model.direction)
    strike_many(sol, p["location"][:10], p["mass"][:10], p["restitution"][:10], peaks=("tip",))
    # Twice: the first call also fills the location table (bladestrike.strikes.location_table), as
    # a campaign's first chunk does; the second is the rate of every later chunk.
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        ours = strike_many(sol, p["location"], p["mass"], p["restitution"],
                           window=scene.window, peak_rtol=scene.model.peak_rtol,
                           peaks=("tip",))["max_tip_deflection"]
        times.append(time.perf_counter() - t0)
    t_first, t_ours = times
    t0 = time.perf_counter()
    (base,) = numpy_baseline(sol, p["location"], p["mass"], p["restitution"], scene.window, 12,
                             outputs=("tip",))
    t_np = time.perf_counter() - t0
    r = strike_many(sol, p["location"][:args.reference], p["mass"][:args.reference],
                    p["restitution"][:args.reference], window=scene.window, modal=True)
    etadot = r["modal"][:, 1]
    t0 = time.perf_counter()
    ivp = np.array([ivp_peaks(sol, v, scene.window, "DOP853", 1e-9)[0]
                    for v in etadot[:args.ivp]])
    t_ivp = time.perf_counter() - t0
    coef = sol.tip_coefficients
    ref = reference_peaks(np.zeros_like(etadot), etadot * coef / sol.frequencies,
                          sol.frequencies, scene.window)[0]

    def err(x, m):
        return np.max(np.abs(x[:m] - ref[:m]) / ref[:m])

    m = args.reference
    rows = [("bladestrike run (end to end, Parquet)", e2e, None),
            ("kernel in process (impact + certified peak), location table filled",
             args.numpy / t_ours, err(ours, m)),
            ("the same, first call (fills the location table)", args.numpy / t_first, None),
            ("plain numpy, 12 samples/period + parabola", args.numpy / t_np, err(base, m)),
            ("scipy solve_ivp DOP853 rtol 1e-9, dense output", args.ivp / t_ivp,
             err(ivp, min(m, args.ivp)))]
    print(f"\n| method | strikes/s | max rel. error of max_tip_deflection (first {m} strikes) |")
    print("|---|---:|---:|")
    for name, rate, e in rows:
        print(f"| {name} | {rate:,.{0 if rate >= 100 else 2}f} | "
              f"{'—' if e is None else f'{e:.1e}'} |")
    print(f"\nend to end / numpy baseline: {e2e / (args.numpy / t_np):.1f}x; "
          f"kernel / numpy: {t_np / t_ours:.1f}x; numpy vs end-to-end strikes: {args.numpy:,} / "
          f"{args.strikes:,}")


if __name__ == "__main__":
    main()
