#!/usr/bin/env python3
"""Compare bedload_rheometer runs with a Yade HydroForceEngine run of the same case.

    python3 examples/compare_yade.py --yade docs/validation/yade-r2d6s2 \
        --bedload yade-conventions=r2d6s2-yade paper-conventions=r2d6s2-paper \
        --window 10 46 --out r2d6s2-comparison

--yade DIR holds Yade's run as docs/validation.md ("Side by side with Yade") describes it:
timeseries.csv (t_since_activation, shields, qstar, one row per coupling period) and
profiles.csv (time-averaged over the window: z_cellcentre_over_d, phi, v_p, u_f, one row per
cell; z = 0 at the mean height of the fixed grains' centres, as in this library). Each
--bedload LABEL=DIR is a bedload_rheometer output directory (timeseries.csv, profiles.csv).
--reference FILE optionally adds the published profiles of the case, the
DATAr2d6s2_Maurinetal2016.py file that Yade ships with its example (read, not copied).

Means of theta and q* are taken over the flow-time window [t0, t1] of each time series, with
standard errors from 5 batch means. The profiles are compared over the transport layer: the
mean relative difference of v_p and u_f between 10 d and 13 d, and the largest difference of
phi between 10 d and 11.5 d. Writes OUT/comparison.json, OUT/profiles.png, OUT/timeseries.png
(1 s means of theta, q* and the height where the mixing length starts) and, in
OUT/table.md, one row per run: theta and q* with their change from the first --bedload run,
and the profiles against Yade's (the docs/validation.md table of conventions is made so, each
run toggling one convention).
"""
import argparse
import csv
import json
import math
import os
import sys


def read_csv(path):
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    reader = csv.DictReader(rows)
    columns = {name: [] for name in reader.fieldnames}
    for row in reader:
        for name in reader.fieldnames:
            columns[name].append(float(row[name]))
    return columns


def window_mean(t, values, t0, t1, batches=5):
    picked = [v for tt, v in zip(t, values) if t0 <= tt <= t1]
    if len(picked) < batches:
        sys.exit("compare_yade: fewer than %d samples in the window [%g, %g] s" % (batches, t0, t1))
    mean = sum(picked) / len(picked)
    size = len(picked) // batches
    means = [sum(picked[b * size:(b + 1) * size]) / size for b in range(batches)]
    var = sum((m - mean) ** 2 for m in means) / (batches - 1)
    return {"mean": mean, "standard_error": math.sqrt(var / batches), "samples": len(picked),
            "batch_means": means}


def interpolate(x, xs, ys):
    if x <= xs[0]:
        return ys[0]
    for k in range(1, len(xs)):
        if x <= xs[k]:
            t = (x - xs[k - 1]) / (xs[k] - xs[k - 1])
            return ys[k - 1] + t * (ys[k] - ys[k - 1])
    return ys[-1]


