"""How the restitution model's results change with the number of modes (docs/impact-models.md).

The paper's case: Table 1 beam, chordwise, omega = 5 rad/s, a = 5 m, m = 0.1 kg, e = 1,
t_I = 1 s, maxima over a 5 s window. Prints a Markdown table.

    python benchmarks/mode_count.py
"""

from bladestrike import PAPER_BEAM, rotating_solution, strike


def main():
    print("| modes | G rho L | impulse [N s] | particle velocity [m/s] | max tip deflection [m] "
          "| time of max [s] | max root moment [N m] |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n in (3, 7, 20, 40):
        sol = rotating_solution(PAPER_BEAM, n, 5.0)
        r = strike(sol, 5.0, 0.1, 1.0)
        g = (2 * 25.0 / r.particle_velocity - 1) / 0.1 * PAPER_BEAM.mass  # from eq. 16
        print(f"| {n} | {g:.4f} | {r.impulse:.6f} | {r.particle_velocity:.6f} | "
              f"{r.max_tip_deflection:.6f} | {r.time_of_max:.6f} | {r.max_root_moment:.2f} |")


if __name__ == "__main__":
    main()
