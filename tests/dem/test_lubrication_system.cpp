// A lubricated law in a whole System: the pairs within the film's reach are listed and felt,
// the same bits for any thread count, side walls included, and the law's film between a grain
// and a wall.
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/stokes_restitution.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/random_gas.hpp"

using namespace bedload;
using bedload_test::state_by_id;
using bedload_test::ThreadCount;
using contact::LubricatedSpringDashpot;

namespace {

LubricatedSpringDashpot film_law(double viscosity) {
  return LubricatedSpringDashpot(contact::LinearSpring{5e4}, contact::RestitutionDamping(0.5),
                                 contact::CoulombSpring{}, {viscosity, 1e-5, 0.2});
}

// A dense moving gas of 5000 grains (radii ±20%, a tenth fixed), under gravity on a slope, in
// a viscous fluid: films form and break, contacts start from films and end in them.
template <class Law = LubricatedSpringDashpot>
dem::System<Law> viscous_gas(const Law& law, double width = 0.0) {
  bedload_test::GasParameters g;
  g.seed = 11;
  g.count = 5000;
  g.length = 0.15;
  g.height = 0.11;
  g.speed = 0.3;
  g.radius_spread = 0.2;
  g.fixed_fraction = 0.1;
  g.min_gap = 1e-5;
  g.width = width;
  dem::SystemParameters sp;
  sp.sort_interval = 3;
  const auto spanwise = width > 0.0 ? dem::Spanwise::walls : dem::Spanwise::periodic;
  return dem::System<Law>(
      bedload_test::random_gas(g),
      dem::Domain(g.length, width > 0.0 ? width : g.length, 0.3, 9.81, spanwise), law, sp);
}

}  // namespace

TEST_CASE("a lubricated gas gives the same bits for one, two and three threads", "[threads]") {
  for (double width : {0.0, 0.15}) {
    std::vector<std::vector<double>> results;
    for (int threads : {1, 2, 3}) {
      ThreadCount use(threads);
      auto sys = viscous_gas(film_law(0.02), width);
      for (int s = 0; s < 600; ++s)
        sys.step();
      REQUIRE(sys.neighbor_list().build_count() > 3);
      results.push_back(state_by_id(sys.particles()));
    }
    CAPTURE(width);
    REQUIRE(results[1] == results[0]);
    REQUIRE(results[2] == results[0]);
  }
}

TEST_CASE("a gas with Stokes-number restitutions gives the same bits for any thread count",
          "[threads]") {
  // Collisions of every Stokes number: some rebound, some hold the pair together.
  const contact::StokesSpringDashpot law(
      contact::LinearSpring{5e4},
      contact::StokesRestitutionDamping(0.5, 0.05, contact::StokesCorrelation::exponential, 35.0),
      contact::CoulombSpring{});
  std::vector<std::vector<double>> results;
  for (int threads : {1, 2, 3}) {
    ThreadCount use(threads);
    auto sys = viscous_gas(law);
    for (int s = 0; s < 600; ++s)
      sys.step();
    results.push_back(state_by_id(sys.particles()));
  }
  REQUIRE(results[1] == results[0]);
  REQUIRE(results[2] == results[0]);
}

TEST_CASE("the film reaches pairs the list keeps beyond the touching distance") {
  // Two grains 0.8 h_c apart, closing: the film slows them before they touch, by the impulse
  // of 6 pi eta R*^2 v/(h + roughness) integrated over the gap they cross.
  dem::ParticleStore p;
  const double r = 0.003;
  const auto law = film_law(0.05);
  const double reach = law.interaction_gap(r, r);
  REQUIRE(reach == Approx(0.2 * 0.5 * r).epsilon(1e-15));
  p.add(Vec3(0.05, 0.05, 0.05), r, 2500.0, false, Vec3(0.01, 0.0, 0.0));
  p.add(Vec3(0.05 + 2.0 * r + 0.8 * reach, 0.05, 0.05), r, 2500.0, false, Vec3(-0.01, 0.0, 0.0));
  dem::System<LubricatedSpringDashpot> sys(std::move(p), dem::Domain(0.1, 0.1, 0.0, 0.0), law);
  REQUIRE(sys.neighbor_list().reach() == Approx(reach).epsilon(1e-15));
  const double m_eff = 0.5 * sys.particles().mass[0];
  const double gap0 = 0.8 * reach;
  double gap = gap0;
  for (int s = 0; s < 200; ++s) {
    sys.step();
    const auto& q = sys.particles();
    gap = (q.position[1] - q.position[0]).norm() - 2.0 * r;
  }
  REQUIRE(gap > 0.0);
  REQUIRE(sys.contact_count() == 0);
  const auto& q = sys.particles();
  const double approach = q.velocity.x[0] - q.velocity.x[1];
  // m_eff Δv = 6 pi eta R*^2 ln((gap0 + eps)/(gap + eps)), R* = r/2.
  const double reduced = 0.5 * r;
  const double expected = 0.02 - 6.0 * std::numbers::pi * 0.05 * reduced * reduced / m_eff *
                                     std::log((gap0 + 1e-5) / (gap + 1e-5));
  REQUIRE(approach == Approx(expected).epsilon(2e-3));
  // Momentum is conserved: the film's forces are equal and opposite.
  REQUIRE(std::abs(q.velocity.x[0] + q.velocity.x[1]) < 1e-15);
}
