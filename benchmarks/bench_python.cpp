// The price of driving a run from Python: the quick bed's coupled periods run by
// bedload.Simulation.run() with a Python observer called after each period (the bedload module,
// in an embedded interpreter), against the same periods of Simulation<PaperModel> run from C++,
// alternated on two copies of one steady bed.
#include <benchmark/benchmark.h>
#include <pybind11/embed.h>

#include <bedload/core/parallel.hpp>
#include <bedload/simulation.hpp>
#include <chrono>
#include <filesystem>
#include <string>

#include "rheometer_options.hpp"

namespace py = pybind11;

namespace {

// The rheometer's quick preset: its bed, deposited and flowed 2 s, is cached in the working
// directory.
bedload::SimulationConfig quick_config() {
  bedload::SimulationConfig c;
  bedload_rheometer::Protocol p;
  bedload_rheometer::apply_preset("quick", c, p);
  return c;
}

std::string steady_bed() {
  const std::string cache = "bedload_python_bed.bin";
  bedload::Simulation<bedload::PaperModel> sim(quick_config());
  try {
    sim.load_checkpoint(cache);
    return cache;
  } catch (const bedload::Error&) {
  }
  sim.deposit();
  for (int k = 0; k < 200; ++k)
    sim.advance_period();
  sim.save_checkpoint(cache);
  return cache;
}

// Argument: periods per run() call from Python (1: one call per period; 10). Counters: each
// side's particle-steps per second and Python's over C++'s; same_bits whether the two runs
// still agree.
void python_driven_period(benchmark::State& state) {
  bedload::parallel::set_thread_count(1);
  const std::string cache = steady_bed();
  static py::scoped_interpreter interpreter;
  py::module_::import("sys").attr("path").attr("insert")(0, BEDLOAD_PYTHON_MODULE_DIR);
  py::module_ bedload_py = py::module_::import("bedload");
  py::object python_sim = bedload_py.attr("Simulation").attr("load")(cache);
  bedload::Simulation<bedload::PaperModel> cpp(quick_config());
  cpp.load_checkpoint(cache);
  py::dict scope;
  scope["sim"] = python_sim;
  py::exec(R"(
rates = []
def observer(s):
    rates.append(s.transport_rate)
)",
           scope);
  py::object observer = scope["observer"];
  const auto periods = static_cast<int>(state.range(0));
  const double duration = periods * cpp.config().coupling_period;
  double python_seconds = 0.0, cpp_seconds = 0.0;
  const double py_before = python_sim.attr("particle_steps").cast<double>();
  const double cpp_before = cpp.particle_steps();
  for (auto _ : state) {
    auto t0 = std::chrono::steady_clock::now();
    python_sim.attr("run")(duration, observer);
    auto t1 = std::chrono::steady_clock::now();
    for (int k = 0; k < periods; ++k) {
      cpp.advance_period();
      benchmark::DoNotOptimize(cpp.transport_rate());
    }
    auto t2 = std::chrono::steady_clock::now();
    python_seconds += std::chrono::duration<double>(t1 - t0).count();
    cpp_seconds += std::chrono::duration<double>(t2 - t1).count();
  }
  const double py_steps = python_sim.attr("particle_steps").cast<double>() - py_before;
  const double cpp_steps = cpp.particle_steps() - cpp_before;
  state.SetItemsProcessed(static_cast<int64_t>(py_steps + cpp_steps));
  state.counters["python_M"] = py_steps / python_seconds / 1e6;
  state.counters["cpp_M"] = cpp_steps / cpp_seconds / 1e6;
  state.counters["python_vs_cpp"] = (py_steps / python_seconds) / (cpp_steps / cpp_seconds);
  state.counters["same_bits"] =
      python_sim.attr("transport_rate").cast<double>() == cpp.transport_rate() ? 1.0 : 0.0;
}

}  // namespace

BENCHMARK(python_driven_period)
    ->ArgNames({"periods"})
    ->Arg(1)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(200)
    ->UseRealTime();
