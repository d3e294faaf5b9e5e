#include <algorithm>
#include <bedload/averaging/sphere_slab.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "support/catch.hpp"

using namespace bedload;
using Law = contact::LinearSpringDashpot;

namespace {

constexpr double d = 0.006;

dem::System<Law> deposited_bed(double lx_in_d, double layers, std::uint64_t seed) {
  dem::BedParameters bp;
  bp.length_x = bp.length_y = lx_in_d * d;
  bp.layers = layers;
  bp.seed = seed;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = dem::default_normal_stiffness(bp);
  dem::System<Law> sys(dem::build_bed(bp), dem::Domain(bp.length_x, bp.length_y), Law(lp));
  dem::deposit(sys);
  return sys;
}

// Solid fraction of the mobile and fixed grains between two heights, exact slab volumes.
double solid_fraction(const dem::ParticleStore& p, double area, double z_lo, double z_hi) {
  double volume = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    volume += averaging::sphere_slab_volume(p.position.z[i], p.radius[i], z_lo, z_hi);
  }
  return volume / (area * (z_hi - z_lo));
}

}  // namespace

TEST_CASE("ten layers deposited on the rough bed pack to a random dense fraction") {
  auto sys = deposited_bed(10.0, 10.0, 7);
  const auto& p = sys.particles();
  REQUIRE(p.mobile_count() == dem::mobile_grain_count([] {
            dem::BedParameters bp;
            bp.length_x = bp.length_y = 10 * d;
            return bp;
          }()));
  double top = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    top = std::max(top, p.position.z[i]);
  // Bulk: two diameters above the rough bottom to two below the surface.
  const double phi = solid_fraction(p, sys.domain().area(), 2.0 * d, top - 2.0 * d);
  INFO("bulk solid fraction " << phi << " between 2 d and " << top / d - 2.0 << " d");
  REQUIRE(phi > 0.55);
  REQUIRE(phi < 0.64);
  // No overlap above 1% of d: the rigid-grain stiffness keeps the grains nearly rigid.
  double worst = 0.0;
  sys.step(dem::NoExternalForce{},
           [&](std::size_t i, std::size_t j, const Vec3& b, const contact::ContactForce&) {
             worst = std::max(worst, p.radius[i] + p.radius[j] - b.norm());
           });
  INFO("largest overlap " << worst / d << " d");
  REQUIRE(worst < 0.01 * d);
  REQUIRE(worst > 0.0);
}

TEST_CASE(
    "the default stiffness follows the rigid-grain rule and refuses a fluid heavier than grains") {
  dem::BedParameters bp;  // 10 layers, φ_max 0.61, d = 6 mm, ρ_p = 2500
  // P_max = 1500 × 0.61 × 10 × 0.006 × 9.81 × cos 0.1 = 536.0 Pa; k_n = 1e4 P_max d.
  const double expected = 1e4 * 1500.0 * 0.61 * 10 * 0.006 * 9.81 * std::cos(0.1) * 0.006;
  REQUIRE(dem::default_normal_stiffness(bp, 1000.0, 9.81, 0.1) == Approx(expected).epsilon(1e-12));
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::default_normal_stiffness(bp, 2600.0), "fluid_density");
  bp.phi_max = 1.2;
  BEDLOAD_REQUIRE_THROWS_NAMING(dem::default_normal_stiffness(bp), "phi_max");
}

TEST_CASE("bed parameters out of range are refused before anything is built") {
  auto bad = [](auto change) {
    dem::BedParameters bp;
    change(bp);
    return dem::build_bed(bp);
  };
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.diameter = 0; }), "diameter");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.density = -2500; }), "density");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.layers = -1; }), "layers");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.roughness = 0.8; }), "roughness");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.cloud_spacing = 0.9; }), "cloud_spacing");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.length_x = 0.001; }), "length_x");
  BEDLOAD_REQUIRE_THROWS_NAMING(bad([](auto& b) { b.diameter_spread = 1.0; }), "diameter_spread");
}

TEST_CASE("the same seed builds the same bed, another seed another one") {
  dem::BedParameters bp;
  bp.length_x = bp.length_y = 6 * d;
  bp.layers = 3;
  const auto a = dem::build_bed(bp);
  const auto b = dem::build_bed(bp);
  bp.seed = 2;
  const auto c = dem::build_bed(bp);
  REQUIRE(a.position.z == b.position.z);
  REQUIRE(a.position.x == b.position.x);
  REQUIRE(a.position.z != c.position.z);
  REQUIRE(a.size() == 36 + dem::mobile_grain_count(bp));
}