def compare_profiles(z, phi, vp, uf, ref):
    """Differences of one run's profiles (z in d) from the reference run's dict of lists."""
    def band(lo, hi):
        return [k for k, zz in enumerate(ref["z"]) if lo <= zz <= hi]
    out = {}
    for name, values in (("v_p", vp), ("u_f", uf)):
        rel = [interpolate(ref["z"][k], z, values) / ref[name][k] - 1.0 for k in band(10.0, 13.0)
               if ref[name][k] > 0.0]
        out[name + "_mean_relative_difference_10_13d"] = sum(rel) / len(rel)
    diffs = [interpolate(ref["z"][k], z, phi) - ref["phi"][k] for k in band(10.0, 11.5)]
    out["phi_largest_difference_10_11.5d"] = max(diffs, key=abs)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--yade", required=True, help="directory of the Yade run")
    parser.add_argument("--bedload", nargs="+", required=True, metavar="LABEL=DIR")
    parser.add_argument("--reference", help="Yade's DATAr2d6s2_Maurinetal2016.py, optional")
    parser.add_argument("--window", nargs=2, type=float, default=[10.0, 46.0], metavar=("T0", "T1"))
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    t0, t1 = args.window
    os.makedirs(args.out, exist_ok=True)

    yade_ts = read_csv(os.path.join(args.yade, "timeseries.csv"))
    yade_pr = read_csv(os.path.join(args.yade, "profiles.csv"))
    yade = {"z": yade_pr["z_cellcentre_over_d"], "phi": yade_pr["phi"], "v_p": yade_pr["v_p"],
            "u_f": yade_pr["u_f"]}
    report = {"window": [t0, t1], "yade": {
        "shields": window_mean(yade_ts["t_since_activation"], yade_ts["shields"], t0, t1),
        "transport_rate": window_mean(yade_ts["t_since_activation"], yade_ts["qstar"], t0, t1)},
        "runs": {}}
    curves = [("Yade", yade["z"], yade["phi"], yade["v_p"], yade["u_f"])]
    series = [("Yade", yade_ts["t_since_activation"], yade_ts["shields"], yade_ts["qstar"], None)]
    for item in args.bedload:
        label, _, path = item.partition("=")
        if not path:
            sys.exit("compare_yade: --bedload takes LABEL=DIR, not '%s'" % item)
        ts = read_csv(os.path.join(path, "timeseries.csv"))
        pr = read_csv(os.path.join(path, "profiles.csv"))
        run = {"shields": window_mean(ts["t"], ts["shields"], t0, t1),
               "transport_rate": window_mean(ts["t"], ts["transport_rate"], t0, t1)}
        run.update(compare_profiles(pr["z_over_d"], pr["phi"], pr["vp_x"], pr["uf_x"], yade))
        for key in ("shields", "transport_rate"):
            a, b = run[key], report["yade"][key]
            run[key + "_difference_in_standard_errors"] = (a["mean"] - b["mean"]) / math.hypot(
                a["standard_error"], b["standard_error"])
        report["runs"][label] = run
        curves.append((label, pr["z_over_d"], pr["phi"], pr["vp_x"], pr["uf_x"]))
        series.append((label, ts["t"], ts["shields"], ts["transport_rate"],
                       ts.get("mixing_start_over_d")))

    if args.reference:
        data = {}
        with open(args.reference) as f:
            exec(compile(f.read(), args.reference, "exec"), data)  # numpy arrays of the case
        ref = {"z": list(data["sig_r2d6s2"]), "phi": list(data["phiPart_r2d6s2"]),
               "v_p": list(data["vxPart_r2d6s2"]), "u_f": list(data["vxFluid_r2d6s2"])}
        report["published_profiles"] = {"phi_max": max(ref["phi"]), "u_f_max": max(ref["u_f"]),
                                        "v_p_max": max(ref["v_p"])}
        curves.append(("Yade, published (300 s)", ref["z"], ref["phi"], ref["v_p"], ref["u_f"]))

    with open(os.path.join(args.out, "comparison.json"), "w") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    labels = list(report["runs"])
    base = report["runs"][labels[0]]
    with open(os.path.join(args.out, "table.md"), "w") as f:
        f.write("| run | theta | change | q* | change | v_p against Yade, 10-13 d | u_f against "
                "Yade, 10-13 d | phi against Yade, 10-11.5 d |\n"
                "| --- | --- | --- | --- | --- | --- | --- | --- |\n")
        y = report["yade"]
        f.write("| Yade | %.4f ± %.4f | | %.3f ± %.3f | | | | |\n" % (
            y["shields"]["mean"], y["shields"]["standard_error"], y["transport_rate"]["mean"],
            y["transport_rate"]["standard_error"]))
        for label in labels:
            run = report["runs"][label]
            row = [label]
            for key, digits in (("shields", 4), ("transport_rate", 3)):
                a, b = run[key], base[key]
                row.append("%.*f ± %.*f" % (digits, a["mean"], digits, a["standard_error"]))
                row.append("" if run is base else "%+.*f ± %.*f" % (
                    digits, a["mean"] - b["mean"], digits,
                    math.hypot(a["standard_error"], b["standard_error"])))
            row.append("%+.1f%%" % (100 * run["v_p_mean_relative_difference_10_13d"]))
            row.append("%+.1f%%" % (100 * run["u_f_mean_relative_difference_10_13d"]))
            row.append("%+.3f" % run["phi_largest_difference_10_11.5d"])
            f.write("| " + " | ".join(row) + " |\n")
    for label, run in report["runs"].items():
        print("%s: theta %.4f +- %.4f (Yade %.4f +- %.4f), q* %.3f +- %.3f (Yade %.3f +- %.3f); "
              "v_p %+.1f%%, u_f %+.1f%% in 10-13 d, phi %+.3f in 10-11.5 d" % (
                  label, run["shields"]["mean"], run["shields"]["standard_error"],
                  report["yade"]["shields"]["mean"], report["yade"]["shields"]["standard_error"],
                  run["transport_rate"]["mean"], run["transport_rate"]["standard_error"],
                  report["yade"]["transport_rate"]["mean"],
                  report["yade"]["transport_rate"]["standard_error"],
                  100 * run["v_p_mean_relative_difference_10_13d"],
                  100 * run["u_f_mean_relative_difference_10_13d"],
                  run["phi_largest_difference_10_11.5d"]))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("compare_yade: matplotlib missing, no figure")
        return
    fig, axes = plt.subplots(1, 3, figsize=(11, 5), sharey=True)
    styles = ["k-", "C0--", "C1-.", "C2:", "C3--", "C4-."]
    for (label, z, phi, vp, uf), style in zip(curves, styles):
        axes[0].plot(phi, z, style, label=label)
        axes[1].plot(vp, z, style)
        axes[2].plot(uf, z, style)
    axes[0].set_xlabel(r"$\phi$")
    axes[1].set_xlabel(r"$\langle v^p_x \rangle$ (m/s)")
    axes[2].set_xlabel(r"$\langle u^f_x \rangle$ (m/s)")
    axes[0].set_ylabel("z / d")
    axes[0].set_ylim(0, 27.5)
    axes[0].legend(loc="upper right", fontsize=8)
    fig.suptitle("r2d6s2, averaged over %g-%g s of flow" % (t0, t1))
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "profiles.png"), dpi=120)

    # theta, q* and where the mixing length starts, in 1 s means against the time of flow.
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for (label, t, theta, q, start), style in zip(series, styles):
        for ax, values in ((axes[0], theta), (axes[1], q), (axes[2], start)):
            if values is None:
                continue
            means = {}
            for tt, v in zip(t, values):
                means.setdefault(int(tt), []).append(v)
            seconds = sorted(means)
            ax.plot([k + 0.5 for k in seconds], [sum(means[k]) / len(means[k]) for k in seconds],
                    style, label=label)
    for ax in axes:
        ax.axvspan(t0, t1, color="0.92", zorder=0)
    axes[0].set_ylabel(r"$\theta$")
    axes[1].set_ylabel(r"$q^*$")
    axes[2].set_ylabel("mixing length\nstarts at z / d")
    axes[2].set_xlabel("time of flow (s); shaded: the averaging window")
    axes[0].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "timeseries.png"), dpi=120)


if __name__ == "__main__":
    main()
