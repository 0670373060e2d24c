"""Paper Fig. 10's sweep with re-contacts followed: max tip deflection and total impulse
against particle mass (omega = 5 rad/s, a = 5 m, t_I = 1 s, 7 modes, 5 s window).

    python benchmarks/recontact_sweep.py [--out docs/figures/recontact_fig10.png]

For each mass the single impact of the paper (re-contact off) is set against the
sequence (re-contact on, particle followed for 0.2 rad of rotation, i.e. 40 ms, and for
the whole of a quarter turn, pi/2 rad = 314 ms), for e = 1 (the paper's Fig. 10) and e = 0.
Prints a table and the number of contacts; writes the picture.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from bladestrike import PAPER_BEAM, rotating_solution
from bladestrike.model.impact import Recontact
from bladestrike.strikes.sequence import sequence_many


def sweep(masses, restitution, follow, solution):
    """Max tip deflection [m], total impulse [N s], contacts and truncation flags per mass."""
    count = masses.size
    r = sequence_many(solution, np.arange(count + 1), 0.0, 5.0, masses, restitution,
                      window=5.0, recontact=follow, peaks=("tip",))
    return r["max_tip_deflection"], r["impulse"], r["contacts"], r["recontact_truncated"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/figures/recontact_fig10.png")
    parser.add_argument("--count", type=int, default=61)
    args = parser.parse_args()
    sol = rotating_solution(PAPER_BEAM, 7, 5.0)
    masses = np.logspace(-3, 2, args.count)
    followings = {"single impact (paper)": False,
                  "re-contact, 0.2 rad (40 ms)": Recontact(angle=0.2),
                  "re-contact, pi/2 rad (314 ms)": Recontact(angle=np.pi / 2, max_contacts=1000)}
    results = {}
    for follow in followings.values():           # load the compiled kernels before timing
        sweep(masses[:2], 1.0, follow, sol)
    for e in (1.0, 0.0):
        for label, follow in followings.items():
            t0 = time.perf_counter()
            results[e, label] = sweep(masses, e, follow, sol)
            dt = time.perf_counter() - t0
            tip, imp, contacts, cut = results[e, label]
            print(f"e = {e:g}, {label:32s}: {dt * 1e3 / masses.size:7.2f} ms/strike (warm), "
                  f"contacts {contacts.min()}..{contacts.max()}, truncated {cut.sum()}/{cut.size}")
    print()
    print(f"{'mass [kg]':>10s}" + "".join(f"  {'e=' + format(e, 'g') + ' ' + k[:13]:>28s}"
                                          for e in (1.0, 0.0) for k in followings))
    for i in range(0, masses.size, max(1, masses.size // 12)):
        row = f"{masses[i]:10.4g}"
        for e in (1.0, 0.0):
            for label in followings:
                tip, imp, contacts, cut = results[e, label]
                flag = "*" if cut[i] else " "
                row += f"  {tip[i]:9.4g} m {imp[i]:9.4g} Ns {contacts[i]:3d}{flag}"
        print(row)
    print("(* : a particle still in reach of the beam when it was dropped)")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    styles = dict(zip(followings, ("k-", "C0--", "C3-")))
    for col, e in enumerate((1.0, 0.0)):
        for label in followings:
            tip, imp, contacts, cut = results[e, label]
            axes[0, col].loglog(masses, tip, styles[label], label=label)
            axes[1, col].loglog(masses, imp, styles[label], label=label)
        axes[0, col].set_title(f"e = {e:g}" + (" (paper Fig. 10)" if e == 1 else ""))
        axes[1, col].set_xlabel("particle mass m [kg]")
    axes[0, 0].set_ylabel("max tip deflection [m]")
    axes[1, 0].set_ylabel("total impulse [N s]")
    axes[0, 0].legend(fontsize=8)
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Paper beam, omega = 5 rad/s, a = 5 m, 7 modes, 5 s window: "
                 "single impact vs re-contacts followed")
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
