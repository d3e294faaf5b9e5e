// The command line of bedload_rheometer: its presets, flags, exit statuses and every check made
// before anything runs or is written. In a header of its own so that the libFuzzer target
// tests/fuzz/fuzz_cli.cpp can drive exactly the parser the program uses.
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <bedload/analysis/shields_target.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/simulation.hpp>
#include <bedload/version.hpp>
#include <cmath>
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

/// The exit statuses of bedload_rheometer (and, 0 to 3, of bedload_fit); docs/simulation.md
/// holds the same table.
enum ExitStatus : int {
  exit_done = 0,         // finished: every output written
  exit_internal = 1,     // an unexpected error inside the program (a defect: please report it)
  exit_bad_input = 2,    // a flag, value, combination or restart file refused: nothing written
  exit_output = 3,       // an output could not be written; finished outputs kept, named
  exit_watchdog = 4,     // the watchdog stopped the run: diagnostic files, last good checkpoint
  exit_interrupted = 5,  // SIGINT or SIGTERM: checkpoint and outputs so far, marked incomplete
  exit_failed = 6        // the run could not go on (the bed did not settle, say)
};

/// The table above, for --help.
inline constexpr const char* exit_status_help =
    "Exit status: 0 done; 1 internal error; 2 bad input (nothing written); 3 an output could "
    "not be written (finished outputs kept under the names the message gives); 4 stopped by the "
    "watchdog (DIR/diagnostic.json and diagnostic_timeseries.csv, last good checkpoint); 5 "
    "interrupted by SIGINT/SIGTERM "
    "(checkpoint and outputs so far, marked incomplete; --restart continues); 6 the run failed "
    "(the bed did not settle, say).";

/// The files this program writes in its output directory (and its vtk/ folder): what
/// --overwrite clears, and nothing else.
inline const std::vector<std::string>& output_files() {
  static const std::vector<std::string> names = {
      "profiles.csv", "timeseries.csv",  "fit.csv",         "summary.json",
      "command.txt",  "checkpoint.bin",  "diagnostic.json", "diagnostic_timeseries.csv",
      "vtk",          "fluid_column.csv"};
  return names;
}

struct Protocol {
  double spinup = 1.0;            // s of coupled flow before looking for a steady state
  double duration = 5.0;          // s of averaging
  double steady_window = 0.5;     // s, windows compared by the steady-state detector
  double max_steady_wait = 20.0;  // s after the spin-up before averaging starts anyway
  int batches = 10;
  int threads = bedload::parallel::thread_count();  // OMP_NUM_THREADS, else every core
  int ranks_y = 1;  // under mpirun or srun: ranks along y (a divisor of the rank count)
  double vtk_every = 0.0;
  bool vtk_contacts = false;   // --vtk-fields contacts: the force network and grain stresses
  int samples_per_period = 1;  // per preset below; see docs/simulation.md
  double checkpoint_every = 0.0;
  double shear_rate_window = 1.0 / 6.0;  // half-width of the γ̇ regression, in d
  double min_inertial_number = 1e-3;     // smallest I of a dense point in the fits
  double inject_nan_at = -1.0;           // testing aid for the watchdog (< 0: never)
  // A wanted Shields number (0: none): the water depth is found for it (analysis/shields_target
  // .hpp), correcting it after each shields_window s of flow until the window's mean theta is
  // within shields_tolerance of it, for at most max_shields_windows windows.
  double target_shields = 0.0;
  double shields_tolerance = 0.02;
  double shields_window = 1.0;
  static constexpr int max_shields_windows = 24;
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
// centre, its implicit drag coupling and the timed deposition; side walls, if any, with the
// floor's m/2 damping and HydroForceEngine's friction on the fluid.
inline void apply_yade_conventions(SimulationConfig& c, Protocol& p) {
  // HydroForceEngine's phi_max, left at its 0.64 by the periodic runs' scripts; the flume's
  // script gives its own packing (0.51), which the flume presets set as phi_max.
  if (c.side_walls == bedload::SideWalls::none) c.mixing_phi_max = 0.64;
  c.mixing_start = bedload::fluid::LiSawamoto::Start::above_packed;
  c.drag_inertial = 0.44;
  c.stiffness_rule = bedload::StiffnessRule::grains_in_series;
  c.steps_per_contact = 5.6;
  c.floor = bedload::BedFloor::wall_half_mass;
  if (c.side_walls == bedload::SideWalls::walls) c.side_walls = bedload::SideWalls::walls_half_mass;
  if (c.side_walls != bedload::SideWalls::none && c.side_wall_friction == 1)
    c.side_wall_friction = 2;  // HydroForceEngine's wall friction
  c.cell_velocity = 1;
  c.drag_coupling = bedload::DragCoupling::yade;
  p.deposition = "yade";
}

/// The presets, as --help and the refusal of an unknown one list them.
inline constexpr const char* preset_names =
    "quick, paper-theta-0.25, paper-theta-0.5, maurin2016-r2d6s2, frey2014-exp6, frey2014-exp14, "
    "frey2014-exp20 or chassagne2020-bidisperse";

/// Whether \p preset is one of the flume presets (frey2014-*), which need side walls.
inline bool flume_preset(const std::string& preset) {
  return preset.rfind("frey2014-", 0) == 0;
}

// The mobile grains of a flume as Maurin et al. (2015) count them: N l_x/d, one per diameter of
// channel and layer.
inline std::uint64_t flume_grains(const SimulationConfig& c) {
  return static_cast<std::uint64_t>(c.layers * c.length_x / c.diameter + 1e-6);
}

// Frey's (2014) quasi-2D flume as Maurin et al. (2015) simulated it: one experiment's mobile
// layers N and free-surface height H above z = 0 (the mean height of the fixed grains' centres,
// their "ground"), both theirs.
inline void apply_flume(SimulationConfig& c, Protocol& p, double layers, double surface) {
  const double d = c.diameter;  // 6 mm glass beads, 2500 kg/m^3, e_n 0.5, mu 0.4: the defaults
  c.length_x = 1000 * d;
  c.length_y = 6.5e-3;  // the channel's width
  c.side_walls = bedload::SideWalls::walls;
  c.layers = layers;
  c.mobile_grains = flume_grains(c);
  c.phi_max = 0.51;  // the quasi-2D packing: the stiffness rule's P_max and the mixing length
  c.water_depth = surface / d - layers;
  c.roughness = 11.0 / 24.0;  // their fixed row: 12 heights d/12 apart about z = 0
  c.dz = surface / 300.0;     // their grid: 301 nodes to the free surface
  c.fluctuations = bedload::coupling::Fluctuations::discrete_random_walk;
  p.spinup = 30.0;
  p.duration = 60.0;
  p.steady_window = 5.0;
  p.max_steady_wait = 0.0;
}

// The presets: the paper's configuration (§3), a quick case, Maurin et al.'s 2016 case and
// Frey's 2014 flume experiments. Lengths in d where the flags take d.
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
  } else if (name == "frey2014-exp6") {
    apply_flume(c, p, 7.08, 53e-3);
  } else if (name == "frey2014-exp14") {
    apply_flume(c, p, 7.37, 57e-3);
  } else if (name == "frey2014-exp20") {
    apply_flume(c, p, 7.30, 59e-3);
  } else if (name == "chassagne2020-bidisperse") {
    // Chassagne et al. (2020, J. Fluid Mech. 895, A30): 9.33 layers of 6 mm grains under one
    // layer of 4 mm grains (10 layers of 6 mm in all), 10 d x 10 d, slope 0.05, 9 d of water,
    // phi_max 0.61, the grid d/30; 300 s of flow, as the authors' Yade example.
    c.length_x = c.length_y = 10 * d;
    c.grain_classes[0] = {.diameter = d, .layers = 10.0 - 4e-3 / d};
    c.grain_classes[1] = {
        .diameter = 4e-3, .layers = 1.0, .placement = bedload::dem::Placement::top};
    c.slope = 0.05;
    c.water_depth = 9.0;
    c.dz = d / 30;
    p.spinup = 20.0;
    p.duration = 280.0;
    p.steady_window = 5.0;
    p.max_steady_wait = 0.0;
  } else {
    throw bedload::ParameterError("preset", name, preset_names);
  }
}

