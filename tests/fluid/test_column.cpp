#include <algorithm>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <bedload/fluid/prandtl.hpp>
#include <cmath>
#include <vector>

#include "support/catch.hpp"

using namespace bedload;

namespace {

// Steady laminar film: u = (g sin α/ν)(h z − z²/2).
double half_poiseuille(double z, double h, double g_sin, double nu) {
  return g_sin / nu * (h * z - 0.5 * z * z);
}

template <class Model>
void run_to_steady(fluid::Column<Model>& column, double dt, double tol = 1e-13) {
  REQUIRE(column.advance_to_steady_state(dt, tol, 100000) > 0);
}

double laminar_error(std::size_t cells) {
  fluid::ColumnParameters p;
  p.height = 0.01;
  p.cell_size = p.height / cells;
  p.fluid.kinematic_viscosity = 1e-4;
  p.slope = 0.001;
  fluid::Column<fluid::Laminar> column(p);
  run_to_steady(column, 10.0);
  const double g_sin = column.gravity_along_slope();
  double worst = 0.0;
  const double top = half_poiseuille(p.height, p.height, g_sin, p.fluid.kinematic_viscosity);
  for (std::size_t c = 0; c < column.cells(); ++c) {
    const double z = column.cell_centre(c);
    worst =
        std::max(worst, std::abs(column.velocity()[c] -
                                 half_poiseuille(z, p.height, g_sin, p.fluid.kinematic_viscosity)));
  }
  return worst / top;
}

}  // namespace

TEST_CASE("the laminar open channel converges to the half-Poiseuille profile, second order") {
  // Relative to the surface velocity. The wall treatment (gradient u₀/(dz/2)) makes every node
  // err by g sin α dz²/(8ν): (dz/h)²/4 relative, 2.5e-5 at 100 cells.
  const double e100 = laminar_error(100);
  const double e200 = laminar_error(200);
  INFO("max relative error " << e100 << " at 100 cells, " << e200 << " at 200");
  REQUIRE(e100 <= 1e-4);
  REQUIRE(e100 == Approx(0.25e-4).epsilon(0.01));
  REQUIRE(e100 / e200 == Approx(4.0).epsilon(0.02));  // second order in dz
}

TEST_CASE("the laminar spin-up from rest follows the analytic series in time") {
  // u(z,t) = u_s(z) − (2 g sin α/(ν h)) Σ sin(λ_k z) e^{−ν λ_k² t}/λ_k³, λ_k = (2k+1)π/(2h).
  fluid::ColumnParameters p;
  p.height = 0.01;
  p.cell_size = p.height / 200;
  p.fluid.kinematic_viscosity = 1e-4;
  p.slope = 0.001;
  fluid::Column<fluid::Laminar> column(p);
  const double nu = p.fluid.kinematic_viscosity;
  const double h = p.height;
  const double g_sin = column.gravity_along_slope();
  const double t_visc = h * h / nu;  // 1 s
  auto series = [&](double z, double t) {
    double u = half_poiseuille(z, h, g_sin, nu);
    for (int k = 0; k < 2000; ++k) {
      const double lambda = (2 * k + 1) * constants::pi / (2 * h);
      u -= 2 * g_sin / (nu * h) * std::sin(lambda * z) * std::exp(-nu * lambda * lambda * t) /
           (lambda * lambda * lambda);
    }
    return u;
  };
  const double u_top = half_poiseuille(h, h, g_sin, nu);
  double t = 0.0;
  // Backward Euler is first order in time: dt = t_visc/2000 keeps the error near 1e-4.
  for (double checkpoint : {0.02, 0.1, 0.3, 1.0}) {
    column.advance(checkpoint * t_visc - t, t_visc / 2000);
    t = checkpoint * t_visc;
    double worst = 0.0;
    for (std::size_t c = 0; c < column.cells(); ++c) {
      worst = std::max(worst, std::abs(column.velocity()[c] - series(column.cell_centre(c), t)));
    }
    INFO("t = " << t << " s: max error " << worst / u_top << " of the steady surface velocity");
    REQUIRE(worst / u_top < 1e-3);
  }
}

