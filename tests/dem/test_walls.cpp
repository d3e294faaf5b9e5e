// Side walls: a Domain with Spanwise::walls bounds y by the planes y = 0 and y = l_y, met through
// the contact law. Bounces and sliding impacts against the analytic collision, the neighbor
// list against brute force without y images, the same bits at any thread count and across a
// checkpoint, and the refusals.
#include <bedload/contact/hertz.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/contact/restitution.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/io/binary.hpp>
#include <cmath>
#include <filesystem>
#include <set>
#include <utility>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/random_gas.hpp"
#include "support/temp_path.hpp"

using namespace bedload;
using bedload_test::state_by_id;
using bedload_test::ThreadCount;
using Law = contact::LinearSpringDashpot;

namespace {

constexpr double r = 0.003;
constexpr double width = 0.02;

// One grain of d = 6 mm at \p x0 moving at \p v0 in a flume 0.1 m long and 20 mm wide, no
// gravity.
dem::System<Law> grain_in_flume(const Vec3& x0, const Vec3& v0, double mass_factor, const Law& law,
                                double steps_per_contact = 100.0) {
  dem::ParticleStore p;
  p.add(x0, r, 2500.0, false, v0);
  dem::SystemParameters sp;
  sp.steps_per_contact = steps_per_contact;
  sp.side_walls.mass_factor = mass_factor;
  return dem::System<Law>(std::move(p), dem::Domain(0.1, width, 0.0, 0.0, dem::Spanwise::walls),
                          law, sp);
}

// A moving polydisperse gas of 5000 grains of d = 3 mm (above parallel::min_parallel_items, so
// the loops split) between side walls 30 mm apart, over a floor, under gravity on a slope:
// grains hit the walls and each other, contacts start and end, the list is rebuilt and sorted.
dem::System<Law> walled_gas(std::size_t sort_interval = 5) {
  bedload_test::GasParameters g;
  g.seed = 11;
  g.count = 5000;
  g.length = 0.3;
  g.width = 0.03;
  g.height = 0.1;
  g.radius = 0.0015;  // solid fraction about 0.08
  g.speed = 0.3;
  g.radius_spread = 0.2;
  g.fixed_fraction = 0.1;
  g.min_gap = 1e-5;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  dem::SystemParameters sp;
  sp.sort_interval = sort_interval;
  sp.floor = {.enabled = true, .height = -0.004, .mass_factor = 1.0};
  return dem::System<Law>(bedload_test::random_gas(g),
                          dem::Domain(g.length, g.width, 0.3, 9.81, dem::Spanwise::walls), Law(lp),
                          sp);
}

}  // namespace

TEST_CASE("a grain bounces off either side wall with the law's restitution for its mass") {
  // Head-on at 0.5 m/s: the rebound speed over the impact speed is the restitution the law
  // delivers for the damping ratio the contact has, e_n with the wall's effective mass m (mass
  // factor 1) and the ratio ζ/√2 with m/2 (Yade's convention), as on the floor. 100 steps per
  // contact put the discrete collision within 0.5% of the continuous one.
  Law law({.normal_stiffness = 5e4, .restitution = 0.5});
  for (const double factor : {1.0, 0.5}) {
    for (const double side : {-1.0, 1.0}) {  // towards y = 0, towards y = width
      INFO("mass factor " << factor << ", wall " << (side < 0 ? "y = 0" : "y = width"));
      const double y0 = side < 0 ? r + 5e-4 : width - r - 5e-4;
      auto sys = grain_in_flume(Vec3(0.05, y0, 0.01), Vec3(0, 0.5 * side, 0), factor, law);
      while (sys.time() < 0.004)  // the contact ends by 1.3 ms; the other wall is 13 mm away
        sys.step();
      const double expected =
          contact::delivered_restitution(law.normal_damping_ratio() * std::sqrt(factor));
      REQUIRE(-sys.particles().velocity.y[0] * side / 0.5 == Approx(expected).epsilon(5e-3));
      REQUIRE(sys.particles().velocity.x[0] == 0.0);
      REQUIRE(sys.particles().velocity.z[0] == 0.0);
      REQUIRE(sys.walls()->touching() == 0);  // it left the wall: its history is cleared
    }
  }
}

