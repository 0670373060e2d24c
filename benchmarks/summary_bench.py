"""Reading campaigns back: time and peak memory of ``run``, ``summary`` and ``report``
against the rows, with pyarrow's plain read of the same columns as the baseline.

For each size N (strikes of campaigns/bench.toml), in new processes as a user runs them
(warm numba cache), prints the wall time [s] and peak resident memory [MiB] (GNU time's
%M) of

* ``bladestrike run campaigns/bench.toml --strikes N --quiet``;
* pyarrow reading every column of the campaign once, file by file (the baseline; nothing
  kept), the faster of two reads (the page cache then as warm as for the others);
* ``bladestrike summary DIR --json --threshold max_tip_deflection=0.3``;
* ``bladestrike report DIR --out page.html --threshold max_tip_deflection=0.3``;

and the ratio of summary's and report's times to the baseline's. The campaigns go to
``--dir`` (default: a temporary directory; 200,000,000 strikes take 20 GB) and are removed
after their row unless ``--keep``.

    python benchmarks/summary_bench.py [--sizes 1e6 1e7 1e8 2e8] [--dir DIR] [--keep]
"""

import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "campaigns" / "bench.toml"
THRESHOLD = "max_tip_deflection=0.3"
#: pyarrow's plain read of every column of every chunk, file by file, nothing kept.
BASELINE = """
import sys, pyarrow.parquet as pq
from pathlib import Path
rows = 0
for f in sorted(Path(sys.argv[1]).glob("part-*.parquet")):
    rows += pq.read_table(f).num_rows
print(rows)
"""


def measured(cmd):
    """(seconds, peak MiB) of one command in a new process, by GNU time."""
    done = subprocess.run(["/usr/bin/time", "-f", "%e %M", *cmd], capture_output=True,
                          text=True, cwd=ROOT)
    if done.returncode:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed:\n{done.stderr}")
    seconds, kib = done.stderr.strip().splitlines()[-1].split()
    return float(seconds), int(kib) / 1024


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=float, nargs="+", default=[1e6, 1e7])
    p.add_argument("--dir", default=None)
    p.add_argument("--keep", action="store_true")
    args = p.parse_args(argv)
    root = Path(args.dir or tempfile.mkdtemp(prefix="summary-bench-"))
    root.mkdir(parents=True, exist_ok=True)
    cli = [sys.executable, "-m", "bladestrike"]
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    print("| strikes | run s | run MiB | pyarrow read s | summary s | summary MiB | "
          "report s | report MiB | summary / read | report / read |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for size in args.sizes:
        n = int(size)
        out = root / f"bench-{n}"
        if not (out / "_SUCCESS").exists():
            shutil.rmtree(out, ignore_errors=True)
            run = measured([*cli, "run", str(SCENE), "--out", str(out), "--strikes", str(n),
                            "--quiet"])
        else:
            run = (float("nan"), float("nan"))
        # The baseline twice, the second counted: the files then sit in the page cache as
        # they do for the summary and report read after it.
        read = min(measured([sys.executable, "-c", BASELINE, str(out)]) for _ in range(2))
        summary = measured([*cli, "summary", str(out), "--json", "--threshold", THRESHOLD])
        report = measured([*cli, "report", str(out), "--out", str(root / "page.html"),
                           "--threshold", THRESHOLD])
        print(f"| {n:,} | {run[0]:.1f} | {run[1]:.0f} | {read[0]:.1f} | {summary[0]:.1f} | "
              f"{summary[1]:.0f} | {report[0]:.1f} | {report[1]:.0f} | "
              f"{summary[0] / read[0]:.2f} | {report[0] / read[0]:.2f} |", flush=True)
        if not args.keep:
            shutil.rmtree(out)


if __name__ == "__main__":
    main()
