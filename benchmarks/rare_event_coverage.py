"""Coverage of the rare-event intervals: every method of ``bladestrike probability``,
many seeds, against a crude Monte Carlo truth computed here.

The scene is campaigns/bench.toml with a 0.5 s window (docs/risk.md#rare-exceedances). Two
events of its tip deflection: ``max_tip_deflection>2.6`` (P ~ 5e-7) and
``max_tip_deflection>1.3`` (P ~ 1e-3).

Stages (each resumable: what is done is kept in ``--dir``):

``truth``
    crude Monte Carlo of the scene in chunks of 4,000,000 strikes, chunk i drawn from
    ``SeedSequence(TRUTH_SEED, spawn_key=(i,))`` through the same standard normal mapping as
    the methods; per chunk, the exceedance counts of both events are kept. ``--strikes``
    sets the total (default 2.2e9: about 1,100 exceedances of the rare event, a truth whose
    own cov is 3 %, a third of the methods' target cov of 0.1).
``reference``
    a second truth of the rare event, stratified: the impulse of the restitution impact,
    J = (1 + e) m v m_eff / (m + m_eff), grows with the mass and the restitution, and the
    tip response is J times the unit-impulse response of the location, so no strike with
    z_mass <= 3 (mass <= 0.448 kg) passes 2.6 m if the tip maximum at mass 0.448 kg and
    e = 1, over 4,501 locations across the scene's range, stays below it (checked here,
    2.09 m). P = Phi(-3) P(event | z_mass > 3), the latter by crude Monte Carlo of the
    conditional (z_mass drawn from the normal tail, the others as they are): 5e7 strikes for
    a cov of 0.7 %, against 2.2e9 for 3 % unconditionally.
``study``
    ``scene_probability`` for each method, event and seed 1..``--seeds`` (default 40),
    default options but the method; each result is kept as one JSON line.
``regions``
    a scene with two failure regions (UNION): crude Monte Carlo of 1e8 strikes (each part
    and the union), then 20 seeds of each method on the union, and their table.
``table``
    per method and event: intervals that contain the truth, mean estimate / truth, the
    scatter of the estimates (their relative standard deviation), the mean cov the method
    reported, mean strikes and seconds; and the truth with its own cov. Markdown, as in
    docs/risk.md.

    python benchmarks/rare_event_coverage.py truth [--strikes 2.2e9] [--dir DIR]
    python benchmarks/rare_event_coverage.py reference
    python benchmarks/rare_event_coverage.py study [--seeds 40] [--methods subset importance]
    python benchmarks/rare_event_coverage.py table
    python benchmarks/rare_event_coverage.py regions

Against an earlier version: ``PYTHONPATH=OLD/src python benchmarks/rare_event_coverage.py
study --name baseline --seeds 10`` runs the same study with the checkout OLD's package, and
``table --name baseline`` prints it; ``cost --baseline-src OLD/src [--seeds 10]`` times
default runs of both, interleaved in new processes, and prints the ratios.
"""

import argparse
import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "campaigns" / "bench.toml"
EVENTS = ("max_tip_deflection>2.6", "max_tip_deflection>1.3")
#: Two failure regions: heavy birds near the tip (deflection) and light particles that
#: rebound fast (particle speed), on opposite sides of the mass axis; each P ~ 1e-5.
UNION = (("max_tip_deflection", 2.06), ("particle_velocity", 45.3))
UNION_STRIKES = 100_000_000
COLUMN = "max_tip_deflection"
TRUTH_SEED = 20261223
CHUNK = 4_000_000


def scene():
    """campaigns/bench.toml with a 0.5 s window."""
    from bladestrike.scene import parse_scene

    text = SCENE.read_text()
    if "duration = 5.0" not in text:
        raise SystemExit(f"{SCENE}: its window is no longer 'duration = 5.0'; update this script")
    return parse_scene(text.replace("duration = 5.0", "duration = 0.5"))


def thresholds():
    return [float(e.split(">")[1]) for e in EVENTS]