TEST_CASE("a bed built in shares holds the whole bed's grains, ids and bits") {
  // Three shares by id, as the ranks of a decomposed run build them, and a share by place: each
  // grain is the whole bed's, with its index there as its id, and together they are the bed.
  dem::BedParameters bp;
  bp.length_x = 10 * d;
  bp.length_y = 6 * d;
  bp.layers = 3;
  bp.diameter_spread = 0.1;
  bp.seed = 11;
  const dem::ParticleStore whole = dem::build_bed(bp);
  std::vector<int> seen(whole.size(), 0);
  const auto same = [&](const dem::ParticleStore& share) {
    for (std::size_t i = 0; i < share.size(); ++i) {
      const auto k = static_cast<std::size_t>(share.id[i]);
      REQUIRE(k < whole.size());
      ++seen[k];
      if (share.position[i] != whole.position[k] || share.radius[i] != whole.radius[k] ||
          share.mass[i] != whole.mass[k] || share.fixed[i] != whole.fixed[k])
        return false;
    }
    return true;
  };
  for (std::int64_t rank = 0; rank < 3; ++rank) {
    const dem::ParticleStore share =
        dem::build_bed(bp, [rank](std::int64_t id, const Vec3&, bool) { return id % 3 == rank; });
    CHECK(same(share));
  }
  CHECK(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
  const dem::ParticleStore left =
      dem::build_bed(bp, [](std::int64_t, const Vec3& c, bool) { return c.x() < 5 * d; });
  CHECK(same(left));
  CHECK(left.size() > whole.size() / 3);
  CHECK(left.size() < 2 * whole.size() / 3);
}

TEST_CASE("a polydisperse cloud deposits without initial overlaps") {
  dem::BedParameters bp;
  bp.length_x = bp.length_y = 6 * d;
  bp.layers = 4;
  bp.diameter_spread = 0.2;
  auto store = dem::build_bed(bp);
  double smallest = 1.0;
  double largest = 0.0;
  for (std::size_t i = 0; i < store.size(); ++i) {
    if (store.fixed[i]) continue;
    smallest = std::min(smallest, store.radius[i]);
    largest = std::max(largest, store.radius[i]);
  }
  REQUIRE(largest / smallest > 1.3);
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = dem::default_normal_stiffness(bp);
  dem::SystemParameters sp;
  sp.max_initial_overlap = 0.0;  // the cloud must start with no overlap at all
  dem::System<Law> sys(std::move(store), dem::Domain(bp.length_x, bp.length_y), Law(lp), sp);
  const auto report = dem::deposit(sys);
  REQUIRE(report.final_kinetic_energy < 1e-6 * 2500 * constants::sphere_volume(d / 2) * 9.81 * d);
}

TEST_CASE("a settled frictional bed holds below its friction angle and flows far above it") {
  // 8 d x 8 d, 5 layers, μ = 0.4 (friction angle 21.8°, angle of repose of such beds ≈ 22-25°).
  auto settled = deposited_bed(8.0, 5.0, 3);
  SECTION("tilted to 0.2 rad (11.5°) it does not creep") {
    auto sys = settled;
    sys.set_slope(0.2);
    // The tilt lets a few surface grains roll into neighbouring pockets (about 0.5 s here);
    // then everything stops and the speeds decay exponentially (1e-6 m/s at 0.8 s, 1e-9 at
    // 1.5 s). Watch from 1 s on: the tangential springs, carried across neighbor-list
    // rebuilds, must hold every grain where it is.
    while (sys.time() < settled.time() + 1.0)
      sys.step();
    const auto start = sys.particles().position;
    double fastest = 0.0;
    const std::size_t builds = sys.neighbor_list().build_count();
    for (int s = 0; s < 10000; ++s) {
      sys.step();
      const auto& p = sys.particles();
      for (std::size_t i = 0; i < p.size(); ++i)
        fastest = std::max(fastest, p.velocity[i].norm());
    }
    double moved = 0.0;
    for (std::size_t i = 0; i < sys.particles().size(); ++i) {
      moved = std::max(moved, (sys.particles().position[i] - start[i]).norm());
    }
    INFO("fastest grain " << fastest << " m/s, largest displacement " << moved << " m");
    REQUIRE(fastest < 1e-6);
    REQUIRE(moved < 1e-8);  // 1e-6 m/s for the 0.14 s watched would be 1.4e-7 m
    REQUIRE(sys.neighbor_list().build_count() == builds);  // nothing moved half a skin
  }
  SECTION("tilted to 0.7 rad (40°) it flows") {
    auto sys = settled;
    sys.set_slope(0.7);
    while (sys.time() < settled.time() + 0.2)
      sys.step();
    const auto& p = sys.particles();
    double mean_vx = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      mean_vx += p.fixed[i] ? 0.0 : p.velocity.x[i];
    mean_vx /= p.mobile_count();
    INFO("mean streamwise velocity " << mean_vx << " m/s");
    REQUIRE(mean_vx > 0.1);  // accelerating avalanche: g sin α t ≈ 1.3 m/s without friction
  }
}
