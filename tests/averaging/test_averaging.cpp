#include <algorithm>
#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/gaussian_kernel.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/averaging/sphere_slab.hpp>
#include <bedload/averaging/time_average.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/random.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <numbers>

#include "support/catch.hpp"
#include "support/simd_width.hpp"

using namespace bedload;

namespace {

// A lattice of grains of diameter d filling nx × nx × nz periods of the cubic cell of side a,
// with the cell's sites given in units of a.
dem::ParticleStore lattice(double d, double a, int nx, int nz, const std::vector<Vec3>& sites) {
  dem::ParticleStore p;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < nx; ++j) {
      for (int i = 0; i < nx; ++i) {
        for (const Vec3& s : sites)
          p.add(a * (Vec3(i, j, k) + s) + Vec3(0, 0, d), 0.5 * d, 2500.0);
      }
    }
  }
  return p;
}

}  // namespace

TEST_CASE("sphere-slab volumes sum to the sphere volume for any slabs") {
  Random rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    const double r = rng.uniform(0.001, 0.01);
    const double zc = rng.uniform(-0.1, 0.1);
    // Slabs from far below to far above, thinner than the grain or much thicker.
    const double dz = std::exp(rng.uniform(std::log(r / 50), std::log(10 * r)));
    const double z0 = zc - r - rng.uniform(0.0, 3.0) * dz - dz;
    double sum = 0.0;
    for (double z = z0; z < zc + r + dz; z += dz)
      sum += averaging::sphere_slab_volume(zc, r, z, z + dz);
    REQUIRE(sum == Approx(constants::sphere_volume(r)).epsilon(1e-12));
  }
  // The packed form has the bits of the scalar one in every lane, the clamps included.
  constexpr std::size_t lanes = simd::width_of<simd::Pack>;
  for (int trial = 0; trial < 2000; ++trial) {
    const double r = rng.uniform(0.001, 0.01);
    const double zc = rng.uniform(-0.1, 0.1);
    double planes[lanes], volumes[lanes];
    for (double& plane : planes)
      plane = zc + rng.uniform(-1.5, 1.5) * r;
    simd::Pack v;
    averaging::sphere_volume_below_lanes(zc, r, simd::load<simd::Pack>(planes), v);
    simd::store(volumes, v);
    for (std::size_t l = 0; l < lanes; ++l)
      REQUIRE(volumes[l] == averaging::sphere_volume_below(zc, r, planes[l]));
  }
  // A grain inside one slab counts whole there, and nothing outside it.
  REQUIRE(averaging::sphere_slab_volume(0.5, 0.1, 0.0, 1.0) ==
          Approx(constants::sphere_volume(0.1)).epsilon(1e-15));
  REQUIRE(averaging::sphere_slab_volume(0.5, 0.1, 0.61, 1.0) == 0.0);
  // Half a sphere below its centre.
  REQUIRE(averaging::sphere_slab_volume(0.5, 0.1, 0.0, 0.5) ==
          Approx(0.5 * constants::sphere_volume(0.1)).epsilon(1e-14));
}

TEST_CASE("simple-cubic and FCC lattices give their packing fractions in the bulk") {
  const double d = 0.006;
  struct Case {
    double a;
    std::vector<Vec3> sites;
    double expected;
  };
  const std::vector<Case> cases{{d, {Vec3(0.5, 0.5, 0.5)}, std::numbers::pi / 6},
                                {std::sqrt(2.0) * d,
                                 {Vec3(0.25, 0.25, 0.25), Vec3(0.75, 0.75, 0.25),
                                  Vec3(0.75, 0.25, 0.75), Vec3(0.25, 0.75, 0.75)},
                                 std::numbers::pi / (3 * std::sqrt(2.0))}};
  for (const auto& c : cases) {
    const int nx = 4;
    const int nz = 6;
    const auto p = lattice(d, c.a, nx, nz, c.sites);
    const double area = nx * c.a * nx * c.a;
    // Slabs one period thick, offset arbitrarily from the lattice planes.
    const averaging::SlabGrid grid(0.3 * d - c.a, c.a, nz + 3);
    const averaging::ProfileSampler<averaging::Slab> sampler(grid, area);
    const auto profile = sampler.sample(p);
    for (std::size_t k = 2; k + 2 < grid.size(); ++k) {
      INFO("slab " << k);
      REQUIRE(profile.phi[k] == Approx(c.expected).epsilon(1e-10));
    }
    // The Gaussian kernel agrees in the bulk, where the profile is uniform.
    const averaging::ProfileSampler<averaging::Gaussian> smooth(grid, area, {.width = 0.2});
    const auto g = smooth.sample(p);
    REQUIRE(g.phi[nz / 2 + 1] == Approx(c.expected).epsilon(1e-6));
  }
}

