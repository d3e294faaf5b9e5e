// Tutorial 3: clear water down a slope.
//
// The fluid column alone, without grains, run from rest to its steady state. Prints CSV
// `z,u` (m, m/s), one row per velocity node: the wall (u = 0), every cell centre and the free
// surface. A laminar column is compared with its analytic steady profile, the half-Poiseuille
// u(z) = g sin α (h z − z²/2)/ν, and the largest difference, relative to the analytic surface
// velocity, goes to stderr (second order in the cell size: about 1e-5 at 100 cells).
//
//   open_channel --mixing-length prandtl --depth 0.1 --slope 0.01 --cells 400 > profile.csv
#include <CLI/CLI.hpp>
#include <algorithm>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/fluid/prandtl.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

namespace {

template <class Model>
int run(const bedload::fluid::ColumnParameters& p, double relaxation_time) {
  bedload::fluid::Column<Model> column(p);
  // Implicit steps of a tenth of the relaxation time until the profile stops changing.
  column.advance_to_steady_state(0.1 * relaxation_time, 1e-10);
  std::printf("z,u\n%.10g,%.10g\n", 0.0, 0.0);
  for (std::size_t c = 0; c < column.cells(); ++c) {
    std::printf("%.10g,%.10g\n", column.cell_centre(c), column.velocity()[c]);
  }
  std::printf("%.10g,%.10g\n", column.height(), column.surface_velocity());
  if constexpr (std::is_same_v<Model, bedload::fluid::Laminar>) {
    const double h = p.height;
    const double g = p.gravity * std::sin(p.slope) / p.fluid.kinematic_viscosity;
    auto exact = [&](double z) { return g * (h * z - 0.5 * z * z); };
    double worst = std::abs(column.surface_velocity() - exact(h));
    for (std::size_t c = 0; c < column.cells(); ++c)
      worst = std::max(worst, std::abs(column.velocity()[c] - exact(column.cell_centre(c))));
    std::fprintf(stderr, "open_channel: half-Poiseuille max_relative_difference = %.3e\n",
                 worst / exact(h));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Steady clear-water open-channel flow down a slope; CSV z,u on stdout"};
  std::string model = "prandtl";
  double depth = 0.1;
  double slope = 0.01;
  double viscosity = 1e-6;
  int cells = 0;
  app.add_option("--mixing-length", model, "laminar or prandtl")
      ->check(CLI::IsMember({"laminar", "prandtl"}))
      ->capture_default_str();
  app.add_option("--depth", depth, "water depth h, m")->capture_default_str();
  app.add_option("--slope", slope, "slope angle, rad")->capture_default_str();
  app.add_option("--viscosity", viscosity, "kinematic viscosity, m^2/s")->capture_default_str();
  app.add_option("--cells", cells,
                 "number of cells, >= 2 (default: 200 for laminar; for prandtl, enough to put the "
                 "first cell inside the viscous sublayer, z+ <= 0.5)");
  CLI11_PARSE(app, argc, argv);
  try {
    bedload::require_positive("depth", depth);
    bedload::require_in_range("slope", slope, 0.0, bedload::constants::pi / 2,
                              bedload::Bounds::open);
    bedload::require_positive("viscosity", viscosity);
    // Prandtl's length vanishes at the wall, so the wall stress is carried by viscosity alone in
    // the first cell: a smooth wall needs its viscous sublayer resolved (first cell z+ <~ 1).
    const double u_star_estimate =
        std::sqrt(bedload::constants::standard_gravity * std::sin(slope) * depth);
    const double cells_for_sublayer = std::ceil(depth * u_star_estimate / viscosity / 0.5);
    if (cells == 0) {
      cells =
          model == "laminar" ? 200 : static_cast<int>(std::clamp(cells_for_sublayer, 200.0, 1e6));
    }
    bedload::require_in_range("cells", cells, 2, 1e7);
    if (model == "prandtl" && cells < 0.5 * cells_for_sublayer) {
      std::fprintf(stderr,
                   "open_channel: warning: the first cell is at z+ = %.1f; the viscous sublayer is "
                   "not resolved and the wall velocity is overestimated (use --cells %.0f)\n",
                   0.5 * depth / cells * u_star_estimate / viscosity, cells_for_sublayer);
    }
    bedload::fluid::ColumnParameters p;
    p.height = depth;
    p.cell_size = depth / cells;
    p.slope = slope;
    p.fluid.kinematic_viscosity = viscosity;
    p.fluid.validate();
    const double u_star = std::sqrt(p.gravity * std::sin(slope) * depth);
    if (model == "laminar") return run<bedload::fluid::Laminar>(p, depth * depth / viscosity);
    return run<bedload::fluid::Prandtl>(p, depth / (bedload::constants::von_karman * u_star));
  } catch (const bedload::Error& e) {
    std::cerr << "open_channel: " << e.what() << '\n';
    return 2;
  }
}