def truth(root, strikes, name="truth", union=False):
    """Crude Monte Carlo counts, chunk by chunk, into root/NAME.jsonl: of both EVENTS, or
    (``union``) of UNION's two conditions and of their union."""
    from bladestrike.campaign.rows import outputs_at
    from bladestrike.risk.probability import _Model

    model = _Model(scene(), UNION if union else ((COLUMN, 0.0),))
    path = root / f"{name}.jsonl"
    done = {json.loads(line)["chunk"] for line in path.read_text().splitlines()} \
        if path.exists() else set()
    chunks = math.ceil(strikes / CHUNK)
    values = np.array(thresholds())
    for i in range(chunks):
        if i in done:
            continue
        t0 = time.perf_counter()
        rng = np.random.default_rng(np.random.SeedSequence(TRUTH_SEED, spawn_key=(i,)))
        z = rng.standard_normal((CHUNK, model.d))
        if union:
            out = outputs_at(model.scene, model.inputs(z))
            hits = [out[c] > v for c, v in UNION]
            counts = np.array([h.sum() for h in hits] + [(hits[0] | hits[1]).sum()])
        else:
            counts = (model(z)[:, None] > values).sum(axis=0)
        record = {"chunk": i, "strikes": CHUNK, "counts": counts.tolist(),
                  "seconds": time.perf_counter() - t0}
        with open(path, "a") as f:
            f.write(json.dumps(record) + "\n")
        print(f"chunk {i + 1}/{chunks}: {counts.tolist()} ({record['seconds']:.2f} s)",
              flush=True)


STRATUM = 3.0
REFERENCE_STRIKES = 50_000_000


def reference(root):
    """The stratified truth of the rare event (module docstring) into root/reference.json."""
    from scipy import stats

    from bladestrike.risk.probability import _Model

    sc = scene()
    event = EVENTS[0]
    value = thresholds()[0]
    model = _Model(sc, ((COLUMN, 0.0),))
    mass = model.names.index("mass")
    # The bound: every input at its most severe but the mass at the stratum's edge.
    loc = sc.distributions["location"]
    a = np.linspace(loc.ppf(0.0), loc.ppf(1.0), 4501)
    edge = {"time": np.zeros(a.size), "location": a,
            "mass": np.full(a.size, sc.distributions["mass"].ppf(stats.norm.cdf(STRATUM))),
            "restitution": np.full(a.size, sc.distributions["restitution"].ppf(1.0)),
            "omega": np.full(a.size, sc.distributions["omega"].p["value"])}
    from bladestrike.campaign.rows import outputs_at

    bound = float(outputs_at(model.scene, edge)[COLUMN].max())
    if not bound < 0.95 * value:
        raise SystemExit(f"the stratum z_mass <= {STRATUM} can reach {bound:.3f} m: no bound")
    tail = stats.norm.sf(STRATUM)
    rng = np.random.default_rng(np.random.SeedSequence(TRUTH_SEED + 1))
    k = n = 0
    t0 = time.perf_counter()
    while n < REFERENCE_STRIKES:
        z = rng.standard_normal((2_000_000, model.d))
        z[:, mass] = stats.norm.isf(rng.random(z.shape[0]) * tail)
        k += int((model(z) > value).sum())
        n += z.shape[0]
    out = {"event": event, "probability": tail * k / n, "cov": 1.0 / math.sqrt(k),
           "strikes": n, "hits": k, "bound": bound, "seconds": time.perf_counter() - t0}
    (root / "reference.json").write_text(json.dumps(out) + "\n")
    print(out)


#: One default run in a new process: its strikes and seconds (the scene's reading and the
#: run, not the interpreter's start), printed as JSON.
ONE_RUN = """
import json, sys, time
sys.path.insert(0, {bench!r})
from rare_event_coverage import scene
from bladestrike.risk.probability import scene_probability
sc = scene()
t0 = time.perf_counter()
r = scene_probability(sc, {event!r}, {method!r}, seed={seed})
print(json.dumps({{"evaluations": r["evaluations"], "seconds": time.perf_counter() - t0}}))
"""