TEST_CASE("Gaussian weights sum to the grain volume and tend to the step kernel") {
  Random rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const double r = 0.003;
    const double zc = rng.uniform(0.01, 0.02);
    const double dz = rng.uniform(0.0002, 0.004);
    const averaging::Gaussian wide{.width = rng.uniform(0.1, 1.0)};
    double sum = 0.0;
    for (double z = zc - wide.reach(r) - dz; z < zc + wide.reach(r) + dz; z += dz) {
      sum += wide.volume(zc, r, z, z + dz);
    }
    REQUIRE(sum == Approx(constants::sphere_volume(r)).epsilon(1e-10));
    // w → 0: the step kernel's exact slab volumes.
    const averaging::Gaussian narrow{.width = 1e-7};
    for (double z = zc - r - dz; z < zc + r + dz; z += dz) {
      REQUIRE(narrow.volume(zc, r, z, z + dz) ==
              Approx(averaging::sphere_slab_volume(zc, r, z, z + dz))
                  .margin(1e-6 * constants::sphere_volume(r)));
    }
  }
}

TEST_CASE("the kinetic stress of grains with prescribed velocities is the analytic one") {
  // A simple-cubic lattice whose grains move at +u or −u along x in alternate columns and all
  // at w along z: ⟨v⟩ = (0, 0, w), v′ = (±u, 0, 0), so σ^k_xx = −ρ_p φ u² and the others vanish.
  const double d = 0.006;
  auto p = lattice(d, d, 4, 6, {Vec3(0.5, 0.5, 0.5)});
  const double u = 0.3;
  const double w = 0.1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int column = static_cast<int>(std::floor(p.position.x[i] / d));
    p.velocity.set(i, Vec3(column % 2 ? u : -u, 0.0, w));
  }
  const averaging::SlabGrid grid(0.0, d, 8);
  const averaging::ProfileSampler<averaging::Slab> sampler(grid, 16 * d * d);
  const auto profile = sampler.sample(p);
  for (std::size_t k = 2; k < 6; ++k) {
    REQUIRE(profile.velocity[k].isApprox(Vec3(0, 0, w), 1e-12));
    REQUIRE(profile.kinetic_stress[k](0, 0) ==
            Approx(-2500.0 * std::numbers::pi / 6 * u * u).epsilon(1e-10));
    REQUIRE(std::abs(profile.kinetic_stress[k](2, 2)) < 1e-12);
    REQUIRE(std::abs(profile.kinetic_stress[k](0, 2)) < 1e-12);
    REQUIRE(profile.fluctuation[k](0, 0) == Approx(u * u).epsilon(1e-10));
    REQUIRE(profile.contact_stress[k].isZero());
  }
}

