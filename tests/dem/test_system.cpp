#include <algorithm>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>
#include <vector>

#include "support/catch.hpp"
#include "support/random_gas.hpp"

using namespace bedload;
using Law = contact::LinearSpringDashpot;

TEST_CASE("a grain sliding on a fixed grain ends up rolling at 5/7 of its speed") {
  // A grain of d = 6 mm slides without spin on top of a fixed grain of radius R = 5 m (a
  // surface flat to r/R ~ 6e-4, and the grain travels a few mm, so gravity along the surface
  // changes the speed by < 1e-4 relative). Friction decelerates it until it rolls; with no
  // rolling resistance the angular momentum about the contact gives v = 5/7 v0 exactly.
  const double r = 0.003;
  const double big = 5.0;
  const double v0 = 0.1;
  dem::ParticleStore p;
  const double lx = 22.0;
  p.add(Vec3(0.5 * lx, 0.5 * lx, -big), big, 2500.0, true);
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  lp.friction = 0.4;
  const double m = 2500.0 * constants::sphere_volume(r);
  const double sag = m * 9.81 / lp.normal_stiffness;  // static overlap
  p.add(Vec3(0.5 * lx, 0.5 * lx, r - sag), r, 2500.0, false, Vec3(v0, 0, 0));
  dem::System<Law> sys(std::move(p), dem::Domain(lx, lx), Law(lp));
  // Sliding lasts 2 v0/(7 μ g) = 7.3 ms; average over the following 8 ms so that the
  // tangential spring's small stick-phase oscillation does not matter.
  while (sys.time() < 0.012)
    sys.step();
  double v = 0.0;
  double spin = 0.0;
  int samples = 0;
  while (sys.time() < 0.020) {
    sys.step();
    v += sys.particles().velocity.x[1];
    spin += sys.particles().angular_velocity.y[1] * r;
    ++samples;
  }
  v /= samples;
  spin /= samples;
  REQUIRE(v == Approx(5.0 / 7.0 * v0).epsilon(0.01));
  REQUIRE(spin == Approx(v).epsilon(0.01));  // rolling: ω r = v
}

TEST_CASE("a pair's forces do not depend on which of its grains holds the list entry") {
  // Two grains of different sizes, spinning, collide obliquely and slide on each other under
  // gravity on a slope. The list keeps the pair in the row of the grain of larger index and
  // the law sees it from the grain of smaller id; swapping the grains' indices (not their ids)
  // must change nothing: the same bits without a periodic image, round-off across one.
  struct Grain {
    Vec3 position, velocity, spin;
  };
  auto run = [](bool swapped, double shift_x) {
    const double lx = 0.05;
    const Grain big{Vec3(0.02 + shift_x, 0.02, 0.02), Vec3(0.2, 0.05, -0.1), Vec3(5, -3, 2)};
    const Grain small{Vec3(0.0251 + shift_x, 0.021, 0.0215), Vec3(-0.1, 0.0, 0.05),
                      Vec3(0, 40, -10)};
    dem::ParticleStore p;
    auto add = [&](const Grain& grain, double r, double density, std::int64_t id) {
      Vec3 at = grain.position;
      at.x() = dem::Domain::wrap_coordinate(at.x(), lx);
      p.add(at, r, density, false, grain.velocity, grain.spin);
      p.id.back() = id;
    };
    if (swapped) {
      add(small, 0.002, 4000.0, 20);
      add(big, 0.003, 2500.0, 10);
    } else {
      add(big, 0.003, 2500.0, 10);
      add(small, 0.002, 4000.0, 20);
    }
    contact::LinearSpringDashpotParameters lp;
    lp.normal_stiffness = 5e4;
    lp.friction = 0.5;
    dem::SystemParameters sp;
    sp.steps_per_contact = 50.0;
    dem::System<Law> sys(std::move(p), dem::Domain(lx, lx, 0.2), Law(lp), sp);
    std::size_t touching_steps = 0;
    for (int s = 0; s < 3000; ++s) {
      sys.step();
      touching_steps += sys.contact_count();
    }
    const auto& q = sys.particles();
    const std::size_t b = q.id[0] == 10 ? 0 : 1;
    std::vector<double> state;
    for (std::size_t i : {b, 1 - b}) {
      for (const Vec3& v : {q.position[i], q.velocity[i], q.angular_velocity[i]})
        state.insert(state.end(), {v.x(), v.y(), v.z()});
    }
    return std::pair{state, touching_steps};
  };
  const auto [plain, touched] = run(false, 0.0);
  REQUIRE(touched > 30);  // a contact of many steps
  REQUIRE(run(true, 0.0).first == plain);
  // The collision turned the small grain's spin (state: position, velocity, spin of the big
  // grain, then of the small one).
  REQUIRE(std::abs(plain[16] - 40.0) > 1.0);
  // Across the periodic boundary in x the branch vector is rounded from either side: the same
  // to round-off, and the same motion as away from the boundary.
  const double shift = 0.05 - 0.0225;  // the pair straddles x = 0
  const auto wrapped = run(false, shift).first;
  const auto wrapped_swapped = run(true, shift).first;
  for (std::size_t k = 0; k < plain.size(); ++k) {
    REQUIRE(wrapped_swapped[k] == Approx(wrapped[k]).margin(1e-12).epsilon(1e-12));
    if (k % 9 >= 3) REQUIRE(wrapped[k] == Approx(plain[k]).margin(1e-9).epsilon(1e-9));
  }
}

