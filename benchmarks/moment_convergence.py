"""Root moment against the mode count on the NREL 5-MW blade, against a finite-element model.

The bird masses of campaigns/nrel5mw_birdstrike.toml, one soft-body pulse each (half-sine,
e = 0, the bird at rest) on the leading edge at ``--location`` (default 45 m), chordwise at
12.1 rpm, 2 s window, with the scene's modal damping (``--damping`` to change it): the max
root moment by force summation (the engine's) and, in brackets, by the curvature of the Ritz
sum (sampled 24 times a period of the fastest mode), and the max root shear, for n = 10 ...
160 modes; then the consistent root reactions of the Hermite finite-element model of
tests/fe_beam.py (no bladestrike import there; its modes below 3 kHz) at two meshes, with the
engine's impulse and pulse duration. Prints Markdown tables [kN m], [kN].

    python benchmarks/moment_convergence.py [--location 45] [--damping 0] [--modes 10 ...]
"""

import argparse
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np

from bladestrike import rotating_solution, strike_many
from bladestrike.model.force_summation import curvature_coefficients
from bladestrike.scene.parsing import load_scene
from bladestrike.strikes.free_response import response_series

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from fe_beam import FEBeam, pulse_response  # noqa: E402

MASSES = (0.085, 0.35, 0.70, 1.15, 1.85, 2.75, 3.65)


def engine(blade, n, omega, location, window, damping):
    """Per mass: (impulse, width, max root moment by force summation, by curvature, max
    root shear)."""
    sol = rotating_solution(blade, n, omega, "chordwise")
    count = len(MASSES)
    r = strike_many(sol, np.full(count, location), np.array(MASSES), 0.0, window=window,
                    impact="pulse", peaks=("root", "shear"), modal=True, damping=damping)
    # The curvature form over the free phase after the pulse (its maxima lie there).
    coef = curvature_coefficients(sol, [0.0])
    tau = np.linspace(0.0, window, int(window * sol.frequencies[-1] / np.pi * 12) + 1)
    curv = np.abs(response_series(sol, r["modal"], coef, tau, damping)[:, 0])
    keep = tau[None, :] >= r["contact_duration"][:, None]
    return (r["impulse"], r["contact_duration"], r["max_root_moment"], (curv * keep).max(1),
            r["max_root_shear"])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--location", type=float, default=45.0)
    p.add_argument("--modes", type=int, nargs="+", default=[10, 20, 40, 80, 160])
    p.add_argument("--elements", type=int, nargs="+", default=[200, 400])
    p.add_argument("--damping", type=float, default=None,
                   help="modal damping ratio of every mode (default: the scene's)")
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")          # the scene's StructuralTwistWarning
    path = ROOT / "campaigns" / "nrel5mw_birdstrike.toml"
    scene = load_scene(path)
    blade, window = scene.beam, scene.window
    omega = float(tomllib.loads(path.read_text())["rotor"]["omega"])
    damping = scene.model.damping[0] if args.damping is None else args.damping
    rows = {n: engine(blade, n, omega, args.location, window, damping) for n in args.modes}
    impulse, width = rows[args.modes[-1]][:2]
    table = (blade.stations("span"), blade.stations("rho"), blade.bending_stiffness("chordwise"))
    fe = {}
    for elements in args.elements:
        model = FEBeam(table=table, hub_radius=blade.hub_radius, n_elements=elements)
        fe[f"FE {model.n_elements} el."] = [
            pulse_response(model, omega, args.location, j, w, window, damping=damping)
            for j, w in zip(impulse, width)]
    print(f"a = {args.location} m, omega = {omega} rad/s, window {window} s, damping {damping}")
    for title, key in (("max root moment [kN m], force summation (curvature)", 2),
                       ("max root shear [kN]", 4)):
        print(f"\n{title}\n\n| n | " + " | ".join(f"{m} kg" for m in MASSES) + " |")
        print("|---:|" + "---:|" * len(MASSES))
        for n, row in rows.items():
            cells = (f"{f / 1e3:.3f} ({c / 1e3:.3f})" for f, c in zip(row[2], row[3])) \
                if key == 2 else (f"{v / 1e3:.2f}" for v in row[4])
            print(f"| {n} | " + " | ".join(cells) + " |")
        name = "max_root_moment" if key == 2 else "max_root_shear"
        for label, out in fe.items():
            print(f"| {label}, {out[0]['modes']} modes | " + " | ".join(
                f"{o[name] / 1e3:.3f}" for o in out) + " |")


if __name__ == "__main__":
    main()
