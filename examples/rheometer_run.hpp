#pragma once
// The bedload rheometer's run for one contact law (bedload_rheometer.cpp has its outputs and
// main()): the Rheometer class, which deposits, runs and averages a Simulation, writes the
// outputs and checkpoints, and run_with(), which drives it and maps every failure to an exit
// status (rheometer_options.hpp's ExitStatus).
#include <algorithm>
#include <atomic>
#include <bedload/analysis/rheology.hpp>
#include <bedload/analysis/rheology_fit.hpp>
#include <bedload/analysis/shields_target.hpp>
#include <bedload/analysis/steady_state.hpp>
#include <bedload/averaging/time_average.hpp>
#include <bedload/io/vtk.hpp>
#include <bedload/simulation.hpp>
#include <bedload/snapshots.hpp>
#include <bedload/version.hpp>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "mixture_report.hpp"
#include "rheology_report.hpp"
#include "rheometer_options.hpp"

namespace bedload_rheometer_run {

using bedload::SimulationConfig;
using bedload_rheometer::Options;
using bedload_rheometer::Protocol;
namespace fs = std::filesystem;
namespace rh = bedload_rheometer;

// The signal that asked the run to stop (SIGINT, SIGTERM), 0 while none has (set by
// bedload_rheometer.cpp's handler).
inline std::atomic<int> stop_signal{0};

// An output that could not be written: the message names what was kept and where.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Write each (name, text) of \p files to DIR/name.tmp, then rename them into place. A run's
// outputs are never lost to a failed rename: the .tmp files stay, and the error names them.
inline void publish(const fs::path& dir,
                    const std::vector<std::pair<std::string, std::string>>& files) {
  for (const auto& [name, text] : files) {
    const fs::path tmp = dir / (name + ".tmp");
    std::ofstream out(tmp);
    out << text;
    out.close();
    if (!out) throw OutputError("cannot write '" + tmp.string() + "'");
  }
  std::vector<std::string> kept;
  std::string why;
  for (const auto& [name, text] : files) {
    std::error_code ec;
    fs::rename(dir / (name + ".tmp"), dir / name, ec);
    if (ec) {
      kept.push_back((dir / (name + ".tmp")).string());
      why = ec.message();
    }
  }
  if (!kept.empty()) {
    std::string list;
    for (const auto& k : kept)
      list += (list.empty() ? "" : ", ") + k;
    throw OutputError("cannot rename the outputs into place (" + why + "); they are kept as " +
                      list);
  }
}

// The protocol's part of a checkpoint: the options it ran with, then its state.
inline void save_options(bedload::io::BinaryWriter& w, const Options& o) {
  auto text = [&](const std::string& s) { w.put(std::vector<char>(s.begin(), s.end())); };
  text(o.preset);
  text(o.conventions);
  text(o.p.deposition);
  const Protocol& p = o.p;
  for (double v : {p.spinup, p.duration, p.steady_window, p.max_steady_wait, p.vtk_every,
                   p.checkpoint_every, p.shear_rate_window, p.min_inertial_number, p.target_shields,
                   p.shields_tolerance, p.shields_window})
    w.put(v);
  for (int v : {p.batches, p.samples_per_period})
    w.put(static_cast<std::int64_t>(v));
}

inline void load_options(bedload::io::BinaryReader& r, Protocol& p, std::string& preset,
                         std::string& conventions) {
  auto text = [&] {
    std::vector<char> v;
    r.get(v);
    return std::string(v.begin(), v.end());
  };
  preset = text();
  conventions = text();
  p.deposition = text();
  for (double* v : {&p.spinup, &p.duration, &p.steady_window, &p.max_steady_wait, &p.vtk_every,
                    &p.checkpoint_every, &p.shear_rate_window, &p.min_inertial_number,
                    &p.target_shields, &p.shields_tolerance, &p.shields_window})
    r.get(*v);
  for (int* v : {&p.batches, &p.samples_per_period}) {
    std::int64_t n = 0;
    r.get(n);
    *v = static_cast<int>(n);
  }
}

// Make the output directory (and its vtk/ folder) and prove it writable before any work: a
// run must not compute for hours and then find it cannot write. With \p overwrite, the
// program's own earlier outputs there are removed, and nothing else.
inline void prepare_output(const fs::path& out, bool overwrite, bool vtk) {
  fs::create_directories(out);
  if (overwrite) {
    for (const auto& name : rh::output_files())
      fs::remove_all(out / name);
  }
  if (vtk) fs::create_directories(out / "vtk");
  const fs::path probe = out / ".bedload_write_probe";
  {
    std::ofstream f(probe);
    f << "probe\n";
    f.close();
    if (!f) throw OutputError("cannot write in the output directory '" + out.string() + "'");
  }
  fs::remove(probe);
}

// The μ(I) and φ(I) fits' warnings: too few dense points, or constants no dense flow has.
inline std::vector<std::string> fit_warnings(const bedload_report::Fits& f) {
  std::vector<std::string> w;
  constexpr std::size_t enough = 20;
  if (f.points < enough) {
    w.push_back("only " + std::to_string(f.points) + " dense points (a fit needs about " +
                std::to_string(enough) + " to be trusted; average longer)");
  }
  if (f.mu) {
    const double mu1 = (*f.mu)["mu1"], mu2 = (*f.mu)["mu2"], i0 = (*f.mu)["I0"];
    if (!(mu1 > 0.0 && mu2 > mu1 && mu2 < 5.0 && i0 > 0.0)) {
      w.push_back("mu(I): constants outside 0 < mu1 < mu2 < 5, I0 > 0 (mu1 = " +
                  bedload::detail::format_value(mu1) +
                  ", mu2 = " + bedload::detail::format_value(mu2) +
                  ", I0 = " + bedload::detail::format_value(i0) + ")");
    }
  }
  if (f.phi) {
    const double phi_max = (*f.phi)["phi_max"], a = (*f.phi)["a"];
    if (!(phi_max > 0.0 && phi_max < 1.0 && a >= 0.0)) {
      w.push_back("phi(I): constants outside 0 < phi_max < 1, a >= 0 (phi_max = " +
                  bedload::detail::format_value(phi_max) +
                  ", a = " + bedload::detail::format_value(a) + ")");
    }
  }
  return w;
}

// One run of the rheometer: the simulation and the protocol's state machine over coupling
// periods (spin-up, wait for a steady transport rate, average), all of whose state a
// checkpoint holds, so that a run resumes exactly from any period boundary. Sim is the
// Simulation of the contact law the configuration names (--contact).
template <class Sim>
class Rheometer {
 public:
  // shields_search: the water depth is being corrected for the wanted theta (--shields),
  // before the spin-up.
  enum Phase : std::uint32_t { spin_up = 0, steady_wait = 1, averaging = 2, shields_search = 3 };
  struct State {
    std::uint32_t phase = spin_up;
    double spin_end = 0.0, wait_end = 0.0, average_start = 0.0, average_end = 0.0;
    std::uint8_t steady = 0;  // the detector found the transport steady
    std::uint8_t tested = 0;  // the detector was asked (not with --max-steady-wait 0)
    double q_sum = 0.0, theta_sum = 0.0;
    std::uint64_t samples = 0;
    // The search of --shields: the current window's end, the theta sums and samples of its two
    // halves, the corrections made and whether theta came within the tolerance.
    double search_end = 0.0, search_sum[2] = {0.0, 0.0};
    std::uint64_t search_samples[2] = {0, 0};
    std::uint32_t search_windows = 0;
    std::uint32_t corrections = 0;
    std::uint8_t searched = 0, search_converged = 0;
    std::uint8_t search_close = 0;  // the last window was within the tolerance
  };