TEST_CASE("an elastic frictionless gas conserves energy over 1e5 steps") {
  bedload_test::GasParameters g;
  g.count = 300;
  g.length = 0.05;
  g.height = 0.05;  // solid fraction about 0.27
  g.speed = 0.3;
  g.seed = 42;
  g.min_gap = 1e-5;
  auto p = bedload_test::random_gas(g);
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  lp.restitution = 1.0;
  lp.friction = 0.0;
  // Each elastic collision leaves an energy error of random sign where the force has its kink
  // at zero overlap, of order (ω₀ dt)² of the pair's energy. Measured on this gas over 1e5
  // steps: 1.3e-4 and 3.5e-4 of the total at 10 steps per contact (seeds 42 and 7), 5.6e-5
  // and 2.1e-5 at 20, 2.5e-5 and 3.7e-5 at 40; so the 1e-4 bound is tested at 20.
  dem::SystemParameters sp;
  sp.steps_per_contact = 20;
  dem::System<Law> sys(std::move(p), dem::Domain(g.length, g.length, 0.0, 0.0), Law(lp), sp);
  auto energy = [&]() {
    // Kinetic energy plus the normal springs' ½ k_n δ², by brute force.
    const auto& q = sys.particles();
    double e = q.kinetic_energy();
    for (std::size_t i = 0; i < q.size(); ++i) {
      for (std::size_t j = i + 1; j < q.size(); ++j) {
        const double d = sys.domain().minimum_image(q.position[j] - q.position[i]).norm();
        const double overlap = q.radius[i] + q.radius[j] - d;
        if (overlap > 0) e += 0.5 * lp.normal_stiffness * overlap * overlap;
      }
    }
    return e;
  };
  const double e0 = energy();
  std::size_t collisions = 0;
  for (int s = 0; s < 100000; ++s) {
    sys.step();
    collisions += sys.contact_count();
  }
  INFO("contact-steps: " << collisions << ", relative energy change " << (energy() - e0) / e0);
  REQUIRE(collisions > 20000);  // a real gas: over a thousand collisions of ~20 steps each
  // Velocity Verlet is symplectic; what remains is the error each contact makes where the
  // force law has its kink at zero overlap (second order in dt/t_c, random in sign).
  REQUIRE(std::abs(energy() - e0) / e0 < 1e-4);
}

