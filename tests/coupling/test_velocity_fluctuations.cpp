// The turbulent velocity fluctuations (coupling::DiscreteRandomWalk): the sampled statistics
// against the imposed ones within their standard errors, the bed-surface rule, the eddy lifetime,
// the seeding, the drag they enter, and the refusals.
#include <algorithm>
#include <bedload/core/error.hpp>
#include <bedload/core/random.hpp>
#include <bedload/coupling/discrete_random_walk.hpp>
#include <bedload/coupling/fluid_forces.hpp>
#include <bedload/coupling/no_fluctuations.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/laminar.hpp>
#include <cmath>
#include <numeric>
#include <vector>

#include "support/catch.hpp"

using namespace bedload;
using coupling::DiscreteRandomWalk;
using coupling::DiscreteRandomWalkParameters;
using coupling::FlowState;

namespace {

constexpr double rho = 1000.0;
constexpr double height = 0.05;
constexpr std::size_t cells = 50;

// A column of \p cells cells to height 0.05 m, flowing at 1 m/s, with the solid fractions
// \p phi (clear water if empty) and the Reynolds stress ρ u*² (1 − z/h) of a uniform open
// channel whose bed friction velocity is \p u_star.
struct Column {
  std::vector<double> velocity = std::vector<double>(cells, 1.0);
  std::vector<double> phi = std::vector<double>(cells, 0.0);
  std::vector<double> stress = std::vector<double>(cells + 1);
  explicit Column(double u_star) {
    for (std::size_t f = 0; f <= cells; ++f)
      stress[f] = rho * u_star * u_star * (1.0 - static_cast<double>(f) / cells);
  }
  [[nodiscard]] FlowState state(double time) const {
    return {.time = time,
            .cell_size = height / cells,
            .height = height,
            .fluid_density = rho,
            .velocity = velocity,
            .solid_fraction = phi,
            .reynolds_stress = stress};
  }
};

// \p n grains at heights spread evenly over (0, 0.9 h), ids in order.
dem::ParticleStore grains(std::size_t n) {
  dem::ParticleStore g;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = 0.9 * height * (static_cast<double>(i) + 0.5) / static_cast<double>(n);
    g.add(Vec3(0.01 * static_cast<double>(i), 0.0, z), 0.003, 2500.0);
  }
  return g;
}

DiscreteRandomWalk walk(DiscreteRandomWalkParameters p = {}) {
  p.enabled = true;
  return DiscreteRandomWalk(p);
}

// The local friction velocity of Column(u_star) at height z.
double local_u_star(double u_star, double z) {
  return u_star * std::sqrt(1.0 - z / height);
}

}  // namespace

TEST_CASE("The fluctuations have the imposed variances and Reynolds stress", "[fluctuations]") {
  // For each grain, the fluctuation over the local u*: standard normals scaled by a_u, a_w, a_v,
  // with <u'w'>/u*^2 = -1. Sample means of n = 40000 draws: the variance of a Gaussian's sample
  // variance is 2 sigma^4 / n, that of the covariance of (u', w') is (s_u^2 s_w^2 + c^2) / n;
  // every statistic must lie within 4 standard errors of its imposed value (a fixed seed, so the
  // test is deterministic; 4 errors keep it from resting on a lucky seed).
  const double u_star = 0.05;
  const Column column(u_star);
  const std::size_t n = 40000;
  const auto g = grains(n);
  struct Intensities {
    double u, w, v;
  };
  for (const Intensities a :
       {Intensities{std::sqrt(2.0), 1.0, 1.0}, Intensities{2.3, 1.27, 1.63}}) {
    CAPTURE(a.u, a.w, a.v);
    auto f =
        walk({.streamwise_intensity = a.u, .normal_intensity = a.w, .spanwise_intensity = a.v});
    f.update(column.state(0.0), g);
    REQUIRE(f.draws() == 1);
    double su = 0, sw = 0, sv = 0, suu = 0, sww = 0, svv = 0, suw = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double s = local_u_star(u_star, g.position.z[i]);
      const double u = f.by_id().x[i] / s, w = f.by_id().z[i] / s, v = f.by_id().y[i] / s;
      su += u, sw += w, sv += v, suu += u * u, sww += w * w, svv += v * v, suw += u * w;
    }
    const double m = static_cast<double>(n);
    CHECK(std::abs(su / m) < 4.0 * a.u / std::sqrt(m));
    CHECK(std::abs(sw / m) < 4.0 * a.w / std::sqrt(m));
    CHECK(std::abs(sv / m) <= 4.0 * a.v / std::sqrt(m));
    CHECK(std::abs(suu / m - a.u * a.u) < 4.0 * a.u * a.u * std::sqrt(2.0 / m));
    CHECK(std::abs(sww / m - a.w * a.w) < 4.0 * a.w * a.w * std::sqrt(2.0 / m));
    CHECK(std::abs(svv / m - a.v * a.v) <= 4.0 * a.v * a.v * std::sqrt(2.0 / m));
    CHECK(std::abs(suw / m + 1.0) < 4.0 * std::sqrt((a.u * a.u * a.w * a.w + 1.0) / m));
  }
}

