// The command line of bedload_rheometer: its presets, flags and every check made before
// anything runs or is written. In a header of its own so that the libFuzzer target
// tests/fuzz/fuzz_cli.cpp can drive exactly the parser the program uses.
#pragma once

#include <CLI/CLI.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/simulation.hpp>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace bedload_rheometer {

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
  // How the bed is laid before the flow: "settle" (damped, then undamped, each until the bed
  // rests) or "yade" (damped 0.2 for sqrt(2 H / (g cos alpha)), H the fluid height, then the
  // flow starts on a bed not yet at rest, as the published Yade scripts).
  std::string deposition = "settle";
  std::string out = "bedload-output";
};

// The conventions of the published Yade runs (Yade 2023.02a's HydroForceEngine and ViscElMat,
// docs/validation.md, "Side by side with Yade"), on top of a preset: the mixing length's
// phi_max 0.64 and its integral from above the highest packed cell, the drag constant 0.44,
// grains in series (half the pair stiffness), Yade's time step (contact time / 5.6), the
// floor box at z = 0 with its m/2 damping, the fluid velocity of the cell holding a grain's
// centre and the timed deposition.
inline void apply_yade_conventions(SimulationConfig& c, Protocol& p) {
  c.mixing_phi_max = 0.64;
  c.mixing_start = bedload::fluid::LiSawamoto::Start::above_packed;
  c.drag_inertial = 0.44;
  c.stiffness_rule = bedload::StiffnessRule::grains_in_series;
  c.steps_per_contact = 5.6;
  c.floor = bedload::BedFloor::wall_half_mass;
  c.cell_velocity = 1;
  p.deposition = "yade";
}

// The presets: the paper's configuration (§3) and a quick case. Lengths in d where the flags
// take d.
inline void apply_preset(const std::string& name, SimulationConfig& c, Protocol& p) {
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
  } else if (name == "maurin2016-r2d6s2") {
    // Maurin, Chauchat & Frey (2016, J. Fluid Mech. 804, 490), case r2d6s2: 20 d x 20 d, 10
    // layers, slope 0.05, 17.5 d of water, their grid (825 nodes to the free surface), 10 s of
    // spin-up; they averaged from 50 s to 300 s.
    c.length_x = c.length_y = 20 * d;
    c.layers = 10;
    c.slope = 0.05;
    c.water_depth = 17.5;
    c.dz = (c.layers + c.water_depth) * d / 824;
    c.seed = 3;
    p.spinup = 10.0;
    p.duration = 20.0;
    p.steady_window = 5.0;
    p.max_steady_wait = 0.0;
  } else {
    throw bedload::ParameterError("preset", name,
                                  "quick, paper-theta-0.25, paper-theta-0.5 or maurin2016-r2d6s2");
  }
}

/// Everything the command line decides.
struct Options {
  std::string preset;
  std::string conventions;
  SimulationConfig c;
  Protocol p;
  std::optional<std::string> restart;
};