TEST_CASE("pair forces conserve momentum and fixed grains never move") {
  bedload_test::GasParameters g;
  g.count = 200;
  g.speed = 0.5;
  g.min_gap = 1e-5;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  SECTION("a gas without gravity keeps its momentum to round-off") {
    dem::System<Law> sys(bedload_test::random_gas(g), dem::Domain(g.length, g.length, 0.0, 0.0),
                         Law(lp));
    const Vec3 momentum0 = sys.particles().momentum();
    std::size_t contacts = 0;
    for (int s = 0; s < 3000; ++s) {
      sys.step();
      contacts += sys.contact_count();
    }
    REQUIRE(contacts > 1000);
    const Vec3 momentum = sys.particles().momentum();
    REQUIRE((momentum - momentum0).norm() < 1e-12 * (1.0 + momentum0.norm()));
  }
  SECTION("so does a larger gas, sorted or not, split over threads") {
    // 2000 grains: unsorted, a pair's partner lies anywhere in memory; sorted, mostly nearby.
    // Either way each partner's share goes through the transpose's gather.
    g.count = 2000;
    g.length = 0.15;
    for (std::size_t sort_interval : {0, 1}) {
      dem::SystemParameters sp;
      sp.sort_interval = sort_interval;
      dem::System<Law> sys(bedload_test::random_gas(g), dem::Domain(g.length, g.length, 0.0, 0.0),
                           Law(lp), sp);
      const Vec3 momentum0 = sys.particles().momentum();
      std::size_t contacts = 0;
      for (int s = 0; s < 2000; ++s) {
        sys.step();
        contacts += sys.contact_count();
      }
      INFO("sort interval " << sort_interval);
      REQUIRE(contacts > 5000);
      const Vec3 momentum = sys.particles().momentum();
      REQUIRE((momentum - momentum0).norm() < 1e-12 * (1.0 + momentum0.norm()));
    }
  }
  SECTION("fixed grains hit by the gas stay where they are, with zero velocity") {
    g.fixed_fraction = 0.2;
    auto p = bedload_test::random_gas(g);
    dem::System<Law> sys(std::move(p), dem::Domain(g.length, g.length, 0.0, 0.0), Law(lp));
    const auto start = sys.particles().position;
    std::size_t fixed_contacts = 0;
    for (int s = 0; s < 3000; ++s) {
      sys.step(dem::NoExternalForce{},
               [&](std::size_t i, std::size_t j, const Vec3&, const contact::ContactForce&) {
                 fixed_contacts += sys.particles().fixed[i] || sys.particles().fixed[j];
               });
    }
    REQUIRE(fixed_contacts > 100);
    const auto& q = sys.particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (!q.fixed[i]) continue;
      // Up to one wrap into the box at a rebuild, which is exact for these in-box positions.
      REQUIRE(q.position[i] == start[i]);
      REQUIRE(q.velocity[i] == Vec3::Zero());
      REQUIRE(q.angular_velocity[i] == Vec3::Zero());
    }
  }
}

TEST_CASE("the neighbor skin changes how often the list is built, not the contacts") {
  // A gas of 2000 grains stepped 400 times with skins of 0.05 d, 0.3 d (near the Simulation's
  // default) and 1 d: the smaller the skin, the more builds, but the same pairs touch at every
  // step and the grains end where they do with the largest skin. The sums over a grain's
  // contacts may take another order (the grains are reordered at other builds), so positions
  // agree to round-off grown over 400 steps, not to the bit: 1e-12 m is 1e-10 of a diameter.
  bedload_test::GasParameters g;
  g.count = 2000;
  g.length = 0.15;
  g.speed = 0.5;
  g.min_gap = 1e-5;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e4;
  const double d = 2.0 * g.radius;
  auto run = [&](double skin) {
    dem::SystemParameters sp;
    sp.skin = skin * d;
    dem::System<Law> sys(bedload_test::random_gas(g), dem::Domain(g.length, g.length, 0.0, 0.0),
                         Law(lp), sp);
    std::vector<std::size_t> contacts;
    for (int s = 0; s < 400; ++s) {
      sys.step();
      contacts.push_back(sys.contact_count());
    }
    return std::tuple(std::move(contacts), sys.neighbor_list().build_count(), sys.particles());
  };
  const auto [contacts_wide, builds_wide, grains_wide] = run(1.0);
  REQUIRE(std::accumulate(contacts_wide.begin(), contacts_wide.end(), std::size_t{0}) > 2000);
  for (double skin : {0.05, 0.3}) {
    INFO("skin " << skin << " d");
    const auto [contacts, builds, grains] = run(skin);
    REQUIRE(contacts == contacts_wide);
    REQUIRE(builds > builds_wide);
    for (std::size_t i = 0; i < grains.size(); ++i) {
      // Match grains by id: the lists reorder them differently.
      const std::size_t k = static_cast<std::size_t>(
          std::find(grains_wide.id.begin(), grains_wide.id.end(), grains.id[i]) -
          grains_wide.id.begin());
      REQUIRE(k < grains_wide.size());
      const Vec3 gap = dem::Domain(g.length, g.length)
                           .minimum_image(grains.position[i] - grains_wide.position[k]);
      REQUIRE(gap.norm() < 1e-12);
    }
  }
}

