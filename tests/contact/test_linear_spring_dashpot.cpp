#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/restitution.hpp>
#include <cmath>

#include "support/catch.hpp"
#include "support/collision.hpp"

using bedload::contact::LinearSpringDashpotParameters;

TEST_CASE("the damping ratio for e_n = 0.5 is the cut-off value, not the textbook one") {
  // With the attractive force cut off, e_n = 0.5 needs ζ ≈ 0.255 (peer notes) instead of the
  // textbook −ln e/√(π² + ln² e) = 0.2155.
  const double zeta = bedload::contact::damping_ratio_for_restitution(0.5);
  REQUIRE(zeta == Approx(0.2550).margin(5e-4));
  REQUIRE(bedload::contact::delivered_restitution(zeta) == Approx(0.5).epsilon(1e-12));
}

TEST_CASE("damping ratio and delivered restitution invert each other over (0, 1]") {
  for (double e : {1e-3, 0.01, 0.1, 0.1353352832366127, 0.2, 0.5, 0.9, 0.999, 1.0}) {
    const double zeta = bedload::contact::damping_ratio_for_restitution(e);
    INFO("e = " << e << ", zeta = " << zeta);
    REQUIRE(bedload::contact::delivered_restitution(zeta) == Approx(e).epsilon(1e-10));
  }
}

TEST_CASE("head-on collisions deliver the requested restitution and contact time") {
  for (double e : {0.1, 0.5, 0.9, 1.0}) {
    LinearSpringDashpotParameters lp;
    lp.normal_stiffness = 5e4;
    lp.restitution = e;
    lp.friction = 0.4;
    for (double steps : {10.0, 50.0}) {
      const auto c = bedload_test::collide(lp, 0.5, 0.0, 0.006, 2500.0, steps);
      INFO("e_n = " << e << ", steps per contact = " << steps);
      // 1% at the default 10 steps per contact, 0.1% at 50: the integration error of the
      // velocity-Verlet dashpot is first order in dt/t_c.
      REQUIRE(c.restitution_normal == Approx(e).epsilon(steps < 20 ? 0.01 : 0.001));
      // The force lasts a whole number of steps: within one step of the analytic t*.
      REQUIRE(std::abs(c.contact_time - c.contact_time_analytic) <= c.time_step * (1 + 1e-9));
    }
  }
}