TEST_CASE("the fluid momentum budget closes to round-off") {
  fluid::ColumnParameters p;
  p.height = 0.05;
  p.cell_size = 0.0005;
  p.slope = 0.05;
  fluid::Column<fluid::LiSawamoto> column(p);
  std::vector<double> phi(column.cells());
  std::vector<double> sink(column.cells());
  std::vector<double> beta(column.cells());
  for (std::size_t c = 0; c < column.cells(); ++c) {
    const double z = column.cell_centre(c);
    phi[c] = 0.6 / (1.0 + std::exp((z - 0.02) / 0.003));
    sink[c] = 50.0 * phi[c];
    beta[c] = 2000.0 * phi[c];
  }
  column.set_solid_fraction(phi);
  for (int period = 0; period < 20; ++period) {
    const auto b = column.advance(0.01, 0.001, sink, beta);
    const double residual =
        b.momentum_change - (b.gravity_impulse - b.wall_impulse - b.drag_impulse);
    REQUIRE(std::abs(residual) <= 1e-12 * (std::abs(b.gravity_impulse) + std::abs(b.drag_impulse)));
  }
}

TEST_CASE("turbulent open channel with Prandtl's length follows the log law") {
  // h = 1 m, slope 0.01: u* = √(g h sin α) = 0.31 m/s, h⁺ = 3.1e5. In 500 < z⁺ < 0.02 h⁺ the
  // viscous stress is below 0.5% of the total and √(1 − z/h) above 0.99, so
  // z du/dz = u*/κ there to about 1%.
  fluid::ColumnParameters p;
  p.height = 1.0;
  p.cell_size = 1e-4;
  p.slope = 0.01;
  fluid::Column<fluid::Prandtl> column(p);
  run_to_steady(column, 100.0, 1e-8);  // Newton reaches ~1e-9 of u, then round-off
  const double u_star = std::sqrt(p.gravity * std::sin(p.slope) * p.height);
  const double nu = p.fluid.kinematic_viscosity;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t c = 0; c < column.cells(); ++c) {
    const double z = column.cell_centre(c);
    const double z_plus = z * u_star / nu;
    if (z_plus < 500 || z > 0.02 * p.height) continue;
    const double x = std::log(z);
    const double y = column.velocity()[c] / u_star;
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  INFO(n << " points, slope " << slope << " vs 1/κ = " << 1 / constants::von_karman);
  REQUIRE(n > 50);
  REQUIRE(slope == Approx(1.0 / constants::von_karman).epsilon(0.02));
  // The wall stress balances the weight of the column (to the 1e-8 left of the transient).
  REQUIRE(column.wall_shear_stress() == Approx(1000 * u_star * u_star).epsilon(1e-6));
  REQUIRE(column.bed_shear_stress() == Approx(1000 * u_star * u_star).epsilon(1e-6));
}

TEST_CASE("the Li & Sawamoto length equals an independent quadrature of Eq. 5") {
  fluid::LiSawamoto model{.kappa = 0.41, .phi_max = 0.61};
  const double dz = 0.0002;
  const std::size_t n = 500;
  // A bed profile that exceeds φ_max at the bottom (0.63) and decays to clear water.
  auto phi_of = [](double z) { return 0.63 / (1.0 + std::exp((z - 0.03) / 0.004)); };
  std::vector<double> phi(n);
  for (std::size_t c = 0; c < n; ++c)
    phi[c] = phi_of((c + 0.5) * dz);
  std::vector<double> faces(n + 1);
  model.lengths(dz, n * dz, phi, faces);
  for (std::size_t f = 0; f <= n; f += 25) {
    // Midpoint quadrature with 64 points per cell of the same piecewise-constant profile,
    // integrand max(0, (φ_max − φ)/φ_max).
    double integral = 0.0;
    const int sub = 64;
    for (std::size_t k = 0; k < f * sub; ++k) {
      const double z = (k + 0.5) * dz / sub;
      const double cell_phi = phi[static_cast<std::size_t>(z / dz)];
      integral += std::max(0.0, (0.61 - cell_phi) / 0.61) * dz / sub;
    }
    INFO("face " << f);
    REQUIRE(faces[f] == Approx(0.41 * integral).epsilon(1e-12).margin(1e-18));
  }
  // Non-decreasing and zero where the bed is denser than φ_max.
  for (std::size_t f = 1; f <= n; ++f)
    REQUIRE(faces[f] >= faces[f - 1]);
  REQUIRE(faces[10] == 0.0);
  // A profile that never reaches φ_max starts growing from the bottom.
  std::fill(phi.begin(), phi.end(), 0.3);
  model.lengths(dz, n * dz, phi, faces);
  REQUIRE(faces[1] == Approx(0.41 * dz * (0.61 - 0.3) / 0.61));
}