TEST_CASE("The bed surface is where phi first reaches the threshold from above", "[fluctuations]") {
  const double dz = 1e-3;
  // From the top: 0, 0.1, 0.3 (below 0.5), then 0.55: the crossing between the centres of
  // cells 2 (0.55) and 3 (0.3) is at (2.5 + 0.05/0.25) dz.
  const std::vector<double> phi = {0.6, 0.6, 0.55, 0.3, 0.1, 0.0};
  CHECK(DiscreteRandomWalk::bed_elevation(phi, dz, 0.5) == Approx(2.7 * dz).epsilon(1e-12));
  // A dense top cell: its centre. No cell dense enough: the column's bottom.
  CHECK(DiscreteRandomWalk::bed_elevation(std::vector<double>{0.6, 0.7}, dz, 0.5) ==
        Approx(1.5 * dz));
  CHECK(DiscreteRandomWalk::bed_elevation(std::vector<double>{0.4, 0.3}, dz, 0.5) == 0.0);
  // A loose layer under the surface does not count: the first dense cell from the top does
  // (cell 2, 0.6, under an empty cell 3: the crossing is a sixth of a cell above its centre).
  const std::vector<double> layered = {0.6, 0.2, 0.6, 0.0};
  CHECK(DiscreteRandomWalk::bed_elevation(layered, dz, 0.5) == Approx((2.5 + 1.0 / 6) * dz));

  // Grains below the bed surface feel no fluctuation, those above do.
  Column column(0.05);
  for (std::size_t c = 0; c < 20; ++c)
    column.phi[c] = 0.55;  // the bed fills the 20 lowest cells: z_b = (19.5 + 0.05/0.55) dz
  auto f = walk();
  const auto g = grains(2000);
  f.update(column.state(0.0), g);
  const double bed = (19.5 + 0.05 / 0.55) * height / cells;
  CHECK(f.bed() == Approx(bed).epsilon(1e-12));
  std::size_t below = 0, above = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const bool moves = f.by_id().x[i] != 0.0 && f.by_id().z[i] != 0.0;
    if (g.position.z[i] <= bed) {
      CHECK_FALSE(moves);
      ++below;
    } else {
      CHECK(moves);
      ++above;
    }
  }
  CHECK(below > 100);
  CHECK(above > 100);
}

TEST_CASE("A fluctuation is held for the eddy lifetime", "[fluctuations]") {
  Column column(0.05);
  for (std::size_t c = 0; c < 10; ++c)
    column.phi[c] = 0.6;
  const double dz = height / cells;
  const double bed = (9.5 + 0.1 / 0.6) * dz;  // where phi falls through 0.5 into cell 10
  const auto g = grains(100);
  auto f = walk();
  f.update(column.state(0.0), g);
  // The water depth over the mean velocity above the bed, 1 m/s (Maurin et al. 2015).
  const double lifetime = (height - bed) / 1.0;
  CHECK(f.lifetime() == Approx(lifetime).epsilon(1e-12));
  const std::vector<double> first = f.by_id().x;
  f.update(column.state(0.99 * lifetime), g);  // within the lifetime: held
  CHECK(f.draws() == 1);
  CHECK(f.by_id().x == first);
  f.update(column.state(lifetime), g);  // at the lifetime: drawn anew
  CHECK(f.draws() == 2);
  CHECK(f.by_id().x != first);
  // A fixed lifetime overrides the rule; a fluid at rest draws nothing and tries again.
  auto fixed = walk({.lifetime = 0.5});
  fixed.update(column.state(0.0), g);
  CHECK(fixed.lifetime() == 0.5);
  Column still(0.0);
  std::fill(still.velocity.begin(), still.velocity.end(), 0.0);
  auto idle = walk();
  idle.update(still.state(0.0), g);
  CHECK(std::isinf(idle.lifetime()));
  CHECK(std::all_of(idle.by_id().x.begin(), idle.by_id().x.end(), [](double u) { return u == 0; }));
  idle.update(still.state(0.01), g);
  CHECK(idle.draws() == 2);
  // Off: nothing is drawn.
  DiscreteRandomWalk off;
  off.update(column.state(0.0), g);
  CHECK_FALSE(off.active());
  CHECK(off.draws() == 0);
}

