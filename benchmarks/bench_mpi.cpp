// The decomposed run under mpiexec: weak scaling of the coupled run (the bed grows with the
// ranks, one slab of 12 d per rank) with the cost of the ghost exchange against the step, and
// strong scaling of the DEM step on the settled bed of bench_dem_step tiled 10 x 10 (1.1e6
// grains) cut over the ranks. Every rank runs every benchmark for a fixed number of iterations
// (they are collective); rank 0 reports.
//
//   mpiexec -n 2 --bind-to core build/release/benchmarks/bench_mpi
#include <mpi.h>

#include <benchmark/benchmark.h>

#include <bedload/bedload.hpp>
#include <bedload/mpi/distributed_simulation.hpp>
#include <memory>

#include "settled_bed.hpp"

namespace {

using Decomposed = bedload::mpi::DistributedSimulation<bedload::PaperModel>;

// The quick bed's depth and grains per area, 12 d long per rank and 12 d wide.
bedload::SimulationConfig weak_config(int ranks) {
  bedload::SimulationConfig c;
  const double d = c.diameter;
  c.length_x = 12.0 * d * ranks;
  c.length_y = 12.0 * d;
  c.layers = 4;
  c.water_depth = 6;
  c.slope = 0.1;
  return c;
}

// Time \p run() over the benchmark's iterations on \p g and report: particle-steps per second
// (all ranks), the share of the ranks' time spent exchanging ghosts (and in the skin test's
// collective) and building lists, ghosts per owned grain and ghost bytes sent per step.
template <class System, class Run>
void measure(benchmark::State& state, System& g, Run&& run) {
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  g.reset_timings();
  const std::size_t steps0 = g.steps();
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : state)
    run();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double steps = static_cast<double>(g.steps() - steps0);
  const auto& t = g.timings();
  const double mine[4] = {t.exchange, t.layout, static_cast<double>(g.ghost_count()),
                          static_cast<double>(g.ghost_bytes_per_step())};
  double sums[4] = {0, 0, 0, 0};
  MPI_Allreduce(mine, sums, 4, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  state.SetItemsProcessed(static_cast<std::int64_t>(steps * static_cast<double>(g.total_count())));
  state.counters["ranks"] = ranks;
  state.counters["grains"] = static_cast<double>(g.total_count());
  state.counters["exchange_share"] = sums[0] / (ranks * wall);
  state.counters["build_share"] = sums[1] / (ranks * wall);
  state.counters["ghosts_per_grain"] = sums[2] / static_cast<double>(g.total_count());
  state.counters["ghost_bytes_per_step"] = sums[3];
  state.counters["seconds_per_step"] = wall / steps;
}

// One coupling period per iteration on a deposited bed (measure()'s counters).
void decomposed_period(benchmark::State& state) {
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  Decomposed sim(bedload::mpi::Communicator(MPI_COMM_WORLD), weak_config(ranks));
  bedload::dem::DepositionParameters settle;
  settle.kinetic_energy_threshold = 1e-2;
  sim.deposit(settle);
  for (int k = 0; k < 20; ++k)  // the flow starts
    sim.advance_period();
  measure(state, sim.grains(), [&] { sim.advance_period(); });
}
BENCHMARK(decomposed_period)->Iterations(40)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same bed and protocol with bedload::Simulation (the shared-memory engine), for the
// decomposed engine's cost per grain on one rank; registered when there is one rank.
void shared_memory_period(benchmark::State& state) {
  bedload::Simulation<bedload::PaperModel> sim(weak_config(1));
  bedload::dem::DepositionParameters settle;
  settle.kinetic_energy_threshold = 1e-2;
  sim.deposit(settle);
  for (int k = 0; k < 20; ++k)
    sim.advance_period();
  const std::size_t steps0 = sim.grains().steps();
  for (auto _ : state)
    sim.advance_period();
  state.SetItemsProcessed(
      static_cast<std::int64_t>(static_cast<double>(sim.grains().steps() - steps0) *
                                static_cast<double>(sim.grains().particles().size())));
}

// The settled 10-layer bed of 30 d x 30 d tiled \p tiles x \p tiles times, on rank 0 alone (the
// decomposed system sends each rank its grains), and its box.
bedload::dem::ParticleStore tiled_bed(std::size_t tiles, bool here) {
  if (!here) return {};
  return bedload_bench::tiled(bedload_bench::settled_bed(30, 10.0), 30 * bedload_bench::diameter,
                              tiles);
}
bedload::dem::Domain tiled_box(std::size_t tiles) {
  const double side = static_cast<double>(tiles) * 30 * bedload_bench::diameter;
  return bedload::dem::Domain(side, side, 0.1);
}
// dem::System's time step for the bed: the lightest pair's contact time over its default steps
// per contact.
double tiled_time_step() {
  bedload::dem::System<bedload_bench::Law> one(tiled_bed(1, true), tiled_box(1),
                                               bedload_bench::paper_law(10.0));
  return one.time_step();
}

// Strong scaling: the DEM step (contacts, gravity, the exchange) of the tiled bed, tiles =
// range(0) (10: 1.1e6 grains), the same bed on any number of ranks (measure()'s counters).
void decomposed_dem_step(benchmark::State& state) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const auto tiles = static_cast<std::size_t>(state.range(0));
  bedload::mpi::DistributedSystem<bedload_bench::Law> g(
      bedload::mpi::Communicator(MPI_COMM_WORLD), tiled_bed(tiles, rank == 0), tiled_box(tiles),
      bedload_bench::paper_law(10.0), {.time_step = tiled_time_step()});
  for (int s = 0; s < 20; ++s)  // the list built, the caches warm
    g.step();
  measure(state, g, [&] { g.step(); });
}
BENCHMARK(decomposed_dem_step)
    ->Arg(10)
    ->Iterations(30)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same bed and steps with dem::System, on one rank, for the cost per grain of each engine.
void shared_memory_dem_step(benchmark::State& state) {
  const auto tiles = static_cast<std::size_t>(state.range(0));
  bedload::dem::SystemParameters sp;
  sp.sort_interval = 20;
  sp.time_step = tiled_time_step();
  bedload::dem::System<bedload_bench::Law> g(tiled_bed(tiles, true), tiled_box(tiles),
                                             bedload_bench::paper_law(10.0), sp);
  for (int s = 0; s < 20; ++s)
    g.step();
  for (auto _ : state)
    g.step();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(g.particles().size()));
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int ranks = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (ranks == 1) {
    benchmark::RegisterBenchmark("shared_memory_period", shared_memory_period)
        ->Iterations(40)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark("shared_memory_dem_step", shared_memory_dem_step)
        ->Arg(10)
        ->Iterations(30)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
  benchmark::Initialize(&argc, argv);
  // Every rank runs the benchmarks; rank 0 reports.
  struct Quiet : benchmark::BenchmarkReporter {
    bool ReportContext(const Context&) override { return true; }
    void ReportRuns(const std::vector<Run>&) override {}
  } quiet;
  if (rank == 0) {
    benchmark::RunSpecifiedBenchmarks();
  } else {
    benchmark::RunSpecifiedBenchmarks(&quiet);
  }
  benchmark::Shutdown();
  MPI_Finalize();
  return 0;
}
