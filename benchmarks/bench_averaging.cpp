// One averaging pass (all profiles and the Eq. 10 stress tensor) of the settled 30 d × 30 d,
// 10-layer bed on slabs of d/30, next to one DEM step of the same bed. Reported in grains per
// second; the ratio of the two times is what docs/performance.md quotes. OMP_NUM_THREADS sets
// the threads.
#include <benchmark/benchmark.h>

#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/gaussian_kernel.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/slab_kernel.hpp>

#include "settled_bed.hpp"

namespace {

template <class Kernel, bedload::averaging::ContactSharing Sharing =
                            bedload::averaging::ContactSharing::branch_length>
void averaging_pass(benchmark::State& state) {
  using namespace bedload;
  const double d = bedload_bench::diameter;
  const double length = 30 * d;
  dem::System<bedload_bench::Law> sys(bedload_bench::settled_bed(30, 10),
                                      dem::Domain(length, length, 0.1),
                                      bedload_bench::paper_law(10));
  averaging::ContactRecorder contacts(sys.particles());
  sys.step();  // the first step evaluates the forces twice; record the contacts of one
  sys.step(dem::NoExternalForce{}, contacts);
  const Kernel kernel{};
  const double reach = kernel.reach(0.5 * d);
  const auto grid = averaging::SlabGrid::covering(-d - reach, 20 * d, d / 30);
  const averaging::ProfileSampler<Kernel> sampler(grid, length * length, kernel, true, Sharing);
  for (auto _ : state) {
    auto profile = sampler.sample(sys.particles(), {}, &contacts);
    benchmark::DoNotOptimize(profile);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(sys.particles().size()));
  state.counters["slabs"] = static_cast<double>(grid.size());
  state.counters["contacts"] = static_cast<double>(contacts.records().size());
}

}  // namespace

BENCHMARK(averaging_pass<bedload::averaging::Slab>)->Unit(benchmark::kMillisecond);
BENCHMARK(averaging_pass<bedload::averaging::Gaussian>)->Unit(benchmark::kMillisecond);
// What Simulation samples: the Slab kernel with contacts shared by grain volume.
BENCHMARK(
    averaging_pass<bedload::averaging::Slab, bedload::averaging::ContactSharing::grain_volume>)
    ->Unit(benchmark::kMillisecond);
