// The bedload rheometer's run with the drag, mixing length and kernel chosen at run time
// (--drag, --mixing-length, --kernel: bedload::SelectableModel), compiled beside
// bedload_rheometer.cpp.
#include <bedload/selectable_policies.hpp>

#include "rheometer_run.hpp"

namespace bedload_rheometer_run {

int run_selectable(const Options& o, const SimulationConfig& c) {
  return run_with<bedload::Simulation<bedload::SelectableModel>>(o, c);
}

}  // namespace bedload_rheometer_run
