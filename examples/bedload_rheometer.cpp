// The bedload "rheometer" of the paper, end to end: a bed of glass beads under a turbulent
// water flow down a slope, run to a statistically steady transport and averaged, writing the
// depth profiles from which the granular rheology is read.
//
//   bedload_rheometer --preset quick --out quick-run
//   bedload_rheometer --preset paper-theta-0.5 --duration 100 --out theta-0.5
//
// Outputs in --out: profiles.csv (time-averaged, one row per slab, with standard errors, the
// shear rate, I, μ, the Eq. 12 balance and the flow part of each slab), timeseries.csv (t,
// transport_rate, shields), fit.csv (μ(I) and φ(I) fitted on the dense part), summary.json
// (every parameter, the seed, θ, q*, the balance residual, the fits, wall time, particle-steps
// per second), and VTK snapshots with --vtk-every. examples/plot_results.py draws the figures.
#include <CLI/CLI.hpp>
#include <bedload/analysis/rheology.hpp>
#include <bedload/analysis/rheology_fit.hpp>
#include <bedload/analysis/steady_state.hpp>
#include <bedload/averaging/time_average.hpp>
#include <bedload/io/vtk.hpp>
#include <bedload/simulation.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rheology_report.hpp"

namespace {

using bedload::SimulationConfig;
namespace fs = std::filesystem;

struct Protocol {
  double spinup = 1.0;            // s of coupled flow before looking for a steady state
  double duration = 5.0;          // s of averaging
  double steady_window = 0.5;     // s, windows compared by the steady-state detector
  double max_steady_wait = 20.0;  // s after the spin-up before averaging starts anyway
  int batches = 10;
  int threads = bedload::parallel::thread_count();  // OMP_NUM_THREADS, else every core
  double vtk_every = 0.0;
  double samples_per_period = 1;  // per preset below; see docs/simulation.md
  double checkpoint_every = 0.0;
  double shear_rate_window = 1.0 / 6.0;  // half-width of the γ̇ regression, in d
  double min_inertial_number = 1e-3;     // smallest I of a dense point in the fits
  double inject_nan_at = -1.0;           // testing aid for the watchdog (< 0: never)
  std::string out = "bedload-output";
};

// The presets: the paper's configuration (§3) and a quick case. Lengths in d where the flags
// take d.
void apply_preset(const std::string& name, SimulationConfig& c, Protocol& p) {
  c = SimulationConfig{};
  p = Protocol{};
  const double d = c.diameter;
  if (name == "quick") {
    c.length_x = c.length_y = 10 * d;
    c.layers = 4;
    c.water_depth = 6;
    c.dz = d / 20;
    p.spinup = 1.0;
    p.duration = 4.0;
    p.steady_window = 0.5;
    p.max_steady_wait = 4.0;
    // A short average of a small bed: ten samples per period cost little here (566 grains)
    // and keep the time averages smooth enough to close Eq. 12 within 5%.
    p.samples_per_period = 10;
  } else if (name == "paper-theta-0.25" || name == "paper-theta-0.5") {
    c.length_x = c.length_y = 30 * d;
    c.layers = 10;
    c.dz = d / 30;
    c.water_depth = name == "paper-theta-0.5" ? 11.0 : 6.0;
    p.spinup = 5.0;
    p.duration = 100.0;
    p.steady_window = 5.0;
    p.max_steady_wait = 100.0;
  } else {
    throw bedload::ParameterError("preset", name, "quick, paper-theta-0.25 or paper-theta-0.5");
  }
}

void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw bedload::Error("bedload_rheometer: cannot write '" + tmp.string() + "'");
  }
  fs::rename(tmp, path);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Run the bedload rheometer: DEM grains under a 1D turbulent flow, averaged depth profiles"};
  std::string preset = "quick";
  std::map<std::string, std::optional<double>> value;  // every numeric flag, to override the preset
  const std::vector<std::pair<std::string, std::string>> numeric = {
      {"diameter", "grain diameter d, m"},
      {"particle-density", "grain density, kg/m^3"},
      {"fluid-density", "fluid density, kg/m^3"},
      {"viscosity", "kinematic viscosity, m^2/s"},
      {"restitution", "normal restitution e_n, (0, 1]"},
      {"friction", "Coulomb friction coefficient"},
      {"stiffness", "normal stiffness k_n, N/m (0: rigid-grain rule 1e4 P_max d)"},
      {"slope", "slope angle, rad"},
      {"length", "periodic length l_x, in d"},
      {"width", "periodic width l_y, in d"},
      {"layers", "mobile layers"},
      {"phi-max", "maximum solid fraction (grain count, mixing length)"},
      {"water-depth", "water depth above the mobile layers, in d"},
      {"dz", "fluid cells and averaging slabs, in d"},
      {"coupling-period", "coupling period, s"},
      {"dt", "DEM time step, s (default: contact time / steps-per-contact)"},
      {"steps-per-contact", "DEM steps per contact"},
      {"fluid-dt", "fluid time step, s"},
      {"spinup", "coupled flow before the steady-state search, s"},
      {"duration", "averaging time, s"},
      {"steady-window", "windows compared to detect a steady transport rate, s"},
      {"max-steady-wait", "longest wait for a steady state after the spin-up, s"},
      {"vtk-every", "interval of VTK particle snapshots, s (0: none)"},
      {"samples-per-period", "DEM steps recorded per coupling period for the averages"},
      {"checkpoint-every", "interval of checkpoints (DIR/checkpoint.bin), s (0: none)"},
      {"shear-rate-window",
       "half-width of the local linear regression giving the shear rate, in d (0: central "
       "differences)"},
      {"min-inertial-number", "smallest I of a dense point in the mu(I) and phi(I) fits"},
      {"inject-nan-at",
       "testing aid: at this flow time (s) set one grain's velocity to NaN, so that the watchdog "
       "stops the run (DIR/diagnostic.json)"}};
  app.add_option("--preset", preset,
                 "quick, paper-theta-0.25 or paper-theta-0.5; later flags override it")
      ->capture_default_str();
  for (const auto& [name, help] : numeric)
    app.add_option("--" + name, value[name], help);
  std::optional<std::int64_t> seed;  // signed, so that a negative seed is refused, not wrapped
  std::optional<int> threads;
  std::optional<int> batches;
  std::optional<std::string> out_dir;
  app.add_option("--seed", seed, "random seed of the bed, 0 to 2^63 - 1");
  app.add_option("--threads", threads,
                 "threads (OpenMP; default OMP_NUM_THREADS or every core); the DEM step gives "
                 "the same bits for any count");
  app.add_option("--batches", batches, "batches for the standard errors, >= 2");
  app.add_option("--out", out_dir, "output directory");
  std::optional<std::string> restart;
  app.add_option("--restart", restart, "continue the run saved in this checkpoint (same flags)");
  CLI11_PARSE(app, argc, argv);

  SimulationConfig c;
  Protocol p;
  try {
    apply_preset(preset, c, p);
    const double d0 = value["diameter"].value_or(c.diameter);
    auto set = [&](const char* name, double& target, double scale = 1.0) {
      if (value[name]) target = *value[name] * scale;
    };
    // Lengths given in d follow the (possibly changed) diameter.
    c.length_x = c.length_x / c.diameter * d0;
    c.length_y = c.length_y / c.diameter * d0;
    c.dz = c.dz / c.diameter * d0;
    c.diameter = d0;
    set("particle-density", c.particle_density);
    set("fluid-density", c.fluid.density);
    set("viscosity", c.fluid.kinematic_viscosity);
    set("restitution", c.restitution);
    set("friction", c.friction);
    set("stiffness", c.normal_stiffness);
    set("slope", c.slope);
    set("length", c.length_x, d0);
    set("width", c.length_y, d0);
    set("layers", c.layers);
    set("phi-max", c.phi_max);
    set("water-depth", c.water_depth);
    set("dz", c.dz, d0);
    set("coupling-period", c.coupling_period);
    set("dt", c.time_step);
    set("steps-per-contact", c.steps_per_contact);
    set("fluid-dt", c.fluid_time_step);
    set("spinup", p.spinup);
    set("duration", p.duration);
    set("steady-window", p.steady_window);
    set("max-steady-wait", p.max_steady_wait);
    set("vtk-every", p.vtk_every);
    set("samples-per-period", p.samples_per_period);
    set("checkpoint-every", p.checkpoint_every);
    set("shear-rate-window", p.shear_rate_window);
    set("min-inertial-number", p.min_inertial_number);
    set("inject-nan-at", p.inject_nan_at);
    if (seed) {
      if (*seed < 0) {
        throw bedload::ParameterError("seed", std::to_string(*seed), "[0, 2^63 - 1]");
      }
      c.seed = static_cast<std::uint64_t>(*seed);
    }
    if (threads) p.threads = *threads;
    if (batches) p.batches = *batches;
    if (out_dir) p.out = *out_dir;
    // Everything is checked before anything is written.
    c.validate();
    bedload::require_non_negative("spinup", p.spinup);
    bedload::require_positive("duration", p.duration);
    bedload::require_positive("steady-window", p.steady_window);
    bedload::require_non_negative("max-steady-wait", p.max_steady_wait);
    bedload::require_non_negative("vtk-every", p.vtk_every);
    bedload::require_in_range("threads", p.threads, 1, 1024);
    bedload::require_in_range("batches", p.batches, 2, 100000);
    bedload::require_in_range("samples-per-period", p.samples_per_period, 1, 100000);
    bedload::require_non_negative("checkpoint-every", p.checkpoint_every);
    bedload::require_in_range("shear-rate-window", p.shear_rate_window, 0.0, 10.0);
    bedload::require_in_range("min-inertial-number", p.min_inertial_number, 0.0, 10.0,
                              bedload::Bounds::left_open);
    if (value["inject-nan-at"]) bedload::require_non_negative("inject-nan-at", p.inject_nan_at);
    if (restart && !fs::is_regular_file(*restart))
      throw bedload::ParameterError("restart", *restart, "an existing checkpoint file");
    if (p.duration < p.batches * c.coupling_period) {
      bedload::throw_parameter_error(
          "duration", p.duration,
          ">= batches x coupling-period = " +
              bedload::detail::format_value(p.batches * c.coupling_period) + " s");
    }
    if (fs::exists(p.out) && !fs::is_directory(p.out)) {
      throw bedload::ParameterError("out", p.out, "a directory (a file of that name exists)");
    }
  } catch (const bedload::Error& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return 2;
  }
  bedload::parallel::set_thread_count(p.threads);

  double flow_start = 0.0;
  try {
    const auto wall_start = std::chrono::steady_clock::now();
    auto wall = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    };
    bedload::Simulation<bedload::PaperModel> sim(c);
    const double d = c.diameter;
    const fs::path out = p.out;
    std::fprintf(
        stderr,
        "bedload_rheometer: %zu grains (%zu mobile), seed %llu, dt %.3g s, %zu fluid cells\n",
        sim.grains().particles().size(), sim.grains().particles().mobile_count(),
        static_cast<unsigned long long>(c.seed), sim.grains().time_step(), sim.column().cells());
    std::string timeseries = "t,transport_rate,shields\n";
    double last_report = 0.0;
    double next_vtk = 0.0;
    int vtk_index = 0;
    double deposition_time = 0.0;
    auto after_period = [&](const char* phase, double phase_end) {
      char line[128];
      std::snprintf(line, sizeof line, "%.6g,%.8g,%.8g\n", sim.time() - flow_start,
                    sim.transport_rate(), sim.shields_number());
      timeseries += line;
      if (p.vtk_every > 0 && sim.time() >= next_vtk) {
        char name[64];
        std::snprintf(name, sizeof name, "particles_%05d.vtk", vtk_index++);
        bedload::io::write_vtk(out / "vtk" / name, sim.grains().particles(), sim.time(), c.seed);
        next_vtk += p.vtk_every;
      }
      if (wall() - last_report > 2.0) {
        last_report = wall();
        const double rate = sim.particle_steps() / wall();  // includes deposition
        const double remaining = std::max(0.0, phase_end - sim.time()) +
                                 (std::string(phase) == "averaging" ? 0.0 : p.duration);
        const double seconds_per_sim_second = wall() / std::max(1e-9, sim.time());
        std::fprintf(
            stderr, "[%s] t = %.2f s, %.3g particle-steps/s, q* = %.4f, theta = %.4f, ETA %.0f s\n",
            phase, sim.time() - flow_start, rate, sim.transport_rate(), sim.shields_number(),
            remaining * seconds_per_sim_second);
      }
    };

    // The protocol as a state machine over coupling periods, so that a checkpoint taken at any
    // period boundary resumes it exactly: spin-up, wait for a steady transport rate, average.
    enum Phase : std::uint32_t { spin_up = 0, steady_wait = 1, averaging = 2 };
    struct State {
      std::uint32_t phase = spin_up;
      double spin_end = 0.0, wait_end = 0.0, average_start = 0.0, average_end = 0.0;
      std::uint8_t steady = 0;
      double q_sum = 0.0, theta_sum = 0.0;
      std::uint64_t samples = 0;
    } state;
    bedload::analysis::SteadyStateDetector detector(p.steady_window);
    const auto& grid = sim.grid();
    const std::size_t n = grid.size();
    std::optional<bedload::averaging::TimeAverage> average_opt;
    std::optional<bedload::averaging::BatchMeans> fluid_opt;
    std::vector<double> q_samples;
    auto start_averaging = [&](double start) {
      state.average_start = start;
      state.average_end = start + p.duration;
      average_opt.emplace(n, start, p.duration, static_cast<std::size_t>(p.batches));
      fluid_opt.emplace(3 * n, start, p.duration, static_cast<std::size_t>(p.batches));
    };
    // The caller's part of a checkpoint: everything the protocol has gathered so far.
    auto save_protocol = [&](bedload::io::BinaryWriter& w) {
      w.put(state);
      w.put(flow_start);
      w.put(deposition_time);
      w.put(next_vtk);
      w.put(vtk_index);
      std::vector<char> text(timeseries.begin(), timeseries.end());
      w.put(text);
      detector.save(w);
      w.put(q_samples);
      if (state.phase == averaging) {
        average_opt->save(w);
        fluid_opt->save(w);
      }
    };
    if (restart) {
      sim.load_checkpoint(*restart, [&](bedload::io::BinaryReader& r) {
        r.get(state);
        r.get(flow_start);
        r.get(deposition_time);
        r.get(next_vtk);
        r.get(vtk_index);
        std::vector<char> text;
        r.get(text);
        timeseries.assign(text.begin(), text.end());
        detector.load(r);
        r.get(q_samples);
        if (state.phase == averaging) {
          start_averaging(state.average_start);
          average_opt->load(r);
          fluid_opt->load(r);
        }
      });
      std::fprintf(stderr, "restarted from %s at t = %.3f s\n", restart->c_str(),
                   sim.time() - flow_start);
    } else {
      const auto deposition = sim.deposit();
      deposition_time = deposition.damped_time + deposition.undamped_time;
      std::fprintf(stderr, "deposited in %.2f s of simulated time\n", sim.time());
      flow_start = sim.time();
      next_vtk = sim.time();
      state.spin_end = sim.time() + p.spinup;
    }
    // Outputs only once the input and any checkpoint have been accepted.
    fs::create_directories(out);
    if (p.vtk_every > 0) fs::create_directories(out / "vtk");
    const double steps_at_start = sim.particle_steps();
    auto steps_per_second = [&] { return (sim.particle_steps() - steps_at_start) / wall(); };
    double next_checkpoint = sim.time() + p.checkpoint_every;
    const double half = 0.5 * c.coupling_period;
    for (;;) {
      if (state.phase == spin_up && sim.time() + half >= state.spin_end) {
        state.phase = steady_wait;
        state.wait_end = sim.time() + p.max_steady_wait;
        state.steady = p.max_steady_wait == 0.0;
      }
      if (state.phase == steady_wait && (state.steady || sim.time() + half >= state.wait_end)) {
        if (!state.steady) {
          std::fprintf(stderr, "warning: no steady transport rate after %.1f s; averaging anyway\n",
                       p.max_steady_wait);
        }
        state.phase = averaging;
        start_averaging(sim.time());
      }
      if (state.phase == averaging && sim.time() + half >= state.average_end) break;
      const double t = sim.time();
      if (p.inject_nan_at >= 0.0 && t - flow_start >= p.inject_nan_at) {
        auto& grains = sim.grains().particles();
        for (std::size_t i = 0; i < grains.size(); ++i) {
          if (!grains.fixed[i]) {
            grains.velocity.x[i] = std::nan("");
            break;
          }
        }
        p.inject_nan_at = -1.0;
      }
      if (state.phase == averaging) {
        sim.advance_period(static_cast<std::size_t>(p.samples_per_period));
        for (const auto& sample : sim.samples())
          average_opt->add(sample.time, sample.profile);
        std::vector<double> f(3 * n, 0.0);
        const auto& column = sim.column();
        for (std::size_t k = 0; k < n; ++k) {
          const double z = grid.centre(k);
          if (z < 0.0 || z > column.height()) continue;
          const std::size_t cell = k - sim.first_fluid_slab();
          f[k] = column.velocity_at(z);
          f[n + k] = 0.5 * (column.viscous_stress(cell) + column.viscous_stress(cell + 1));
          f[2 * n + k] = 0.5 * (column.reynolds_stress(cell) + column.reynolds_stress(cell + 1));
        }
        fluid_opt->add(t, f);
        state.q_sum += sim.transport_rate();
        q_samples.push_back(sim.transport_rate());
        state.theta_sum += sim.shields_number();
        ++state.samples;
        after_period("averaging", state.average_end);
      } else {
        sim.advance_period();
        if (state.phase == steady_wait) {
          detector.add(sim.time(), sim.transport_rate());
          state.steady = detector.steady();
        }
        after_period(state.phase == spin_up ? "spin-up" : "steady?",
                     state.phase == spin_up ? state.spin_end : state.wait_end);
      }
      if (p.checkpoint_every > 0.0 && sim.time() + half >= next_checkpoint) {
        sim.save_checkpoint(out / "checkpoint.bin", save_protocol);
        next_checkpoint += p.checkpoint_every;
      }
    }
    const bool steady = state.steady != 0;
    const double steady_time = state.average_start - flow_start;
    const double q_sum = state.q_sum;
    const double theta_sum = state.theta_sum;
    const std::size_t samples = static_cast<std::size_t>(state.samples);
    auto& average = *average_opt;
    auto& fluid = *fluid_opt;
    const auto result = average.result();
    const auto fm = fluid.mean();
    const auto fse = fluid.standard_error();
    const auto& m = result.mean;
    const auto& se = result.standard_error;

    // The rheology (analysis/rheology.hpp): γ̇ by a local linear regression over
    // ±shear-rate-window, I = γ̇ d/√(P/ρ_p), μ = τ_xz/P, the weight term and residual of
    // Eq. 12, the split at the shear-rate peak, and the fits of Eqs. 8-9 on the dense part.
    bedload::analysis::MeanProfiles mean;
    for (std::size_t k = 0; k < n; ++k) {
      mean.z.push_back(grid.centre(k));
      mean.phi.push_back(m.phi[k]);
      mean.velocity.push_back(m.velocity[k].x());
      mean.particle_shear_stress.push_back(m.shear_stress(k));
      mean.particle_pressure.push_back(m.pressure(k));
      mean.fluid_viscous_stress.push_back(fm[n + k]);
      mean.reynolds_stress.push_back(fm[2 * n + k]);
      mean.phi_se.push_back(se.phi[k]);
      mean.velocity_se.push_back(se.velocity[k].x());
      mean.shear_stress_se.push_back(se.stress(k)(0, 2));
      mean.pressure_se.push_back(se.kinetic_stress[k](2, 2) + se.contact_stress[k](2, 2));
    }
    bedload::analysis::RheologySettings settings;
    settings.diameter = d;
    settings.particle_density = c.particle_density;
    settings.fluid_density = c.fluid.density;
    settings.gravity = c.gravity;
    settings.slope = c.slope;
    settings.fluid_bottom = 0.0;
    settings.surface_height = c.surface_height();
    settings.derivative_half_width = p.shear_rate_window * d;
    const auto rheo = bedload::analysis::analyse(mean, settings);
    const auto dense = bedload::analysis::dense_points(mean, rheo, p.min_inertial_number);
    const auto fits = bedload_report::fit_all(dense);
    std::string profiles =
        "z,z_over_d,phi,vp_x,uf_x,tau_p_xz,p_p,tau_f_xz,reynolds_xz,gravity_xz,shear_rate,inertial_"
        "number,mu,"
        "momentum_residual,phi_se,vp_x_se,uf_x_se,tau_p_xz_se,p_p_se,tau_f_xz_se,reynolds_xz_se,"
        "shear_rate_se,inertial_number_se,mu_se,part\n";
    for (std::size_t k = 0; k < n; ++k) {
      const double z = grid.centre(k);
      char row[1024];
      std::snprintf(row, sizeof row,
                    "%.8g,%.6g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.8g,%.4g,%."
                    "4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%.4g,%d\n",
                    z, z / d, m.phi[k], m.velocity[k].x(), fm[k], mean.particle_shear_stress[k],
                    mean.particle_pressure[k], fm[n + k], fm[2 * n + k], rheo.weight[k],
                    rheo.shear_rate[k], rheo.inertial_number[k], rheo.friction[k], rheo.residual[k],
                    se.phi[k], se.velocity[k].x(), fse[k], mean.shear_stress_se[k],
                    mean.pressure_se[k], fse[n + k], fse[2 * n + k], rheo.shear_rate_se[k],
                    rheo.inertial_number_se[k], rheo.friction_se[k],
                    static_cast<int>(rheo.part[k]));
      profiles += row;
    }

    const double q_mean = q_sum / static_cast<double>(samples);
    double q_var = 0.0;
    const std::size_t per_batch =
        std::max<std::size_t>(1, q_samples.size() / static_cast<std::size_t>(p.batches));
    std::vector<double> q_batches;
    for (std::size_t b = 0; b + per_batch <= q_samples.size(); b += per_batch) {
      double s = 0.0;
      for (std::size_t i = b; i < b + per_batch; ++i)
        s += q_samples[i];
      q_batches.push_back(s / static_cast<double>(per_batch));
    }
    for (double qb : q_batches)
      q_var += (qb - q_mean) * (qb - q_mean);
    const double q_se =
        q_batches.size() > 1 ? std::sqrt(q_var / (q_batches.size() - 1.0) / q_batches.size()) : 0.0;

    nlohmann::json summary;
    summary["preset"] = preset;
    summary["seed"] = c.seed;
    summary["parameters"] = {{"diameter", c.diameter},
                             {"particle_density", c.particle_density},
                             {"fluid_density", c.fluid.density},
                             {"viscosity", c.fluid.kinematic_viscosity},
                             {"restitution", c.restitution},
                             {"friction", c.friction},
                             {"tangential_stiffness_ratio", c.tangential_stiffness_ratio},
                             {"normal_stiffness", sim.grains().law().parameters().normal_stiffness},
                             {"slope", c.slope},
                             {"length_x", c.length_x},
                             {"length_y", c.length_y},
                             {"layers", c.layers},
                             {"phi_max", c.phi_max},
                             {"water_depth_over_d", c.water_depth},
                             {"free_surface_height", c.surface_height()},
                             {"dz", c.dz},
                             {"coupling_period", c.coupling_period},
                             {"time_step", sim.grains().time_step()},
                             {"steps_per_contact", c.steps_per_contact},
                             {"fluid_time_step", c.fluid_time_step},
                             {"spinup", p.spinup},
                             {"duration", p.duration},
                             {"steady_window", p.steady_window},
                             {"max_steady_wait", p.max_steady_wait},
                             {"batches", p.batches},
                             {"threads", p.threads},
                             {"gravity", c.gravity},
                             {"shear_rate_window_over_d", p.shear_rate_window},
                             {"min_inertial_number", p.min_inertial_number}};
    summary["grains"] = sim.grains().particles().size();
    summary["mobile_grains"] = sim.grains().particles().mobile_count();
    summary["deposition_time"] = deposition_time;
    summary["steady_state_reached"] = steady;
    summary["averaging_start"] = steady_time;
    summary["samples"] = samples;
    summary["shields"] = theta_sum / static_cast<double>(samples);
    summary["shields_from_mean_profile"] = rheo.shields;
    summary["transport_rate"] = q_mean;
    summary["transport_rate_standard_error"] = q_se;
    summary["momentum_balance_max_residual_over_bed_shear_stress"] = rheo.max_relative_residual;
    summary["rheology"] = bedload_report::balance_json(rheo, settings);
    summary["rheology"]["min_inertial_number"] = p.min_inertial_number;
    summary["rheology"]["fits"] = bedload_report::fits_json(fits);
    summary["drag_impulse_to_grains"] = sim.drag_impulse_to_grains();
    summary["drag_impulse_from_fluid"] = sim.drag_impulse_from_fluid();
    summary["wall_time"] = wall();
    summary["particle_steps_per_second"] = steps_per_second();
    write_atomically(out / "profiles.csv", profiles);
    write_atomically(out / "timeseries.csv", timeseries);
    write_atomically(out / "fit.csv",
                     bedload_report::fit_csv_header() + bedload_report::fit_csv_rows(preset, fits));
    write_atomically(out / "summary.json", summary.dump(2) + "\n");
    std::fprintf(
        stderr, "done: theta = %.4f, q* = %.4f +- %.4f, %.0f s wall, %.3g particle-steps/s -> %s\n",
        summary["shields"].get<double>(), q_mean, q_se, wall(), sim.particle_steps() / wall(),
        out.string().c_str());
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
  } catch (const bedload::WatchdogError& e) {
    // What, where and when, next to the last good checkpoint (written only after a period
    // that passed the watchdog, so it is intact).
    const auto& d = e.diagnostic();
    nlohmann::json j;
    j["what"] = d.what;
    j["quantity"] = d.quantity;
    j["value"] = bedload::detail::format_value(d.value);
    j["allowed"] = d.limit;
    j["grain_index"] = d.grain_index;
    j["grain_id"] = d.grain_id;
    j["fluid_cell"] = d.fluid_cell;
    j["position"] = {d.x, d.y, d.z};
    j["time"] = d.time;
    j["flow_time"] = d.time - flow_start;
    j["step"] = d.step;
    j["preset"] = preset;
    j["seed"] = c.seed;
    const fs::path checkpoint = fs::path(p.out) / "checkpoint.bin";
    j["last_good_checkpoint"] = fs::exists(checkpoint) ? checkpoint.string() : "";
    j["message"] = e.what();
    std::error_code ec;
    fs::create_directories(p.out, ec);
    try {
      write_atomically(fs::path(p.out) / "diagnostic.json", j.dump(2) + "\n");
    } catch (const bedload::Error& w) {
      std::cerr << "bedload_rheometer: " << w.what() << '\n';
    }
    std::cerr << "bedload_rheometer: " << e.what() << "\nbedload_rheometer: stopped; see "
              << (fs::path(p.out) / "diagnostic.json").string()
              << (fs::exists(checkpoint) ? "; the last good checkpoint is " + checkpoint.string()
                                         : std::string())
              << '\n';
    return 4;
  } catch (const bedload::Error& e) {
    std::cerr << "bedload_rheometer: " << e.what() << '\n';
    return 3;
  }
  return 0;
}