/// Parse and check the command line: the options, or the exit status to end with after the
/// messages written to \p out and \p err (0 after --help, 2 for a bad flag or value). Throws
/// nothing.
inline std::variant<Options, int> parse_options(int argc, const char* const* argv,
                                                std::ostream& out, std::ostream& err) {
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
      {"phi-max", "packing fraction that counts the grains (and sets P_max of the stiffness rule)"},
      {"mixing-phi-max", "phi_max of the Li & Sawamoto mixing length (default: --phi-max)"},
      {"drag-inertial", "inertial constant a of the drag, C_D = (a + b/Re)(1 - phi)^-n"},
      {"drag-viscous", "viscous constant b of the drag"},
      {"drag-exponent", "hindrance exponent n of the drag"},
      {"water-depth", "water depth above the mobile layers, in d"},
      {"dz", "fluid cells and averaging slabs, in d"},
      {"coupling-period", "coupling period, s"},
      {"dt", "DEM time step, s (default: contact time / steps-per-contact)"},
      {"steps-per-contact", "DEM steps per contact"},
      {"skin", "Verlet skin of the neighbor list, in d (0: 0.25)"},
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
                 "quick, paper-theta-0.25, paper-theta-0.5 or maurin2016-r2d6s2; later flags "
                 "override it")
      ->capture_default_str();
  std::string conventions = "paper";
  app.add_option("--conventions", conventions,
                 "paper, or yade: those of the published Yade runs (docs/validation.md), on top "
                 "of the preset; later flags override them")
      ->check(CLI::IsMember({"paper", "yade"}))
      ->capture_default_str();
  std::optional<std::string> floor;
  app.add_option("--floor", floor,
                 "a flat floor at z = 0 under the rough bed: none, wall, or wall-half-mass "
                 "(Yade's damping, effective mass m/2)")
      ->check(CLI::IsMember({"none", "wall", "wall-half-mass"}));
  std::optional<std::string> velocity_at_grain;
  app.add_option("--fluid-velocity-at-grain", velocity_at_grain,
                 "interpolated (linear between the column's nodes) or cell (the cell holding "
                 "the centre, as Yade)")
      ->check(CLI::IsMember({"interpolated", "cell"}));
  std::optional<std::string> deposition;
  app.add_option("--deposition", deposition,
                 "settle (until the bed rests) or yade (damped for sqrt(2 H/(g cos alpha)), then "
                 "the flow)")
      ->check(CLI::IsMember({"settle", "yade"}));
  for (const auto& [name, help] : numeric)
    app.add_option("--" + name, value[name], help);
  std::optional<std::string> mixing_start;
  app.add_option("--mixing-start", mixing_start,
                 "where the Li & Sawamoto integral starts: wall (each cell denser than phi_max "
                 "adds nothing) or above-packed (above the highest cell with phi >= phi_max, as "
                 "Yade)")
      ->check(CLI::IsMember({"wall", "above-packed"}));
  std::optional<std::string> stiffness_rule;
  app.add_option("--stiffness-rule", stiffness_rule,
                 "with --stiffness 0: pair (a pair's k_n = 1e4 P_max d) or grains-in-series "
                 "(each grain's, a pair half of it, as Yade's ViscElMat)")
      ->check(CLI::IsMember({"pair", "grains-in-series"}));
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e, out, err);
  }

  SimulationConfig c;
  Protocol p;
  try {
    apply_preset(preset, c, p);
    if (conventions == "yade") apply_yade_conventions(c, p);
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
    set("mixing-phi-max", c.mixing_phi_max);
    set("drag-inertial", c.drag_inertial);
    set("drag-viscous", c.drag_viscous);
    set("drag-exponent", c.drag_exponent);
    if (mixing_start) {
      c.mixing_start = *mixing_start == "wall" ? bedload::fluid::LiSawamoto::Start::wall
                                               : bedload::fluid::LiSawamoto::Start::above_packed;
    }
    if (floor) {
      c.floor = *floor == "none"   ? bedload::BedFloor::none
                : *floor == "wall" ? bedload::BedFloor::wall
                                   : bedload::BedFloor::wall_half_mass;
    }
    if (velocity_at_grain) c.cell_velocity = *velocity_at_grain == "cell" ? 1 : 0;
    if (deposition) p.deposition = *deposition;
    if (stiffness_rule) {
      c.stiffness_rule = *stiffness_rule == "pair" ? bedload::StiffnessRule::pair
                                                   : bedload::StiffnessRule::grains_in_series;
    }
    set("water-depth", c.water_depth);
    set("dz", c.dz, d0);
    set("coupling-period", c.coupling_period);
    set("dt", c.time_step);
    set("steps-per-contact", c.steps_per_contact);
    set("skin", c.skin, d0);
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
    err << "bedload_rheometer: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {  // a path the file system cannot even look at, say
    err << "bedload_rheometer: " << e.what() << '\n';
    return 2;
  }
  return Options{preset, conventions, c, p, restart};
}

}  // namespace bedload_rheometer
