// The fluid resolution of one coupling period (0.01 s) on the paper's grid: water depth plus
// bed ≈ 27.5 d at dz = d/30 (825 cells), a bed-like φ profile, Li & Sawamoto's length and a
// drag sink, at several fluid time steps. Reported per period (and as cells × steps per second).
#include <benchmark/benchmark.h>

#include <bedload/fluid/column.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <cmath>
#include <vector>

namespace {

void fluid_coupling_period(benchmark::State& state) {
  using namespace bedload;
  const double d = 0.006;
  const double fluid_dt = 1e-6 * static_cast<double>(state.range(0));
  fluid::ColumnParameters p;
  p.height = 27.5 * d;
  p.cell_size = d / 30;
  p.slope = 0.1;
  fluid::Column<fluid::LiSawamoto> column(p);
  std::vector<double> phi(column.cells());
  std::vector<double> beta(column.cells());
  for (std::size_t c = 0; c < column.cells(); ++c) {
    const double z = column.cell_centre(c);
    phi[c] = 0.61 / (1.0 + std::exp((z - 10 * d) / d));  // 10 layers of bed
    beta[c] = 3e4 * phi[c];                              // drag coefficient per unit volume
  }
  column.set_solid_fraction(phi);
  column.advance(1.0, 1e-3, {}, beta);  // spin up to a developed profile
  for (auto _ : state) {
    auto budget = column.advance(0.01, fluid_dt, {}, beta);
    benchmark::DoNotOptimize(budget);
  }
  const auto steps = static_cast<int64_t>(std::ceil(0.01 / fluid_dt - 1e-9));
  state.SetItemsProcessed(state.iterations() * steps * static_cast<int64_t>(column.cells()));
  state.counters["cells"] = static_cast<double>(column.cells());
  state.counters["fluid_steps_per_period"] = static_cast<double>(steps);
}

}  // namespace

// Fluid time step in µs: 10 (as in the published runs), 100, 1000, 10000 (one step a period).
BENCHMARK(fluid_coupling_period)
    ->Arg(10)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);
