"""How a strike's cost scales: modes, window, hub speed, outputs, threads, impact models.

Every row is measured in this one run on this machine, against a baseline run beside it
(timed in turns with it, best of ``--repeats``):

* strikes/s of the engine (:func:`bladestrike.strike_many`, impact + certified peak search,
  no I/O) on strikes of ``campaigns/bench.toml`` with one setting changed from the scene's
  (7 modes, 5 s window, omega = 5 rad/s, tip maximum, 2 threads);
* strikes/s of the plain numpy baseline in the same configuration
  (:func:`bladestrike.commands.bench.numpy_baseline`: impact in numpy, the outputs on a grid of 12
  samples per period of the fastest mode as BLAS products, parabola through the best
  sample; for the spanwise bending moment the same at every span station, for the impulse
  alone :func:`bladestrike.commands.bench.numpy_impact`), and their ratio;
* the maximum relative error of max_tip_deflection, of the engine and of the baseline,
  against :func:`bladestrike.commands.bench.reference_peaks` (numpy, direct sin/cos on 64 samples
  per fastest period, fewer where its tables would pass REFERENCE_ENTRIES (said in the
  table), then Newton in every interval that could hold the maximum);
* the peak search's fine grid (intervals of the window) and its work per strike
  (evaluations: sampled points, coarse and fine, and double-precision evaluations,
  counted by :func:`bladestrike.kernels.peak.peak_abs`), which explain the growth;
* the contact, pulse and sequence (re-contact; a flock of Poisson(2.5) strikes per
  realization) kernels, against the restitution kernel in the same configuration;
* the issue's three targets (kernel in process on 2 threads, ``bladestrike run`` end to
  end, the lead over numpy with the error over >= 10,000 strikes): target against reached.

Prints markdown tables and writes a picture (``--figure``, default
docs/figures/scaling.png; not with ``--quick`` unless asked for).

    python benchmarks/scaling_bench.py [--quick] [--repeats 5] [--budget 0.25]
        [--e2e-strikes 1000000] [--figure docs/figures/scaling.png]
"""

import argparse
import ctypes
import glob
import math
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

from bladestrike import rotating_solution, strike_many
from bladestrike.commands.bench import (
    machine,
    numpy_baseline,
    numpy_impact,
    parabolic_max,
    reference_peaks,
)
from bladestrike.kernels import peak
from bladestrike.scene.parsing import load_scene
from bladestrike.scene.sampling import draw
from bladestrike.strikes import location_table
from bladestrike.strikes.free_response import solution_spectrum
from bladestrike.strikes.sequence import sequence_many
from bladestrike.strikes.spanwise import station_coefficients

sys.path.insert(0, str(Path(__file__).resolve().parent))
from campaign_bench import end_to_end  # noqa: E402  (bladestrike run, timed as a user runs it)

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "campaigns" / "bench.toml"
#: Samples per fastest period of the numpy baseline (as in campaign_bench.py).
NUMPY_SAMPLES = 12
#: Largest table of the reference (modes x grid points); above it the reference samples
#: fewer than 64 points per period (its Newton stage still searches every interval that
#: could hold the maximum).
REFERENCE_ENTRIES = 10_000_000
#: Grid values per numpy block (strikes x points): keeps the products in memory.
BLOCK_VALUES = 2_000_000
#: The scene's settings, and the values of each table.
BASE = {"modes": 7, "window": 5.0, "omega": 5.0, "outputs": ("tip",), "threads": 2,
        "impact": "restitution"}
OUTPUTS = {"impulse only": (), "tip": ("tip",), "tip and root moment": ("tip", "root"),
           "all (tip, root, spanwise moment)": ("tip", "root", "moment")}
TABLES = {"modes": (3, 7, 20, 40), "window": (0.5, 5.0, 50.0), "omega": (1.0, 5.0, 10.0),
          "outputs": tuple(OUTPUTS), "threads": (1, 2)}
QUICK_TABLES = {"modes": (3, 7), "window": (0.5, 5.0), "omega": (5.0,),
                "outputs": ("impulse only", "tip"), "threads": (1, 2)}
