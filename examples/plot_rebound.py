#!/usr/bin/env python3
"""Draw e/e_dry against the Stokes number from the CSV of examples/07_immersed_rebound.cpp.

    immersed_rebound --target wall > rebound.csv
    python3 examples/plot_rebound.py rebound.csv rebound.png

Beside the simulated collisions it draws lubrication theory for the same film (the
program's `analytic_over_dry` column) and the fit of Legendre et al. (2006) to the
experiments of Joseph et al. (2001) and Gondret et al. (2002), e/e_dry = exp(-35/St), with
the experiments' threshold of no rebound, St about 10.
"""
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 3:
        sys.stderr.write("usage: plot_rebound.py REBOUND.csv OUT.png\n")
        return 2
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.stderr.write(f"plot_rebound.py: {argv[1]} holds no collisions\n")
        return 2
    st = [float(r["stokes"]) for r in rows]
    simulated = [float(r["restitution_over_dry"]) for r in rows]
    theory = [float(r["analytic_over_dry"]) for r in rows]
    lo, hi = min(st), max(st)
    fine = [lo * (hi / lo) ** (k / 399) for k in range(400)]
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.plot(fine, [math.exp(-35.0 / s) for s in fine], color="0.55", lw=2.5,
            label="experiments: fit exp(-35/St) (Legendre et al. 2006)")
    ax.axvline(10.0, color="0.55", ls=":", lw=1.2,
               label="experiments: no rebound below St ~ 10 (Joseph et al. 2001)")
    ax.plot(st, theory, color="tab:blue", lw=1.2, label="lubrication theory, same film")
    ax.plot(st, simulated, "o", mfc="none", color="tab:red", label="bedload, LubricatedSpringDashpot")
    ax.set_xscale("log")
    ax.set_xlabel(r"St = $\rho_p v d / (9 \eta)$")
    ax.set_ylabel(r"$e / e_\mathrm{dry}$")
    ax.set_ylim(-0.03, 1.05)
    ax.legend(loc="lower right", fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=130)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