TEST_CASE("the Li & Sawamoto length from above the packed cell is Yade's, cell for cell") {
  // Yade 2023.02a's HydroForceEngine (ilm = 2, phiMax = 0.64) read back on three synthetic
  // profiles of its r2d6s2 grid (825 cells of 27.5 d / 824, d = 6 mm): a bed at 0.61 up to
  // 10.5 d, the same with one cell at 0.65 at 5 d, and a bed at 0.64. l_m / d at some nodes,
  // printed by Yade to 7 digits (docs/validation.md, "Side by side with Yade").
  const double d = 0.006;
  const std::size_t n = 825;
  const double dz = 27.5 * d / 824;
  struct Node {
    std::size_t node;
    double bed, one_cell, packed;
  };
  constexpr Node yade[] = {{50, 3.207012e-02, 0.0, 0.0},
                           {150, 9.621037e-02, 0.0, 0.0},
                           {200, 1.282805e-01, 3.121492e-02, 0.0},
                           {300, 1.924207e-01, 9.535517e-02, 0.0},
                           {315, 2.020418e-01, 1.049762e-01, 0.0},
                           {350, 6.809556e-01, 5.838900e-01, 4.789138e-01},
                           {500, 2.733443e+00, 2.636378e+00, 2.531402e+00},
                           {824, 7.166817e+00, 7.069752e+00, 6.964775e+00}};
  auto profile = [&](double bed, bool one_cell) {
    std::vector<double> phi(n, 0.0);
    for (std::size_t c = 0; c < n; ++c)
      if ((c + 0.5) * dz < 10.5 * d) phi[c] = bed;
    if (one_cell) phi[150] = 0.65;  // the cell whose centre lies just above 5 d
    return phi;
  };
  const fluid::LiSawamoto model{
      .kappa = 0.41, .phi_max = 0.64, .start = fluid::LiSawamoto::Start::above_packed};
  std::vector<double> bed(n + 1), one_cell(n + 1), packed(n + 1);
  model.lengths(dz, 27.5 * d, profile(0.61, false), bed);
  model.lengths(dz, 27.5 * d, profile(0.61, true), one_cell);
  model.lengths(dz, 27.5 * d, profile(0.64, false), packed);
  // One cell's length in the bed, κ (0.64 − 0.61)/0.64 dz: Yade starts the integral a third of
  // it higher just above the packed cell (its own detail at the threshold), so that profile
  // agrees to half a cell's length; the others to Yade's printed digits.
  const double cell = 0.41 * 0.03 / 0.64 * dz / d;
  for (const Node& y : yade) {
    INFO("node " << y.node);
    REQUIRE(bed[y.node] / d == Approx(y.bed).epsilon(2e-6));
    REQUIRE(std::abs(one_cell[y.node] / d - y.one_cell) <= 0.5 * cell);
    REQUIRE(packed[y.node] / d == Approx(y.packed).epsilon(2e-6).margin(1e-12));
  }
  // The wall reading counts the deficit of every cell below the packed one (the paper's).
  std::vector<double> wall(n + 1);
  fluid::LiSawamoto{.kappa = 0.41, .phi_max = 0.64}.lengths(dz, 27.5 * d, profile(0.61, true),
                                                            wall);
  REQUIRE(wall[200] / d == Approx(199 * cell).epsilon(1e-12));
  REQUIRE(one_cell[200] / d == Approx(49 * cell).epsilon(1e-12));
}

TEST_CASE("bad column input throws errors that name the parameter") {
  auto make = [](auto change) {
    fluid::ColumnParameters p;
    change(p);
    return fluid::Column<fluid::LiSawamoto>(p);
  };
  BEDLOAD_REQUIRE_THROWS_NAMING(make([](auto& p) { p.fluid.kinematic_viscosity = 0; }),
                                "viscosity");
  BEDLOAD_REQUIRE_THROWS_NAMING(make([](auto& p) { p.fluid.density = -1; }), "fluid_density");
  BEDLOAD_REQUIRE_THROWS_NAMING(make([](auto& p) { p.height = 0; }), "height");
  BEDLOAD_REQUIRE_THROWS_NAMING(make([](auto& p) { p.cell_size = -1e-4; }), "dz");
  BEDLOAD_REQUIRE_THROWS_NAMING(make([](auto& p) { p.cell_size = 1.0; }), "dz");
  // A grid too coarse for the grains it is coupled to.
  BEDLOAD_REQUIRE_THROWS_NAMING(make([](auto& p) {
                                  p.grain_diameter = 0.006;
                                  p.cell_size = 0.007;
                                }),
                                "dz");
  REQUIRE_NOTHROW(make([](auto& p) {
    p.grain_diameter = 0.006;
    p.cell_size = 0.006;
  }));
  BEDLOAD_REQUIRE_THROWS_NAMING((fluid::Column<fluid::LiSawamoto>(
                                    fluid::ColumnParameters{}, fluid::LiSawamoto{.phi_max = 1.0})),
                                "phi_max");
  BEDLOAD_REQUIRE_THROWS_NAMING((fluid::Column<fluid::LiSawamoto>(
                                    fluid::ColumnParameters{}, fluid::LiSawamoto{.phi_max = 0.0})),
                                "phi_max");
  fluid::Column<fluid::LiSawamoto> column(fluid::ColumnParameters{});
  std::vector<double> phi(column.cells(), 0.2);
  phi[17] = 1.0;
  BEDLOAD_REQUIRE_THROWS_NAMING(column.set_solid_fraction(phi), "phi");
  phi[17] = -0.1;
  BEDLOAD_REQUIRE_THROWS_NAMING(column.set_solid_fraction(phi), "phi");
  phi.pop_back();
  BEDLOAD_REQUIRE_THROWS_NAMING(column.set_solid_fraction(phi), "phi.size");
  BEDLOAD_REQUIRE_THROWS_NAMING(column.advance(0.01, 0.0), "fluid_dt");
  BEDLOAD_REQUIRE_THROWS_NAMING(column.advance(-0.01, 0.001), "duration");
  // Nothing was changed by the refused calls.
  REQUIRE(column.solid_fraction()[17] == 0.0);
}

