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
#include <variant>
#include <vector>

#include "rheology_report.hpp"
#include "rheometer_options.hpp"

namespace {

using bedload::SimulationConfig;
using bedload_rheometer::Protocol;
namespace fs = std::filesystem;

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
  auto parsed = bedload_rheometer::parse_options(argc, argv, std::cout, std::cerr);
  if (const int* status = std::get_if<int>(&parsed)) return *status;
  bedload_rheometer::Options& options = std::get<bedload_rheometer::Options>(parsed);
  const std::string& preset = options.preset;
  SimulationConfig& c = options.c;
  Protocol& p = options.p;
  const std::optional<std::string>& restart = options.restart;
  bedload::parallel::set_thread_count(p.threads);

  double flow_start = 0.0;
  try {
    const auto wall_start = std::chrono::steady_clock::now();
    auto wall = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    };
    bedload::Simulation<bedload::PaperModel> sim(c);
    // Particle-steps done by this process: all of them for a fresh run (deposition included),
    // those after the checkpoint for a restart.
    double steps_origin = 0.0;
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
        const double rate = (sim.particle_steps() - steps_origin) / wall();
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
      // A period is a whole number of DEM steps, a little longer or shorter than
      // coupling_period, and the averaging stops at the period boundary nearest its end: the
      // samples of the last period may lie up to about half a period past the nominal end.
      // The accumulators' window covers them (one period more), so no sample is ever refused.
      const double window = p.duration + c.coupling_period;
      average_opt.emplace(n, start, window, static_cast<std::size_t>(p.batches));
      fluid_opt.emplace(3 * n, start, window, static_cast<std::size_t>(p.batches));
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
      steps_origin = sim.particle_steps();
      std::fprintf(stderr, "restarted from %s at t = %.3f s\n", restart->c_str(),
                   sim.time() - flow_start);
    } else {
      bedload::dem::DepositionParameters how;
      if (p.deposition == "yade") {
        how.damped_duration = std::sqrt(2.0 * c.surface_height() / (c.gravity * std::cos(c.slope)));
      }
      const auto deposition = sim.deposit(how);
      deposition_time = deposition.damped_time + deposition.undamped_time;
      std::fprintf(stderr, "deposited in %.2f s of simulated time\n", sim.time());
      if (p.deposition == "yade") {
        // Yade's scripts then solve the fluid alone for 1 s over the bed held still.
        sim.spin_up_fluid(1.0);
        std::fprintf(stderr, "fluid spun up for 1 s over the grains held still: theta = %.4f\n",
                     sim.shields_number());
      }
      flow_start = sim.time();
      next_vtk = sim.time();
      state.spin_end = sim.time() + p.spinup;
    }
    // Outputs only once the input and any checkpoint have been accepted.
    fs::create_directories(out);
    if (p.vtk_every > 0) fs::create_directories(out / "vtk");
    auto steps_per_second = [&] { return (sim.particle_steps() - steps_origin) / wall(); };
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
        fluid_opt->add(t, sim.fluid_profile());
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
    auto settings = sim.rheology_settings();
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
    summary["conventions"] = options.conventions;
    summary["seed"] = c.seed;
    summary["parameters"] = {
        {"diameter", c.diameter},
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
        {"mixing_phi_max", c.resolved_mixing_phi_max()},
        {"mixing_start",
         c.mixing_start == bedload::fluid::LiSawamoto::Start::wall ? "wall" : "above-packed"},
        {"drag_inertial", c.drag_inertial},
        {"drag_viscous", c.drag_viscous},
        {"drag_exponent", c.drag_exponent},
        {"floor", c.floor == bedload::BedFloor::none   ? "none"
                  : c.floor == bedload::BedFloor::wall ? "wall"
                                                       : "wall-half-mass"},
        {"fluid_velocity_at_grain", c.cell_velocity ? "cell" : "interpolated"},
        {"deposition", p.deposition},
        {"stiffness_rule",
         c.stiffness_rule == bedload::StiffnessRule::pair ? "pair" : "grains-in-series"},
        {"water_depth_over_d", c.water_depth},
        {"free_surface_height", c.surface_height()},
        {"dz", c.dz},
        {"coupling_period", c.coupling_period},
        {"time_step", sim.grains().time_step()},
        {"steps_per_contact", c.steps_per_contact},
        {"skin", sim.grains().neighbor_list().skin()},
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
    summary["drag_impulse_relative_difference"] =
        (sim.drag_impulse_from_fluid() - sim.drag_impulse_to_grains()) /
        sim.drag_impulse_to_grains();
    summary["wall_time"] = wall();
    summary["particle_steps_per_second"] = steps_per_second();
    write_atomically(out / "profiles.csv", profiles);
    write_atomically(out / "timeseries.csv", timeseries);
    write_atomically(out / "fit.csv",
                     bedload_report::fit_csv_header() + bedload_report::fit_csv_rows(preset, fits));
    write_atomically(out / "summary.json", summary.dump(2) + "\n");
    std::fprintf(
        stderr, "done: theta = %.4f, q* = %.4f +- %.4f, %.0f s wall, %.3g particle-steps/s -> %s\n",
        summary["shields"].get<double>(), q_mean, q_se, wall(), steps_per_second(),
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