TEST_CASE("The same seed gives the same fluctuations in any storage order", "[fluctuations]") {
  const Column column(0.05);
  auto g = grains(500);
  auto a = walk({.seed = 7});
  auto b = walk({.seed = 7});
  auto other = walk({.seed = 8});
  a.update(column.state(0.0), g);
  other.update(column.state(0.0), g);
  // b sees the grains reversed in memory: each grain keeps its draw, found by its id.
  std::vector<std::int32_t> order(g.size());
  std::iota(order.rbegin(), order.rend(), 0);
  g.permute(order);
  b.update(column.state(0.0), g);
  CHECK(a.by_id().x == b.by_id().x);
  CHECK(a.by_id().z == b.by_id().z);
  CHECK(a.by_id().x != other.by_id().x);
}

TEST_CASE("The fluctuation enters the drag as a fluid velocity", "[fluctuations]") {
  // A grain at rest in a fluid at rest with the fluctuation u' feels the drag of a grain moving
  // at -u' through still fluid (the relative velocity is all the drag sees).
  const drag::DallavalleRichardsonZaki closure{};
  const coupling::FluidForces<drag::DallavalleRichardsonZaki> forces(closure, {});
  const dem::Domain domain(0.1, 0.1, 0.0, 9.81);
  const Vec3 u_prime(0.12, -0.03, 0.05);
  fluid::ColumnParameters cp;
  cp.height = 0.05;
  cp.cell_size = 1e-3;
  const fluid::Column<fluid::Laminar> still(cp);
  dem::ParticleStore at_rest;
  at_rest.add(Vec3(0.05, 0.05, 0.02), 0.003, 2500.0);
  dem::ParticleStore moving = at_rest;
  moving.velocity.set(0, -u_prime);
  dem::Vec3Array by_id;
  by_id.push_back(u_prime);
  coupling::FluidForces<drag::DallavalleRichardsonZaki>::Blocks<fluid::Column<fluid::Laminar>>
      fluctuating(forces, domain, still, nullptr, &by_id);
  fluctuating.prepare(at_rest);
  fluctuating.apply_block(at_rest, 0, 1);
  coupling::FluidForces<drag::DallavalleRichardsonZaki>::Blocks<fluid::Column<fluid::Laminar>>
      plain(forces, domain, still);
  plain.prepare(moving);
  plain.apply_block(moving, 0, 1);
  for (std::size_t c = 0; c < 3; ++c) {
    CAPTURE(c);
    CHECK(at_rest.force[0][c] == Approx(moving.force[0][c]).epsilon(1e-14).margin(1e-18));
  }
  CHECK(at_rest.force[0].x() > 0.0);  // along u'
}

TEST_CASE("Bad fluctuation parameters are refused by name", "[fluctuations][errors]") {
  auto refused = [](DiscreteRandomWalkParameters p, const char* name) {
    CAPTURE(name);
    try {
      p.validate();
      FAIL("accepted");
    } catch (const ParameterError& e) {
      CHECK(e.parameter() == name);
    }
  };
  refused({.lifetime = -0.1}, "fluctuation_lifetime");
  refused({.lifetime = std::numeric_limits<double>::infinity()}, "fluctuation_lifetime");
  refused({.streamwise_intensity = 0.5, .normal_intensity = 1.0}, "fluctuation_streamwise");
  refused({.spanwise_intensity = -1.0}, "fluctuation_spanwise");
  refused({.bed_fraction = 1.0}, "fluctuation_bed_fraction");
  refused({.bed_fraction = 0.0}, "fluctuation_bed_fraction");
  struct Config {
    coupling::Fluctuations fluctuations = coupling::Fluctuations::discrete_random_walk;
  };
  CHECK_THROWS_AS(coupling::NoFluctuations::from_config(Config{}), ParameterError);
  CHECK_NOTHROW(coupling::NoFluctuations::from_config(Config{coupling::Fluctuations::none}));
}

TEST_CASE("KeyedRandom is a pure function of its key", "[fluctuations]") {
  KeyedRandom a(1, 2, 3), b(1, 2, 3), c(1, 3, 2);
  const auto first = a.bits();
  CHECK(first == b.bits());
  CHECK(first != c.bits());
  // Uniform in (0, 1]: the mean of 10^5 draws within 4 standard errors (1/sqrt(12 n)) of 1/2.
  double sum = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const double u = a.uniform_open();
    REQUIRE(u > 0.0);
    REQUIRE(u <= 1.0);
    sum += u;
  }
  CHECK(std::abs(sum / 1e5 - 0.5) < 4.0 / std::sqrt(12.0 * 1e5));
}
