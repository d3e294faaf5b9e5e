// The side walls' friction on the fluid column: the friction factor against the smooth-pipe law's
// published values, the steady flow of a narrow clear-water channel against its analytic
// solutions (laminar: the whole profile; turbulent: the velocity the walls' friction alone
// balances), the momentum budget, and the refusals.
#include <algorithm>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/fluid/side_wall_friction.hpp>
#include <cmath>
#include <limits>

#include "support/catch.hpp"

using namespace bedload;

namespace {

constexpr double width = 6.5e-3;  // the flume of Frey (2014)
constexpr double nu = 1e-6;

fluid::ColumnParameters narrow_channel(double slope, double height, std::size_t cells) {
  fluid::ColumnParameters p;
  p.height = height;
  p.cell_size = height / static_cast<double>(cells);
  p.fluid.kinematic_viscosity = nu;
  p.slope = slope;
  p.side_walls.width = width;
  return p;
}

// 1/√f of the smooth Colebrook–White law at \p re, by bisection on its residual (increasing in
// x = 1/√f): independent of the library's Newton iteration.
double colebrook_smooth(double re) {
  double lo = 1.0, hi = 30.0;
  for (int k = 0; k < 200; ++k) {
    const double x = 0.5 * (lo + hi);
    (x + 2.0 * std::log10(2.51 * x / re) > 0.0 ? hi : lo) = x;
  }
  const double x = 0.5 * (lo + hi);
  return 1.0 / (x * x);
}

}  // namespace

TEST_CASE("the smooth-wall friction factor is the Prandtl-Karman law, laminar below") {
  // The smooth-pipe values of the Moody chart (Colebrook 1939; Prandtl's law): f = 0.0309 at
  // Re = 1e4, 0.0180 at 1e5, 0.0116 at 1e6, to their three printed figures.
  REQUIRE(fluid::smooth_wall_friction_factor(1e4) == Approx(0.0309).epsilon(2e-3));
  REQUIRE(fluid::smooth_wall_friction_factor(1e5) == Approx(0.0180).epsilon(3e-3));
  REQUIRE(fluid::smooth_wall_friction_factor(1e6) == Approx(0.0116).epsilon(5e-3));
  for (const double re : {2.5e3, 8e3, 3e4, 1e6, 1e8}) {
    INFO("Re = " << re);
    REQUIRE(fluid::smooth_wall_friction_factor(re) == Approx(colebrook_smooth(re)).epsilon(1e-12));
  }
  // The laminar slot law 96/Re below the crossing, and no jump where the turbulent law starts.
  REQUIRE(fluid::smooth_wall_friction_factor(500.0) == 96.0 / 500.0);
  REQUIRE(fluid::smooth_wall_friction_factor(1500.0) == 96.0 / 1500.0);
  REQUIRE(fluid::smooth_wall_friction_factor(1e3 * (1.0 - 1e-12)) ==
          Approx(fluid::smooth_wall_friction_factor(1e3)).epsilon(1e-9));
  // The two laws cross near Re = 1.9e3, where f is continuous.
  const double below = fluid::smooth_wall_friction_factor(1.85e3);
  const double above = fluid::smooth_wall_friction_factor(1.95e3);
  REQUIRE(below == 96.0 / 1.85e3);
  REQUIRE(above == Approx(colebrook_smooth(1.95e3)).epsilon(1e-12));
  REQUIRE(above < below);
  // The sink coefficient: 12 ν/W² at rest, (2/W)(f/8)|u| once turbulent.
  const fluid::SideWallFriction walls{width};
  REQUIRE(walls.coefficient(0.0, nu) == 12.0 * nu / (width * width));
  const double u = 0.6;
  REQUIRE(walls.coefficient(-u, nu) ==
          Approx(2.0 / width * colebrook_smooth(u * 2 * width / nu) / 8.0 * u).epsilon(1e-12));
}

TEST_CASE("a laminar narrow channel reaches the analytic profile of wall-bounded slot flow") {
  // Laminar slot law: the side walls take ρ 12 ν u/W² per volume, so the steady column solves
  // ν u'' − k u + g sin α = 0 with k = 12 ν/W², u(0) = 0, u'(h) = 0:
  // u = u∞ (1 − cosh((h − z)/δ)/cosh(h/δ)), u∞ = g sin α/k (the mean velocity of plane
  // Poiseuille flow under that gradient), δ = W/√12. At α = 0.002, u∞ = 0.069 m/s and
  // Re = 2 W u/ν < 900 everywhere, the laminar branch. The scheme's error is second order, about
  // (dz/δ)²/8 = 1.4e-5 of u∞ at dz = δ/94; 1e-4 is allowed.
  const double slope = 0.002, h = 0.02;
  fluid::Column<fluid::Laminar> column(narrow_channel(slope, h, 1000));
  REQUIRE(column.advance_to_steady_state(0.05, 1e-13, 100000) > 0);
  const double k = 12.0 * nu / (width * width);
  const double u_inf = column.gravity_along_slope() / k;
  const double delta = width / std::sqrt(12.0);
  double worst = 0.0;
  for (std::size_t c = 0; c < column.cells(); ++c) {
    const double z = column.cell_centre(c);
    const double exact = u_inf * (1.0 - std::cosh((h - z) / delta) / std::cosh(h / delta));
    worst = std::max(worst, std::abs(column.velocity()[c] - exact) / u_inf);
  }
  INFO("largest error " << worst << " of u_inf = " << u_inf << " m/s");
  REQUIRE(worst < 1e-4);
  REQUIRE(u_inf * 2.0 * width / nu < 1e3);
}