  Rheometer(Options options, const SimulationConfig& c)
      : m_o(std::move(options)), m_sim(c), m_detector(m_o.p.steady_window) {
    std::vector<double> diameters;
    for (std::size_t k = 0; k < m_sim.size_classes().size(); ++k)
      diameters.push_back(m_sim.size_classes().diameter(k));
    m_mixture.reset(diameters);
    if (m_mixture.active())
      m_timeseries =
          "t,transport_rate,shields,mixing_start_over_d" + m_mixture.timeseries_header() + "\n";
  }

  Sim& sim() noexcept { return m_sim; }
  const Options& options() const noexcept { return m_o; }
  // Whether this process writes the outputs the run publishes as it goes (false on the MPI
  // ranks but rank 0).
  void set_writes_outputs(bool writes) noexcept { m_writes = writes; }

  // A restart: the checkpoint's run, with the flags that may change (merge_restart).
  void restart(const fs::path& checkpoint) {
    m_sim.load_checkpoint(checkpoint, [&](bedload::io::BinaryReader& r) {
      const Options typed = m_o;
      Protocol saved = m_o.p;
      std::string preset, conventions;
      load_options(r, saved, preset, conventions);
      // The state as it was saved, then the flags that may change.
      m_o.p = saved;
      m_detector = bedload::analysis::SteadyStateDetector(saved.steady_window);
      load_state(r);
      m_o = rh::merge_restart(typed, m_sim.config(), saved, preset, conventions,
                              m_state.phase == averaging);
    });
    m_steps_origin = m_sim.particle_steps();
    std::fprintf(stderr, "restarted from %s at t = %.3f s\n", checkpoint.c_str(),
                 m_sim.time() - m_flow_start);
  }

  // A fresh run: the deposition (and, with --deposition yade, 1 s of fluid alone).
  void deposit() {
    const SimulationConfig& c = m_sim.config();
    bedload::dem::DepositionParameters how;
    if (m_o.p.deposition == "yade") {
      how.damped_duration = std::sqrt(2.0 * c.surface_height() / (c.gravity * std::cos(c.slope)));
    }
    const auto deposition = m_sim.deposit(how);
    m_deposition_time = deposition.damped_time + deposition.undamped_time;
    std::fprintf(stderr, "deposited in %.2f s of simulated time\n", m_sim.time());
    if (m_o.p.deposition == "yade") {
      m_sim.spin_up_fluid(1.0);
      std::fprintf(stderr, "fluid spun up for 1 s over the grains held still: theta = %.4f\n",
                   m_sim.shields_number());
    }
    begin_flow();
  }

  // A new run from another run's state (--fork): its grains and flow, with the slope and water
  // depth of the fork (merge_fork); with --shields the depth starts from the parent's, corrected
  // for the wanted theta.
  void fork(const fs::path& checkpoint) {
    m_sim.load_checkpoint(checkpoint, [](bedload::io::BinaryReader& r) { r.skip_rest(); });
    m_o = rh::merge_fork(m_o, m_sim.config());
    m_forked_from = checkpoint.string();
    m_forked_at = m_sim.time();
    m_steps_origin = m_sim.particle_steps();
    const SimulationConfig parent = m_sim.config();
    double depth = m_o.c.water_depth;
    if (m_o.p.target_shields != 0.0 && !m_o.given.count("water-depth")) {
      // The parent's theta, taken to the fork's slope as clear water would (theta ~ tan alpha at
      // a depth), corrected as the search corrects; a parent whose flow has not yet reached the
      // threshold of motion (a checkpoint of the deposition, say) tells nothing, and the fork
      // starts from the clear-water estimate, as a fresh run.
      namespace an = bedload::analysis;
      const double theta =
          m_sim.shields_number() * an::shields_per_depth(m_o.c) / an::shields_per_depth(parent);
      depth =
          theta >= an::shields_range(m_o.c).threshold
              ? an::corrected_water_depth(m_o.c, parent.water_depth, m_o.p.target_shields, theta)
              : an::water_depth_for_shields(m_o.c, m_o.p.target_shields);
    }
    if (m_o.c.slope != parent.slope || depth != parent.water_depth)
      m_sim.set_flow(m_o.c.slope, depth);
    std::fprintf(stderr, "forked from %s at t = %.3f s: slope %.4g, water depth %.4g d\n",
                 checkpoint.c_str(), m_forked_at, m_sim.config().slope, m_sim.config().water_depth);
    begin_flow();
  }

  // The flow starts now: the search of --shields first, if asked, else the spin-up.
  void begin_flow() {
    m_flow_start = m_sim.time();
    m_next_vtk = m_sim.time();
    if (m_o.p.target_shields != 0.0) {
      m_state.phase = shields_search;
      m_state.searched = 1;
      m_state.search_end = m_sim.time() + m_o.p.shields_window;
    } else {
      m_state.spin_end = m_sim.time() + m_o.p.spinup;
    }
  }