TEST_CASE("bad inputs throw errors that name the parameter") {
  dem::ParticleStore p;
  BEDLOAD_REQUIRE_THROWS_NAMING(p.add(Vec3::Zero(), -0.001, 2500.0), "radius");
  BEDLOAD_REQUIRE_THROWS_NAMING(p.add(Vec3::Zero(), 0.0, 2500.0), "radius");
  BEDLOAD_REQUIRE_THROWS_NAMING(p.add(Vec3::Zero(), 0.001, -1.0), "density");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BEDLOAD_REQUIRE_THROWS_NAMING(p.add(Vec3(0, nan, 0), 0.001, 2500.0), "position.y");
  BEDLOAD_REQUIRE_THROWS_NAMING(p.add(Vec3::Zero(), 0.001, 2500.0, false, Vec3(nan, 0, 0)),
                                "velocity.x");
  REQUIRE(p.size() == 0);  // nothing half-added

  contact::LinearSpringDashpotParameters lp;
  auto law_with = [](auto change) {
    contact::LinearSpringDashpotParameters q;
    change(q);
    return Law(q);
  };
  BEDLOAD_REQUIRE_THROWS_NAMING(law_with([](auto& q) { q.normal_stiffness = 0; }),
                                "normal_stiffness");
  BEDLOAD_REQUIRE_THROWS_NAMING(law_with([](auto& q) { q.tangential_stiffness_ratio = -1; }),
                                "tangential_stiffness_ratio");
  BEDLOAD_REQUIRE_THROWS_NAMING(law_with([](auto& q) { q.restitution = 0; }), "restitution");
  BEDLOAD_REQUIRE_THROWS_NAMING(law_with([](auto& q) { q.restitution = 1.01; }), "restitution");
  BEDLOAD_REQUIRE_THROWS_NAMING(law_with([](auto& q) { q.friction = -0.1; }), "friction");
  BEDLOAD_REQUIRE_THROWS_NAMING(law_with([](auto& q) { q.tangential_damping_ratio = -0.1; }),
                                "tangential_damping_ratio");

  BEDLOAD_REQUIRE_THROWS_NAMING(dem::Domain(0.0, 1.0), "length_x");
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::Domain(1.0, -1.0), "length_y");
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::Domain(1.0, 1.0, 2.0), "slope");

  auto two_grains = [](double gap) {
    dem::ParticleStore q;
    q.add(Vec3(0.05, 0.05, 0.05), 0.003, 2500.0);
    q.add(Vec3(0.05 + 0.006 + gap, 0.05, 0.05), 0.003, 2500.0);
    return q;
  };
  lp.normal_stiffness = 5e4;
  const Law law(lp);
  // Periodic length below twice the interaction range 2 (2r + skin) = 2 × 6.6 mm.
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.013, 0.1), law),
                                "length_x");
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.1, 0.013), law),
                                "length_y");
  REQUIRE_NOTHROW(dem::System<Law>(two_grains(0.001), dem::Domain(0.0133, 0.0133), law));
  // 2% of a diameter overlap, 1% allowed.
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(-0.00012), dem::Domain(0.1, 0.1), law),
                                "initial_overlap");
  dem::SystemParameters sp;
  sp.time_step = 1e-3;
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.1, 0.1), law, sp),
                                "time_step");
  sp = {};
  sp.steps_per_contact = 1.0;
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.1, 0.1), law, sp),
                                "steps_per_contact");
  sp = {};
  sp.local_damping = 1.0;
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.1, 0.1), law, sp),
                                "local_damping");
  sp = {};
  sp.prefetch = static_cast<dem::SystemParameters::Prefetch>(4);
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.1, 0.1), law, sp),
                                "prefetch");
  sp = {};
  sp.skin = -1.0;
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(two_grains(0.001), dem::Domain(0.1, 0.1), law, sp),
                                "skin");
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(dem::ParticleStore{}, dem::Domain(0.1, 0.1), law),
                                "particle_count");

  // NaN that appears in the state during a run is reported with the grain and the field.
  dem::System<Law> sys(two_grains(0.001), dem::Domain(0.1, 0.1), law);
  sys.step();
  REQUIRE_NOTHROW(sys.check_state());
  sys.particles().velocity.z[1] = nan;
  REQUIRE_THROWS_AS(sys.check_state(), StateError);
  REQUIRE_THROWS_WITH(sys.check_state(),
                      bedload_test::contains("grain 1 has a non-finite velocity"));
  // ... and a NaN position stops the run at the next neighbor-list build at the latest.
  sys.particles().velocity.z[1] = 0.0;
  sys.particles().position.x[0] = nan;
  REQUIRE_THROWS_AS(sys.step(), StateError);
}