TEST_CASE("in a settled bed on a slope the contact stress carries the weight above") {
  // Equilibrium of a static bed: P(z) = ∫_z ρ_p φ g cos α dz′ and τ_xz(z) = ∫_z ρ_p φ g sin α dz′.
  // Exactly, a plane carries the weight of the grains whose centres are above it; the φ
  // integral spreads each grain over its height, which differs locally where the packing is
  // layered: ±1% on 12 d × 12 d (1.6% on 8 d × 8 d), hence the 2% bound of the issue.
  const double d = 0.006;
  dem::BedParameters bp;
  bp.length_x = bp.length_y = 12 * d;
  bp.layers = 8;
  bp.seed = 5;
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = dem::default_normal_stiffness(bp);
  dem::System<contact::LinearSpringDashpot> sys(
      dem::build_bed(bp), dem::Domain(bp.length_x, bp.length_y), contact::LinearSpringDashpot(lp));
  dem::deposit(sys);
  const double alpha = 0.2;
  sys.set_slope(alpha);
  // The tilt lets a few surface grains roll into new pockets; then the bed rests again
  // (tests/dem: speeds below 1e-6 m/s after 1 s).
  const double tilted = sys.time();
  while (sys.time() < tilted + 1.0)
    sys.step();
  averaging::ContactRecorder contacts(sys.particles());
  sys.step(dem::NoExternalForce{}, contacts);
  const averaging::SlabGrid grid = averaging::SlabGrid::covering(-1.5 * d, 12 * d, d / 10);
  const averaging::ProfileSampler<averaging::Slab> sampler(grid, sys.domain().area());
  const auto profile = sampler.sample(sys.particles(), {}, &contacts);
  // Weight of the solid above each slab centre, from the φ profile itself.
  double top = 0.0;
  for (std::size_t k = 0; k < grid.size(); ++k)
    top = profile.phi[k] > 0.3 ? grid.centre(k) : top;
  std::vector<double> above(grid.size(), 0.0);
  double integral = 0.0;
  for (std::size_t k = grid.size(); k-- > 0;) {
    above[k] = integral + 0.5 * profile.phi[k] * grid.dz();
    integral += profile.phi[k] * grid.dz();
  }
  const double g = 9.81;
  double worst_p = 0.0;
  double worst_t = 0.0;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double z = grid.centre(k);
    if (z < 2 * d || z > top - 2 * d) continue;  // away from the rough bottom and the surface
    const double p_expected = 2500.0 * g * std::cos(alpha) * above[k];
    const double t_expected = 2500.0 * g * std::sin(alpha) * above[k];
    worst_p = std::max(worst_p, std::abs(profile.pressure(k) / p_expected - 1.0));
    worst_t = std::max(worst_t, std::abs(profile.shear_stress(k) / t_expected - 1.0));
  }
  INFO("largest relative deviation: pressure " << worst_p << ", shear " << worst_t << ", bed top "
                                               << top / d << " d");
  REQUIRE(top > 6 * d);
  REQUIRE(worst_p < 0.02);
  REQUIRE(worst_t < 0.02);
  // An independent weight, from the grains and not from the sampler: a horizontal plane at
  // height z carries the weight of the mobile grains whose centres lie above it (the fixed
  // grains hold themselves), so the slab's mean over its planes is Σ m_i g cos α s_i / A with s_i
  // the fraction of the slab below the centre. Branch-length sharing gives the contact stress
  // of exactly those planes, so only the bed's residual motion separates the two: at rest
  // (speeds below 1e-6 m/s) its accelerations are below 1e-4 g, hence a bound of 1e-3.
  const auto& grains = sys.particles();
  double worst_plane = 0.0;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double z = grid.centre(k);
    if (z < 2 * d || z > top - 2 * d) continue;
    double weight = 0.0;
    for (std::size_t i = 0; i < grains.size(); ++i) {
      if (grains.fixed[i]) continue;
      const double below = (grains.position.z[i] - grid.lower(k)) / grid.dz();
      weight += grains.mass[i] * g * std::clamp(below, 0.0, 1.0);
    }
    const double area = sys.domain().area();
    worst_plane = std::max(worst_plane,
                           std::abs(profile.pressure(k) / (weight * std::cos(alpha) / area) - 1.0));
    worst_plane = std::max(
        worst_plane, std::abs(profile.shear_stress(k) / (weight * std::sin(alpha) / area) - 1.0));
  }
  INFO("against the weight of the grains above each plane: largest relative deviation "
       << worst_plane);
  REQUIRE(worst_plane < 1e-3);
  // Contacts shared by the volume of the sphere sliding along the branch (as Simulation does)
  // walk the slabs in SIMD lanes: the same bits at every width, and the same weight carried.
  const averaging::ProfileSampler<averaging::Slab> by_volume(
      grid, sys.domain().area(), {}, true, averaging::ContactSharing::grain_volume);
  averaging::Profile one;
  {
    const bedload_test::WidthLimit scalar(1);
    one = by_volume.sample(sys.particles(), {}, &contacts);
  }
  for (std::size_t width : {2, 4, 8}) {
    const bedload_test::WidthLimit limit(width);
    const auto packed = by_volume.sample(sys.particles(), {}, &contacts);
    for (std::size_t k = 0; k < grid.size(); ++k) {
      INFO("width " << width << ", slab " << k);
      REQUIRE(packed.contact_stress[k] == one.contact_stress[k]);
    }
  }
  double worst_volume = 0.0;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double z = grid.centre(k);
    if (z < 2 * d || z > top - 2 * d) continue;
    const double p_expected = 2500.0 * g * std::cos(alpha) * above[k];
    worst_volume = std::max(worst_volume, std::abs(one.pressure(k) / p_expected - 1.0));
  }
  INFO("shared by grain volume: largest relative deviation of the pressure " << 100 * worst_volume
                                                                             << "%");
  REQUIRE(worst_volume < 0.02);
}
