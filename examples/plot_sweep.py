#!/usr/bin/env python3
"""Figures of a bedload_sweep study, from its table (bedload_sweep collect) and its cases.

    python3 examples/plot_sweep.py SWEEP_OUT

writes into SWEEP_OUT:
  transport_law.png  q*(theta) of every finished case, with its standard error, beside the
                     classical transport laws: Meyer-Peter & Mueller (1948),
                     q* = 8 (theta - 0.047)^1.5, and Wong & Parker's (2006) correction of it,
                     q* = 3.97 (theta - 0.0495)^1.5;
  mu_of_I.png        mu(I) of every finished case's grain-dominated part (profiles.csv, part 1,
                     I > 0), each case a colour, with the paper's mu(I) (mu1 0.35, mu2 0.97, I0 0.69).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def meyer_peter_mueller(theta):
    return 8.0 * max(theta - 0.047, 0.0) ** 1.5


def wong_parker(theta):
    return 3.97 * max(theta - 0.0495, 0.0) ** 1.5


def number(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return math.nan
    return v


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_sweep.py SWEEP_OUT (the manifest's out, holding sweep.csv)")
    out = sys.argv[1]
    table = os.path.join(out, "sweep.csv")
    if not os.path.isfile(table):
        sys.exit(f"plot_sweep.py: no {table}: run 'bedload_sweep collect MANIFEST' first")
    with open(table, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "finished"]
    if not rows:
        sys.exit(f"plot_sweep.py: no finished case in {table}")

    theta = [number(r["shields"]) for r in rows]
    q = [number(r["transport_rate"]) for r in rows]
    q_se = [number(r["transport_rate_standard_error"]) for r in rows]
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    ax.errorbar(theta, q, yerr=q_se, fmt="o", color="k", capsize=3, label="bedload (this sweep)")
    hi = max(theta) * 1.15
    grid = [0.03 + (hi - 0.03) * k / 200 for k in range(201)]
    ax.plot(grid, [meyer_peter_mueller(t) for t in grid], "-", label="Meyer-Peter & Mueller 1948")
    ax.plot(grid, [wong_parker(t) for t in grid], "--", label="Wong & Parker 2006")
    ax.set_xlabel(r"Shields number $\theta$")
    ax.set_ylabel(r"transport rate $q^*$")
    ax.legend(frameon=False)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "transport_law.png"), dpi=130)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for r in rows:
        path = os.path.join(out, r["name"], "profiles.csv")
        if not os.path.isfile(path):
            continue
        with open(path, newline="") as f:
            dense = [p for p in csv.DictReader(f) if p["part"] == "1"]
        dense = [p for p in dense if number(p["inertial_number"]) > 0.0]
        i = [number(p["inertial_number"]) for p in dense]
        mu = [number(p["mu"]) for p in dense]
        ax.plot(i, mu, ".", ms=4, label=f"{r['name']} ($\\theta$ = {number(r['shields']):.3g})")
    grid = [10 ** (-3 + 3.5 * k / 200) for k in range(201)]
    ax.plot(grid, [0.35 + (0.97 - 0.35) / (0.69 / x + 1.0) for x in grid], "k-",
            label=r"paper: $\mu_1$ 0.35, $\mu_2$ 0.97, $I_0$ 0.69")
    ax.set_xscale("log")
    ax.set_xlabel(r"inertial number $I$")
    ax.set_ylabel(r"$\mu = \tau^p_{xz} / P^p$")
    ax.legend(frameon=False, fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "mu_of_I.png"), dpi=130)
    plt.close(fig)
    print(f"plot_sweep.py: {len(rows)} finished cases -> {out}/transport_law.png, mu_of_I.png")


if __name__ == "__main__":
    main()