#: Flock realizations: Poisson strikes per realization, window [s], modal damping ratio
#: (docs/performance.md, impact sequences).
FLOCK = {"mean": 2.5, "window": 1.0, "damping": 0.02}
TARGETS = {"kernel": 1_000_000, "end_to_end": 500_000, "lead": 10.0, "error": 1e-6}


def blas_threads(count):
    """Set OpenBLAS's thread count (numpy's bundled scipy-openblas), best effort: the
    numpy baseline then runs on as many threads as the kernel. Returns whether it was set."""
    import numpy

    libs = glob.glob(os.path.join(os.path.dirname(numpy.__file__) + ".libs", "*openblas*"))
    for path in libs:
        lib = ctypes.CDLL(path)
        for name in ("scipy_openblas_set_num_threads64_", "openblas_set_num_threads"):
            if hasattr(lib, name):
                getattr(lib, name)(ctypes.c_int(count))
                return True
    return False


def best_of(fns, repeats, cpu=None):
    """Best wall time [s] of each function, timed in turns (one untimed round first); with
    a dict ``cpu``, also the best process CPU time [s] of each (all threads together: a
    measure of work that a busy machine's other processes disturb less than wall time)."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, math.inf)
    least = dict.fromkeys(fns, math.inf)
    for _ in range(repeats):
        for k, fn in fns.items():
            c = time.process_time()
            t = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t)
            least[k] = min(least[k], time.process_time() - c)
    if cpu is not None:
        cpu.update(least)
    return best


def sized(fn, budget, least=64, most=200_000):
    """A strike count whose run of ``fn(count)`` takes about ``budget`` seconds (from a
    pilot of ``least`` strikes, after one untimed call that loads the kernels)."""
    fn(least)
    t = time.perf_counter()
    fn(least)
    per = (time.perf_counter() - t) / least
    return int(min(most, max(least, budget / max(per, 1e-9))))


class Strikes:
    """The scene's strikes, drawn once; the first ``count`` of them on demand."""

    def __init__(self, scene, count):
        self.p = draw(scene.distributions, scene.seed, 0, count)
        self.count = count

    def take(self, count, contact=False):
        p = self.p
        e = np.maximum(p["restitution"][:count], 1e-3) if contact else p["restitution"][:count]
        return p["location"][:count], p["mass"][:count], e


