// The bedload rheometer's runs with the contact laws for immersed collisions (--lubrication
// film, --lubrication stokes), and the Python module's handles of the same Simulation types.
#include "rheometer_run.hpp"
#include "simulation_handle.hpp"

namespace bedload_rheometer_run {

int run_film(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::LubricatedModel>>(o, c);
}

int run_stokes(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::StokesRestitutionModel>>(o, c);
}

}  // namespace bedload_rheometer_run

namespace bedload_python {

std::unique_ptr<SimulationHandle> make_film(const bedload::SimulationConfig& c) {
  return std::make_unique<SimulationOf<bedload::Simulation<bedload::LubricatedModel>>>("film", c);
}

std::unique_ptr<SimulationHandle> make_stokes(const bedload::SimulationConfig& c) {
  return std::make_unique<SimulationOf<bedload::Simulation<bedload::StokesRestitutionModel>>>(
      "stokes", c);
}

}  // namespace bedload_python