  // The end of a window of the search. Each window's theta is the mean of its second half.
  // - Not settled (the means of the two halves differ by more than twice the tolerance of the
  //   second: the fluid still spinning up, the transport still growing): the window is flowed
  //   again at the same depth.
  // - Settled and within the tolerance of the wanted theta: once is not enough (a flow may go on
  //   drifting slower than the halves tell), so the next window confirms it at the same depth;
  //   two such windows in a row end the search.
  // - Settled and further: the water depth is corrected (analysis::corrected_water_depth).
  // After max_shields_windows windows the search ends anyway, unconverged. The spin-up follows.
  void search_step() {
    const Protocol& p = m_o.p;
    const SimulationConfig& c = m_sim.config();
    const auto mean = [&](int h) {
      return m_state.search_sum[h] /
             static_cast<double>(std::max<std::uint64_t>(1, m_state.search_samples[h]));
    };
    const double theta = mean(1);
    const double before = mean(0);
    const bool settled = std::abs(theta - before) <= 2.0 * p.shields_tolerance * theta;
    ++m_state.search_windows;
    m_search.push_back({m_sim.time() - m_flow_start, c.water_depth, theta});
    const bool close = settled && std::abs(theta / p.target_shields - 1.0) <= p.shields_tolerance;
    const bool confirmed = close && m_state.search_close;
    m_state.search_close = close;
    m_state.search_end = m_sim.time() + p.shields_window;
    m_state.search_sum[0] = m_state.search_sum[1] = 0.0;
    m_state.search_samples[0] = m_state.search_samples[1] = 0;
    if (confirmed ||
        m_state.search_windows >= static_cast<std::uint32_t>(Protocol::max_shields_windows)) {
      m_state.search_converged = confirmed;
      std::fprintf(stderr,
                   "%stheta = %.4f at a water depth of %.4g d after %u corrections (wanted %.4g)\n",
                   confirmed ? "" : "warning: no theta within the tolerance: ", theta,
                   c.water_depth, m_state.corrections, p.target_shields);
      m_state.phase = spin_up;
      m_state.spin_end = m_sim.time() + p.spinup;
      return;
    }
    if (!settled || close) {
      std::fprintf(stderr, "theta = %.4f at a water depth of %.4g d, %s (%.4f before)\n", theta,
                   c.water_depth, close ? "to be confirmed" : "still changing", before);
      return;
    }
    const double depth =
        bedload::analysis::corrected_water_depth(c, c.water_depth, p.target_shields, theta);
    std::fprintf(stderr, "theta = %.4f at a water depth of %.4g d: now %.4g d\n", theta,
                 c.water_depth, depth);
    m_sim.set_flow(c.slope, depth);
    ++m_state.corrections;
  }

  // Coupling periods to the end of the averaging; false if a signal stopped them first (the
  // state then at a period boundary, checkpointed).
  bool run() {
    const Protocol& p = m_o.p;
    const double half = 0.5 * m_sim.config().coupling_period;
    const fs::path out = p.out;
    double next_checkpoint = m_sim.time() + p.checkpoint_every;
    for (;;) {
      if (m_state.phase == shields_search && m_sim.time() + half >= m_state.search_end)
        search_step();
      if (m_state.phase == spin_up && m_sim.time() + half >= m_state.spin_end) {
        m_state.phase = steady_wait;
        m_state.wait_end = m_sim.time() + p.max_steady_wait;
        m_state.tested = p.max_steady_wait > 0.0;
      }
      if (m_state.phase == steady_wait &&
          (m_state.steady || !m_state.tested || m_sim.time() + half >= m_state.wait_end)) {
        if (m_state.tested && !m_state.steady) {
          std::fprintf(stderr, "warning: no steady transport rate after %.1f s; averaging anyway\n",
                       p.max_steady_wait);
        }
        m_state.phase = averaging;
        start_averaging(m_sim.time());
      }
      if (m_state.phase == averaging && m_sim.time() + half >= m_state.average_end) return true;
      if (stop_signal.load() != 0) {
        m_sim.save_checkpoint(out / "checkpoint.bin", [&](auto& w) { save(w); });
        return false;
      }
      period();
      if (p.checkpoint_every > 0.0 && m_sim.time() + half >= next_checkpoint) {
        m_sim.save_checkpoint(out / "checkpoint.bin", [&](auto& w) { save(w); });
        if (m_writes) publish(out, {{"summary.json", status_summary("running")}});
        next_checkpoint += p.checkpoint_every;
      }
    }
  }

  // The outputs, averaged over what the run has averaged so far (\p complete: all of it).
  std::vector<std::pair<std::string, std::string>> outputs(bool complete) const;

  double flow_start() const noexcept { return m_flow_start; }
  // summary.json while the run is not finished: \p status ("running", "stopped by the
  // watchdog", "failed"), where the run is and its last checkpoint, so that a run killed
  // without a chance to write (SIGKILL, a node lost) still says it did not finish.
  std::string status_summary(const char* status) const {
    static constexpr const char* phases[] = {"spin-up", "steady-state wait", "averaging",
                                             "shields search"};
    nlohmann::json j;
    j["complete"] = false;
    j["status"] = status;
    j["version"] = bedload::version_string;
    j["command_line"] = m_o.command_line;
    j["preset"] = m_o.preset;
    j["seed"] = m_sim.config().seed;
    j["phase"] = phases[std::min<std::uint32_t>(m_state.phase, 3)];
    j["flow_time"] = m_sim.time() - m_flow_start;
    j["wall_time"] = wall();
    const fs::path checkpoint = fs::path(m_o.p.out) / "checkpoint.bin";
    j["checkpoint"] = fs::exists(checkpoint) ? checkpoint.string() : "";
    if (m_o.p.target_shields != 0.0) j["shields_requested"] = m_o.p.target_shields;
    return j.dump(2) + "\n";
  }