/// A flag whose value is a number: its name, its help, where the value lives (in the flag's
/// unit: lengths in d are scaled by the diameter when applied), and the name the library's
/// checks give the quantity, so that a refusal names the flag the user typed.
struct NumericFlag {
  const char* name;
  const char* help;
  const char* parameter;  // SimulationConfig's or the protocol's name of the quantity
  bool in_d;              // given in grain diameters
  double* (*field)(SimulationConfig&, Protocol&);
};

/// Every numeric flag.
inline const std::vector<NumericFlag>& numeric_flags() {
  using C = SimulationConfig;
  using P = Protocol;
  static const std::vector<NumericFlag> flags = {
      {"diameter", "grain diameter d, m", "diameter", false, [](C& c, P&) { return &c.diameter; }},
      {"particle-density", "grain density, kg/m^3", "particle_density", false,
       [](C& c, P&) { return &c.particle_density; }},
      {"fluid-density", "fluid density, kg/m^3", "fluid_density", false,
       [](C& c, P&) { return &c.fluid.density; }},
      {"viscosity", "kinematic viscosity, m^2/s", "kinematic_viscosity", false,
       [](C& c, P&) { return &c.fluid.kinematic_viscosity; }},
      {"restitution", "normal restitution e_n, (0, 1]", "restitution", false,
       [](C& c, P&) { return &c.restitution; }},
      {"friction", "Coulomb friction coefficient", "friction", false,
       [](C& c, P&) { return &c.friction; }},
      {"stiffness", "normal stiffness k_n, N/m (0: the rigid-grain rule, see --stiffness-rule)",
       "normal_stiffness", false, [](C& c, P&) { return &c.normal_stiffness; }},
      {"effective-modulus",
       "with --contact hertz: E* of the Hertz contact, Pa (0: the force of the rigid-grain rule "
       "at an overlap of 1e-4 d)",
       "effective_modulus", false, [](C& c, P&) { return &c.effective_modulus; }},
      {"roughness",
       "with --lubrication film: roughness of the grains, where the film gives way to the solid "
       "contact, in d (0: 1e-3)",
       "lubrication_roughness", true, [](C& c, P&) { return &c.lubrication_roughness; }},
      {"lubrication-range",
       "with --lubrication film: the film's reach h_c / R*, in (0, 1] (R* = r_i r_j/(r_i + r_j))",
       "lubrication_range", false, [](C& c, P&) { return &c.lubrication_range; }},
      {"critical-stokes",
       "with --lubrication stokes --stokes-correlation lubrication-theory: St_c of f = 1 - St_c/St",
       "critical_stokes", false, [](C& c, P&) { return &c.critical_stokes; }},
      {"stokes-decay", "with --lubrication stokes: beta of f = exp(-beta/St)", "stokes_decay",
       false, [](C& c, P&) { return &c.stokes_decay; }},
      {"slope", "slope angle, rad", "slope", false, [](C& c, P&) { return &c.slope; }},
      {"length", "periodic length l_x, in d", "length_x", true,
       [](C& c, P&) { return &c.length_x; }},
      {"width", "width l_y, in d: periodic, or between the side walls (--side-walls)", "length_y",
       true, [](C& c, P&) { return &c.length_y; }},
      {"layers", "mobile layers", "layers", false, [](C& c, P&) { return &c.layers; }},
      {"phi-max", "packing fraction that counts the grains (and sets P_max of the stiffness rule)",
       "phi_max", false, [](C& c, P&) { return &c.phi_max; }},
      {"mixing-phi-max", "phi_max of the Li & Sawamoto mixing length (default: --phi-max)",
       "mixing_phi_max", false, [](C& c, P&) { return &c.mixing_phi_max; }},
      {"kernel-width", "with --kernel gaussian: its standard deviation, in d", "kernel_width",
       false, [](C& c, P&) { return &c.kernel_width; }},
      {"kappa", "von Karman constant of the mixing length", "kappa", false,
       [](C& c, P&) { return &c.kappa; }},
      {"drag-inertial", "inertial constant a of the drag, C_D = (a + b/Re)(1 - phi)^-n",
       "drag_inertial", false, [](C& c, P&) { return &c.drag_inertial; }},
      {"drag-viscous", "viscous constant b of the drag", "drag_viscous", false,
       [](C& c, P&) { return &c.drag_viscous; }},
      {"drag-exponent", "hindrance exponent n of the drag", "drag_exponent", false,
       [](C& c, P&) { return &c.drag_exponent; }},
      {"water-depth", "water depth above the mobile layers, in d", "water_depth", false,
       [](C& c, P&) { return &c.water_depth; }},
      {"dz", "fluid cells and averaging slabs, in d", "dz", true, [](C& c, P&) { return &c.dz; }},
      {"coupling-period", "coupling period, s", "coupling_period", false,
       [](C& c, P&) { return &c.coupling_period; }},
      {"dt", "DEM time step, s (0: contact time / steps-per-contact)", "time_step", false,
       [](C& c, P&) { return &c.time_step; }},
      {"steps-per-contact", "DEM steps per contact (>= 5)", "steps_per_contact", false,
       [](C& c, P&) { return &c.steps_per_contact; }},
      {"skin", "Verlet skin of the neighbor list, in d (0: 0.25)", "skin", true,
       [](C& c, P&) { return &c.skin; }},
      {"fluid-dt", "fluid time step, s", "fluid_time_step", false,
       [](C& c, P&) { return &c.fluid_time_step; }},
      {"fluctuation-lifetime",
       "with --fluctuations drw: eddy lifetime, s (0: water depth / mean velocity above the bed)",
       "fluctuation_lifetime", false, [](C& c, P&) { return &c.fluctuation_lifetime; }},
      {"fluctuation-streamwise", "with --fluctuations drw: sigma_u / u*", "fluctuation_streamwise",
       false, [](C& c, P&) { return &c.fluctuation_streamwise; }},
      {"fluctuation-normal", "with --fluctuations drw: sigma_w / u* (normal to the bed)",
       "fluctuation_normal", false, [](C& c, P&) { return &c.fluctuation_normal; }},
      {"fluctuation-spanwise", "with --fluctuations drw: sigma_v / u* (across the flow)",
       "fluctuation_spanwise", false, [](C& c, P&) { return &c.fluctuation_spanwise; }},
      {"fluctuation-bed-fraction",
       "with --fluctuations drw: the solid fraction of the bed surface, above which grains "
       "fluctuate",
       "fluctuation_bed_fraction", false, [](C& c, P&) { return &c.fluctuation_bed_fraction; }},
      {"size-min", "with --size-distribution: smallest diameter, in d", "size_min", true,
       [](C& c, P&) { return &c.size_min; }},
      {"size-max", "with --size-distribution: largest diameter, in d", "size_max", true,
       [](C& c, P&) { return &c.size_max; }},
      {"size-sigma", "with --size-distribution lognormal: standard deviation of ln d", "size_sigma",
       false, [](C& c, P&) { return &c.size_sigma; }},
      {"shields",
       "a wanted Shields number: the water depth is estimated from the weight of the water "
       "(Eq. 12), then corrected by the coupled flow until theta is within --shields-tolerance "
       "(replaces --water-depth; 0: none)",
       "shields", false, [](C&, P& p) { return &p.target_shields; }},
      {"shields-tolerance", "with --shields: the relative tolerance of the theta found",
       "shields-tolerance", false, [](C&, P& p) { return &p.shields_tolerance; }},
      {"shields-window",
       "with --shields: flow after each change of the water depth, s; theta is averaged over its "
       "second half",
       "shields-window", false, [](C&, P& p) { return &p.shields_window; }},
      {"spinup", "coupled flow before the steady-state search, s", "spinup", false,
       [](C&, P& p) { return &p.spinup; }},
      {"duration", "averaging time, s", "duration", false, [](C&, P& p) { return &p.duration; }},
      {"steady-window", "windows compared to detect a steady transport rate, s", "steady-window",
       false, [](C&, P& p) { return &p.steady_window; }},
      {"max-steady-wait", "longest wait for a steady state after the spin-up, s (0: none)",
       "max-steady-wait", false, [](C&, P& p) { return &p.max_steady_wait; }},
      {"vtk-every", "interval of VTK particle snapshots, s (0: none)", "vtk-every", false,
       [](C&, P& p) { return &p.vtk_every; }},
      {"checkpoint-every", "interval of checkpoints (DIR/checkpoint.bin), s (0: none)",
       "checkpoint-every", false, [](C&, P& p) { return &p.checkpoint_every; }},
      {"shear-rate-window",
       "half-width of the local linear regression giving the shear rate, in d (0: central "
       "differences)",
       "shear-rate-window", false, [](C&, P& p) { return &p.shear_rate_window; }},
      {"min-inertial-number", "smallest I of a dense point in the mu(I) and phi(I) fits",
       "min-inertial-number", false, [](C&, P& p) { return &p.min_inertial_number; }},
      {"inject-nan-at",
       "testing aid: at this flow time (s) set one grain's velocity to NaN, so that the watchdog "
       "stops the run (DIR/diagnostic.json)",
       "inject-nan-at", false, [](C&, P& p) { return &p.inject_nan_at; }}};
  return flags;
}