def _numpy_rows(sol, location, mass, restitution, window, outputs):
    # The numpy baseline of the requested outputs (the module docstring).
    if not outputs:
        numpy_impact(sol, location, mass, restitution)
        return None
    plain = tuple(o for o in outputs if o in ("tip", "root"))
    points = int(math.ceil(window * sol.frequencies.max() / (2 * math.pi) * NUMPY_SAMPLES)) + 1
    block = max(1, min(500, BLOCK_VALUES // points))
    maxima = numpy_baseline(sol, location, mass, restitution, window, NUMPY_SAMPLES,
                            outputs=plain, block=block)
    if "moment" in outputs:
        # Every station's moment on the same grid: one product per block of strikes.
        _, coef = station_coefficients(sol, "moment")
        etadot = numpy_impact(sol, location, mass, restitution)
        w = sol.frequencies
        t = np.linspace(0.0, window, points)
        basis = np.sin(np.outer(w, t)) / w[:, None]
        step = max(1, block // coef.shape[0])
        span = np.empty(len(etadot))
        for s in range(0, len(etadot), step):
            e = etadot[s:s + step]
            y = ((e[:, None, :] * coef[None]).reshape(-1, sol.n)) @ basis
            span[s:s + step] = parabolic_max(y).reshape(len(e), -1).max(axis=1)
        maxima.append(span)
    return maxima[0] if "tip" in outputs else None


def reference_tip(sol, etadot, window):
    """max_tip_deflection by the independent reference, and its samples per period."""
    w = sol.frequencies
    samples = 64
    while samples > 8 and sol.n * window * w.max() / (2 * math.pi) * samples > \
            REFERENCE_ENTRIES:
        samples //= 2
    points = int(window * w.max() / (2 * math.pi) * samples) + 1
    coef = sol.tip_coefficients
    ref, _ = reference_peaks(np.zeros_like(etadot), etadot * coef / w, w, window, samples,
                             block=max(1, min(128, BLOCK_VALUES // points)))
    return ref, samples


#: Fewest strikes of an engine run: the size of a batch that uses the location table
#: (bladestrike.strikes.location_table), as every chunk of a campaign does.
TABLED = location_table.MIN_STRIKES


def tabled_tip(sol, strikes, window, rtol, count):
    """strike_many's tip maximum (and modal state) of the first ``count`` strikes, computed
    in a batch of at least TABLED strikes, as a campaign computes them: the errors are
    then those of the rows a campaign writes."""
    loc, mass, e = strikes.take(max(count, TABLED))
    r = strike_many(sol, loc, mass, e, window=window, peak_rtol=rtol, peaks=("tip",),
                    modal=True)
    return {k: v[:count] for k, v in r.items()}


def search_work(sol, etadot, window, rtol, count):
    """Fine grid intervals of the window and mean evaluations of the tip's peak search per
    strike (peak_abs on the first ``count`` strikes)."""
    spec = solution_spectrum(sol)
    intervals = int(peak.peak_tables(spec, window)[0][1, 1])
    coef = sol.tip_coefficients
    work = [peak.peak_abs(np.zeros(sol.n), e * coef / sol.frequencies, spec, window, rtol)[2]
            for e in etadot[:count]]
    return intervals, float(np.mean(work))


_BASE_RUNS = {}


def base_engine(scene, strikes, args):
    """The engine in the scene's own configuration (BASE) as a function of no argument
    (with its strike count as ``.count``), timed in turns with every row: each row's cost
    is then also a ratio to it, measured under the same load."""
    if "fn" not in _BASE_RUNS:
        sol = rotating_solution(scene.beam, BASE["modes"], BASE["omega"], scene.model.direction)

        def engine(count):
            loc, mass, e = strikes.take(count)
            strike_many(sol, loc, mass, e, window=BASE["window"], peak_rtol=scene.model.peak_rtol,
                        peaks=BASE["outputs"])
        numba.set_num_threads(BASE["threads"])
        count = min(strikes.count, sized(engine, args.budget, least=TABLED))

        def fn():
            # The base's own threads, whatever the row's (its engine sets them back).
            numba.set_num_threads(BASE["threads"])
            engine(count)
        fn.count = count
        _BASE_RUNS["fn"] = fn
    return _BASE_RUNS["fn"]


def measure(scene, strikes, cfg, args, label):
    """One row: engine and baseline rates in the configuration ``cfg``, errors, work."""
    numba.set_num_threads(cfg["threads"])
    blas_threads(cfg["threads"])
    sol = rotating_solution(scene.beam, cfg["modes"], cfg["omega"], scene.model.direction)
    impact = cfg["impact"]
    window = cfg["window"]
    rtol = scene.model.peak_rtol
    contact = impact == "contact"

    def engine(count):
        numba.set_num_threads(cfg["threads"])      # the base run between sets its own
        loc, mass, e = strikes.take(count, contact)
        return strike_many(sol, loc, mass, e, window=window, peak_rtol=rtol,
                           peaks=cfg["outputs"], impact=impact)

    def baseline(count):
        loc, mass, e = strikes.take(count, contact)
        return _numpy_rows(sol, loc, mass, e, window, cfg["outputs"])

    n_engine = min(strikes.count, sized(engine, args.budget, least=TABLED))
    n_numpy = min(strikes.count, sized(baseline, args.budget, least=16))
    base = base_engine(scene, strikes, args)
    cpu = {}
    t = best_of({"engine": lambda: engine(n_engine), "numpy": lambda: baseline(n_numpy),
                 "base": base}, args.repeats, cpu)
    row = {"label": label, **cfg, "rate": n_engine / t["engine"],
           "numpy": n_numpy / t["numpy"], "strikes": n_engine, "numpy_strikes": n_numpy,
           "base": base.count / t["base"], "cpu": cpu["engine"] / n_engine,
           "cpu_numpy": cpu["numpy"] / n_numpy, "cpu_base": cpu["base"] / base.count}
    if "tip" in cfg["outputs"]:
        # At least 64 strikes however slow the baseline (it runs on them once more).
        m = min(args.reference, strikes.count, max(64, n_numpy))
        r = tabled_tip(sol, strikes, window, rtol, m)
        etadot = r["modal"][:, 1]
        ref, samples = reference_tip(sol, etadot, window)
        row["error"] = float(np.max(np.abs(r["max_tip_deflection"] - ref) / ref))
        row["numpy_error"] = float(np.max(np.abs(baseline(m) - ref) / ref))
        row["reference"] = (m, samples)
        row["grid"], row["work"] = search_work(sol, etadot, window, rtol, min(m, 200))
    print(f"  {label}: {row['rate']:,.0f} strikes/s (numpy {row['numpy']:,.0f}/s)",
          file=sys.stderr, flush=True)
    return row


def measure_models(scene, strikes, args):
    """Contact, pulse and sequence kernels against the restitution kernel, same strikes and
    configuration (tip and root maxima, 2 threads)."""
    numba.set_num_threads(2)
    sol = rotating_solution(scene.beam, BASE["modes"], BASE["omega"], scene.model.direction)
    rtol = scene.model.peak_rtol
    window = BASE["window"]
    peaks = ("tip", "root")

    def single(impact):
        def fn(count):
            loc, mass, e = strikes.take(count, impact == "contact")
            strike_many(sol, loc, mass, e, window=window, peak_rtol=rtol, peaks=peaks,
                        impact=impact)
        return fn

    def recontact(count):
        loc, mass, e = strikes.take(count)
        sequence_many(sol, np.arange(count + 1), 0.0, loc, mass, e, window=window,
                      peak_rtol=rtol, peaks=peaks, recontact=True)

    rng = np.random.default_rng(20261216)
    per = rng.poisson(FLOCK["mean"], strikes.count)
    starts = np.concatenate([[0], np.cumsum(per)])
    arrival = np.concatenate([np.sort(rng.uniform(0.0, FLOCK["window"], k)) for k in per])
    total = int(starts[-1])
    pool = draw(scene.distributions, scene.seed + 1, 0, total)

    def flock(count):
        s = int(starts[count])
        sequence_many(sol, starts[:count + 1], arrival[:s], pool["location"][:s],
                      pool["mass"][:s], pool["restitution"][:s], window=FLOCK["window"],
                      peak_rtol=rtol, peaks=peaks, recontact=True, damping=FLOCK["damping"])

    def flock_baseline(count):
        # The same strikes one by one with the restitution kernel, each over the flock's
        # window, damped alike: what the flock would cost without its sequences.
        s = int(starts[count])
        strike_many(sol, pool["location"][:s], pool["mass"][:s], pool["restitution"][:s],
                    window=FLOCK["window"], peak_rtol=rtol, peaks=peaks,
                    damping=FLOCK["damping"])

    cases = {"restitution": (single("restitution"), None),
             "contact (k_c = 1e5 N/m)": (single("contact"), single("restitution")),
             "pulse (half sine)": (single("pulse"), single("restitution")),
             "sequence: re-contact, 1 strike per realization": (recontact,
                                                               single("restitution")),
             f"sequence: flock, Poisson({FLOCK['mean']:g}) strikes per realization, "
             f"{FLOCK['window']:g} s window, {FLOCK['damping']:.0%} damping, re-contact":
                 (flock, flock_baseline)}
    rows = []
    for name, (fn, base) in cases.items():
        # The restitution kernel, here and as every baseline, on batches of a campaign's
        # chunk size or more, which take their maxima from the location table.
        n = min(strikes.count, sized(fn, args.budget,
                                     least=TABLED if name == "restitution" else 16))
        fns = {"model": lambda fn=fn, n=n: fn(n)}
        if base is not None:
            nb = min(strikes.count, sized(base, args.budget, least=TABLED))
            fns["base"] = lambda base=base, nb=nb: base(nb)
        t = best_of(fns, args.repeats)
        row = {"label": name, "rate": n / t["model"], "strikes": n}
        if base is not None:
            row["base"] = nb / t["base"]
        if name.startswith("sequence: flock"):
            row["per_strike"] = int(starts[n]) / t["model"]
        rows.append(row)
        print(f"  {name}: {row['rate']:,.0f}/s", file=sys.stderr, flush=True)
    return rows


def measure_targets(scene, strikes, args):
    """The issue's targets on the bench scene (tip maximum): kernel in process on 2
    threads, end to end, lead over numpy and the error over ``args.error_strikes``."""
    numba.set_num_threads(2)
    blas_threads(2)
    sol = rotating_solution(scene.beam, scene.model.modes, scene.distributions["omega"].p["value"],
                            scene.model.direction)
    rtol = scene.model.peak_rtol

    def engine(count):
        loc, mass, e = strikes.take(count)
        return strike_many(sol, loc, mass, e, window=scene.window, peak_rtol=rtol,
                           peaks=("tip",))

    def baseline(count):
        loc, mass, e = strikes.take(count)
        return numpy_baseline(sol, loc, mass, e, scene.window, NUMPY_SAMPLES, outputs=("tip",))

    def one_thread(count):
        # The baseline on one BLAS thread: on a busy 2-core machine it can be the faster.
        blas_threads(1)
        baseline(count)
        blas_threads(2)

    n_engine = min(strikes.count, sized(engine, 4 * args.budget, least=TABLED))
    n_numpy = min(strikes.count, sized(baseline, 4 * args.budget))
    runs = {"engine": lambda: engine(n_engine), "numpy": lambda: baseline(n_numpy),
            "numpy1": lambda: one_thread(n_numpy)}
    t = best_of(runs, args.repeats)
    m = min(strikes.count, args.error_strikes)
    r = tabled_tip(sol, strikes, scene.window, rtol, m)
    ref, samples = reference_tip(sol, r["modal"][:, 1], scene.window)
    error = float(np.max(np.abs(r["max_tip_deflection"] - ref) / ref))
    numpy_error = float(np.max(np.abs(baseline(m) - ref) / ref))
    numpy_rate = n_numpy / t["numpy"]
    # The command between two timings of the baseline (it cannot be timed in turns).
    e2e = end_to_end(args.e2e_strikes)
    t2 = best_of({k: runs[k] for k in ("numpy", "numpy1")}, args.repeats)
    return {"kernel": n_engine / t["engine"], "kernel_strikes": n_engine, "numpy": numpy_rate,
            "numpy_after": n_numpy / t2["numpy"], "numpy_strikes": n_numpy, "e2e": e2e,
            "numpy1": n_numpy / t["numpy1"], "numpy1_after": n_numpy / t2["numpy1"],
            "error": error, "numpy_error": numpy_error, "error_strikes": m,
            "reference_samples": samples}


def fit_exponent(x, cost):
    """Least-squares slope of log(cost) against log(x), and the slopes between neighbours."""
    lx, lc = np.log(np.asarray(x, float)), np.log(np.asarray(cost, float))
    slope = np.polyfit(lx, lc, 1)[0]
    return slope, np.diff(lc) / np.diff(lx)


def _e(v):
    return "—" if v is None else f"{v:.1e}"


def print_table(name, rows):
    head = {"modes": "modes", "window": "window [s]", "omega": "hub speed [rad/s]",
            "outputs": "outputs", "threads": "threads"}[name]
    print(f"\n### {head}\n")
    print(f"| {head} | strikes/s | numpy strikes/s | engine / numpy | "
          "wall cost / bench scene's (same rounds) | CPU µs/strike, engine | CPU µs/strike, "
          "numpy | "
          "max rel. error, engine | max rel. error, numpy | fine grid intervals | "
          "evaluations/strike | error strikes (ref. samples/period) |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        cells = [r["label"], f"{r['rate']:,.0f}", f"{r['numpy']:,.0f}",
                 f"{r['rate'] / r['numpy']:.2f}", f"{r['base'] / r['rate']:.3g}",
                 f"{r['cpu'] * 1e6:,.2f}", f"{r['cpu_numpy'] * 1e6:,.2f}"]
        if "grid" in r:
            m, samples = r["reference"]
            cells += [_e(r["error"]), _e(r["numpy_error"]), f"{r['grid']:,}",
                      f"{r['work']:,.0f}", f"{m} ({samples})"]
        else:
            cells += ["—"] * 5
        print("| " + " | ".join(cells) + " |")


def print_growth(results):
    for name, key in (("modes", "modes"), ("window", "window")):
        rows = results.get(name, [])
        if len(rows) < 2:
            continue
        x = [r[key] for r in rows]
        for what, values in (("engine CPU time/strike", [r["cpu"] for r in rows]),
                             ("numpy CPU time/strike", [r["cpu_numpy"] for r in rows]),
                             ("engine wall cost / bench scene's, same rounds",
                              [r["base"] / r["rate"] for r in rows]),
                             ("engine µs/strike", [1 / r["rate"] for r in rows]),
                             ("numpy µs/strike", [1 / r["numpy"] for r in rows]),
                             ("fine grid intervals", [r["grid"] for r in rows]),
                             ("evaluations/strike", [r["work"] for r in rows])):
            slope, local = fit_exponent(x, values)
            print(f"- {what} ~ {name}^{slope:.2f} (between neighbours: "
                  f"{', '.join(f'{v:.2f}' for v in local)})")


def plot(results, models, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    for ax, (name, xlabel) in zip(axes.flat[:3], (("modes", "modes"),
                                                  ("window", "window [s]"),
                                                  ("omega", "hub speed [rad/s]"))):
        rows = results.get(name, [])
        x = [r[name] for r in rows]
        ax.loglog(x, [r["rate"] for r in rows], "o-", label="bladestrike (certified)")
        ax.loglog(x, [r["numpy"] for r in rows], "s--", label="numpy, 12 samples/period")
        ax.set_xticks(x)
        ax.set_xticklabels([f"{v:g}" for v in x])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(xlabel)
        ax.set_ylabel("strikes/s")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    ax = axes.flat[3]
    bars = [(f"{r['label']}", r["rate"]) for r in results.get("outputs", [])]
    bars += [(f"{r['threads']} thread{'s' if r['threads'] > 1 else ''}", r["rate"])
             for r in results.get("threads", [])]
    bars += [(r["label"].split(",")[0], r["rate"]) for r in models]
    ax.barh([b[0] for b in bars], [b[1] for b in bars])
    ax.set_xscale("log")
    ax.set_xlabel("strikes (realizations) / s")
    ax.tick_params(axis="y", labelsize=7)
    fig.suptitle("campaigns/bench.toml, one setting changed at a time")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="few settings and strikes: checks that everything runs")
    ap.add_argument("--repeats", type=int, default=None, help="timed rounds (best of)")
    ap.add_argument("--budget", type=float, default=None,
                    help="seconds per timed call (sets the strike counts)")
    ap.add_argument("--reference", type=int, default=None,
                    help="strikes whose error is measured per row")
    ap.add_argument("--error-strikes", type=int, default=None,
                    help="strikes of the targets' error (at least 10,000 for the target)")
    ap.add_argument("--e2e-strikes", type=int, default=None,
                    help="strikes of the end-to-end command (the target's: 4,000,000)")
    ap.add_argument("--figure", default=None)
    ap.add_argument("--tables", default=None,
                    help="comma-separated tables to measure (default: all of "
                         + ", ".join(TABLES) + ")")
    ap.add_argument("--no-targets", action="store_true")
    ap.add_argument("--no-models", action="store_true")
    args = ap.parse_args(argv)
    defaults = ({"repeats": 1, "budget": 0.03, "reference": 20, "error_strikes": 200,
                 "e2e_strikes": 2000, "figure": None} if args.quick else
                {"repeats": 5, "budget": 0.25, "reference": 200, "error_strikes": 10_000,
                 "e2e_strikes": 1_000_000, "figure": str(ROOT / "docs/figures/scaling.png")})
    for k, v in defaults.items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    tables = QUICK_TABLES if args.quick else TABLES
    if args.tables is not None:
        tables = {k: tables[k] for k in args.tables.split(",") if k}
    scene = load_scene(SCENE)
    info = machine()
    t_start = time.perf_counter()
    print(f"{info['date']}, {info['cpu']} ({info['platform']}), {info['cores']} cores, "
          f"Python {info['python']}, numpy {info['numpy']}, numba {info['numba']}; load "
          f"average at start {', '.join(f'{v:.2f}' for v in os.getloadavg())}; "
          f"best of {args.repeats}, about {args.budget:g} s per timed call; "
          f"OpenBLAS threads set: {blas_threads(2)}")
    strikes = Strikes(scene, 200_000 if not args.quick else TABLED)
    results = {}
    for name, values in tables.items():
        results[name] = []
        for v in values:
            cfg = dict(BASE)
            if name == "outputs":
                cfg["outputs"] = OUTPUTS[v]
            else:
                cfg[name] = v
            label = v if name == "outputs" else f"{v:g}"
            results[name].append(measure(scene, strikes, cfg, args, label))
    models = [] if args.no_models else measure_models(scene, strikes, args)
    targets = None if args.no_targets else measure_targets(scene, strikes, args)
    numba.set_num_threads(2)

    print(f"\n## Scaling (engine: strike_many, certified peak search, rtol "
          f"{scene.model.peak_rtol:g}; baseline: numpy, {NUMPY_SAMPLES} samples per fastest "
          f"period)")
    print(f"\nOne setting changed at a time from {SCENE.name}: {BASE['modes']} modes, window "
          f"{BASE['window']:g} s, omega {BASE['omega']:g} rad/s, tip maximum, 2 threads "
          "(numba and OpenBLAS alike).")
    for name, rows in results.items():
        print_table(name, rows)
    print("\n### Growth (least-squares exponent of the log-log fit)\n")
    print_growth(results)
    if models:
        print("\n### Impact models and sequences (tip and root maxima, 2 threads)\n")
        print("| kernel | strikes (realizations)/s | µs each | baseline: restitution "
              "kernel, same strikes/s | kernel / baseline |\n|---|---:|---:|---:|---:|")
        for r in models:
            base = r.get("base")
            extra = (f" ({r['per_strike']:,.0f} strikes/s)" if "per_strike" in r else "")
            ratio = "—" if base is None else f"{r['rate'] / base:.3f}"
            print(f"| {r['label']} | {r['rate']:,.0f}{extra} | {1e6 / r['rate']:,.1f} | "
                  f"{'—' if base is None else f'{base:,.0f}'} | {ratio} |")
    if targets:
        tg = targets
        print(f"\n### Targets (issue 13), {SCENE.name}, 2 threads\n")
        print("| target | reached | met |\n|---|---:|---|")
        print(f"| kernel in process >= {TARGETS['kernel']:,} strikes/s | "
              f"{tg['kernel']:,.0f} ({tg['kernel_strikes']:,} strikes) | "
              f"{'yes' if tg['kernel'] >= TARGETS['kernel'] else 'no'} |")
        print(f"| end to end `bladestrike run {SCENE.name} --strikes "
              f"{args.e2e_strikes:,}` >= {TARGETS['end_to_end']:,} strikes/s | "
              f"{tg['e2e']:,.0f} | {'yes' if tg['e2e'] >= TARGETS['end_to_end'] else 'no'} |")
        # The command cannot be timed in turns with the baseline: against the faster of
        # the baseline's runs before and after it (the smaller, safer lead).
        fastest = max(tg["numpy"], tg["numpy_after"], tg["numpy1"], tg["numpy1_after"])
        lead = tg["e2e"] / fastest
        m = tg["error_strikes"]
        print(f"| end to end / numpy >= {TARGETS['lead']:g}x | {lead:.2f}x (numpy on 2 / 1 "
              f"BLAS threads {tg['numpy']:,.0f} / {tg['numpy1']:,.0f} strikes/s before the "
              f"command, {tg['numpy_after']:,.0f} / {tg['numpy1_after']:,.0f} after: the "
              f"fastest taken; kernel / numpy on 2 threads, timed in turns, "
              f"{tg['kernel'] / tg['numpy']:.2f}x, on 1 {tg['kernel'] / tg['numpy1']:.2f}x) | "
              f"{'yes' if lead >= TARGETS['lead'] else 'no'} |")
        print(f"| max rel. error of max_tip_deflection <= {TARGETS['error']:g} over >= 10,000 "
              f"strikes | {tg['error']:.1e} over {tg['error_strikes']:,} (numpy "
              f"{tg['numpy_error']:.1e}; reference {tg['reference_samples']} samples/period) | "
              f"{'yes' if tg['error'] <= TARGETS['error'] and m >= 10_000 else 'no'} |")
    print(f"\nrun time {time.perf_counter() - t_start:.0f} s; load average at end "
          f"{', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    if args.figure:
        plot(results, models, args.figure)
        print(f"picture: {args.figure}")
    return results, models, targets


if __name__ == "__main__":
    main()
