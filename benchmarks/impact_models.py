"""The three impact models side by side, for the paper's case; writes a picture and prints a table.

Paper's case: Table 1 beam, chordwise, omega = 5 rad/s, a = 5 m (tip), m = 0.1 kg, t_I = 0,
5 s window. Restitution and contact with e = 1 (the paper's elastic particle), the contact
spring at its default k_c = 1e5 N/m; the pulse (a soft body) with e = 0 and its default
half-sine of the substitute bird's duration.

    python benchmarks/impact_models.py [--out docs/figures/impact_models.png]
"""

import argparse
import warnings

import numpy as np

from bladestrike import PAPER_BEAM, LinearValidityWarning, rotating_solution, strike
from bladestrike.model.impact import ImpactModel

MODES = (3, 5, 7, 10, 20, 40, 80)
MODELS = (("restitution", ImpactModel("restitution"), 1.0),
          ("contact", ImpactModel("contact"), 1.0),
          ("pulse", ImpactModel("pulse"), 0.0))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs/figures/impact_models.png")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    warnings.simplefilter("ignore", LinearValidityWarning)
    results = {}
    for name, model, e in MODELS:
        for n in MODES:
            results[name, n] = strike(rotating_solution(PAPER_BEAM, n, 5.0), 5.0, 0.1, e,
                                      time=0.0, impact=model)
    print("| modes | " + " | ".join(f"{name} impulse [N s] | {name} max tip [m]"
                                     for name, _, _ in MODELS) + " |")
    print("|---:|" + "---:|" * (2 * len(MODELS)))
    for n in MODES:
        print(f"| {n} | " + " | ".join(f"{results[name, n].impulse:.4f} | "
                                       f"{results[name, n].max_tip_deflection:.4f}"
                                       for name, _, _ in MODELS) + " |")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for j, (name, _, e) in enumerate(MODELS):
        label = f"{name} (e = {e:g})"
        axes[0].semilogx(MODES, [results[name, n].impulse for n in MODES], "o-",
                         color=f"C{j}", label=label)
        axes[1].semilogx(MODES, [results[name, n].max_tip_deflection for n in MODES], "o-",
                         color=f"C{j}", label=label)
        t = np.linspace(0.0, 1.0, 2001)
        axes[2].plot(t, results[name, 40].tip_deflection(t), color=f"C{j}", label=label)
    axes[0].set_ylabel("impulse [N s]")
    axes[1].set_ylabel("max |tip deflection| over 5 s [m]")
    for ax in axes[:2]:
        ax.set_xlabel("number of modes")
        ax.minorticks_off()
        ax.set_xticks(MODES, [str(n) for n in MODES])
    axes[2].set_xlabel("time since impact [s]")
    axes[2].set_ylabel("tip deflection, 40 modes [m]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("paper's case: omega = 5 rad/s, a = 5 m, m = 0.1 kg; the rigid impact "
                 "falls with every mode added, the contact spring and the soft-body pulse "
                 "settle", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