TEST_CASE("a grain sliding into a side wall loses mu (1 + e) v_n of its speed along it") {
  // Oblique impact, v = (5, -0.5, 0) m/s, μ = 0.1: the contact point never stops sliding (that
  // would take a tangential impulse of 2/7 m v_t; friction gives at most μ (1 + e) m v_n =
  // 0.075 m v_n), so the friction impulse is μ times the normal impulse m (1 + e) v_n, with the
  // delivered e (the normal force is cut off at zero). The grain leaves at
  // v_x = v_t − μ (1 + e) v_n, spinning about z at ω = (5/2) μ (1 + e) v_n / r, the sign set by
  // the wall. One thing falls short of that: at the touch the dashpot gives the normal force
  // c_n v_n at once while the tangential spring starts at zero, so for t* ≈ μ c_n v_n / (k_t v_t)
  // = 0.7 µs the spring is below μ F_n, about 0.15% of the friction impulse at this v_t (0.9% at
  // v_t = 1 m/s). 0.5% allows for it and for the discrete contact (100 steps); the loss and the
  // spin measured fall 0.3% short.
  const double mu = 0.1;
  Law law({.normal_stiffness = 5e4, .restitution = 0.5, .friction = mu});
  const double e = contact::delivered_restitution(law.normal_damping_ratio());
  const double vt = 5.0, vn = 0.5;
  for (const double side : {-1.0, 1.0}) {
    INFO("wall " << (side < 0 ? "y = 0" : "y = width"));
    const double y0 = side < 0 ? r + 2e-4 : width - r - 2e-4;
    auto sys = grain_in_flume(Vec3(0.05, y0, 0.01), Vec3(vt, vn * side, 0), 1.0, law);
    while (sys.time() < 0.002)
      sys.step();
    const auto& p = sys.particles();
    REQUIRE(-p.velocity.y[0] * side / vn == Approx(e).epsilon(5e-3));
    const double loss = mu * (1.0 + e) * vn;
    REQUIRE(p.velocity.x[0] == Approx(vt - loss).epsilon(5e-3 * loss / vt));
    // Friction at the contact point r n (n = side ŷ) along −x: torque r n × F = side r μ F_n ẑ.
    REQUIRE(p.angular_velocity.z[0] == Approx(side * 2.5 * loss / r).epsilon(5e-3));
    REQUIRE(sys.walls()->touching() == 0);
  }
}

TEST_CASE("between side walls the neighbor list holds the brute-force pairs, none through y") {
  auto sys = walled_gas(0);
  const auto& p = sys.particles();
  const auto& list = sys.neighbor_list();
  const double lx = sys.domain().length_x();
  const double skin = list.skin();
  std::set<std::pair<std::int64_t, std::int64_t>> listed, expected;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::int32_t e = list.offsets()[i]; e < list.offsets()[i + 1]; ++e) {
      REQUIRE(list.image_y()[e] == 0);
      const auto j = static_cast<std::size_t>(list.neighbors()[e]);
      listed.insert(std::minmax(p.id[i], p.id[j]));
    }
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (p.fixed[i] && p.fixed[j]) continue;
      double dx = p.position.x[j] - p.position.x[i];
      dx -= lx * std::round(dx / lx);  // periodic in x only
      const double dy = p.position.y[j] - p.position.y[i];
      const double dz = p.position.z[j] - p.position.z[i];
      if (std::sqrt(dx * dx + dy * dy + dz * dz) < p.radius[i] + p.radius[j] + skin)
        expected.insert(std::minmax(p.id[i], p.id[j]));
    }
  }
  REQUIRE(listed.size() == expected.size());
  REQUIRE(listed == expected);
}

TEST_CASE("a walled run gives the same bits for one, two and three threads", "[threads]") {
  std::vector<std::vector<double>> results;
  std::size_t wall_contacts = 0;
  for (int threads : {1, 2, 3}) {
    ThreadCount use(threads);
    auto sys = walled_gas();
    std::size_t touching = 0;
    for (int s = 0; s < 1200; ++s) {
      sys.step();
      touching += sys.walls()->touching(1) + sys.walls()->touching(2);
    }
    results.push_back(state_by_id(sys.particles()));
    wall_contacts = touching;
    // No grain got through a wall (a contact overlaps by well under a radius).
    const auto& p = sys.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      REQUIRE(p.position.y[i] > 0.5 * p.radius[i]);
      REQUIRE(p.position.y[i] < 0.03 - 0.5 * p.radius[i]);
    }
  }
  REQUIRE(wall_contacts > 1000);  // the walls were hit, step after step
  REQUIRE(results[1] == results[0]);
  REQUIRE(results[2] == results[0]);
}

TEST_CASE("a walled run restored from a checkpoint continues bit for bit") {
  auto sys = walled_gas();
  for (int s = 0; s < 300; ++s)
    sys.step();
  REQUIRE(sys.walls()->touching(1) + sys.walls()->touching(2) > 0);  // histories to carry
  io::BinaryWriter w;
  sys.save(w);
  const auto file = bedload_test::temp_path("bedload_test_walls.bin");
  w.write_file(file, 1);
  auto copy = walled_gas();
  io::BinaryReader reader(file, 1);
  copy.load(reader);
  reader.finish();
  std::filesystem::remove(file);
  for (int s = 0; s < 300; ++s) {
    sys.step();
    copy.step();
  }
  REQUIRE(sys.neighbor_list().sort_count() > 1);  // the histories followed a sort
  REQUIRE(state_by_id(copy.particles()) == state_by_id(sys.particles()));
}

