#!/usr/bin/env python3
"""Compare bedload_rheometer runs of the frey2014-* presets with Frey's (2014) measurements.

Usage: plot_frey2014.py [--data DIR] [--out FIGURE] EXP[:LABEL]=RUN_DIR ...
  e.g. plot_frey2014.py 6=exp6 14=exp14 20=exp20 --out frey2014.png
       plot_frey2014.py 14=exp14 "14:no fluctuations=exp14-nofluct" --out variants.png

Each RUN_DIR is a finished run (profiles.csv, summary.json). The measured profiles of the solid
fraction and the grain velocity, on the heights z/d above the mean centre of the fixed grains
that the presets use as z = 0, are read from DIR/Frey2014_EXP<n>.py (Debian's yade package
installs them under its examples: the default DIR). Writes one figure, phi(z) and v_p(z) of every
experiment against its measurements, and prints each run's transport rate and the mean
differences from the measurements over the measured heights.
"""
import argparse
import ast
import csv
import json
import os
import re
import sys

DEFAULT_DATA = ("/usr/share/doc/yade/examples/FluidCouplingVANS1D/validations/DEMCoupling/"
                "Maurinetal2015/expData")


def measured(path):
    """The arrays zData, alphasData, usData of one measurement file, read as literals."""
    text = open(path).read()
    arrays = {}
    for name in ("zData", "alphasData", "usData"):
        match = re.search(name + r"\s*=\s*array\(\s*(\[.*?\])\s*\)", text, re.S)
        if not match:
            sys.exit(f"plot_frey2014.py: {path} has no {name}")
        arrays[name] = ast.literal_eval(match.group(1))
    return arrays


def simulated(run):
    """z/d, phi and v_p of a run's profiles.csv, and its summary."""
    rows = list(csv.DictReader(open(os.path.join(run, "profiles.csv"))))
    z = [float(r["z_over_d"]) for r in rows]
    phi = [float(r["phi"]) for r in rows]
    vp = [float(r["vp_x"]) for r in rows]
    summary = json.load(open(os.path.join(run, "summary.json")))
    return z, phi, vp, summary


def interpolate(x, xs, ys):
    for k in range(len(xs) - 1):
        if xs[k] <= x <= xs[k + 1]:
            t = (x - xs[k]) / (xs[k + 1] - xs[k])
            return (1 - t) * ys[k] + t * ys[k + 1]
    return float("nan")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+",
                        help="EXP[:LABEL]=RUN_DIR, EXP one of 6, 14, 20; LABEL names a variant")
    parser.add_argument("--data", default=DEFAULT_DATA, help="folder of Frey2014_EXP<n>.py")
    parser.add_argument("--out", default="frey2014.png", help="figure to write")
    args = parser.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_phi, ax_vp) = plt.subplots(1, 2, figsize=(9, 5), sharey=True)
    colors = {"6": "tab:green", "14": "tab:blue", "20": "tab:red"}
    styles = ["-", "--", ":", "-."]
    seen = {}
    for spec in args.runs:
        key, _, run = spec.partition("=")
        exp, _, label = key.partition(":")
        if exp not in colors or not run:
            sys.exit(f"plot_frey2014.py: '{spec}': expected EXP[:LABEL]=RUN_DIR with EXP 6, 14 or 20")
        data = measured(os.path.join(args.data, f"Frey2014_EXP{exp}.py"))
        z, phi, vp, summary = simulated(run)
        c = colors[exp]
        variant = seen.get(exp, 0)
        seen[exp] = variant + 1
        style = styles[variant % len(styles)]
        ax_phi.plot(phi, z, style, color=c, label=f"EXP{exp} simulated" + (f", {label}" if label else ""))
        if variant == 0:
            ax_phi.plot(data["alphasData"], data["zData"], "o", ms=3, color=c, mfc="none",
                        label=f"EXP{exp} measured")
            ax_vp.plot(data["usData"], data["zData"], "o", ms=3, color=c, mfc="none")
        # v_p where there are grains to average (phi > 1e-3): above, a few saltating grains.
        dense = [(v, h) for v, h, f in zip(vp, z, phi) if f > 1e-3]
        ax_vp.plot([v for v, _ in dense], [h for _, h in dense], style, color=c)
        dphi = [interpolate(zm, z, phi) - m for zm, m in zip(data["zData"], data["alphasData"])]
        dvp = [interpolate(zm, z, vp) - m for zm, m in zip(data["zData"], data["usData"])]
        n = len(dphi)
        print(f"EXP{exp}{' (' + label + ')' if label else ''}: q* = {summary.get('transport_rate', float('nan')):.4f} "
              f"+- {summary.get('transport_rate_standard_error', float('nan')):.4f}, "
              f"{summary.get('transport_rate_grains_per_second', float('nan')):.3g} grains/s, "
              f"theta = {summary.get('shields', float('nan')):.4f}; over {n} measured heights "
              f"mean |phi - phi_exp| = {sum(abs(v) for v in dphi) / n:.3f}, "
              f"mean |v_p - v_p,exp| = {sum(abs(v) for v in dvp) / n:.3f} m/s")
    ax_phi.set_xlabel(r"$\phi$")
    ax_phi.set_ylabel(r"$z/d$")
    ax_vp.set_xlabel(r"$\langle v_x^p \rangle$ (m/s)")
    ax_phi.set_ylim(2.5, 10)
    for ax in (ax_phi, ax_vp):
        ax.grid(alpha=0.3)
    ax_phi.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