namespace {

// One grain of d = 6 mm above a floor at z = 0, moving at \p v0 with spin \p w0, in a box whose
// gravity is \p g (m/s², along −z).
dem::System<Law> grain_over_floor(const Vec3& x0, const Vec3& v0, double mass_factor, double g,
                                  const Law& law, double steps_per_contact = 10.0) {
  dem::ParticleStore p;
  p.add(x0, 0.003, 2500.0, false, v0);
  dem::SystemParameters sp;
  sp.steps_per_contact = steps_per_contact;
  sp.floor = {.enabled = true, .height = 0.0, .mass_factor = mass_factor};
  return dem::System<Law>(std::move(p), dem::Domain(0.1, 0.1, 0.0, g), law, sp);
}

}  // namespace

TEST_CASE("a grain bounces off the floor with the law's restitution for its effective mass") {
  // Head-on at 0.5 m/s without gravity: the rebound speed over the impact speed is the law's
  // delivered restitution for the damping ratio the contact actually has. With the floor's
  // effective mass m (mass factor 1) that is e_n; with m/2 (Yade's convention) the dashpot,
  // sized for m/2, damps a grain of mass m with the ratio ζ/√2. At 100 steps per contact the
  // discrete collision delivers the continuous value to well below the 0.5% allowed (the law's
  // correction for coarser steps assumes the mass it is given, m/2 with the second factor).
  Law law({.normal_stiffness = 5e4, .restitution = 0.5});
  for (const double factor : {1.0, 0.5}) {
    INFO("mass factor " << factor);
    auto sys =
        grain_over_floor(Vec3(0.05, 0.05, 0.0035), Vec3(0, 0, -0.5), factor, 0.0, law, 100.0);
    while (sys.time() < 0.01)
      sys.step();
    const double expected =
        contact::delivered_restitution(law.normal_damping_ratio() * std::sqrt(factor));
    REQUIRE(sys.particles().velocity.z[0] / 0.5 == Approx(expected).epsilon(5e-3));
    REQUIRE(sys.walls()->touching() == 0);  // it left the floor: its history is cleared
  }
}

TEST_CASE("a grain sliding on the floor ends up rolling at 5/7 of its speed, resting on it") {
  // As on a large fixed grain (above): friction turns sliding into rolling at 5/7 v0. At rest
  // the grain's weight sits on the spring: overlap m g / k_n.
  Law law({.normal_stiffness = 5e4, .friction = 0.4});
  const double r = 0.003;
  const double m = 2500.0 * constants::sphere_volume(r);
  const double sag = m * 9.81 / 5e4;
  const double v0 = 0.1;
  auto sys = grain_over_floor(Vec3(0.05, 0.05, r - sag), Vec3(v0, 0, 0), 1.0, 9.81, law);
  while (sys.time() < 0.012)
    sys.step();
  double v = 0.0, spin = 0.0, z = 0.0;
  int samples = 0;
  while (sys.time() < 0.020) {
    sys.step();
    v += sys.particles().velocity.x[0];
    spin += sys.particles().angular_velocity.y[0] * r;
    z += sys.particles().position.z[0];
    ++samples;
  }
  REQUIRE(v / samples == Approx(5.0 / 7.0 * v0).epsilon(0.01));
  REQUIRE(spin / samples == Approx(v / samples).epsilon(0.01));
  REQUIRE(r - z / samples == Approx(sag).epsilon(0.01));
  REQUIRE(sys.walls()->touching() == 1);
  // Bad parameters are refused by name.
  dem::ParticleStore p;
  p.add(Vec3(0.05, 0.05, 0.01), r, 2500.0);
  dem::SystemParameters sp;
  sp.floor = {.enabled = true, .height = 0.0, .mass_factor = 0.0};
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(p, dem::Domain(0.1, 0.1), law, sp),
                                "floor_mass_factor");
  sp.floor = {.enabled = true, .height = std::nan(""), .mass_factor = 1.0};
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::System<Law>(p, dem::Domain(0.1, 0.1), law, sp),
                                "floor_height");
}
