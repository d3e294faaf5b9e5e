"""The quick case from Python, step by step as in a notebook: deposit the bed, let the flow
develop, average the depth profiles, read the rheology off them with numpy and fit mu(I).

    PYTHONPATH=build/release/examples/python python3 examples/python/quick_profiles.py OUT_DIR

writes OUT_DIR/profiles.png (phi, grain and fluid velocity, stresses against depth) and
OUT_DIR/mu_of_i.png (mu against I with the fitted Eq. 8), and prints the fit.
"""

import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bedload  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("out", help="directory for the figures")
parser.add_argument("--spinup", type=float, default=1.0, help="flow before averaging, s")
parser.add_argument("--duration", type=float, default=4.0, help="averaging time, s")
parser.add_argument("--threads", type=int, default=bedload.threads())
args = parser.parse_args()
os.makedirs(args.out, exist_ok=True)
bedload.set_threads(args.threads)

# %% The bed of the rheometer's quick preset: 10 d x 10 d, 4 mobile layers, 6 d of water.
config = bedload.preset("quick")
sim = bedload.Simulation(config)
sim.deposit()
print(f"{len(sim.grains.x)} grains deposited; model '{sim.model}', seed {config.seed}")

# %% Let the flow develop, watching the transport rate once per coupling period.
history = []
sim.run(args.spinup, observer=lambda s: history.append((s.time, s.transport_rate)))
print(f"after {args.spinup} s: q* = {sim.transport_rate:.3f}, theta = {sim.shields_number:.3f}")

# %% Average the profiles: one recorded sample per period, batch-means standard errors.
average = bedload.ProfileAverage(sim, start=sim.time, window=args.duration, batches=4)
sim.run(args.duration, observer=lambda s: average.add_samples(s), samples=1)
result = average.result(sim)
mean, se = result["mean"], result["standard_error"]
z = mean["z"] / config.diameter

# %% The rheology with numpy: shear rate, pressure, I = |dv/dz| d / sqrt(P / rho_p), mu.
vx = mean["velocity"][:, 0]
shear_rate = np.gradient(vx, mean["z"])
pressure = mean["pressure"]
tau = mean["shear_stress"]
dense = (pressure > 0) & (mean["phi"] > 0.3) & (np.abs(shear_rate) > 0)
inertial = np.abs(shear_rate[dense]) * config.diameter / np.sqrt(pressure[dense] /
                                                                   config.particle_density)
mu = tau[dense] / pressure[dense]
keep = inertial > 1e-3
fit = bedload.fit_mu_of_i(inertial[keep], mu[keep])
print("mu(I):", ", ".join(f"{k} = {v:.3f} +- {fit['standard_error'][k]:.3f}"
                          for k, v in fit["value"].items()), f"({fit['points']} points)")

# %% Figures.
fig, ax = plt.subplots(1, 3, figsize=(11, 4), sharey=True)
ax[0].errorbar(mean["phi"], z, xerr=se["phi"], fmt=".-")
ax[0].set_xlabel("phi")
ax[0].set_ylabel("z / d")
column = sim.fluid_column()
ax[1].plot(vx, z, ".-", label="grains")
ax[1].plot(column["u"], column["z"] / config.diameter, "-", label="fluid")
ax[1].set_xlabel("velocity (m/s)")
ax[1].legend()
ax[2].plot(pressure, z, ".-", label="P")
ax[2].plot(tau, z, ".-", label="tau_xz")
ax[2].set_xlabel("particle stress (Pa)")
ax[2].legend()
fig.tight_layout()
fig.savefig(os.path.join(args.out, "profiles.png"), dpi=120)

fig, ax = plt.subplots(figsize=(5, 4))
ax.plot(inertial[keep], mu[keep], "o", label="dense slabs")
i = np.geomspace(inertial[keep].min(), inertial[keep].max(), 100)
v = fit["value"]
ax.plot(i, v["mu1"] + (v["mu2"] - v["mu1"]) / (v["I0"] / i + 1), "-", label="Eq. 8 fit")
ax.set_xscale("log")
ax.set_xlabel("I")
ax.set_ylabel("mu")
ax.legend()
fig.tight_layout()
fig.savefig(os.path.join(args.out, "mu_of_i.png"), dpi=120)
print(f"figures in {args.out}")