  // The state the run ends in, for a fork of it (--fork) or a longer restart.
  void save_final_checkpoint() {
    m_sim.save_checkpoint(fs::path(m_o.p.out) / "checkpoint.bin", [&](auto& w) { save(w); });
  }
  // t, q*, θ and the mixing length's start of every period completed so far.
  const std::string& timeseries() const noexcept { return m_timeseries; }
  double wall() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_wall_start).count();
  }
  double steps_per_second() const { return (m_sim.particle_steps() - m_steps_origin) / wall(); }

 private:
  void start_averaging(double start) {
    const Protocol& p = m_o.p;
    const std::size_t n = m_sim.grid().size();
    m_state.average_start = start;
    m_state.average_end = start + p.duration;
    // A period is a whole number of DEM steps, a little longer or shorter than
    // coupling_period, and the averaging stops at the period boundary nearest its end: the
    // samples of the last period may lie up to about half a period past the nominal end.
    // The accumulators' window covers them (one period more), so no sample is ever refused.
    const double window = p.duration + m_sim.config().coupling_period;
    m_average.emplace(n, start, window, static_cast<std::size_t>(p.batches));
    m_fluid.emplace(3 * n, start, window, static_cast<std::size_t>(p.batches));
    m_mixture.start_averaging(n, start, window, static_cast<std::size_t>(p.batches));
  }

  void period() {
    Protocol& p = m_o.p;
    const double t = m_sim.time();
    if (p.inject_nan_at >= 0.0 && t - m_flow_start >= p.inject_nan_at) {
      auto& grains = m_sim.grains().particles();
      for (std::size_t i = 0; i < grains.size(); ++i) {
        if (!grains.fixed[i]) {
          grains.velocity.x[i] = std::nan("");
          break;
        }
      }
      p.inject_nan_at = -1.0;
    }
    // A period that may end at a snapshot records its last step's contacts for it.
    if (p.vtk_contacts && t + 1.5 * m_sim.config().coupling_period > m_next_vtk)
      m_sim.record_contacts_at_period_end();
    if (m_state.phase == averaging) {
      m_sim.advance_period(static_cast<std::size_t>(p.samples_per_period));
      for (const auto& sample : m_sim.samples()) {
        m_average->add(sample.time, sample.profile);
        m_mixture.add_sample(sample.time, sample.classes);
      }
      m_fluid->add(t, m_sim.fluid_profile());
      m_state.q_sum += m_sim.transport_rate();
      m_q_samples.push_back(m_sim.transport_rate());
      m_state.theta_sum += m_sim.shields_number();
      ++m_state.samples;
      after_period("averaging", m_state.average_end);
    } else {
      m_sim.advance_period();
      if (m_state.phase == steady_wait) {
        m_detector.add(m_sim.time(), m_sim.transport_rate());
        m_state.steady = m_detector.steady();
      }
      if (m_state.phase == shields_search) {
        const int half = m_sim.time() > m_state.search_end - 0.5 * p.shields_window ? 1 : 0;
        m_state.search_sum[half] += m_sim.shields_number();
        ++m_state.search_samples[half];
      }
      after_period(m_state.phase == spin_up          ? "spin-up"
                   : m_state.phase == shields_search ? "shields"
                                                     : "steady?",
                   m_state.phase == spin_up          ? m_state.spin_end
                   : m_state.phase == shields_search ? m_state.search_end
                                                     : m_state.wait_end);
    }
  }

  // The height, in d, below which the mixing length is zero: the wall, or with the Li &
  // Sawamoto integral started above the packed cells (Yade's), the top of the highest cell at
  // its phi_max, where the turbulence of the column starts.
  [[nodiscard]] double mixing_start_over_d() const {
    const auto lm = m_sim.column().mixing_length();
    std::size_t f = 0;
    while (f + 1 < lm.size() && lm[f + 1] == 0.0)
      ++f;
    return static_cast<double>(f) * m_sim.column().cell_size() / m_o.c.diameter;
  }

  void after_period(const char* phase, double phase_end) {
    const Protocol& p = m_o.p;
    char line[128];
    std::snprintf(line, sizeof line, "%.6g,%.8g,%.8g,%.6g", m_sim.time() - m_flow_start,
                  m_sim.transport_rate(), m_sim.shields_number(), mixing_start_over_d());
    m_timeseries += line;
    if (m_mixture.active()) {
      m_timeseries +=
          m_mixture.add_period(m_sim.time() - m_flow_start, m_sim.class_transport_rates(),
                               m_sim.class_centroids(), m_o.c.diameter, m_state.phase == averaging);
    }
    m_timeseries += '\n';
    if (p.vtk_every > 0 && m_sim.time() >= m_next_vtk) snapshot();
    if (wall() - m_last_report > 2.0) {
      m_last_report = wall();
      const double remaining = std::max(0.0, phase_end - m_sim.time()) +
                               (std::string(phase) == "averaging" ? 0.0 : p.duration);
      const double seconds_per_sim_second = wall() / std::max(1e-9, m_sim.time());
      std::fprintf(stderr,
                   "[%s] t = %.2f s, %.3g particle-steps/s, q* = %.4f, theta = %.4f, ETA %.0f s\n",
                   phase, m_sim.time() - m_flow_start, steps_per_second(), m_sim.transport_rate(),
                   m_sim.shields_number(), remaining * seconds_per_sim_second);
    }
  }

  // A snapshot (--vtk-every): the grains as vtk/particles_NNNNN.vtp, the collection
  // vtk/particles.pvd listing every snapshot with its flow time, and the column's profiles at
  // that time appended to fluid_column.csv's rows.
  // With --vtk-fields contacts, the grains carry their contact stress and the force network of
  // the same step goes to vtk/contacts_NNNNN.vtp, listed in vtk/contacts.pvd.
  void snapshot() {
    const double t = m_sim.time() - m_flow_start;
    char name[64];
    std::snprintf(name, sizeof name, "particles_%05d.vtp", m_vtk_index);
    const fs::path dir = fs::path(m_o.p.out) / "vtk";
    const auto& grains = m_sim.grains().particles();
    const std::uint64_t seed = m_sim.config().seed;
    if (m_o.p.vtk_contacts) {
      if (m_sim.contacts_time() != m_sim.time())
        throw bedload::Error("bedload_rheometer: the snapshot's contacts were not recorded");
      char network[64];
      std::snprintf(network, sizeof network, "contacts_%05d.vtp", m_vtk_index);
      bedload::io::write_vtp(dir / network,
                             bedload::io::contact_network(grains, m_sim.contacts(), t, seed));
      m_contact_entries.push_back({t, network});
      bedload::io::write_pvd(dir / "contacts.pvd", m_contact_entries);
      bedload::io::write_vtp(dir / name,
                             bedload::io::grain_snapshot(grains, m_sim.contacts(), t, seed));
    } else {
      bedload::io::write_vtp(dir / name, bedload::io::grain_snapshot(grains, t, seed));
    }
    ++m_vtk_index;
    m_vtk_entries.push_back({t, name});
    bedload::io::write_pvd(dir / "particles.pvd", m_vtk_entries);
    auto& column = m_sim.column();
    const auto nut = column.eddy_viscosity();
    for (std::size_t k = 0; k < column.cells(); ++k) {
      char row[160];
      std::snprintf(row, sizeof row, "%.6g,%.8g,%.8g,%.8g,%.8g,%.8g\n", t, column.cell_centre(k),
                    column.velocity()[k], column.solid_fraction()[k], 0.5 * (nut[k] + nut[k + 1]),
                    0.5 * (column.reynolds_stress(k) + column.reynolds_stress(k + 1)));
      m_fluid_column += row;
    }
    m_next_vtk += m_o.p.vtk_every;
  }

  void save(bedload::io::BinaryWriter& w) const {
    save_options(w, m_o);
    w.put(m_state);
    w.put(m_flow_start);
    w.put(m_deposition_time);
    w.put(m_next_vtk);
    w.put(m_vtk_index);
    w.put(std::vector<char>(m_timeseries.begin(), m_timeseries.end()));
    m_detector.save(w);
    w.put(m_q_samples);
    std::vector<double> search;
    for (const auto& s : m_search)
      search.insert(search.end(), {s.flow_time, s.water_depth, s.shields});
    w.put(search);
    w.put(std::vector<char>(m_forked_from.begin(), m_forked_from.end()));
    w.put(m_forked_at);
    for (const auto* entries : {&m_vtk_entries, &m_contact_entries}) {
      std::vector<double> times;
      std::string names;
      for (const auto& e : *entries) {
        times.push_back(e.time);
        names += e.file + '\n';
      }
      w.put(times);
      w.put(std::vector<char>(names.begin(), names.end()));
    }
    w.put(std::vector<char>(m_fluid_column.begin(), m_fluid_column.end()));
    if (m_state.phase == averaging) {
      m_average->save(w);
      m_fluid->save(w);
    }
    if (m_mixture.active()) m_mixture.save(w, m_state.phase == averaging);
  }

  void load_state(bedload::io::BinaryReader& r) {
    r.get(m_state);
    r.get(m_flow_start);
    r.get(m_deposition_time);
    r.get(m_next_vtk);
    r.get(m_vtk_index);
    std::vector<char> text;
    r.get(text);
    m_timeseries.assign(text.begin(), text.end());
    m_detector.load(r);
    r.get(m_q_samples);
    std::vector<double> search;
    r.get(search);
    m_search.clear();
    for (std::size_t k = 0; k + 2 < search.size(); k += 3)
      m_search.push_back({search[k], search[k + 1], search[k + 2]});
    std::vector<char> forked;
    r.get(forked);
    m_forked_from.assign(forked.begin(), forked.end());
    r.get(m_forked_at);
    for (auto* entries : {&m_vtk_entries, &m_contact_entries}) {
      std::vector<double> times;
      std::vector<char> names;
      r.get(times);
      r.get(names);
      entries->clear();
      std::size_t from = 0;
      const std::string all(names.begin(), names.end());
      for (double t : times) {
        const std::size_t end = all.find('\n', from);
        if (end == std::string::npos)
          throw bedload::Error("bedload_rheometer: checkpoint is malformed (snapshots)");
        entries->push_back({t, all.substr(from, end - from)});
        from = end + 1;
      }
    }
    std::vector<char> column;
    r.get(column);
    m_fluid_column.assign(column.begin(), column.end());
    if (m_state.phase == averaging) {
      start_averaging(m_state.average_start);
      m_average->load(r);
      m_fluid->load(r);
    }
    if (m_mixture.active()) m_mixture.load(r, m_state.phase == averaging);
  }

  Options m_o;
  Sim m_sim;
  bool m_writes = true;
  State m_state;
  bedload::analysis::SteadyStateDetector m_detector;
  std::optional<bedload::averaging::TimeAverage> m_average;
  std::optional<bedload::averaging::BatchMeans> m_fluid;
  bedload_report::MixtureRecord m_mixture;
  std::vector<double> m_q_samples;
  // Each window of the search of --shields: its end (flow time, s), the water depth (d) and
  // the window's mean theta.
  struct SearchWindow {
    double flow_time, water_depth, shields;
  };
  std::vector<SearchWindow> m_search;
  std::vector<bedload::io::PvdEntry> m_vtk_entries;      // the snapshots written, with their times
  std::vector<bedload::io::PvdEntry> m_contact_entries;  // the force networks written
  // fluid_column.csv: the column at each snapshot (t, z, u, phi, nu_t, R_xz per cell).
  std::string m_fluid_column = "t,z,u,phi,nu_t,reynolds_xz\n";
  std::string m_forked_from;  // the checkpoint a fork started from, else empty
  double m_forked_at = 0.0;   // its simulated time, s
  std::string m_timeseries = "t,transport_rate,shields,mixing_start_over_d\n";
  double m_flow_start = 0.0;
  double m_deposition_time = 0.0;
  double m_next_vtk = 0.0;
  int m_vtk_index = 0;
  double m_last_report = 0.0;
  double m_steps_origin = 0.0;  // particle-steps before this process (those of a checkpoint)
  std::chrono::steady_clock::time_point m_wall_start = std::chrono::steady_clock::now();
};