TEST_CASE("a turbulent narrow channel runs at the speed its side walls' friction balances") {
  // Far above the bed (h ≈ 17 viscous lengths √(ν/β) here) the column is uniform and gravity
  // balances the walls alone: g sin α = (2/W)(f/8) u∞², with f of the smooth law at
  // Re = 2 W u∞/ν, solved here by fixed point with the bisection above: u∞ = 0.66 m/s,
  // Re = 8.6e3 at α = 0.05. The top cell reaches it to 1e-9.
  const double slope = 0.05, h = 0.02;
  fluid::Column<fluid::Laminar> column(narrow_channel(slope, h, 400));
  REQUIRE(column.advance_to_steady_state(0.01, 1e-14, 100000) > 0);
  const double g_sin = column.gravity_along_slope();
  double u = 0.5;
  for (int k = 0; k < 200; ++k)
    u = std::sqrt(4.0 * width * g_sin / colebrook_smooth(2.0 * width * u / nu));
  INFO("u_inf = " << u << " m/s, Re = " << 2.0 * width * u / nu);
  REQUIRE(2.0 * width * u / nu > 5e3);
  REQUIRE(column.velocity().back() == Approx(u).epsilon(1e-9));
}

TEST_CASE("Yade's wall friction is its natural-log law with its steady sink") {
  // f: the root of 1/sqrt(f) = 2 ln(Re sqrt(f)) + 0.32, by bisection on x = 1/sqrt(f) (the
  // residual x - 2 ln(Re/x) - 0.32 increases with x), from Re = 10 to 1e6.
  auto bisection = [](double re) {
    double lo = 1e-6, hi = 100.0;
    for (int k = 0; k < 200; ++k) {
      const double x = 0.5 * (lo + hi);
      (x - 2.0 * std::log(re / x) - 0.32 > 0.0 ? hi : lo) = x;
    }
    const double x = 0.5 * (lo + hi);
    return 1.0 / (x * x);
  };
  for (const double re : {10.0, 100.0, 3250.0, 1e4, 1e6}) {
    CAPTURE(re);
    CHECK(fluid::yade_wall_friction_factor(re) == Approx(bisection(re)).epsilon(1e-12));
  }
  // At 0.5 m/s in the 6.5 mm flume: f = 0.0074 against the smooth law's 0.0347, and the sink
  // (2/W)(f/8)(u^2 + u^3)/2 16% of the smooth one.
  const fluid::SideWallFriction yade{.width = width, .law = fluid::SideWallFriction::Law::yade};
  const fluid::SideWallFriction smooth{.width = width};
  const double u = 0.5;
  CHECK(fluid::yade_wall_friction_factor(u * width / nu) == Approx(0.0074).epsilon(0.01));
  CHECK(yade.coefficient(u, nu) ==
        Approx(2.0 / width * bisection(u * width / nu) / 8.0 * 0.5 * (u + u * u)).epsilon(1e-12));
  CHECK(yade.coefficient(u, nu) / smooth.coefficient(u, nu) == Approx(0.161).epsilon(0.01));
  CHECK(yade.coefficient(0.0, nu) == 0.0);
  // A turbulent narrow channel with that law: far above the bed gravity balances the walls at
  // g sin(alpha) = (2/W)(f/8)(u^2 + u^3)/2, solved here by bisection in u: 1.38 m/s. The weaker
  // friction lets the wall's influence reach higher (viscous length sqrt(nu/beta) = 1.7 mm, the
  // top 12 of them above it): the top cell reaches u_inf to 1e-7 (measured 3.4e-8).
  const double slope = 0.05, h = 0.02;
  auto p = narrow_channel(slope, h, 400);
  p.side_walls.law = fluid::SideWallFriction::Law::yade;
  fluid::Column<fluid::Laminar> column(p);
  REQUIRE(column.advance_to_steady_state(0.01, 1e-14, 100000) > 0);
  const double g_sin = column.gravity_along_slope();
  double lo = 0.1, hi = 20.0;
  for (int k = 0; k < 200; ++k) {
    const double v = 0.5 * (lo + hi);
    const double sink = 2.0 / width * bisection(v * width / nu) / 8.0 * 0.5 * (v * v + v * v * v);
    (sink > g_sin ? hi : lo) = v;
  }
  INFO("u_inf = " << lo << " m/s");
  REQUIRE(column.velocity().back() == Approx(lo).epsilon(1e-7));
}

TEST_CASE("the side walls' impulse closes the column's momentum budget") {
  // ρ Σ ε u dz changes by the gravity impulse minus the bed wall's and the side walls' to
  // round-off, from rest through the turbulent transient (solid fraction in the lower cells,
  // a sink of drag beside them).
  auto p = narrow_channel(0.05, 0.02, 200);
  fluid::Column<fluid::Laminar> column(p);
  std::vector<double> phi(column.cells(), 0.0);
  std::vector<double> drag(column.cells(), 0.0);
  for (std::size_t c = 0; c < 40; ++c) {
    phi[c] = 0.5;
    drag[c] = 20.0;
  }
  column.set_solid_fraction(phi);
  for (int k = 0; k < 20; ++k) {
    const fluid::MomentumBudget b = column.advance(0.01, 1e-3, {}, drag);
    REQUIRE(b.side_wall_impulse > 0.0);
    const double balance =
        b.gravity_impulse - b.wall_impulse - b.drag_impulse - b.side_wall_impulse;
    REQUIRE(b.momentum_change == Approx(balance).margin(1e-12 * b.gravity_impulse));
  }
}

TEST_CASE("a side-wall width that is negative or not finite is refused by name") {
  for (const double w :
       {-1e-3, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    auto p = narrow_channel(0.05, 0.02, 100);
    p.side_walls.width = w;
    BEDLOAD_REQUIRE_THROWS_NAMING(fluid::Column<fluid::Laminar>{p}, "channel_width");
  }
}