/// The value of \p flag in \p c and \p p, in the flag's unit.
inline double flag_value(const NumericFlag& flag, const SimulationConfig& c, const Protocol& p) {
  auto cc = c;
  auto pp = p;
  const double v = *flag.field(cc, pp);
  return flag.in_d ? v / c.diameter : v;
}

/// A flag whose value is one of a few words.
struct ChoiceFlag {
  const char* name;
  const char* help;
  std::vector<std::string> choices;
  std::string (*get)(const SimulationConfig&, const Protocol&);
  void (*set)(SimulationConfig&, Protocol&, const std::string&);
};

/// Every such flag but --preset and --conventions.
inline const std::vector<ChoiceFlag>& choice_flags() {
  using C = SimulationConfig;
  using P = Protocol;
  using Start = bedload::fluid::LiSawamoto::Start;
  static const std::vector<ChoiceFlag> flags = {
      {"contact",
       "the contact law: linear (the paper's spring-dashpot) or hertz (Hertz-Mindlin, "
       "contact::HertzMindlin: restitution e_n at every speed, k_t/k_n = "
       "tangential-stiffness-ratio)",
       {"linear", "hertz"},
       [](const C& c, const P&) {
         return std::string(
             c.contact_model == bedload::contact::ContactModel::hertz_mindlin ? "hertz" : "linear");
       },
       [](C& c, P&, const std::string& v) {
         c.contact_model = v == "hertz" ? bedload::contact::ContactModel::hertz_mindlin
                                        : bedload::contact::ContactModel::linear_spring_dashpot;
       }},
      {"lubrication",
       "none; film: the normal lubrication force 6 pi eta R*^2 v_n/(h + roughness) between "
       "grains within --lubrication-range of touching (contact::LubricatedSpringDashpot); or "
       "stokes: no film, each collision's restitution e_dry f(St) from its Stokes number "
       "(contact::StokesSpringDashpot, see --stokes-correlation). With --contact linear",
       {"none", "film", "stokes"},
       [](const C& c, const P&) {
         using L = bedload::contact::LubricationModel;
         return std::string(c.lubrication == L::film                 ? "film"
                            : c.lubrication == L::stokes_restitution ? "stokes"
                                                                     : "none");
       },
       [](C& c, P&, const std::string& v) {
         using L = bedload::contact::LubricationModel;
         c.lubrication = v == "film" ? L::film : v == "stokes" ? L::stokes_restitution : L::none;
       }},
      {"stokes-correlation",
       "with --lubrication stokes: f(St) of e = e_dry f(St): exponential (exp(-beta/St), the fit "
       "of Legendre et al. 2006 to the experiments, beta = --stokes-decay) or lubrication-theory "
       "(1 - St_c/St, St_c = --critical-stokes)",
       {"exponential", "lubrication-theory"},
       [](const C& c, const P&) {
         return std::string(c.stokes_correlation ==
                                    bedload::contact::StokesCorrelation::lubrication_theory
                                ? "lubrication-theory"
                                : "exponential");
       },
       [](C& c, P&, const std::string& v) {
         c.stokes_correlation = v == "lubrication-theory"
                                    ? bedload::contact::StokesCorrelation::lubrication_theory
                                    : bedload::contact::StokesCorrelation::exponential;
       }},
      {"drag",
       "the drag closure: dallavalle (the paper's Eq. 7, C_D = (a + b/Re)(1 - phi)^-n), "
       "di-felice, schiller-naumann or stokes (bedload::SelectableModel for any but the paper's "
       "three; with --contact linear, --lubrication none)",
       {"dallavalle", "di-felice", "schiller-naumann", "stokes"},
       [](const C& c, const P&) {
         using D = bedload::DragChoice;
         return std::string(c.drag_choice == D::di_felice          ? "di-felice"
                            : c.drag_choice == D::schiller_naumann ? "schiller-naumann"
                            : c.drag_choice == D::stokes           ? "stokes"
                                                                   : "dallavalle");
       },
       [](C& c, P&, const std::string& v) {
         using D = bedload::DragChoice;
         c.drag_choice = v == "di-felice"          ? D::di_felice
                         : v == "schiller-naumann" ? D::schiller_naumann
                         : v == "stokes"           ? D::stokes
                                                   : D::dallavalle_richardson_zaki;
       }},
      {"mixing-length",
       "the mixing length: li-sawamoto (the paper's Eq. 5), prandtl (kappa z) or laminar (no "
       "turbulence)",
       {"li-sawamoto", "prandtl", "laminar"},
       [](const C& c, const P&) {
         using M = bedload::MixingLengthChoice;
         return std::string(c.mixing_length_choice == M::prandtl   ? "prandtl"
                            : c.mixing_length_choice == M::laminar ? "laminar"
                                                                   : "li-sawamoto");
       },
       [](C& c, P&, const std::string& v) {
         using M = bedload::MixingLengthChoice;
         c.mixing_length_choice = v == "prandtl"   ? M::prandtl
                                  : v == "laminar" ? M::laminar
                                                   : M::li_sawamoto;
       }},
      {"kernel",
       "the averaging kernel: slab (Jackson's step kernel, the paper's) or gaussian (of width "
       "--kernel-width)",
       {"slab", "gaussian"},
       [](const C& c, const P&) {
         return std::string(c.kernel_choice == bedload::KernelChoice::gaussian ? "gaussian"
                                                                               : "slab");
       },
       [](C& c, P&, const std::string& v) {
         c.kernel_choice =
             v == "gaussian" ? bedload::KernelChoice::gaussian : bedload::KernelChoice::slab;
       }},
      {"mixing-start",
       "where the Li & Sawamoto integral starts: wall (each cell denser than phi_max adds "
       "nothing) or above-packed (above the highest cell with phi >= phi_max, as Yade)",
       {"wall", "above-packed"},
       [](const C& c, const P&) {
         return std::string(c.mixing_start == Start::wall ? "wall" : "above-packed");
       },
       [](C& c, P&, const std::string& v) {
         c.mixing_start = v == "wall" ? Start::wall : Start::above_packed;
       }},
      {"stiffness-rule",
       "with --stiffness 0: pair (a pair's k_n = 1e4 P_max d) or grains-in-series (each "
       "grain's, a pair half of it, as Yade's ViscElMat)",
       {"pair", "grains-in-series"},
       [](const C& c, const P&) {
         return std::string(c.stiffness_rule == bedload::StiffnessRule::pair ? "pair"
                                                                             : "grains-in-series");
       },
       [](C& c, P&, const std::string& v) {
         c.stiffness_rule =
             v == "pair" ? bedload::StiffnessRule::pair : bedload::StiffnessRule::grains_in_series;
       }},
      {"floor",
       "a flat floor at z = 0 under the rough bed: none, wall, or wall-half-mass (Yade's "
       "damping, effective mass m/2)",
       {"none", "wall", "wall-half-mass"},
       [](const C& c, const P&) {
         return std::string(c.floor == bedload::BedFloor::none   ? "none"
                            : c.floor == bedload::BedFloor::wall ? "wall"
                                                                 : "wall-half-mass");
       },
       [](C& c, P&, const std::string& v) {
         c.floor = v == "none"   ? bedload::BedFloor::none
                   : v == "wall" ? bedload::BedFloor::wall
                                 : bedload::BedFloor::wall_half_mass;
       }},
      {"side-walls",
       "none (y periodic), walls (two frictional planes y = 0 and y = width: a flume), or "
       "walls-half-mass (Yade's damping, effective mass m/2)",
       {"none", "walls", "walls-half-mass"},
       [](const C& c, const P&) {
         return std::string(c.side_walls == bedload::SideWalls::none    ? "none"
                            : c.side_walls == bedload::SideWalls::walls ? "walls"
                                                                        : "walls-half-mass");
       },
       [](C& c, P&, const std::string& v) {
         c.side_walls = v == "none"    ? bedload::SideWalls::none
                        : v == "walls" ? bedload::SideWalls::walls
                                       : bedload::SideWalls::walls_half_mass;
       }},
      {"wall-friction",
       "with side walls: on (their smooth-wall friction on the fluid), yade (the friction of "
       "Yade's HydroForceEngine) or off (the grains still meet them)",
       {"on", "yade", "off"},
       [](const C& c, const P&) {
         return std::string(c.side_wall_friction == 0   ? "off"
                            : c.side_wall_friction == 2 ? "yade"
                                                        : "on");
       },
       [](C& c, P&, const std::string& v) {
         c.side_wall_friction = v == "off" ? 0 : v == "yade" ? 2 : 1;
       }},
      {"fluctuations",
       "turbulent velocity fluctuations felt by the grains: none, or drw (a discrete random walk "
       "with the local Reynolds stress, coupling::DiscreteRandomWalk)",
       {"none", "drw"},
       [](const C& c, const P&) {
         return std::string(c.fluctuations == bedload::coupling::Fluctuations::none ? "none"
                                                                                    : "drw");
       },
       [](C& c, P&, const std::string& v) {
         c.fluctuations = v == "none" ? bedload::coupling::Fluctuations::none
                                      : bedload::coupling::Fluctuations::discrete_random_walk;
       }},
      {"size-distribution",
       "the mobile diameters: none (one size, or --grain-class), uniform in [size-min, "
       "size-max], or lognormal (median --diameter, --size-sigma, within [size-min, size-max])",
       {"none", "uniform", "lognormal"},
       [](const C& c, const P&) {
         using D = bedload::dem::SizeDistribution;
         return std::string(c.size_distribution == D::none      ? "none"
                            : c.size_distribution == D::uniform ? "uniform"
                                                                : "lognormal");
       },
       [](C& c, P&, const std::string& v) {
         using D = bedload::dem::SizeDistribution;
         c.size_distribution = v == "none" ? D::none : v == "uniform" ? D::uniform : D::lognormal;
       }},
      {"fluid-velocity-at-grain",
       "interpolated (linear between the column's nodes) or cell (the cell holding the centre, "
       "as Yade)",
       {"interpolated", "cell"},
       [](const C& c, const P&) { return std::string(c.cell_velocity ? "cell" : "interpolated"); },
       [](C& c, P&, const std::string& v) { c.cell_velocity = v == "cell" ? 1 : 0; }},
      {"drag-coupling",
       "exact (the fluid loses each cell's drag impulse exactly; stable while the drag relaxes "
       "the fluid slower than the coupling period) or yade (an implicit sink rho tau u, as "
       "Yade, stable at any period, not exact)",
       {"exact", "yade"},
       [](const C& c, const P&) {
         return std::string(c.drag_coupling == bedload::DragCoupling::exact ? "exact" : "yade");
       },
       [](C& c, P&, const std::string& v) {
         c.drag_coupling =
             v == "exact" ? bedload::DragCoupling::exact : bedload::DragCoupling::yade;
       }},
      {"deposition",
       "settle (until the bed rests) or yade (damped for sqrt(2 H/(g cos alpha)), then 1 s of "
       "fluid alone, then the flow)",
       {"settle", "yade"},
       [](const C&, const P& p) { return p.deposition; },
       [](C&, P& p, const std::string& v) { p.deposition = v; }},
      {"vtk-fields",
       "with --vtk-every: grains (positions, velocities, forces) or contacts (also each grain's "
       "contact stress tensor and vtk/contacts_NNNNN.vtp, the force network: one line per "
       "contact with its normal and tangential force)",
       {"grains", "contacts"},
       [](const C&, const P& p) { return std::string(p.vtk_contacts ? "contacts" : "grains"); },
       [](C&, P& p, const std::string& v) { p.vtk_contacts = v == "contacts"; }}};
  return flags;
}

