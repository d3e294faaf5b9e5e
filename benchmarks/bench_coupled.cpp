// The full coupled step of Simulation<PaperModel>: one coupling period (DEM with fluid forces,
// averaging for φ, fluid solve), on the quick preset's bed, on the paper's 30 d × 30 d bed and
// in the Frey (2014) flume (frey2014-exp6: 1000 d long, side walls 6.5 mm apart, velocity
// fluctuations) in their flows,
// with the shares of the fluid solve, of one averaging pass (φ, the grains' velocity and drag)
// and of one recorded sample (the contact stress as well).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <bedload/core/parallel.hpp>
#include <bedload/selectable_policies.hpp>
#include <bedload/simulation.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "cpu_pin.hpp"
#include "rheometer_options.hpp"

namespace {

// The bed of side \p cells d: 10 the quick preset's, 30 paper-theta-0.5's, 1000 the
// frey2014-exp6 flume.
bedload::SimulationConfig config_for(int cells) {
  bedload::SimulationConfig c;
  if (cells == 1000) {
    bedload_rheometer::Protocol p;
    bedload_rheometer::apply_preset("frey2014-exp6", c, p);
    return c;
  }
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

// Load \p sim (made from config_for(side)) with the deposited bed in its steady flow, cached
// as a checkpoint in the working directory (the paper bed takes minutes to deposit and flow); a
// stale or foreign file is simply rebuilt.
template <class Sim>
void steady_bed(Sim& sim, int side, const std::string& law = "") {
  using namespace bedload;
  // The paper bed needs about 10 s of flow to reach its steady transport (θ ≈ 0.53,
  // grains saltating at up to 1.5 m/s), the quick bed about 1 s; a bed measured too early,
  // nearly at rest, rebuilds its neighbor list a fraction as often as the runs do. The flume
  // is timed after 10 s of flow as well.
  const std::string cache = "bedload_coupled_bed_" + std::to_string(side) + law + ".bin";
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
}

// Arguments: the bed side in d (10: quick preset, 30: paper-theta-0.5, 1000: the flume), the
// threads, and the averaging samples (contact stress included) per period, as
// bedload_rheometer's --samples-per-period.
void coupled_period(benchmark::State& state) {
  using namespace bedload;
  parallel::set_thread_count(static_cast<int>(state.range(1)));
  const auto samples = static_cast<std::size_t>(state.range(2));
  const int side = static_cast<int>(state.range(0));
  Simulation<PaperModel> sim(config_for(side));
  steady_bed(sim, side);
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

// The coupled step's parallel efficiency, measured as bench_dem_step's *_thread_scaling rows
// measure the DEM step's: one Simulation (the paper bed in its steady flow, one recorded sample
// per period as in the paper presets) advances in alternate coupling periods at one thread
// pinned to each CPU in turn and at `threads` threads, the CPUs' order rotating from one
// iteration to the next, so that every rate is taken on the same flow in the same minutes of
// the host and the team's turn follows each CPU's turn equally often (rates
// from separate rows differ by the host's drift, 10-20% on the development VM). A period is
// 555 steps; the load balancers' shares move to a new team within its first few tens of steps.
// Each round also advances `threads` independent copies of the bed (loaded from the same
// checkpoint), one per thread at one thread each, all at the same time, as bench_dem_step's
// *_copies rows do: what the cores give together to work that shares nothing, in the same
// minutes (on a shared host the cores can be slower together than alone; on the development
// VM of 2026-12-21 they were not).
// Reports the rates and
//  - efficiency: rate(threads) / Σ over those CPUs of rate(one thread on it);
//  - efficiency_vs_fastest: rate(threads) / (threads × the fastest core's one-thread rate);
//  - efficiency_vs_copies: rate(threads) / rate_copies, where rate_copies is the sum of the
//    copies' rates, each over its own period (the most a parallel run of one Simulation could
//    give on these cores at that time).
// Where the CPUs cannot be pinned, the one-thread periods run where the system puts them and
// both compare with their mean rate.
void coupled_thread_scaling(benchmark::State& state) {
  using namespace bedload;
  using clock = std::chrono::steady_clock;
  const int threads = static_cast<int>(state.range(0));
  const int side = 30;
  const bedload_bench::CpuPin pins;
  const bool pinned = static_cast<int>(pins.cpus().size()) >= threads && pins.pin(pins.cpus()[0]);
  pins.release();
  const auto singles = static_cast<std::size_t>(pinned ? threads : 1);
  parallel::set_thread_count(threads);
  Simulation<PaperModel> sim(config_for(side));
  steady_bed(sim, side);
  sim.advance_period(1);  // the team's threads start before any pinning
  // The independent copies, each advanced at one thread by its own thread of the copies' turn.
  std::vector<std::unique_ptr<Simulation<PaperModel>>> copies;
  parallel::set_thread_count(1);
  for (int c = 0; c < threads; ++c) {
    copies.push_back(std::make_unique<Simulation<PaperModel>>(config_for(side)));
    steady_bed(*copies.back(), side);
    copies.back()->advance_period(1);
  }
  std::vector<double> copy_seconds(copies.size(), 0.0);
  std::vector<double> copy_steps(copies.size(), 0.0);
  std::vector<double> seconds(singles + 1, 0.0);  // [c]: one thread on CPU c; [singles]: team
  std::vector<double> steps(singles + 1, 0.0);
  bedload_bench::RoundTrips trips;  // the CPUs' cache-line round trips, ns
  std::size_t round = 0;
  for (auto _ : state) {
    for (std::size_t turn = 0; turn <= singles + 1; ++turn) {
      // The one-thread turns, then the team's, then the copies'; the CPUs of the one-thread
      // turns in rotated order from round to round, so that the team's turn follows each CPU's
      // turn (whose core then holds the bed in its cache) equally often.
      const std::size_t k =
          turn < singles ? (round + turn) % singles : (turn == singles ? singles : singles + 1);
      if (k == singles + 1) {  // the copies, at the same time
        parallel::set_thread_count(1);
        BEDLOAD_OMP(parallel num_threads(threads)) {
          const auto c = static_cast<std::size_t>(parallel::thread_index());
          Simulation<PaperModel>& copy = *copies[c];
          const double before = copy.particle_steps();
          const auto start = clock::now();
          copy.advance_period(1);
          copy_seconds[c] += std::chrono::duration<double>(clock::now() - start).count();
          copy_steps[c] += copy.particle_steps() - before;
        }
        continue;
      }
      const bool single = k < singles;
      parallel::set_thread_count(single ? 1 : threads);
      if (single && pinned) (void)pins.pin(pins.cpus()[k]);
      const double before = sim.particle_steps();
      const auto start = clock::now();
      sim.advance_period(1);
      seconds[k] += std::chrono::duration<double>(clock::now() - start).count();
      steps[k] += sim.particle_steps() - before;
      if (single && pinned) pins.release();
    }
    // Where the host has the two CPUs this round (see round_trip_ns()).
    if (pinned && threads >= 2) trips.measure(pins);
    ++round;
  }
  parallel::set_thread_count(threads);
  double total = 0.0;
  for (const double s : steps)
    total += s;
  double together = 0.0;  // Σ of the copies' rates
  for (std::size_t c = 0; c < copies.size(); ++c) {
    total += copy_steps[c];
    together += copy_steps[c] / copy_seconds[c];
  }
  state.SetItemsProcessed(static_cast<int64_t>(total));
  double cores = 0.0;    // Σ of the one-thread rates over the CPUs
  double fastest = 0.0;  // the highest one-thread rate
  for (std::size_t c = 0; c < singles; ++c) {
    const double rate = steps[c] / seconds[c];
    if (pinned) state.counters["rate_1_thread_cpu" + std::to_string(pins.cpus()[c])] = rate;
    cores += rate;
    fastest = std::max(fastest, rate);
  }
  if (!pinned) cores *= threads;
  const double team = steps[singles] / seconds[singles];
  state.counters["grains"] = static_cast<double>(sim.grains().particles().size());
  state.counters["threads"] = threads;
  state.counters["rate_threads"] = team;
  state.counters["efficiency"] = team / cores;
  state.counters["efficiency_vs_fastest"] = team / (threads * fastest);
  state.counters["rate_copies"] = together;
  state.counters["efficiency_vs_copies"] = team / together;
  if (trips.count > 0) {
    state.counters["round_trip_ns"] = trips.mean();
    state.counters["round_trip_ns_max"] = trips.max;
  }
}

// The quick bed's coupled period with each contact law for immersed collisions: law 0 the
// paper's, 1 the lubrication film (contact::LubricatedSpringDashpot, roughness 10⁻³ d, reach
// 0.1 R*), 2 the Stokes-number restitution (contact::StokesSpringDashpot, exp(−35/St)). Each
// bed flows 2 s from its own deposit (cached). Counters: the contacts' and the list's memory
// per grain, the DEM steps per period and the solid contacts per grain.
template <class Model>
void immersed_period(benchmark::State& state, bedload::contact::LubricationModel lubrication,
                     const std::string& name) {
  using namespace bedload;
  parallel::set_thread_count(static_cast<int>(state.range(0)));
  SimulationConfig c = config_for(10);
  c.lubrication = lubrication;
  Simulation<Model> sim(c);
  steady_bed(sim, 10, name);
  const double steps_before = sim.particle_steps();
  for (auto _ : state)
    sim.advance_period(0);
  state.SetItemsProcessed(static_cast<int64_t>(sim.particle_steps() - steps_before));
  const double grains = static_cast<double>(sim.grains().particles().size());
  state.counters["bytes_per_grain"] = static_cast<double>(sim.grains().bytes()) / grains;
  state.counters["steps_per_period"] = c.coupling_period / sim.grains().time_step();
  state.counters["contacts_per_grain"] = static_cast<double>(sim.grains().contact_count()) / grains;
  state.counters["transport_rate"] = sim.transport_rate();
}

// The price of choosing the policies at run time: Simulation<SelectableModel> with the paper's
// three choices against the compiled Simulation<PaperModel>, one period of each in turn on the
// same steady quick bed, with `samples` recorded samples per period. Counters: each one's
// particle-steps per second, their ratio, and whether the two runs still hold the same bits.
void selectable_dispatch(benchmark::State& state) {
  using namespace bedload;
  parallel::set_thread_count(static_cast<int>(state.range(0)));
  const auto samples = static_cast<std::size_t>(state.range(1));
  const SimulationConfig c = config_for(10);
  Simulation<PaperModel> paper(c);
  Simulation<SelectableModel> chosen(c);
  steady_bed(paper, 10);
  steady_bed(chosen, 10);  // the same checkpoint: the choices are the paper's
  double paper_seconds = 0.0, chosen_seconds = 0.0;
  const double paper_before = paper.particle_steps();
  const double chosen_before = chosen.particle_steps();
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    paper.advance_period(samples);
    auto t1 = std::chrono::steady_clock::now();
    chosen.advance_period(samples);
    auto t2 = std::chrono::steady_clock::now();
    paper_seconds += std::chrono::duration<double>(t1 - t0).count();
    chosen_seconds += std::chrono::duration<double>(t2 - t1).count();
  }
  const double paper_steps = paper.particle_steps() - paper_before;
  const double chosen_steps = chosen.particle_steps() - chosen_before;
  state.SetItemsProcessed(static_cast<int64_t>(paper_steps + chosen_steps));
  state.counters["paper_M"] = paper_steps / paper_seconds / 1e6;
  state.counters["selectable_M"] = chosen_steps / chosen_seconds / 1e6;
  state.counters["selectable_vs_paper"] =
      (chosen_steps / chosen_seconds) / (paper_steps / paper_seconds);
  const auto& a = paper.grains().particles();
  const auto& b = chosen.grains().particles();
  state.counters["same_bits"] = a.position.x == b.position.x && a.velocity.x == b.velocity.x &&
                                        paper.transport_rate() == chosen.transport_rate()
                                    ? 1.0
                                    : 0.0;
}

void immersed_dry(benchmark::State& state) {
  immersed_period<bedload::PaperModel>(state, bedload::contact::LubricationModel::none, "");
}
void immersed_film(benchmark::State& state) {
  immersed_period<bedload::LubricatedModel>(state, bedload::contact::LubricationModel::film,
                                            "_film");
}
void immersed_stokes(benchmark::State& state) {
  immersed_period<bedload::StokesRestitutionModel>(
      state, bedload::contact::LubricationModel::stokes_restitution, "_stokes");
}

}  // namespace

BENCHMARK(selectable_dispatch)
    ->ArgNames({"threads", "samples"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(300)
    ->UseRealTime();
BENCHMARK(immersed_dry)
    ->ArgNames({"threads"})
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();
BENCHMARK(immersed_film)
    ->ArgNames({"threads"})
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();
BENCHMARK(immersed_stokes)
    ->ArgNames({"threads"})
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();
BENCHMARK(coupled_period)
    ->ArgNames({"side", "threads", "samples"})
    ->Args({10, 1, 10})
    ->Args({10, 2, 10})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(5.0)
    ->UseRealTime();
BENCHMARK(coupled_period)
    ->ArgNames({"side", "threads", "samples"})
    ->Args({1000, 1, 1})  // the flume, one sample per period as its presets
    ->Args({1000, 2, 1})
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
BENCHMARK(coupled_thread_scaling)
    ->ArgNames({"threads"})
    ->Arg(2)
    ->Iterations(12)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
