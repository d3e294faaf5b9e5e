// One full DEM step (neighbor-list check and rebuilds, contacts, gravity, integration) on a
// settled 10-layer bed, reported as particle-steps per second (items_per_second).
#include <benchmark/benchmark.h>

#include "settled_bed.hpp"

namespace {

void dem_step_settled_bed(benchmark::State& state) {
  using namespace bedload;
  const double cells = static_cast<double>(state.range(0));
  auto store = bedload_bench::settled_bed(cells, 10.0);
  const double length = cells * bedload_bench::diameter;
  dem::System<bedload_bench::Law> sys(std::move(store), dem::Domain(length, length, 0.1),
                                      bedload_bench::paper_law(10.0));
  for (int s = 0; s < 200; ++s)
    sys.step();  // warm the list and the caches
  const std::size_t builds = sys.neighbor_list().build_count();
  for (auto _ : state) {
    sys.step();
    benchmark::ClobberMemory();
  }
  const auto n = static_cast<double>(sys.particles().size());
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * sys.particles().size()));
  state.counters["grains"] = n;
  state.counters["contacts_per_grain"] = 2.0 * sys.contact_count() / n;
  state.counters["list_pairs_per_grain"] = sys.neighbor_list().pair_count() / n;
  state.counters["rebuilds"] = static_cast<double>(sys.neighbor_list().build_count() - builds);
  state.counters["bytes_per_grain"] = static_cast<double>(sys.bytes()) / n;
}

}  // namespace

BENCHMARK(dem_step_settled_bed)->Arg(30)->Unit(benchmark::kMillisecond)->MinTime(2.0);
