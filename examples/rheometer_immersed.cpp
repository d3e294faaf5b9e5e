// The bedload rheometer's runs with the contact laws for immersed collisions (--lubrication
// film, --lubrication stokes), compiled beside bedload_rheometer.cpp.
#include "rheometer_run.hpp"

namespace bedload_rheometer_run {

int run_film(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::LubricatedModel>>(o, c);
}

int run_stokes(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::StokesRestitutionModel>>(o, c);
}

}  // namespace bedload_rheometer_run
