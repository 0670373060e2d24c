"""The run-up picture of docs/speed-profiles.md: max tip deflection and impulse against
strike time over the spin-up of campaigns/spinup_birdstrike.toml.

    PYTHONPATH=src python benchmarks/spinup_figure.py [STRIKES]

Runs the scene's first STRIKES rows (default 400, its count) and writes
docs/figures/spinup_strike_time.png.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from bladestrike.campaign.rows import compute_rows  # noqa: E402
from bladestrike.scene.parsing import load_scene

ROOT = Path(__file__).resolve().parent.parent


def main(count):
    scene = load_scene(ROOT / "campaigns" / "spinup_birdstrike.toml")
    rows = compute_rows(scene, scene.seed, 0, count)
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    t = rows["time"]
    colour = rows["location"]
    axes[0].plot(sorted(t), scene.profile.speed(sorted(t))[0], "k-")
    axes[0].set_ylabel("omega(t_I) [rad/s]")
    axes[0].set_title(f"{scene.profile.describe()}: {count} strikes, a in [2.5, 5] m, "
                      f"m = 0.1 kg, e = 1")
    for ax, key, label in ((axes[1], "max_tip_deflection", "max |tip deflection| [m]"),
                           (axes[2], "impulse", "impulse [N s]")):
        points = ax.scatter(t, rows[key], c=colour, s=8, cmap="viridis")
        ax.set_ylabel(label)
    axes[1].plot(sorted(t), abs(rows["tip_before_impact"][t.argsort()]), "r-", lw=0.8,
                 label="|tip before impact| (profile alone)")
    axes[1].legend(loc="upper left", fontsize=8)
    axes[2].set_xlabel("strike time t_I [s]")
    fig.colorbar(points, ax=axes[1:], label="impact location a [m]")
    out = ROOT / "docs" / "figures" / "spinup_strike_time.png"
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 400)