TEST_CASE("side walls refuse a channel narrower than a grain and grains outside it") {
  Law law({.normal_stiffness = 5e4});
  const dem::Domain narrow(0.1, 0.005, 0.0, 9.81, dem::Spanwise::walls);
  dem::ParticleStore p;
  p.add(Vec3(0.05, 0.0025, 0.01), r, 2500.0);
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(p, narrow, law), "length_y");
  const dem::Domain flume(0.1, width, 0.0, 9.81, dem::Spanwise::walls);
  dem::ParticleStore outside;
  outside.add(Vec3(0.05, width + 0.001, 0.01), r, 2500.0);
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(outside, flume, law), "position.y");
  dem::ParticleStore pressed;
  pressed.add(Vec3(0.05, r - 0.001, 0.01), r, 2500.0);  // 1/6 of a diameter into the wall
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(pressed, flume, law), "initial_overlap");
  dem::ParticleStore fine;
  fine.add(Vec3(0.05, 0.01, 0.01), r, 2500.0);
  dem::SystemParameters sp;
  sp.side_walls.mass_factor = 0.0;
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(fine, flume, law, sp), "wall_mass_factor");
  REQUIRE_NOTHROW(dem::System<Law>(fine, flume, law));
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::Domain(0.1, width, 0.0, 9.81, static_cast<dem::Spanwise>(7)),
                                "spanwise");
  // The same narrow box is refused as a periodic one for another reason: two interaction
  // ranges.
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(p, dem::Domain(0.1, 0.005), law), "length_y");
}

TEST_CASE("a periodic box wraps y and a walled one leaves it as it is") {
  const dem::Domain periodic(1.0, 2.0);
  const dem::Domain walled(1.0, 2.0, 0.0, 9.81, dem::Spanwise::walls);
  REQUIRE(periodic.periodic_y());
  REQUIRE_FALSE(walled.periodic_y());
  REQUIRE(periodic.wrap(Vec3(1.5, 2.5, 3.0)).y() == Approx(0.5));
  REQUIRE(walled.wrap(Vec3(1.5, 2.5, 3.0)).y() == 2.5);
  REQUIRE(walled.wrap(Vec3(1.5, 2.5, 3.0)).x() == Approx(0.5));
  REQUIRE(periodic.minimum_image(Vec3(0.0, 1.5, 0.0)).y() == Approx(-0.5));
  REQUIRE(walled.minimum_image(Vec3(0.0, 1.5, 0.0)).y() == 1.5);
  REQUIRE(walled.with_slope(0.2).spanwise() == dem::Spanwise::walls);
  REQUIRE(walled.with_slope(0.2).slope() == 0.2);
}

TEST_CASE("a Hertz grain rests on the floor at the overlap of a sphere on a plane, R* = r") {
  // Hertz on a plane: m g = (4/3) E* √r δ^(3/2), so δ = (3 m g / (4 E* √r))^(2/3) = 0.525 µm here;
  // a plane taken as a mirror grain (R* = r/2) would give 2^(1/3) = 1.26 times more. The law's
  // damping (e = 0.3) settles the grain within the first 20 ms; the last 30 ms are averaged. 1%
  // allows for what is left of the oscillation.
  const contact::HertzMindlin law(contact::HertzSpring{1e8, r, 0.25},
                                  contact::RestitutionDamping(0.3),
                                  contact::CoulombSpring{0.5, 0.4, 0.0});
  const double m = 2500.0 * constants::sphere_volume(r);
  const double expected = std::pow(3.0 * m * 9.81 / (4.0 * 1e8 * std::sqrt(r)), 2.0 / 3.0);
  dem::ParticleStore p;
  p.add(Vec3(0.05, 0.01, r - expected), r, 2500.0);
  dem::SystemParameters sp;
  sp.floor = {.enabled = true, .height = 0.0, .mass_factor = 1.0};
  dem::System<contact::HertzMindlin> sys(
      std::move(p), dem::Domain(0.1, width, 0.0, 9.81, dem::Spanwise::walls), law, sp);
  while (sys.time() < 0.02)
    sys.step();
  double overlap = 0.0;
  int samples = 0;
  while (sys.time() < 0.05) {
    sys.step();
    overlap += r - sys.particles().position.z[0];
    ++samples;
  }
  REQUIRE(overlap / samples == Approx(expected).epsilon(0.01));
  REQUIRE(sys.walls()->touching(0) == 1);  // the floor, plane 0; not the side walls
  REQUIRE(sys.walls()->touching() == 1);
}