template <class Sim>
std::vector<std::pair<std::string, std::string>> Rheometer<Sim>::outputs(bool complete) const {
  const Protocol& p = m_o.p;
  const SimulationConfig& c = m_sim.config();
  const double d = c.diameter;
  nlohmann::json summary;
  summary["complete"] = complete;
  summary["status"] = complete ? "finished" : "interrupted";
  summary["version"] = bedload::version_string;
  summary["command_line"] = m_o.command_line;
  summary["preset"] = m_o.preset;
  summary["conventions"] = m_o.conventions;
  summary["seed"] = c.seed;
  summary["parameters"] = {{"diameter", c.diameter},
                           {"particle_density", c.particle_density},
                           {"fluid_density", c.fluid.density},
                           {"viscosity", c.fluid.kinematic_viscosity},
                           {"restitution", c.restitution},
                           {"friction", c.friction},
                           {"tangential_stiffness_ratio", c.tangential_stiffness_ratio},
                           {"slope", c.slope},
                           {"length_x", c.length_x},
                           {"length_y", c.length_y},
                           {"layers", c.layers},
                           {"phi_max", c.phi_max},
                           {"mixing_phi_max", c.resolved_mixing_phi_max()},
                           {"drag_inertial", c.drag_inertial},
                           {"drag_viscous", c.drag_viscous},
                           {"drag_exponent", c.drag_exponent},
                           {"water_depth_over_d", c.water_depth},
                           {"free_surface_height", c.surface_height()},
                           {"dz", c.dz},
                           {"coupling_period", c.coupling_period},
                           {"time_step", m_sim.grains().time_step()},
                           {"steps_per_contact", c.steps_per_contact},
                           {"skin", m_sim.grains().neighbor_list().skin()},
                           {"fluid_time_step", c.fluid_time_step},
                           {"fluctuation_lifetime", c.fluctuation_lifetime},
                           {"fluctuation_streamwise", c.fluctuation_streamwise},
                           {"fluctuation_normal", c.fluctuation_normal},
                           {"fluctuation_spanwise", c.fluctuation_spanwise},
                           {"fluctuation_bed_fraction", c.fluctuation_bed_fraction},
                           {"spinup", p.spinup},
                           {"duration", p.duration},
                           {"steady_window", p.steady_window},
                           {"max_steady_wait", p.max_steady_wait},
                           {"batches", p.batches},
                           {"samples_per_period", p.samples_per_period},
                           {"threads", p.threads},
                           {"gravity", c.gravity},
                           {"shear_rate_window_over_d", p.shear_rate_window},
                           {"min_inertial_number", p.min_inertial_number}};
  // The contact law's stiffness as the run used it (the rigid-grain rule resolved).
  const auto& law = m_sim.grains().law();
  if constexpr (requires { law.normal().stiffness; }) {
    summary["parameters"]["normal_stiffness"] = law.normal().stiffness;
  } else {
    summary["parameters"]["effective_modulus"] = law.normal().effective_modulus;
  }
  // The lubrication film as the run used it (the roughness resolved), and its time step.
  if constexpr (bedload::acts_across_gaps_v<std::remove_cvref_t<decltype(law)>>) {
    summary["parameters"]["lubrication_roughness"] = law.lubrication().roughness;
    summary["parameters"]["lubrication_range"] = law.lubrication().range;
    summary["parameters"]["lubrication_viscosity"] = law.lubrication().viscosity;
    summary["parameters"]["time_step"] = m_sim.grains().time_step();
  }
  if constexpr (std::remove_cvref_t<decltype(law)>::per_contact) {  // e_dry f(St)
    summary["parameters"]["critical_stokes"] = c.critical_stokes;
    summary["parameters"]["stokes_decay"] = c.stokes_decay;
  }
  if (c.polydisperse()) {
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t k = 0; k < c.grain_class_count(); ++k) {
      const auto& g = c.grain_classes[k];
      list.push_back(
          {{"diameter", g.diameter},
           {"layers", g.layers},
           {"share", g.share},
           {"placement", g.placement == bedload::dem::Placement::top ? "top" : "mixed"}});
    }
    summary["parameters"]["grain_classes"] = list;
    summary["parameters"]["size_min"] = c.size_min;
    summary["parameters"]["size_max"] = c.size_max;
    summary["parameters"]["size_sigma"] = c.size_sigma;
    summary["parameters"]["mobile_layers"] = c.mobile_layers();
  }
  for (const auto& flag : rh::choice_flags()) {
    std::string key = flag.name;
    std::replace(key.begin(), key.end(), '-', '_');
    summary["parameters"][key] = flag.get(c, p);
  }
  summary["grains"] = m_sim.grains().particles().size();
  summary["mobile_grains"] = m_sim.grains().particles().mobile_count();
  if constexpr (requires { m_sim.fluctuations().draws(); }) {
    const auto& f = m_sim.fluctuations();
    if (f.active()) {
      summary["fluctuations"] = {{"draws", f.draws()},
                                 {"last_bed_elevation_over_d", f.bed() / d},
                                 {"last_lifetime", f.lifetime()}};
    }
  }
  summary["deposition_time"] = m_deposition_time;
  if (!m_forked_from.empty())
    summary["forked_from"] = {{"checkpoint", m_forked_from}, {"time", m_forked_at}};
  if (p.target_shields != 0.0) {
    nlohmann::json windows = nlohmann::json::array();
    for (const auto& s : m_search)
      windows.push_back({{"flow_time", s.flow_time},
                         {"depth_over_d", s.water_depth},
                         {"mean_shields", s.shields}});
    summary["shields_requested"] = p.target_shields;
    summary["shields_search"] = {
        {"tolerance", p.shields_tolerance},           {"window", p.shields_window},
        {"corrections", m_state.corrections},         {"windows_flowed", m_state.search_windows},
        {"converged", m_state.search_converged != 0}, {"windows", windows}};
  }
  summary["steady_state_tested"] = m_state.tested != 0;
  summary["steady_state_reached"] = m_state.steady != 0;
  summary["drag_impulse_to_grains"] = m_sim.drag_impulse_to_grains();
  summary["drag_impulse_from_fluid"] = m_sim.drag_impulse_from_fluid();
  summary["drag_impulse_relative_difference"] =
      (m_sim.drag_impulse_from_fluid() - m_sim.drag_impulse_to_grains()) /
      m_sim.drag_impulse_to_grains();
  summary["flow_time"] = m_sim.time() - m_flow_start;
  summary["wall_time"] = wall();
  summary["particle_steps_per_second"] = steps_per_second();
  std::vector<std::pair<std::string, std::string>> files{{"timeseries.csv", m_timeseries}};
  if (p.vtk_every > 0.0) files.emplace_back("fluid_column.csv", m_fluid_column);
  const std::size_t samples = static_cast<std::size_t>(m_state.samples);
  if (m_state.phase != averaging || samples < 2) {
    // Stopped before two periods were averaged: no profiles yet.
    summary["samples"] = samples;
    files.emplace_back("summary.json", summary.dump(2) + "\n");
    return files;
  }
  const auto& grid = m_sim.grid();
  const std::size_t n = grid.size();
  const auto result = m_average->result();
  const auto fm = m_fluid->mean();
  const auto fse = m_fluid->standard_error();
  const auto& m = result.mean;
  const auto& se = result.standard_error;

  // The rheology (analysis/rheology.hpp): γ̇ by a local linear regression over
  // ±shear-rate-window, I = γ̇ d/√(P/ρ_p), μ = τ_xz/P, the weight term and residual of
  // Eq. 12, the split at the shear-rate peak, and the fits of Eqs. 8-9 on the dense part.
  const auto mean = bedload_report::mean_profiles(grid, result, fm);
  auto settings = m_sim.rheology_settings();
  settings.derivative_half_width = p.shear_rate_window * d;
  const auto rheo = bedload::analysis::analyse(mean, settings);
  const auto dense = bedload::analysis::dense_points(mean, rheo, p.min_inertial_number);
  const auto fits = bedload_report::fit_all(dense);
  std::string profiles =
      "z,z_over_d,phi,vp_x,uf_x,tau_p_xz,p_p,tau_f_xz,reynolds_xz,gravity_xz,shear_rate,inertial_"
      "number,mu,"
      "momentum_residual,phi_se,vp_x_se,uf_x_se,tau_p_xz_se,p_p_se,tau_f_xz_se,reynolds_xz_se,"
      "shear_rate_se,inertial_number_se,mu_se,part" +
      m_mixture.profile_header() + "\n";
  const auto classes = m_mixture.results();
  for (std::size_t k = 0; k < n; ++k) {
    const double z = grid.centre(k);
    char row[1024];
    std::snprintf(row, sizeof row,
                  "%.12g,%.6g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.4g,%."
                  "4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%d",
                  z, z / d, m.phi[k], m.velocity[k].x(), fm[k], mean.particle_shear_stress[k],
                  mean.particle_pressure[k], fm[n + k], fm[2 * n + k], rheo.weight[k],
                  rheo.shear_rate[k], rheo.inertial_number[k], rheo.friction[k], rheo.residual[k],
                  se.phi[k], se.velocity[k].x(), fse[k], mean.shear_stress_se[k],
                  mean.pressure_se[k], fse[n + k], fse[2 * n + k], rheo.shear_rate_se[k],
                  rheo.inertial_number_se[k], rheo.friction_se[k], static_cast<int>(rheo.part[k]));
    profiles += row;
    if (m_mixture.active()) profiles += bedload_report::MixtureRecord::profile_row(classes, k);
    profiles += '\n';
  }

  const double q_mean = m_state.q_sum / static_cast<double>(samples);
  double q_var = 0.0;
  const std::size_t per_batch =
      std::max<std::size_t>(1, m_q_samples.size() / static_cast<std::size_t>(p.batches));
  std::vector<double> q_batches;
  for (std::size_t b = 0; b + per_batch <= m_q_samples.size(); b += per_batch) {
    double s = 0.0;
    for (std::size_t i = b; i < b + per_batch; ++i)
      s += m_q_samples[i];
    q_batches.push_back(s / static_cast<double>(per_batch));
  }
  for (double qb : q_batches)
    q_var += (qb - q_mean) * (qb - q_mean);
  const double q_se =
      q_batches.size() > 1 ? std::sqrt(q_var / (q_batches.size() - 1.0) / q_batches.size()) : 0.0;

  summary["averaging_start"] = m_state.average_start - m_flow_start;
  summary["averaged_time"] = m_sim.time() - m_state.average_start;
  summary["samples"] = samples;
  summary["shields"] = m_state.theta_sum / static_cast<double>(samples);
  summary["shields_from_mean_profile"] = rheo.shields;
  summary["transport_rate"] = q_mean;
  summary["transport_rate_standard_error"] = q_se;
  // The same rate as grains crossing the width l_y per second: for one size q* sqrt((rho_p/rho_f
  // - 1) g cos(alpha) d^3) l_y / (pi d^3 / 6); for a mixture each class's part over its own
  // grain volume (grains_per_q the ratio to q* of their sum).
  double grains_per_q = std::sqrt((c.particle_density / c.fluid.density - 1.0) * c.gravity *
                                  std::cos(c.slope) * d * d * d) *
                        c.length_y / (bedload::constants::pi * d * d * d / 6.0);
  if (c.polydisperse()) {
    summary["mixture_diameter"] = m_sim.mixture_diameter();
    const auto& sc = m_sim.size_classes();
    const auto& g = m_sim.grains().particles();
    std::vector<std::size_t> count(sc.size(), 0);
    std::vector<double> volume(sc.size(), 0.0);
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (g.fixed[i]) continue;
      const std::size_t k = sc.of(g.radius[i]);
      ++count[k];
      volume[k] += bedload::constants::sphere_volume(g.radius[i]);
    }
    double all = 0.0;
    for (double v : volume)
      all += v;
    const std::vector<double> q =
        m_mixture.active() ? m_mixture.mean_rates() : std::vector<double>{};
    const double scale = m_sim.transport_scale();
    double grains = 0.0;
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t k = 0; k < sc.size(); ++k) {
      nlohmann::json e = {
          {"class", k + 1}, {"grains", count[k]}, {"volume_share", volume[k] / all}};
      if (sc.size() > 1) {
        const double dk = sc.diameter(k);
        const double per_second =
            q[k] * scale * c.length_y / (bedload::constants::pi * dk * dk * dk / 6.0);
        e["diameter"] = dk;
        e["transport_rate"] = q[k];
        e["transport_rate_grains_per_second"] = per_second;
        grains += per_second;
      }
      list.push_back(e);
    }
    summary["grain_classes"] = list;
    if (m_mixture.active()) {
      grains_per_q = q_mean != 0.0 ? grains / q_mean : 0.0;
      summary["segregation"] = m_mixture.segregation(1.0);
    }
  }
  summary["transport_rate_grains_per_second"] = q_mean * grains_per_q;
  summary["transport_rate_grains_per_second_standard_error"] = q_se * grains_per_q;
  summary["momentum_balance_max_residual_over_bed_shear_stress"] = rheo.max_relative_residual;
  summary["rheology"] = bedload_report::balance_json(rheo, settings);
  summary["rheology"]["min_inertial_number"] = p.min_inertial_number;
  summary["rheology"]["fits"] = bedload_report::fits_json(fits);
  const auto warnings = fit_warnings(fits);
  summary["rheology"]["fits"]["trusted"] = warnings.empty();
  summary["rheology"]["fits"]["warnings"] = warnings;
  files.emplace_back("profiles.csv", profiles);
  files.emplace_back(
      "fit.csv", bedload_report::fit_csv_header() + bedload_report::fit_csv_rows(m_o.preset, fits));
  files.emplace_back("summary.json", summary.dump(2) + "\n");
  if (complete) {
    std::fprintf(stderr,
                 "done: theta = %.4f, q* = %.4f +- %.4f (%.3g +- %.2g grains/s), %.0f s wall, %.3g "
                 "particle-steps/s -> %s\n",
                 summary["shields"].get<double>(), q_mean, q_se, q_mean * grains_per_q,
                 q_se * grains_per_q, wall(), steps_per_second(), p.out.c_str());
  }
  if (fits.mu) {
    std::fprintf(
        stderr,
        "mu(I) on %zu dense points: mu1 = %.3f +- %.3f, mu2 = %.3f +- %.3f, I0 = %.3f +- %.3f\n",
        fits.points, fits.mu->value[0], fits.mu->standard_error[0], fits.mu->value[1],
        fits.mu->standard_error[1], fits.mu->value[2], fits.mu->standard_error[2]);
  } else {
    std::fprintf(stderr, "mu(I): %s\n", fits.mu_error.c_str());
  }
  if (fits.phi) {
    std::fprintf(stderr, "phi(I): phi_max = %.3f +- %.3f, a = %.3f +- %.3f\n", fits.phi->value[0],
                 fits.phi->standard_error[0], fits.phi->value[1], fits.phi->standard_error[1]);
  } else {
    std::fprintf(stderr, "phi(I): %s\n", fits.phi_error.c_str());
  }
  for (const auto& w : warnings)
    std::fprintf(stderr, "warning: fits not to be trusted: %s\n", w.c_str());
  return files;
}

