"""Cold and warm wall times of bladestrike commands, per impact model.

Cold: a new process with a fresh, empty numba cache directory (NUMBA_CACHE_DIR), so every
kernel the command uses compiles. Warm: new processes on the cache the cold run filled,
so every kernel loads from disk. Each command starts from an empty cache of its own, so a
command's cold time counts only what it compiles itself (kernels compile on first use:
a restitution strike compiles no contact, pulse or sequence code). Also measured: the
cold `bladestrike compile` (every kernel into the cache) and a strike after it.

    python benchmarks/startup_bench.py [--warm-runs 3] [--json]
"""

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STRIKE = ["strike", "--omega", "5", "--location", "4", "--mass", "0.1", "--restitution", "0.5",
          "--json"]
COMMANDS = {
    "strike (restitution)": STRIKE,
    "strike --impact contact": STRIKE + ["--impact", "contact"],
    "strike --impact pulse": STRIKE + ["--impact", "pulse"],
    "strike --recontact": STRIKE + ["--recontact"],
    "run campaigns/bench.toml --strikes 1000": ["run", str(ROOT / "campaigns" / "bench.toml"),
                                                "--strikes", "1000", "--quiet", "--out"],
}


def _run(args, env, out_dir=None):
    argv = [sys.executable, "-m", "bladestrike", *args]
    if out_dir is not None:
        argv.append(str(out_dir))
    t = time.perf_counter()
    subprocess.run(argv, env=env, check=True, capture_output=True)
    return time.perf_counter() - t


def _measure(args, warm_runs):
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"))
        needs_out = args[-1] == "--out"
        cold = _run(args, env, Path(tmp) / "out0" if needs_out else None)
        warm = [_run(args, env, Path(tmp) / f"out{i + 1}" if needs_out else None)
                for i in range(warm_runs)]
    return cold, statistics.median(warm)


def _after_compile(warm_runs):
    # `bladestrike compile` into an empty cache, then strikes of every model load from it.
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"))
        compile_time = _run(["compile"], env)
        strikes = [_run(COMMANDS["strike --impact contact"], env) for _ in range(warm_runs)]
    return compile_time, statistics.median(strikes)


def machine():
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--warm-runs", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import bladestrike"], check=True, capture_output=True)
    rows = {"import bladestrike": (None, time.perf_counter() - t)}
    for name, command in COMMANDS.items():
        rows[name] = _measure(command, args.warm_runs)
    compile_time, after = _after_compile(args.warm_runs)
    rows["compile (every kernel)"] = (compile_time, None)
    rows["strike --impact contact after compile"] = (None, after)
    head = {"date": datetime.date.today().isoformat(), "machine": machine(),
            "cores": os.cpu_count(), "python": platform.python_version()}
    if args.json:
        print(json.dumps({**head, "seconds": {k: {"cold": c, "warm": w}
                                              for k, (c, w) in rows.items()}}))
        return
    print(f"{head['date']}, {head['machine']}, {head['cores']} cores, Python {head['python']}")
    print("| command | cold (empty cache) [s] | warm (median) [s] |")
    print("|---|---|---|")
    for name, (cold, warm) in rows.items():
        print(f"| `{name}` | {'' if cold is None else f'{cold:.1f}'} | "
              f"{'' if warm is None else f'{warm:.2f}'} |")


if __name__ == "__main__":
    main()
