// The bedload "rheometer" of the paper, end to end: a bed of glass beads under a turbulent
// water flow down a slope, run to a statistically steady transport and averaged, writing the
// depth profiles from which the granular rheology is read.
//
//   bedload_rheometer --preset quick --out quick-run
//   bedload_rheometer --preset paper-theta-0.5 --duration 100 --out theta-0.5
//
// Outputs in --out: command.txt (the command line, written first), profiles.csv
// (time-averaged, one row per slab, with standard errors, the shear rate, I, μ, the Eq. 12
// balance and the flow part of each slab), timeseries.csv (t, transport_rate, shields,
// mixing_start_over_d), fit.csv (μ(I) and φ(I) fitted on the dense part), summary.json (the
// version, the command line, every parameter, the seed, θ, q*, the balance residual, the fits and
// how far to trust them, wall time, particle-steps per second, whether the run is complete;
// "running" until it is), VTK XML snapshots (vtk/*.vtp, vtk/particles.pvd) and fluid_column.csv
// with --vtk-every, and checkpoints with --checkpoint-every. examples/plot_results.py draws the
// figures. The exit statuses are rheometer_options.hpp's ExitStatus (docs/simulation.md).
// Started by mpirun or srun (and built with MPI), it runs one case decomposed over the ranks.
#include <csignal>
#include <iostream>

#include "rheometer_run.hpp"
#if defined(BEDLOAD_RHEOMETER_MPI)
#include "rheometer_mpi.hpp"
#endif

int main(int argc, char** argv) {
#if defined(BEDLOAD_RHEOMETER_MPI)
  // Under mpirun or srun: the run decomposed over the ranks (docs/mpi.md).
  if (bedload_rheometer_mpi::launched_by_mpi()) return bedload_rheometer_mpi::run(argc, argv);
#endif
  std::signal(SIGINT, bedload_rheometer_on_stop_signal);
  std::signal(SIGTERM, bedload_rheometer_on_stop_signal);
  return bedload_rheometer_run::run_rheometer(argc, argv, std::cout, std::cerr);
}
