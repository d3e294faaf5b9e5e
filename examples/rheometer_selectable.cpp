// The bedload rheometer's run with the drag, mixing length and kernel chosen at run time
// (--drag, --mixing-length, --kernel: bedload::SelectableModel), and the Python module's handle
// of the same Simulation type.
#include <bedload/selectable_policies.hpp>

#include "rheometer_run.hpp"
#include "simulation_handle.hpp"

namespace bedload_rheometer_run {

int run_selectable(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::SelectableModel>>(o, c);
}

}  // namespace bedload_rheometer_run

namespace bedload_python {

std::unique_ptr<SimulationHandle> make_selectable(const bedload::SimulationConfig& c) {
  return std::make_unique<SimulationOf<bedload::Simulation<bedload::SelectableModel>>>("selectable",
                                                                                       c);
}

}  // namespace bedload_python