def cost(root, baseline_src, seeds, methods):
    """Default runs of this checkout against another's (``baseline_src``, its src folder),
    interleaved in new processes on the same machine: median strikes and seconds, and
    their ratios, per event and method (warm numba caches: one run of each first)."""
    import os
    import subprocess

    def one(src, event, method, seed):
        env = {**os.environ, "PYTHONPATH": str(src)}
        code = ONE_RUN.format(bench=str(ROOT / "benchmarks"), event=event, method=method,
                              seed=seed)
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True, timeout=3600)
        return json.loads(done.stdout.splitlines()[-1])

    trees = {"this": ROOT / "src", "baseline": Path(baseline_src)}
    for src in trees.values():
        one(src, EVENTS[1], "subset", 0)
    print("| event | method | strikes (this / baseline) | seconds (this / baseline) |")
    print("|---|---|---:|---:|")
    for event in EVENTS[::-1]:
        for method in methods:
            got = {k: [] for k in trees}
            for seed in range(1, seeds + 1):
                for k, src in trees.items():
                    got[k].append(one(src, event, method, seed))
            med = {k: {q: float(np.median([r[q] for r in v])) for q in ("evaluations",
                                                                          "seconds")}
                   for k, v in got.items()}
            this, base = med["this"], med["baseline"]
            print(f"| `{event}` | {method} | {this['evaluations']:,.0f} / "
                  f"{base['evaluations']:,.0f} = {this['evaluations'] / base['evaluations']:.2f}"
                  f" | {this['seconds']:.2f} / {base['seconds']:.2f} = "
                  f"{this['seconds'] / base['seconds']:.2f} |", flush=True)


def union_events():
    """The two conditions of UNION and their union, as --event spells them."""
    parts = [f"{c}>{v:g}" for c, v in UNION]
    return (*parts, "|".join(parts))


def truth_estimates(root, name="truth", events=EVENTS):
    """{event: (P, cov, strikes, seconds)} from root/NAME.jsonl."""
    path = root / f"{name}.jsonl"
    if not path.exists():
        raise SystemExit(f"{path}: no truth yet (run the truth or regions stage first)")
    records = [json.loads(line) for line in path.read_text().splitlines()]
    n = sum(r["strikes"] for r in records)
    seconds = sum(r["seconds"] for r in records)
    out = {}
    for j, event in enumerate(events):
        k = sum(r["counts"][j] for r in records)
        p = k / n
        out[event] = (p, math.sqrt((1 - p) / (n * p)) if k else math.inf, n, seconds)
    return out


def _done(path):
    if not path.exists():
        return {}
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    return {(r["event"], r["method"], r["seed"]): r for r in rows}


def study(root, seeds, methods, name="study", events=EVENTS[::-1], options=None):
    """scene_probability for every event, method and seed into root/NAME.jsonl."""
    from bladestrike.risk.probability import scene_probability

    sc = scene()
    path = root / f"{name}.jsonl"
    done = _done(path)
    for event in events:
        for seed in range(1, seeds + 1):
            for method in methods:
                if (event, method, seed) in done:
                    continue
                t0 = time.perf_counter()
                extra = options if method == "subset" and options else {}
                r = scene_probability(sc, event, method, seed=seed, **extra)
                record = {"event": event, "method": method, "seed": seed,
                          "seconds": time.perf_counter() - t0,
                          **{k: r.get(k) for k in ("probability", "cov", "ci95_low",
                                                   "ci95_high", "evaluations", "interval",
                                                   "replicates")},
                          "components": len(r["density"]["shifts"]) if "density" in r else None}
                with open(path, "a") as f:
                    f.write(json.dumps(record) + "\n")
                print(f"{event} {method} seed {seed}: {r['probability']:.4g} "
                      f"(cov {r['cov']:.3f}, {r['evaluations']:,} strikes, "
                      f"{record['seconds']:.1f} s)", flush=True)