TEST_CASE("the Shields number of a clear-water column over a 6 mm bed") {
  // τ_b = ρ g sin α h in clear water; θ = τ_b/((ρ_p − ρ_f) g cos α d).
  fluid::ColumnParameters p;
  p.height = 0.1;
  p.cell_size = 0.0005;
  p.slope = 0.01;
  fluid::Column<fluid::Prandtl> column(p);
  run_to_steady(column, 10.0, 1e-8);
  const double tau = 1000 * 9.81 * std::sin(0.01) * 0.1;
  REQUIRE(column.bed_shear_stress() == Approx(tau).epsilon(1e-6));
  const double theta =
      fluid::shields_number(column.bed_shear_stress(), 2500, 1000, 9.81, 0.01, 0.006);
  REQUIRE(theta == Approx(tau / (1500 * 9.81 * std::cos(0.01) * 0.006)).epsilon(1e-6));
  // The viscous and Reynolds parts add up to the total stress ρ g sin α (h − z) at each face.
  for (std::size_t f = 0; f < column.cells(); f += 20) {
    const double z = f * column.cell_size();
    REQUIRE(column.viscous_stress(f) + column.reynolds_stress(f) ==
            Approx(1000 * 9.81 * std::sin(0.01) * (0.1 - z)).epsilon(1e-5));
  }
  BEDLOAD_REQUIRE_THROWS_NAMING(fluid::shields_number(1.0, 900, 1000, 9.81, 0.0, 0.006),
                                "particle_density - fluid_density");
}

TEST_CASE("the error of the fluid time step is first order and small at 1 ms") {
  // The paper's grid (27.5 d at dz = d/30), a 10-layer bed profile and a drag coefficient,
  // spun up from rest for 0.1 s: the fastest transient a bedload run sees. Reference: 1e-5 s.
  const double d = 0.006;
  auto spin_up = [&](double dt) {
    fluid::ColumnParameters p;
    p.height = 27.5 * d;
    p.cell_size = d / 30;
    p.slope = 0.1;
    fluid::Column<fluid::LiSawamoto> column(p);
    std::vector<double> phi(column.cells());
    std::vector<double> beta(column.cells());
    for (std::size_t c = 0; c < column.cells(); ++c) {
      phi[c] = 0.61 / (1.0 + std::exp((column.cell_centre(c) - 10 * d) / d));
      beta[c] = 3e4 * phi[c];
    }
    column.set_solid_fraction(phi);
    for (int period = 0; period < 10; ++period)
      column.advance(0.01, dt, {}, beta);
    return std::vector<double>(column.velocity().begin(), column.velocity().end());
  };
  const auto reference = spin_up(1e-5);
  const double top = *std::max_element(reference.begin(), reference.end());
  auto error = [&](double dt) {
    const auto u = spin_up(dt);
    double worst = 0.0;
    for (std::size_t c = 0; c < u.size(); ++c)
      worst = std::max(worst, std::abs(u[c] - reference[c]));
    return worst / top;
  };
  const double e1 = error(1e-3);
  const double e2 = error(2e-3);
  INFO("relative error " << e1 << " at 1 ms, " << e2 << " at 2 ms");
  // 1.75e-3 against this 1e-5 s reference; 1.8e-3 against the 1e-6 s one of docs/fluid.md (the
  // reference's own error, 1.6e-5, is what separates the two).
  REQUIRE(e1 < 2e-3);
  REQUIRE(e2 / e1 == Approx(2.0).epsilon(0.05));
}