// What, where and when, next to the last good checkpoint (written only after a period that
// passed the watchdog, so it is intact), and the time series of every period that passed it.
inline int stopped_by_watchdog(const bedload::WatchdogError& e, const Options& o, double flow_start,
                               const std::string& timeseries) {
  const auto& d = e.diagnostic();
  nlohmann::json j;
  j["what"] = d.what;
  j["quantity"] = d.quantity;
  j["value"] = d.value;
  j["allowed"] = d.limit;
  j["grain_index"] = d.grain_index;
  j["grain_id"] = d.grain_id;
  j["fluid_cell"] = d.fluid_cell;
  j["position"] = {d.x, d.y, d.z};
  j["time"] = d.time;
  j["flow_time"] = d.time - flow_start;
  j["step"] = d.step;
  j["preset"] = o.preset;
  j["seed"] = o.c.seed;
  j["version"] = bedload::version_string;
  j["command_line"] = o.command_line;
  const fs::path checkpoint = fs::path(o.p.out) / "checkpoint.bin";
  j["last_good_checkpoint"] = fs::exists(checkpoint) ? checkpoint.string() : "";
  j["message"] = e.what();
  try {
    publish(o.p.out,
            {{"diagnostic.json", j.dump(2) + "\n"}, {"diagnostic_timeseries.csv", timeseries}});
  } catch (const std::exception& w) {
    std::cerr << "bedload_rheometer: " << w.what() << '\n';
  }
  std::cerr << "bedload_rheometer: " << e.what() << "\nbedload_rheometer: stopped; see "
            << (fs::path(o.p.out) / "diagnostic.json").string()
            << (fs::exists(checkpoint) ? "; the last good checkpoint is " + checkpoint.string()
                                       : std::string())
            << '\n';
  return rh::exit_watchdog;
}