def table(root, name="study", truth_name="truth", events=EVENTS):
    """The coverage table (module docstring), markdown."""
    truths = truth_estimates(root, truth_name, events)
    runs = list(_done(root / f"{name}.jsonl").values())
    ref = root / "reference.json"
    refs = {}
    if ref.exists() and events == EVENTS:
        r = json.loads(ref.read_text())
        refs[r["event"]] = (r["probability"], r["cov"])
    print("| event | truth | method | seeds | intervals that contain the truth "
          "| mean / truth | scatter (cov) | mean reported cov | strikes | seconds |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for event in events:
        p, cov, n, _ = truths[event]
        kinds = [(p, f"{p:.4g} (crude, cov {cov:.3f}, {n:.3g} strikes)")]
        if event in refs:
            kinds.append((refs[event][0], f"{refs[event][0]:.4g} (stratified, cov "
                                           f"{refs[event][1]:.3f})"))
        for (p, label), method in ((k, m) for k in kinds
                                   for m in sorted({r["method"] for r in runs})):
            rs = [r for r in runs if r["event"] == event and r["method"] == method]
            if not rs:
                continue
            est = np.array([r["probability"] for r in rs])
            inside = sum(r["ci95_low"] <= p <= r["ci95_high"] for r in rs)
            cell = event.replace("|", "\\|")
            print(f"| `{cell}` | {label} | {method} | "
                  f"{len(rs)} | {inside} of {len(rs)} | {est.mean() / p:.3f} | "
                  f"{est.std(ddof=1) / est.mean():.3f} | "
                  f"{np.mean([r['cov'] for r in rs]):.3f} | "
                  f"{np.mean([r['evaluations'] for r in rs]):,.0f} | "
                  f"{np.mean([r['seconds'] for r in rs]):.1f} |")
            if method == "importance" and rs[0].get("components"):
                print(f"<!-- shifted components of the importance density: "
                      f"{sorted(r['components'] for r in rs)} -->")
    for event in events:
        p, cov, n, seconds = truths[event]
        print(f"\ntruth of `{event}`: {p:.4g}, cov {cov:.4f}, {n:,} strikes in {seconds:,.0f} s "
              f"({n / seconds:,.0f} strikes/s)")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("stage", choices=("truth", "reference", "study", "table", "regions",
                                     "cost"))
    p.add_argument("--baseline-src", default=None,
                   help="cost: the src folder of the checkout to compare with")
    p.add_argument("--dir", default=str(ROOT / "benchmarks" / "coverage-study"))
    p.add_argument("--strikes", type=float, default=2.2e9)
    p.add_argument("--seeds", type=int, default=40)
    p.add_argument("--methods", nargs="+", default=["subset", "importance"])
    p.add_argument("--pilot-runs", type=int, default=None,
                   help="subset's --pilot-runs in study and regions (default: its default)")
    p.add_argument("--name", default="study",
                   help="the study's file in --dir (study: NAME.jsonl; table: its rows)")
    args = p.parse_args(argv)
    root = Path(args.dir)
    root.mkdir(parents=True, exist_ok=True)
    print(f"# {platform.processor() or platform.machine()}, {time.strftime('%Y-%m-%d')}",
          file=sys.stderr)
    options = {"pilot_runs": args.pilot_runs} if args.pilot_runs else None
    if args.stage == "truth":
        truth(root, int(args.strikes))
    elif args.stage == "reference":
        reference(root)
    elif args.stage == "study":
        study(root, args.seeds, args.methods, args.name, options=options)
    elif args.stage == "table":
        table(root, args.name)
    elif args.stage == "cost":
        if not args.baseline_src:
            p.error("cost needs --baseline-src")
        cost(root, args.baseline_src, min(args.seeds, 10), args.methods)
    else:
        truth(root, UNION_STRIKES, "regions_truth", union=True)
        name = args.name if args.name != "study" else "regions"
        study(root, min(args.seeds, 20), args.methods, name, union_events()[2:], options)
        table(root, name, "regions_truth", union_events())


if __name__ == "__main__":
    main()
