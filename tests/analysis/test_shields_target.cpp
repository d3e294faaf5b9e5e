// analysis/shields_target.hpp: the reachable Shields numbers, the clear-water depth for one and
// its correction, against their closed forms.
#include <bedload/analysis/shields_target.hpp>
#include <bedload/drag/drag_formulas.hpp>
#include <bedload/simulation_config.hpp>
#include <cmath>

#include "support/catch.hpp"

using namespace bedload;

TEST_CASE("the reachable Shields numbers are the threshold of motion and the onset of suspension") {
  const SimulationConfig c;  // 6 mm glass beads in water
  const auto r = analysis::shields_range(c);
  // D* = d ((s - 1) g / nu^2)^(1/3) with s - 1 = 1.5, g = 9.81, nu = 1e-6: 147.03.
  CHECK(r.grain_size_number == Approx(0.006 * std::cbrt(1.5 * c.gravity / 1e-12)).epsilon(1e-12));
  CHECK(r.grain_size_number == Approx(147.03).epsilon(1e-4));
  // Soulsby & Whitehouse at D* = 147: 0.30/177.4 + 0.055 (1 - e^-2.94) = 0.0538.
  CHECK(r.threshold == Approx(0.0538).epsilon(2e-3));
  // The settling speed balances the buoyant weight with the model's drag, and u* = w_s.
  const auto drag = drag::DallavalleRichardsonZaki::from_config(c);
  const double w = r.settling_speed;
  const double weight = 1500.0 * constants::pi * std::pow(0.006, 3) / 6.0 * c.gravity;
  CHECK(drag::momentum_exchange(drag, w, 0.006, 0.0, c.fluid) * w == Approx(weight).epsilon(1e-9));
  CHECK(r.suspension ==
        Approx(w * w / (1.5 * c.gravity * std::cos(c.slope) * 0.006)).epsilon(1e-12));
  CHECK(r.suspension > 1.0);
}

TEST_CASE("the water depth for a Shields number is the clear water's, and corrections move it") {
  SimulationConfig c;
  c.slope = 0.1;
  const double per_d = std::tan(0.1) * 1000.0 / 1500.0;
  CHECK(analysis::shields_per_depth(c) == Approx(per_d).epsilon(1e-14));
  CHECK(analysis::water_depth_for_shields(c, 0.3) == Approx(0.3 / per_d).epsilon(1e-14));
  // A measured theta short of the wanted one deepens the water by the clear-water slope;
  // one above it makes it shallower, never below 1 d.
  CHECK(analysis::corrected_water_depth(c, 6.0, 0.3, 0.25) == Approx(6.0 + 0.05 / per_d));
  CHECK(analysis::corrected_water_depth(c, 6.0, 0.3, 0.35) == Approx(6.0 - 0.05 / per_d));
  CHECK(analysis::corrected_water_depth(c, 2.0, 0.1, 0.9) == 1.0);
}

TEST_CASE("a Shields number out of reach is refused with the range") {
  SimulationConfig c;
  REQUIRE_THROWS_WITH(
      analysis::water_depth_for_shields(c, 0.01),
      Catch::Contains("'shields' = 0.01") && Catch::Contains("threshold of motion"));
  REQUIRE_THROWS_WITH(analysis::water_depth_for_shields(c, 10.0), Catch::Contains("to suspension"));
  c.slope = 0.0;
  REQUIRE_THROWS_WITH(analysis::water_depth_for_shields(c, 0.3),
                      Catch::Contains("a flow on a slope"));
  c.slope = 0.5;  // theta 0.06 would need 0.16 d of water
  REQUIRE_THROWS_WITH(analysis::water_depth_for_shields(c, 0.06),
                      Catch::Contains("'slope' = 0.5") && Catch::Contains("0.164"));
}
