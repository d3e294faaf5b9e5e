// The bedload rheometer's program logic, shared by bedload_rheometer and the Python module's
// bedload.rheometer.run(): the runs of the paper's and Hertz-Mindlin's contact laws, and
// run_rheometer(), which parses a command line, picks the compiled Simulation for it and runs it;
// and the Python module's handles of the same two Simulation types (simulation_handle.hpp).
#include <cstdint>
#include <iostream>
#include <optional>
#include <string>
#include <variant>

#include "rheometer_run.hpp"
#include "simulation_handle.hpp"

extern "C" void bedload_rheometer_on_stop_signal(int signal) {
  bedload_rheometer_run::stop_signal.store(signal);
}

namespace bedload_rheometer_run {

int run_paper(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::PaperModel>>(o, c);
}

int run_hertz(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::HertzMindlinModel>>(o, c);
}

namespace {

int run(Options o) {
  if (o.p.ranks_y != 1) {
    throw bedload::ParameterError("ranks-y", std::to_string(o.p.ranks_y),
                                  "1: the cut in y is for a run under mpirun or srun");
  }
  bedload::parallel::set_thread_count(o.p.threads);
  // A restart's configuration is the checkpoint's: read it first (its head is the same for
  // every contact law), build on it.
  // A fork starts from a checkpoint's state, with its configuration.
  const auto saved_config = [](const std::string& path) {
    // A decomposed run's checkpoint (format 1002, mpi::DistributedSimulation's) restarts under
    // mpirun or srun, on any number of ranks.
    if (bedload::io::checkpoint_format(path) == std::optional<std::uint32_t>(1002)) {
      throw bedload::Error("bedload: checkpoint '" + path +
                           "' was written by a decomposed run (format 1002): restart it under "
                           "mpirun or srun (docs/mpi.md)");
    }
    return bedload::Simulation<bedload::PaperModel>::checkpoint_config(path);
  };
  const SimulationConfig c = o.restart ? saved_config(*o.restart)
                             : o.fork  ? saved_config(*o.fork)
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

int run_rheometer(int argc, char** argv, std::ostream& out, std::ostream& err) {
  auto parsed = rh::parse_options(argc, argv, out, err);
  if (const int* status = std::get_if<int>(&parsed)) return *status;
  try {
    return run(std::get<Options>(std::move(parsed)));
  } catch (const bedload::ParameterError& e) {
    err << "bedload_rheometer: " << rh::describe(e, nullptr) << '\n';
    return rh::exit_bad_input;
  } catch (const fs::filesystem_error& e) {
    err << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_output;
  } catch (const bedload::Error& e) {  // a checkpoint that cannot be read, say
    err << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_bad_input;
  } catch (const std::exception& e) {
    err << "bedload_rheometer: internal error: " << e.what() << '\n';
    return rh::exit_internal;
  }
}

}  // namespace bedload_rheometer_run

namespace bedload_python {

std::unique_ptr<SimulationHandle> make_paper(const bedload::SimulationConfig& c) {
  return std::make_unique<SimulationOf<bedload::Simulation<bedload::PaperModel>>>("paper", c);
}

std::unique_ptr<SimulationHandle> make_hertz(const bedload::SimulationConfig& c) {
  return std::make_unique<SimulationOf<bedload::Simulation<bedload::HertzMindlinModel>>>("hertz",
                                                                                         c);
}

std::unique_ptr<SimulationHandle> make_simulation(const bedload::SimulationConfig& c) {
  using bedload::contact::LubricationModel;
  const bool linear = c.contact_model == bedload::contact::ContactModel::linear_spring_dashpot;
  if (bedload_rheometer::selectable(c)) {
    if (!linear || c.lubrication != LubricationModel::none) {
      throw bedload::ParameterError(
          "drag_choice", "a drag, mixing length or kernel other than the paper's",
          "the paper's three with contact 'hertz' or lubrication 'film'/'stokes' (the run-time "
          "choice is compiled for the linear contact law without lubrication)");
    }
    return make_selectable(c);
  }
  if (c.lubrication == LubricationModel::film) return make_film(c);
  if (c.lubrication == LubricationModel::stokes_restitution) return make_stokes(c);
  if (!linear) return make_hertz(c);
  return make_paper(c);
}

std::unique_ptr<SimulationHandle> load_simulation(const std::filesystem::path& path) {
  auto handle = make_simulation(bedload::Simulation<bedload::PaperModel>::checkpoint_config(path));
  handle->load_checkpoint(path);
  return handle;
}

}  // namespace bedload_python