template <class Sim>
int run_with(const Options& o, const SimulationConfig& c) {
  std::optional<Rheometer<Sim>> rheometer;
  try {
    rheometer.emplace(o, c);
    if (o.restart) rheometer->restart(*o.restart);
    if (o.fork) rheometer->fork(*o.fork);
  } catch (const bedload::ParameterError& e) {
    std::cerr << "bedload_rheometer: " << rh::describe(e, &o) << '\n';
    return rh::exit_bad_input;
  } catch (const bedload::WatchdogError& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_bad_input;
  } catch (const bedload::Error& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_bad_input;
  }
  Rheometer<Sim>& r = *rheometer;
  const Options& options = r.options();
  const fs::path out = options.p.out;
  const Sim& sim = r.sim();
  std::fprintf(
      stderr,
      "bedload_rheometer %s: %zu grains (%zu mobile), seed %llu, dt %.3g s, %zu fluid cells\n",
      bedload::version_string, sim.grains().particles().size(),
      sim.grains().particles().mobile_count(), static_cast<unsigned long long>(sim.config().seed),
      sim.grains().time_step(), sim.column().cells());
  try {
    // Every input accepted: the output directory, proven writable, and the command line.
    prepare_output(out, options.overwrite && !options.restart, options.p.vtk_every > 0);
    {
      std::ofstream f(out / "command.txt", options.restart ? std::ios::app : std::ios::trunc);
      f << (options.restart ? "restart: " : "") << "bedload_rheometer " << options.command_line
        << "\n";
      if (!f) throw OutputError("cannot write '" + (out / "command.txt").string() + "'");
    }
    publish(out, {{"summary.json", r.status_summary("running")}});
    if (!options.restart && !options.fork) r.deposit();
    const bool finished = r.run();
    if (finished && options.p.checkpoint_every > 0.0) r.save_final_checkpoint();
    publish(out, r.outputs(finished));
    if (!finished) {
      std::cerr << "bedload_rheometer: stopped by signal " << stop_signal.load()
                << " at t = " << sim.time() - r.flow_start()
                << " s; the outputs so far are marked incomplete "
                << "and " << (out / "checkpoint.bin").string()
                << " holds the run: --restart it to continue\n";
      return rh::exit_interrupted;
    }
  } catch (const bedload::WatchdogError& e) {
    try {
      publish(out, {{"summary.json", r.status_summary("stopped by the watchdog")}});
    } catch (const std::exception&) {
    }
    return stopped_by_watchdog(e, options, r.flow_start(), r.timeseries());
  } catch (const OutputError& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_output;
  } catch (const fs::filesystem_error& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return rh::exit_output;
  } catch (const bedload::Error& e) {  // a StateError among them: the bed did not settle, say
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    try {
      publish(out, {{"summary.json", r.status_summary("failed")}});
    } catch (const std::exception&) {
    }
    return rh::exit_failed;
  }
  return rh::exit_done;
}

// The run for each contact law, one per translation unit so that the builds compile them side
// by side: the paper's and Hertz-Mindlin's in bedload_rheometer.cpp, the laws for immersed
// collisions in rheometer_immersed.cpp.
int run_paper(const Options& o, const SimulationConfig& c);
int run_hertz(const Options& o, const SimulationConfig& c);
int run_film(const Options& o, const SimulationConfig& c);
int run_stokes(const Options& o, const SimulationConfig& c);
int run_selectable(const Options& o, const SimulationConfig& c);

/// The whole program on the command line \p argv (argv[0] the program's name): the options
/// parsed (help and errors to \p out and \p err), the run of the compiled Simulation they need,
/// every failure turned into its ExitStatus. Returns the exit status (rheometer_models.cpp).
int run_rheometer(int argc, char** argv, std::ostream& out, std::ostream& err);

}  // namespace bedload_rheometer_run

/// SIGINT and SIGTERM: sets stop_signal, so that the run checkpoints and stops at the next
/// period boundary (exit status 5).
extern "C" void bedload_rheometer_on_stop_signal(int signal);
