// The full coupled step of Simulation<PaperModel>: one coupling period (DEM with fluid forces,
// averaging for φ, fluid solve), on the quick preset's bed and on the paper's 30 d × 30 d bed
// in their steady flows,
// with the shares of the fluid solve, of one averaging pass (φ, the grains' velocity and drag)
// and of one recorded sample (the contact stress as well).
#include <benchmark/benchmark.h>

#include <bedload/core/parallel.hpp>
#include <bedload/simulation.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

namespace {

bedload::SimulationConfig config_for(int cells) {
  bedload::SimulationConfig c;
  const double d = c.diameter;
  c.length_x = c.length_y = cells * d;
  if (cells <= 10) {  // the rheometer's quick preset
    c.layers = 4;
    c.water_depth = 6;
    c.dz = d / 20;
  } else {  // paper-theta-0.5
    c.layers = 10;
    c.water_depth = 11;
    c.dz = d / 30;
  }
  return c;
}

// Arguments: the bed side in d (10: quick preset, 30: paper-theta-0.5), the threads, and the
// averaging samples (contact stress included) per period, as bedload_rheometer's
// --samples-per-period.
void coupled_period(benchmark::State& state) {
  using namespace bedload;
  parallel::set_thread_count(static_cast<int>(state.range(1)));
  const auto samples = static_cast<std::size_t>(state.range(2));
  const int side = static_cast<int>(state.range(0));
  Simulation<PaperModel> sim(config_for(side));
  // The deposited bed in its steady flow, cached as a checkpoint in the working directory
  // (the paper bed takes minutes to deposit and flow); a stale or foreign file is simply
  // rebuilt. The paper bed needs about 10 s of flow to reach its steady transport (θ ≈ 0.53,
  // grains saltating at up to 1.5 m/s), the quick bed about 1 s; a bed measured too early,
  // nearly at rest, rebuilds its neighbor list a fraction as often as the runs do.
  const std::string cache = "bedload_coupled_bed_" + std::to_string(side) + ".bin";
  bool cached = false;
  if (std::filesystem::exists(cache)) {
    try {
      sim.load_checkpoint(cache);
      cached = true;
    } catch (const Error&) {
    }
  }
  if (!cached) {
    std::fprintf(stderr, "depositing the %d d bed and letting it flow (cached in %s)...\n", side,
                 cache.c_str());
    sim.deposit();
    const int periods = side <= 10 ? 200 : 1000;  // 2 s and 10 s
    for (int k = 0; k < periods; ++k)
      sim.advance_period();
    sim.save_checkpoint(cache);
  }
  double fluid_seconds = 0.0;
  double averaging_seconds = 0.0;
  double period_seconds = 0.0;
  double recorded_seconds = 0.0;
  const double steps_before = sim.particle_steps();
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    sim.advance_period(samples);
    period_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // The non-DEM parts of the period, timed alone on copies of the same state, outside the
    // benchmark's clock (items_per_second counts the periods alone).
    state.PauseTiming();
    auto column = sim.column();
    t0 = std::chrono::steady_clock::now();
    column.advance(sim.config().coupling_period, sim.config().fluid_time_step);
    fluid_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    t0 = std::chrono::steady_clock::now();
    auto profile = sim.sampler().sample(sim.grains().particles(), sim.grain_drag());
    averaging_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(profile);
    // One recorded sample (what each of the period's `samples` costs besides its step): the
    // contacts of a step taken on a copy of the grains, then the profile with the contact
    // stress.
    auto grains = sim.grains();
    averaging::ContactRecorder contacts(grains.particles());
    grains.step(dem::NoExternalForce{}, contacts);
    t0 = std::chrono::steady_clock::now();
    auto recorded = sim.sampler().sample(grains.particles(), sim.grain_drag(), &contacts);
    recorded_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(recorded);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(static_cast<int64_t>(sim.particle_steps() - steps_before));
  state.counters["grains"] = static_cast<double>(sim.grains().particles().size());
  state.counters["steps_per_period"] = sim.config().coupling_period / sim.grains().time_step();
  state.counters["bytes_per_grain"] = static_cast<double>(sim.grains().bytes()) /
                                      static_cast<double>(sim.grains().particles().size());
  state.counters["fluid_share"] = fluid_seconds / period_seconds;
  state.counters["averaging_share"] = averaging_seconds / period_seconds;
  // A recorded sample (contact stress included) against a period without samples: with s
  // samples per period the averaging costs about averaging_share + s × sample_share of it.
  state.counters["sample_share"] = recorded_seconds / period_seconds;
  state.counters["transport_rate"] = sim.transport_rate();
  state.counters["shields"] = sim.shields_number();
}

}  // namespace

BENCHMARK(coupled_period)
    ->ArgNames({"side", "threads", "samples"})
    ->Args({10, 1, 10})
    ->Args({10, 2, 10})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();
BENCHMARK(coupled_period)
    ->ArgNames({"side", "threads", "samples"})
    ->Args({30, 1, 0})
    ->Args({30, 1, 1})  // the paper presets' one sample per period
    ->Args({30, 1, 10})
    ->Args({30, 2, 0})
    ->Args({30, 2, 1})
    ->Args({30, 2, 10})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10)
    ->UseRealTime();
