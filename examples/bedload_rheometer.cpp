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
#include <csignal>
#include <iostream>
#include <variant>

#include "rheometer_run.hpp"

namespace bedload_rheometer_run {

int run_paper(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::PaperModel>>(o, c);
}

int run_hertz(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::HertzMindlinModel>>(o, c);
}

}  // namespace bedload_rheometer_run

namespace {

using namespace bedload_rheometer_run;

extern "C" void on_stop_signal(int signal) {
  stop_signal.store(signal);
}

int run(Options o) {
  bedload::parallel::set_thread_count(o.p.threads);
  // A restart's configuration is the checkpoint's: read it first (its head is the same for
  // every contact law), build on it.
  // A fork starts from a checkpoint's state, with its configuration.
  const SimulationConfig c =
      o.restart ? bedload::Simulation<bedload::PaperModel>::checkpoint_config(*o.restart)
      : o.fork  ? bedload::Simulation<bedload::PaperModel>::checkpoint_config(*o.fork)
                : o.c;
  if (rh::selectable(c)) return run_selectable(o, c);
  if (c.lubrication == bedload::contact::LubricationModel::film) return run_film(o, c);
  if (c.lubrication == bedload::contact::LubricationModel::stokes_restitution) {
    return run_stokes(o, c);
  }
  if (c.contact_model == bedload::contact::ContactModel::hertz_mindlin) return run_hertz(o, c);
  return run_paper(o, c);
}

}  // namespace

int main(int argc, char** argv) {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  auto parsed = rh::parse_options(argc, argv, std::cout, std::cerr);
  if (const int* status = std::get_if<int>(&parsed)) return *status;
  try {
    return run(std::get<Options>(std::move(parsed)));
  } catch (const fs::filesystem_error& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_output;
  } catch (const bedload::Error& e) {  // a checkpoint that cannot be read, say
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_bad_input;
  } catch (const std::exception& e) {
    std::cerr << "bedload_rheometer: internal error: " << e.what() << '\n';
    return rh::exit_internal;
  }
}
