"""Every shipped scene end to end, against the bench scene in the same run.

For each scene (campaigns/bench.toml first, the baseline; the README's example scene,
read from README.md's TOML block; every other scene in campaigns/), ``bladestrike run
SCENE --strikes N --quiet`` in a new process as a user runs it, after one small warm-up
run that loads the kernels from numba's cache: wall time, strikes/s, and the bench scene's
rate over the scene's (how many times slower it is). Prints a markdown table.

    python benchmarks/scenes_bench.py [--scale 1.0]

``--scale`` multiplies every scene's strike count (a scene's count is set so that it runs
for about 5-20 s on a 2-core machine).
"""

import argparse
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: (scene, strikes): the bench scene first, the baseline of the ratios.
SCENES = (("campaigns/bench.toml", 2_000_000), ("README.md example", 20_000),
          ("campaigns/birdstrike.toml", 5_000), ("campaigns/nrel5mw_birdstrike.toml", 400),
          ("campaigns/spinup_birdstrike.toml", 100))


def readme_scene(folder):
    """The README's example scene (its first TOML block) as a file in ``folder``."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S).group(1)
    path = Path(folder) / "example.toml"
    path.write_text(block)
    return path


def timed_run(scene, strikes, out):
    """Seconds of ``bladestrike run scene --strikes N --quiet`` in a new process."""
    cmd = [sys.executable, "-m", "bladestrike", "run", str(scene), "--out", str(out),
           "--strikes", str(strikes), "--quiet"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scale", type=float, default=1.0)
    args = p.parse_args(argv)
    print(f"{date.today()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}; warm numba cache")
    print("| scene | strikes | wall [s] | strikes/s | bench scene / this |")
    print("|---|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        base = None
        for i, (name, count) in enumerate(SCENES):
            scene = readme_scene(tmp) if name.startswith("README") else ROOT / name
            strikes = max(1, int(count * args.scale))
            timed_run(scene, min(strikes, 64), Path(tmp) / f"warm-{i}")
            seconds = timed_run(scene, strikes, Path(tmp) / f"run-{i}")
            rate = strikes / seconds
            base = base or rate
            print(f"| {name} | {strikes:,} | {seconds:.2f} | {rate:,.0f} | {base / rate:,.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