/// Everything the command line decides.
struct Options {
  std::string preset;
  std::string conventions;
  SimulationConfig c;
  Protocol p;
  std::optional<std::string> restart;
  std::optional<std::string> fork;
  bool overwrite = false;
  // The flags given, as typed (name without "--" -> value), for a restart's checks.
  std::map<std::string, std::string> given;
  std::string command_line;  // the arguments, each quoted where the shell would need it
};

namespace detail {

// The argument \p a as a shell would need it written.
inline std::string quoted(const std::string& a) {
  if (!a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789-_=./:+,") == std::string::npos) {
    return a;
  }
  std::string q = "'";
  for (char ch : a)
    q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

// An integer flag's text as an integer in [lo, hi], or a refusal naming the flag.
inline long long integer(const std::string& flag, const std::string& text, long long lo,
                         long long hi) {
  std::size_t used = 0;
  long long v = 0;
  bool ok = !text.empty() && text.find_first_of(" \t\n") == std::string::npos;
  if (ok) {
    try {
      v = std::stoll(text, &used, 10);
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok || used != text.size() || v < lo || v > hi) {
    throw bedload::ParameterError(
        "--" + flag, text,
        "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

// A --grain-class value, DIAMETER:LAYERS[:mixed|top] or DIAMETER:share=S[:mixed|top] with
// DIAMETER in d (\p d, m), as a class; or a refusal naming the flag and the form.
inline bedload::dem::GrainClass grain_class(const std::string& text, double d) {
  const std::string form =
      "DIAMETER:LAYERS[:mixed|top] or DIAMETER:share=S[:mixed|top], "
      "DIAMETER in d, LAYERS > 0, S in (0, 1]";
  std::vector<std::string> parts;
  std::size_t from = 0;
  for (std::size_t at; (at = text.find(':', from)) != std::string::npos; from = at + 1)
    parts.push_back(text.substr(from, at - from));
  parts.push_back(text.substr(from));
  auto number = [&](const std::string& t) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (t.empty() || used != t.size() || !std::isfinite(v))
      throw bedload::ParameterError("--grain-class", text, form);
    return v;
  };
  if (parts.size() < 2 || parts.size() > 3)
    throw bedload::ParameterError("--grain-class", text, form);
  bedload::dem::GrainClass g;
  g.diameter = number(parts[0]) * d;
  if (parts[1].rfind("share=", 0) == 0) {
    g.share = number(parts[1].substr(6));
  } else {
    g.layers = number(parts[1]);
  }
  if (parts.size() == 3) {
    if (parts[2] == "top") {
      g.placement = bedload::dem::Placement::top;
    } else if (parts[2] != "mixed") {
      throw bedload::ParameterError("--grain-class", text, form);
    }
  }
  return g;
}

}  // namespace detail

/// The message for a refused parameter: the flag the user typed and its unit when the
/// parameter has one, then the library's own words.
inline std::string describe(const bedload::ParameterError& e, const Options* o = nullptr) {
  for (const auto& flag : numeric_flags()) {
    if (e.parameter() != flag.parameter && e.parameter() != flag.name) continue;
    std::string text = "--" + std::string(flag.name);
    if (o != nullptr) {
      const auto typed = o->given.find(flag.name);
      if (typed != o->given.end()) text += " " + typed->second;
      if (flag.in_d) text += " (in d)";
    }
    return text + ": " + e.what();
  }
  if (e.parameter() == "mobile_grains") return "--mobile-grains: " + std::string(e.what());
  for (const auto& flag : choice_flags()) {
    std::string dashed = e.parameter();
    std::replace(dashed.begin(), dashed.end(), '_', '-');
    if (dashed == flag.name) {
      std::string text = "--" + dashed;
      if (o != nullptr && o->given.count(dashed)) text += " " + o->given.at(dashed);
      return text + ": " + e.what();
    }
  }
  if (e.parameter().rfind("grain_classes", 0) == 0) {
    std::string text = "--grain-class";
    if (o != nullptr && o->given.count("grain-class")) text += " " + o->given.at("grain-class");
    return text + " (diameters in d): " + e.what();
  }
  if (e.parameter() == "seed" || e.parameter() == "mobile-grains" || e.parameter() == "threads" ||
      e.parameter() == "ranks-y" || e.parameter() == "batches" ||
      e.parameter() == "samples-per-period" || e.parameter() == "out" ||
      e.parameter() == "restart" || e.parameter() == "fork" || e.parameter() == "preset") {
    return "--" + e.parameter() + ": " + e.what();
  }
  return e.what();
}

/// Whether \p c names a drag, mixing length or kernel other than the paper's: such a run is a
/// Simulation<bedload::SelectableModel>.
inline bool selectable(const SimulationConfig& c) {
  return c.drag_choice != bedload::DragChoice::dallavalle_richardson_zaki ||
         c.mixing_length_choice != bedload::MixingLengthChoice::li_sawamoto ||
         c.kernel_choice != bedload::KernelChoice::slab;
}

/// Every check of \p o that needs no file written: the configuration, the protocol and their
/// combinations, the restart file, and the output directory (a directory or nothing at that
/// path, under a directory; empty unless --overwrite or --restart). Throws ParameterError
/// naming the flag.
inline void validate(const Options& o) {
  const SimulationConfig& c = o.c;
  const Protocol& p = o.p;
  if (c.lubrication != bedload::contact::LubricationModel::none &&
      c.contact_model != bedload::contact::ContactModel::linear_spring_dashpot) {
    throw bedload::ParameterError("--lubrication", "film or stokes",
                                  "none with --contact hertz (the lubricated laws here are the "
                                  "linear spring-dashpot's: --contact linear)");
  }
  if (selectable(c) && (c.lubrication != bedload::contact::LubricationModel::none ||
                        c.contact_model != bedload::contact::ContactModel::linear_spring_dashpot)) {
    const std::string flag =
        c.drag_choice != bedload::DragChoice::dallavalle_richardson_zaki     ? "drag"
        : c.mixing_length_choice != bedload::MixingLengthChoice::li_sawamoto ? "mixing-length"
                                                                             : "kernel";
    throw bedload::ParameterError(
        "--" + flag, o.given.count(flag) ? o.given.at(flag) : std::string("(preset)"),
        "its default with --contact hertz or --lubrication film/stokes (the run-time choice of "
        "the drag, mixing length and kernel is compiled for --contact linear without "
        "lubrication: bedload::SelectableModel)");
  }
  if (flume_preset(o.preset) && c.side_walls == bedload::SideWalls::none) {
    throw bedload::ParameterError(
        "--side-walls", "none",
        "walls or walls-half-mass: --preset " + o.preset +
            " is a flume 6.5 mm wide, which a periodic width would make a box narrower than two "
            "grains");
  }
  c.validate();
  // The contact law the run will use, built once here so that its own checks (a restitution
  // its dashpot cannot deliver, say) name the flag before anything is written.
  using Lubrication = bedload::contact::LubricationModel;
  if (c.lubrication == Lubrication::film) {
    (void)bedload::contact::LubricatedSpringDashpot::from_config(c);
  } else if (c.lubrication == Lubrication::stokes_restitution) {
    (void)bedload::contact::StokesSpringDashpot::from_config(c);
  } else if (c.contact_model == bedload::contact::ContactModel::hertz_mindlin) {
    (void)bedload::contact::HertzMindlin::from_config(c);
  } else {
    (void)bedload::contact::LinearSpringDashpot::from_config(c);
  }
  bedload::require_non_negative("spinup", p.spinup);
  bedload::require_positive("duration", p.duration);
  bedload::require_positive("steady-window", p.steady_window);
  bedload::require_non_negative("max-steady-wait", p.max_steady_wait);
  bedload::require_non_negative("vtk-every", p.vtk_every);
  if (p.vtk_contacts && p.vtk_every == 0.0)
    throw bedload::ParameterError("vtk-fields", "contacts", "grains, unless --vtk-every is > 0");
  bedload::require_in_range("threads", p.threads, 1, 1024);
  bedload::require_in_range("batches", p.batches, 2, 100000);
  bedload::require_in_range("samples-per-period", p.samples_per_period, 1, 100000);
  bedload::require_non_negative("checkpoint-every", p.checkpoint_every);
  bedload::require_in_range("shear-rate-window", p.shear_rate_window, 0.0, 10.0);
  bedload::require_in_range("min-inertial-number", p.min_inertial_number, 0.0, 10.0,
                            bedload::Bounds::left_open);
  if (o.given.count("inject-nan-at"))
    bedload::require_non_negative("inject-nan-at", p.inject_nan_at);
  if (o.restart && !fs::is_regular_file(*o.restart))
    throw bedload::ParameterError("restart", *o.restart, "an existing checkpoint file");
  if (o.fork && !fs::is_regular_file(*o.fork))
    throw bedload::ParameterError("fork", *o.fork, "an existing checkpoint file");
  if (o.fork && o.restart) {
    throw bedload::ParameterError("--fork", *o.fork,
                                  "no --fork with --restart (a restart continues a run, a fork "
                                  "starts a new one from a run's state)");
  }
  bedload::require_in_range("shields-tolerance", p.shields_tolerance, 1e-4, 0.5);
  if (p.shields_window < 2.0 * c.coupling_period) {
    bedload::throw_parameter_error(
        "shields-window", p.shields_window,
        ">= 2 coupling periods = " + bedload::detail::format_value(2.0 * c.coupling_period) + " s");
  }
  if (p.target_shields != 0.0) {
    if (o.given.count("water-depth")) {
      throw bedload::ParameterError("--water-depth", o.given.at("water-depth"),
                                    "no --water-depth with --shields (the water depth is what "
                                    "--shields finds: give one of them)");
    }
    (void)bedload::analysis::water_depth_for_shields(c, p.target_shields);
  }
  if (p.duration < p.batches * c.coupling_period) {
    bedload::throw_parameter_error(
        "duration", p.duration,
        ">= batches x coupling-period = " +
            bedload::detail::format_value(p.batches * c.coupling_period) + " s");
  }
  if (p.out.empty()) throw bedload::ParameterError("out", "''", "a directory path");
  const fs::path out(p.out);
  if (fs::exists(out)) {
    if (!fs::is_directory(out))
      throw bedload::ParameterError("out", p.out, "a directory (a file of that name exists)");
    if (!o.overwrite && !o.restart && !fs::is_empty(out)) {
      throw bedload::ParameterError(
          "out", p.out,
          "a new or empty directory (this one holds files: give --overwrite to replace this "
          "program's outputs there, or another directory)");
    }
  } else {
    // The directory will be made under its nearest existing ancestor, which must be one.
    fs::path above = fs::absolute(out).parent_path();
    while (!above.empty() && !fs::exists(above) && above != above.root_path())
      above = above.parent_path();
    if (!fs::is_directory(above)) {
      throw bedload::ParameterError(
          "out", p.out, "a path under a directory ('" + above.string() + "' is not one)");
    }
  }
}

/// Call \p refuse(flag, given, saved) for the first flag given in \p o whose value differs from
/// the checkpoint's \p saved_c (and, for a protocol flag, \p saved_p's), but for the flags in
/// \p free: every numeric and choice flag, --seed, --grain-class and --mobile-grains.
template <class Refuse>
void refuse_changed_flags(const Options& o, const SimulationConfig& saved_c,
                          const Protocol& saved_p, const std::vector<std::string>& free,
                          Refuse&& refuse) {
  const auto given = [&](const std::string& name) {
    return o.given.count(name) != 0 && std::find(free.begin(), free.end(), name) == free.end();
  };
  for (const auto& flag : numeric_flags()) {
    if (!given(flag.name)) continue;
    const double typed = flag_value(flag, o.c, o.p);
    const double saved = flag_value(flag, saved_c, saved_p);
    if (!(typed == saved || (std::isnan(typed) && std::isnan(saved))))
      refuse(flag.name, o.given.at(flag.name), bedload::detail::format_value(saved));
  }
  for (const auto& flag : choice_flags()) {
    if (given(flag.name) && flag.get(o.c, o.p) != flag.get(saved_c, saved_p))
      refuse(flag.name, o.given.at(flag.name), flag.get(saved_c, saved_p));
  }
  if (given("seed") && o.c.seed != saved_c.seed)
    refuse("seed", o.given.at("seed"), std::to_string(saved_c.seed));
  if (given("grain-class") && o.c.first_difference(saved_c).rfind("grain_class", 0) == 0)
    refuse("grain-class", o.given.at("grain-class"), "the checkpoint's classes");
  if (given("mobile-grains") && o.c.mobile_grains != saved_c.mobile_grains)
    refuse("mobile-grains", o.given.at("mobile-grains"), std::to_string(saved_c.mobile_grains));
}

/// A restart continues the checkpoint's run: the configuration and protocol are the saved
/// ones (\p saved_c, \p saved_p, made from \p saved_preset and \p saved_conventions), and a
/// flag of \p o that would change them is refused by name, but for those safe to change: the
/// threads, the checkpoint and VTK intervals, the output directory, the testing aid
/// --inject-nan-at, and, while the checkpoint is before the averaging (\p averaging false), a
/// longer --duration with any --batches. Once the averaging has begun its samples are binned
/// into batches cut from the duration, so neither may change. Returns the options to run.
inline Options merge_restart(const Options& o, const SimulationConfig& saved_c,
                             const Protocol& saved_p, const std::string& saved_preset,
                             const std::string& saved_conventions, bool averaging) {
  Options m = o;
  m.c = saved_c;
  m.p = saved_p;
  m.preset = saved_preset;
  m.conventions = saved_conventions;
  m.p.threads = o.p.threads;
  m.p.ranks_y = o.p.ranks_y;
  m.p.out = o.p.out;
  m.p.checkpoint_every = o.p.checkpoint_every;
  m.p.vtk_every = o.p.vtk_every;
  m.p.vtk_contacts = o.p.vtk_contacts;
  m.p.inject_nan_at = o.p.inject_nan_at;
  auto refuse = [](const std::string& flag, const std::string& given, const std::string& saved) {
    throw bedload::ParameterError("--" + flag, given,
                                  saved + ", the checkpoint's (a restart continues its run)");
  };
  const auto given = [&](const char* name) { return o.given.count(name) != 0; };
  if (given("preset") && o.preset != saved_preset) refuse("preset", o.preset, saved_preset);
  if (given("conventions") && o.conventions != saved_conventions)
    refuse("conventions", o.conventions, saved_conventions);
  refuse_changed_flags(o, saved_c, saved_p,
                       {"checkpoint-every", "vtk-every", "vtk-fields", "inject-nan-at", "duration"},
                       refuse);
  if (given("samples-per-period") && o.p.samples_per_period != saved_p.samples_per_period)
    refuse("samples-per-period", o.given.at("samples-per-period"),
           std::to_string(saved_p.samples_per_period));
  // The duration and the batches: the checkpoint's, or before the averaging a longer duration.
  const bool duration = given("duration") && o.p.duration != saved_p.duration;
  const bool batches = given("batches") && o.p.batches != saved_p.batches;
  if (duration || batches) {
    const std::string flag = duration ? "duration" : "batches";
    if (averaging) {
      refuse(flag, o.given.at(flag),
             (duration ? bedload::detail::format_value(saved_p.duration)
                       : std::to_string(saved_p.batches)) +
                 " (the averaging has begun: its batches are cut)");
    }
    if (duration && !(o.p.duration > saved_p.duration)) {
      refuse("duration", o.given.at("duration"),
             "> " + bedload::detail::format_value(saved_p.duration) + " (only a longer one)");
    }
    m.p.duration = duration ? o.p.duration : saved_p.duration;
    m.p.batches = batches ? o.p.batches : saved_p.batches;
  }
  validate(m);
  return m;
}

/// A fork starts a new run, with \p o's protocol, from the state of a checkpoint written for
/// \p saved_c: its grains, laws and box are the checkpoint's, and a flag of \p o that would
/// change them is refused by name, but for --slope and --water-depth, which change the flow
/// (and --shields, part of the protocol, which sets the water depth). Returns the options to
/// run: \p saved_c with the slope and depth given.
inline Options merge_fork(const Options& o, const SimulationConfig& saved_c) {
  Options m = o;
  m.c = saved_c;
  auto refuse = [](const std::string& flag, const std::string& given, const std::string& saved) {
    throw bedload::ParameterError("--" + flag, given,
                                  saved +
                                      ", the checkpoint's (a fork keeps its grains, laws and "
                                      "box: only --slope, --water-depth and --shields change)");
  };
  // A protocol flag reads the same Protocol on both sides: only the configuration's compare.
  refuse_changed_flags(o, saved_c, o.p, {"slope", "water-depth"}, refuse);
  if (o.given.count("slope")) m.c.slope = o.c.slope;
  if (o.given.count("water-depth")) m.c.water_depth = o.c.water_depth;
  validate(m);
  return m;
}

/// Parse and check the command line: the options, or the exit status to end with after the
/// messages written to \p out and \p err (0 after --help or --version, exit_bad_input for any
/// bad flag, value or combination). Writes no file. Throws nothing.
inline std::variant<Options, int> parse_options(int argc, const char* const* argv,
                                                std::ostream& out, std::ostream& err) {
  CLI::App app{
      "Run the bedload rheometer: DEM grains under a 1D turbulent flow, averaged depth profiles. "
      "Defaults shown are the quick preset's; another preset or --conventions yade sets its "
      "own, and every flag given overrides them."};
  app.footer(exit_status_help);
  app.set_version_flag("--version", std::string("bedload_rheometer ") + bedload::version_string);
  std::string preset = "quick";
  app.add_option("--preset", preset, std::string(preset_names) + "; later flags override it")
      ->capture_default_str();
  std::string conventions = "paper";
  app.add_option("--conventions", conventions,
                 "paper, or yade: those of the published Yade runs (docs/validation.md), on top "
                 "of the preset; later flags override them")
      ->check(CLI::IsMember({"paper", "yade"}))
      ->capture_default_str();
  SimulationConfig quick_c;
  Protocol quick_p;
  apply_preset("quick", quick_c, quick_p);
  std::map<std::string, std::optional<double>> value;
  for (const auto& flag : numeric_flags()) {
    auto* option = app.add_option("--" + std::string(flag.name), value[flag.name], flag.help);
    const double v = flag_value(flag, quick_c, quick_p);
    option->default_str(std::isnan(v) ? std::string("unset") : bedload::detail::format_value(v));
  }
  std::map<std::string, std::optional<std::string>> choice;
  for (const auto& flag : choice_flags()) {
    app.add_option("--" + std::string(flag.name), choice[flag.name], flag.help)
        ->check(CLI::IsMember(flag.choices))
        ->default_str(flag.get(quick_c, quick_p));
  }
  std::optional<std::string> seed, mobile, threads, batches, samples;
  app.add_option(
         "--seed", seed,
         "random seed of the bed and the velocity fluctuations, an integer in [0, 2^63 - 1]")
      ->default_str(std::to_string(quick_c.seed));
  app.add_option("--mobile-grains", mobile,
                 "mobile grains, an integer in [0, 10^9] (0: from --layers and --phi-max)")
      ->default_str(std::to_string(quick_c.mobile_grains));
  app.add_option("--threads", threads,
                 "threads (OpenMP; default OMP_NUM_THREADS or every core); a run gives the same "
                 "bits for any count")
      ->default_str(std::to_string(quick_p.threads));
  app.add_option("--batches", batches, "batches for the standard errors, an integer >= 2")
      ->default_str(std::to_string(quick_p.batches));
  app.add_option("--samples-per-period", samples,
                 "DEM steps recorded per coupling period for the averages, an integer >= 1")
      ->default_str(std::to_string(quick_p.samples_per_period));
  std::vector<std::string> classes;
  app.add_option("--grain-class", classes,
                 "a size class of the mobile grains, DIAMETER:LAYERS[:mixed|top] (LAYERS of its "
                 "own diameter) or DIAMETER:share=S[:mixed|top] (a share S of the volume of "
                 "--layers layers of d), DIAMETER in d; top: a layer of its own on the classes "
                 "before it. Repeat for each class (at most 8); replaces the preset's classes")
      ->default_str("none");
  std::optional<std::string> out_dir;
  app.add_option("--out", out_dir, "output directory (new or empty, or see --overwrite)")
      ->default_str(quick_p.out);
  bool overwrite = false;
  app.add_flag("--overwrite", overwrite,
               "replace this program's files in a non-empty --out (and nothing else there)");
  std::optional<std::string> ranks_y;
  app.add_option("--ranks-y", ranks_y,
                 "under mpirun or srun: ranks along y, a divisor of the rank count; the ranks form "
                 "a grid of ranks/N slabs in x by N in y (docs/mpi.md)")
      ->default_str("1");
  std::optional<std::string> restart;
  app.add_option("--restart", restart,
                 "continue the run saved in this checkpoint: its configuration is the "
                 "checkpoint's; only --threads, --ranks-y, --checkpoint-every, --vtk-every, "
                 "--vtk-fields, --out, "
                 "--inject-nan-at and a longer --duration with --batches in proportion may "
                 "differ");
  std::optional<std::string> fork;
  app.add_option("--fork", fork,
                 "start a new run from the state saved in this checkpoint (another run's, at any "
                 "phase), skipping the deposition: its grains, laws and box are the checkpoint's, "
                 "and --slope, --water-depth or --shields may change the flow; the protocol "
                 "(--spinup, --duration, ...) is this command line's");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e, out, err);  // --help, --version: exit 0
  } catch (const CLI::ParseError& e) {
    app.exit(e, out, err);
    return exit_bad_input;
  }

  Options o;
  for (int k = 1; k < argc; ++k)
    o.command_line += (k > 1 ? " " : "") + detail::quoted(argv[k]);
  for (const auto& [name, v] : value)
    if (v) o.given[name] = bedload::detail::format_value(*v);
  for (const auto& [name, v] : choice)
    if (v) o.given[name] = *v;
  for (const auto& [name, v] :
       std::map<std::string, const std::optional<std::string>*>{{"seed", &seed},
                                                                {"mobile-grains", &mobile},
                                                                {"threads", &threads},
                                                                {"ranks-y", &ranks_y},
                                                                {"batches", &batches},
                                                                {"samples-per-period", &samples},
                                                                {"out", &out_dir},
                                                                {"restart", &restart},
                                                                {"fork", &fork}})
    if (*v) o.given[name] = **v;
  if (!classes.empty()) {
    std::string joined;
    for (const auto& k : classes)
      joined += (joined.empty() ? "" : " ") + k;
    o.given["grain-class"] = joined;
  }
  if (app.count("--preset")) o.given["preset"] = preset;
  if (app.count("--conventions")) o.given["conventions"] = conventions;
  SimulationConfig& c = o.c;
  Protocol& p = o.p;
  try {
    apply_preset(preset, c, p);
    if (conventions == "yade") apply_yade_conventions(c, p);
    // Lengths given in d follow the (possibly changed) diameter.
    const double d0 = value["diameter"].value_or(c.diameter);
    c.length_x = c.length_x / c.diameter * d0;
    c.length_y = c.length_y / c.diameter * d0;
    c.dz = c.dz / c.diameter * d0;
    c.skin = c.skin / c.diameter * d0;
    for (auto& g : c.grain_classes)
      g.diameter = g.diameter / c.diameter * d0;
    c.diameter = d0;
    for (const auto& flag : numeric_flags()) {
      if (value[flag.name]) *flag.field(c, p) = *value[flag.name] * (flag.in_d ? d0 : 1.0);
    }
    for (const auto& flag : choice_flags()) {
      if (choice[flag.name]) flag.set(c, p, *choice[flag.name]);
    }
    if (!classes.empty()) {
      if (classes.size() > c.grain_classes.size()) {
        throw bedload::ParameterError("--grain-class", std::to_string(classes.size()) + " classes",
                                      "at most " + std::to_string(c.grain_classes.size()));
      }
      c.grain_classes = {};
      for (std::size_t k = 0; k < classes.size(); ++k)
        c.grain_classes[k] = detail::grain_class(classes[k], c.diameter);
    }
    if (seed) c.seed = static_cast<std::uint64_t>(detail::integer("seed", *seed, 0, INT64_MAX));
    if (mobile) {
      c.mobile_grains =
          static_cast<std::uint64_t>(detail::integer("mobile-grains", *mobile, 0, 1000000000));
    } else if (flume_preset(preset)) {
      c.mobile_grains = flume_grains(c);  // from the layers and length given
    }
    if (threads) p.threads = static_cast<int>(detail::integer("threads", *threads, 1, 1024));
    if (ranks_y) p.ranks_y = static_cast<int>(detail::integer("ranks-y", *ranks_y, 1, 1 << 20));
    if (batches) p.batches = static_cast<int>(detail::integer("batches", *batches, 2, 100000));
    if (samples) {
      p.samples_per_period =
          static_cast<int>(detail::integer("samples-per-period", *samples, 1, 100000));
    }
    if (out_dir) p.out = *out_dir;
    if (p.target_shields != 0.0 && !value["water-depth"])
      c.water_depth = bedload::analysis::water_depth_for_shields(c, p.target_shields);
    o.preset = preset;
    o.conventions = conventions;
    o.restart = restart;
    o.fork = fork;
    o.overwrite = overwrite;
    validate(o);
  } catch (const bedload::ParameterError& e) {
    err << "bedload_rheometer: " << describe(e, &o) << '\n';
    return exit_bad_input;
  } catch (const bedload::Error& e) {
    err << "bedload_rheometer: " << e.what() << '\n';
    return exit_bad_input;
  } catch (const std::exception& e) {  // a path the file system cannot even look at, say
    err << "bedload_rheometer: " << e.what() << '\n';
    return exit_bad_input;
  }
  return o;
}

}  // namespace bedload_rheometer
