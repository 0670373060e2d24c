"""Installed like a library: a wheel built from this checkout, installed with pip into a fresh
virtual environment that cannot import the source tree, runs `bladestrike paper` and
`bladestrike run` on the scenes it ships, from a directory outside the repository.

The new environment borrows the dependencies (numba, numpy, scipy, pandas, pyarrow,
matplotlib) from this interpreter's site-packages through a .pth file, written after the
wheel is installed; a .pth line adds a directory but does not run the .pth files inside it,
so this environment's editable install of bladestrike stays invisible there."""

import importlib.metadata
import importlib.util
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import tomllib
import venv
from pathlib import Path

import pandas as pd
import pytest

from limits import COMPILE_TIMEOUT, SUBPROCESS_TIMEOUT

ROOT = Path(__file__).resolve().parents[1]
IGNORED = (".git", ".venv", "venv", ".ci-venv", "build", "dist", "*.egg-info", "__pycache__",
           ".pytest_cache", ".hypothesis", "paper-figures", "*.nbi", "*.nbc")


def _run(cmd, **kw):
    # A build or a first run compiles: COMPILE_TIMEOUT, so that a hang fails the test.
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                          timeout=COMPILE_TIMEOUT, **kw)
    assert proc.returncode == 0, (
        f"{' '.join(map(str, cmd))} exited {proc.returncode}\n--- stdout\n{proc.stdout}\n"
        f"--- stderr\n{proc.stderr}")
    return proc.stdout


def _source_copy(dest):
    """The checkout's files (tracked and untracked, not ignored) copied to ``dest``: an
    in-tree build would reuse the checkout's build/ folder, whose stale modules land in the
    wheel."""
    try:
        names = subprocess.run(["git", "ls-files", "-z", "--cached", "--others",
                                "--exclude-standard"], cwd=ROOT, capture_output=True,
                               check=True, timeout=SUBPROCESS_TIMEOUT).stdout.decode().split("\0")
    except (OSError, subprocess.CalledProcessError):  # not a git checkout
        shutil.copytree(ROOT, dest, symlinks=True, ignore=shutil.ignore_patterns(*IGNORED))
        return
    for name in filter(None, names):
        src, dst = ROOT / name, dest / name
        if not src.is_symlink() and not src.is_file():  # deleted, not yet staged
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_symlink():  # src/bladestrike/scenes -> ../../campaigns
            os.symlink(os.readlink(src), dst)
        else:
            shutil.copy2(src, dst)


def _build_wheel(tmp_path):
    source = tmp_path / "source"
    _source_copy(source)
    wheels = tmp_path / "wheels"
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", wheels, source]
    try:  # the build backend of pyproject.toml, here (the [test] extra brings it): offline
        backend = (int(importlib.metadata.version("setuptools").split(".")[0]) >= 68
                   and importlib.util.find_spec("wheel") is not None)
    except importlib.metadata.PackageNotFoundError:
        backend = False
    if backend:
        cmd[4:4] = ["--no-build-isolation", "--no-index"]
    _run(cmd)
    (wheel,) = wheels.glob("bladestrike-*.whl")
    return wheel


def _dependency_dirs():
    """This interpreter's site-packages (and any others on its path), without any that
    holds a bladestrike package."""
    dirs = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"],
            *site.getsitepackages(),
            *(p for p in sys.path if Path(p).name in ("site-packages", "dist-packages"))]
    if site.ENABLE_USER_SITE:
        dirs.append(site.getusersitepackages())
    out = []
    for d in map(Path, dirs):
        if d.is_dir() and not (d / "bladestrike").exists() and d not in out:
            out.append(d)
    return out


# A build, an install and two commands that compile every kernel they run from an empty
# cache (102 s on 2 cores, 2026-12-24): longer than the suite's default limit.
@pytest.mark.timeout(3 * COMPILE_TIMEOUT)
def test_wheel_runs_paper_and_a_shipped_scene(tmp_path):
    wheel = _build_wheel(tmp_path)

    env_dir = tmp_path / "env"
    venv.create(env_dir, with_pip=True)
    bindir = env_dir / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / "python"
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "PYTHONSTARTUP")}
    env.update(NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"), PYTHONNOUSERSITE="1",
               PIP_DISABLE_PIP_VERSION_CHECK="1", MPLBACKEND="Agg")
    work = tmp_path / "work"  # not the repository
    work.mkdir()
    # Installed before the dependencies are visible: pip sees no other bladestrike.
    _run([python, "-m", "pip", "install", "--no-deps", "--no-index", "--quiet", wheel],
         cwd=work, env=env)
    purelib = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()"
                         "['purelib'])"], cwd=work, env=env).strip())
    (purelib / "_outer_dependencies.pth").write_text(
        "".join(f"{d}\n" for d in _dependency_dirs()))

    probe = ("import importlib.resources, bladestrike, numba, pyarrow\n"
             "from bladestrike.scene.shipped import shipped_scene\n"
             "scenes = importlib.resources.files('bladestrike') / 'scenes'\n"
             "assert shipped_scene() == scenes, (shipped_scene(), scenes)\n"
             "print(bladestrike.__file__)\n"
             "print(scenes / 'bench.toml')\n")
    package, bench = _run([python, "-c", probe], cwd=work, env=env).splitlines()
    package, bench = Path(package), Path(bench)
    assert package.resolve().is_relative_to(env_dir.resolve()), package
    assert bench.is_file() and bench.read_text() == (ROOT / "campaigns" / "bench.toml").read_text()

    exe = bindir / "bladestrike"
    figures = work / "figures"
    _run([exe, "paper", "--out", figures], cwd=work, env=env)
    names = sorted(p.stem for p in (ROOT / "campaigns" / "paper").glob("*.toml"))
    assert len(names) == 10
    for name in names:
        for ext in (".csv", ".png"):
            assert (figures / (name + ext)).stat().st_size > 0, name + ext
    assert (figures / "key_numbers.json").stat().st_size > 0

    campaign = work / "bench-run"
    _run([exe, "run", bench, "--out", campaign, "--strikes", 200, "--quiet"], cwd=work, env=env)
    df = pd.read_parquet(campaign)
    assert len(df) == 200
    assert sorted(df["strike_id"]) == list(range(200))
    outputs = tomllib.loads(bench.read_text())["outputs"]["columns"]
    assert set(outputs) <= set(df.columns)
    assert df["max_tip_deflection"].notna().all() and (df["impulse"] > 0).any()
