// The rheology analysis: fits of Eqs. 8-9 against synthetic data with a known answer, the
// shear-rate derivative, the Eq. 12 balance and the split at the shear-rate peak on profiles
// whose answer is known in closed form.
#include <bedload/analysis/rheology.hpp>
#include <bedload/analysis/rheology_fit.hpp>
#include <bedload/core/random.hpp>
#include <cmath>
#include <support/catch.hpp>
#include <vector>

namespace {

using namespace bedload::analysis;

double normal(bedload::Random& rng) {  // Box-Muller
  const double u = 1.0 - rng.uniform();
  return std::sqrt(-2.0 * std::log(u)) * std::cos(6.283185307179586 * rng.uniform());
}

// n points with I log-uniform in [1e-3, 1], μ and φ from the paper's laws plus Gaussian noise.
std::vector<RheologyPoint> synthetic(std::uint64_t seed, std::size_t n, double mu_noise,
                                     double phi_noise) {
  bedload::Random rng(seed);
  std::vector<RheologyPoint> points;
  for (std::size_t i = 0; i < n; ++i) {
    const double inertial = std::pow(10.0, -3.0 + 3.0 * rng.uniform());
    points.push_back({inertial, mu_of_i(inertial, 0.35, 0.97, 0.69) + mu_noise * normal(rng),
                      mu_noise, phi_of_i(inertial, 0.6, 0.31) + phi_noise * normal(rng),
                      phi_noise});
  }
  return points;
}

}  // namespace

TEST_CASE("mu(I) and phi(I) fits recover known constants within their uncertainties") {
  const auto points = synthetic(7, 120, 0.01, 0.003);
  const auto mu = fit_mu_of_i(points);
  const auto phi = fit_phi_of_i(points);
  REQUIRE(mu.weighted);
  REQUIRE(mu.points == 120);
  const double truth_mu[] = {0.35, 0.97, 0.69};
  for (int i = 0; i < 3; ++i) {
    INFO(mu.names[static_cast<std::size_t>(i)] << " = " << mu.value[i] << " +- "
                                               << mu.standard_error[i]);
    REQUIRE(mu.standard_error[i] > 0.0);
    REQUIRE(std::abs(mu.value[i] - truth_mu[i]) < 3.0 * mu.standard_error[i]);
  }
  REQUIRE(std::abs(phi["phi_max"] - 0.6) < 3.0 * phi.standard_error[0]);
  REQUIRE(std::abs(phi["a"] - 0.31) < 3.0 * phi.standard_error[1]);
  // With the noise the points were given, χ² per degree of freedom is about 1 (117 dof: ±0.4
  // is more than three of its standard deviations, √(2/117) = 0.13).
  REQUIRE(mu.reduced_chi_square() == Approx(1.0).margin(0.4));
  REQUIRE(phi.reduced_chi_square() == Approx(1.0).margin(0.4));
  // Noise-free data are fitted exactly.
  const auto exact = fit_mu_of_i(synthetic(3, 40, 0.0, 0.0));
  REQUIRE_FALSE(exact.weighted);
  REQUIRE(exact["mu1"] == Approx(0.35).epsilon(1e-8));
  REQUIRE(exact["mu2"] == Approx(0.97).epsilon(1e-8));
  REQUIRE(exact["I0"] == Approx(0.69).epsilon(1e-8));
}

TEST_CASE("The reported uncertainties have the coverage of a standard error") {
  // Over many independent data sets the truth lies within one reported standard error about 68%
  // of the time. 300 sets: the binomial spread of the fraction is √(0.68·0.32/300) = 0.027, so
  // [0.58, 0.78] is more than 3.5 of them either side; an error off by a factor 1.5 fails.
  int inside_mu1 = 0, inside_i0 = 0, inside_a = 0;
  const int sets = 300;
  for (int s = 0; s < sets; ++s) {
    const auto points = synthetic(1000 + static_cast<std::uint64_t>(s), 60, 0.02, 0.005);
    const auto mu = fit_mu_of_i(points);
    const auto phi = fit_phi_of_i(points);
    inside_mu1 += std::abs(mu["mu1"] - 0.35) < mu.standard_error[0];
    inside_i0 += std::abs(mu["I0"] - 0.69) < mu.standard_error[2];
    inside_a += std::abs(phi["a"] - 0.31) < phi.standard_error[1];
  }
  for (int inside : {inside_mu1, inside_i0, inside_a}) {
    INFO("fraction within one standard error: " << inside / double(sets));
    REQUIRE(inside / double(sets) > 0.58);
    REQUIRE(inside / double(sets) < 0.78);
  }
}

TEST_CASE("Correlated errors along the profile widen the uncertainties to the right size") {
  // Points in order of I (as a depth profile lists them) with AR(1) noise of lag-1 correlation
  // 0.7: about (1 + 0.7)/(1 − 0.7) = 5.7 neighbours share each error. Treated as independent,
  // the truth would fall within one error only about 35% of the time.
  int inside_mu1 = 0, inside_mu2 = 0, inside_phi = 0;
  double tau = 0.0;
  const int sets = 200;
  for (int s = 0; s < sets; ++s) {
    bedload::Random rng(5000 + static_cast<std::uint64_t>(s));
    std::vector<RheologyPoint> points;
    double e_mu = 0.0, e_phi = 0.0;
    for (int i = 0; i < 200; ++i) {
      const double inertial = std::pow(10.0, -3.0 + 3.0 * (i + 0.5) / 200.0);
      e_mu = 0.7 * e_mu + std::sqrt(1 - 0.49) * 0.02 * normal(rng);
      e_phi = 0.7 * e_phi + std::sqrt(1 - 0.49) * 0.005 * normal(rng);
      points.push_back({inertial, mu_of_i(inertial, 0.35, 0.97, 0.69) + e_mu, 0.02,
                        phi_of_i(inertial, 0.6, 0.31) + e_phi, 0.005});
    }
    const auto mu = fit_mu_of_i(points);
    const auto phi = fit_phi_of_i(points);
    tau += mu.residual_correlation / sets;
    inside_mu1 += std::abs(mu["mu1"] - 0.35) < mu.standard_error[0];
    inside_mu2 += std::abs(mu["mu2"] - 0.97) < mu.standard_error[1];
    inside_phi += std::abs(phi["phi_max"] - 0.6) < phi.standard_error[0];
  }
  INFO("mean residual correlation " << tau);
  REQUIRE(tau > 3.5);
  REQUIRE(tau < 7.0);
  for (int inside : {inside_mu1, inside_mu2, inside_phi}) {
    INFO("fraction within one standard error: " << inside / double(sets));
    REQUIRE(inside / double(sets) > 0.55);
    REQUIRE(inside / double(sets) < 0.80);
  }
}

TEST_CASE("A fit refuses too few or non-finite points") {
  auto points = synthetic(1, 3, 0.01, 0.01);
  BEDLOAD_REQUIRE_THROWS_NAMING(fit_mu_of_i(points), "mu(I) fit.points");
  points = synthetic(1, 10, 0.01, 0.01);
  REQUIRE_NOTHROW(fit_phi_of_i(points));
  points[4].phi = std::nan("");
  BEDLOAD_REQUIRE_THROWS_NAMING(fit_phi_of_i(points), "phi(I) fit.point[4]");
}

TEST_CASE("Shear rate by local linear regression") {
  const std::size_t n = 60;
  const double dz = 2e-4;
  std::vector<double> z(n), v(n), se(n, 1e-3);
  for (std::size_t k = 0; k < n; ++k) {
    z[k] = 0.01 + dz * static_cast<double>(k);
    v[k] = 0.3 + 12.0 * z[k] - 400.0 * z[k] * z[k];  // quadratic: a centred window is exact
  }
  std::vector<double> rate, rate_se;
  shear_rate_profile(z, v, se, 5, rate, rate_se);
  for (std::size_t k = 5; k + 5 < n; ++k)
    REQUIRE(rate[k] == Approx(12.0 - 800.0 * z[k]).margin(1e-9));
  // Truncated windows at the ends are still first-order right.
  REQUIRE(rate[0] == Approx(12.0 - 800.0 * z[0]).margin(800.0 * 3 * dz));
  // One slab each side is the central difference, error σ/(√2 dz) for independent slabs.
  shear_rate_profile(z, v, se, 1, rate, rate_se);
  REQUIRE(rate[10] == Approx((v[11] - v[9]) / (2 * dz)).epsilon(1e-12));
  REQUIRE(rate_se[10] == Approx(1e-3 / (std::sqrt(2.0) * dz)).epsilon(1e-12));
  // A wider window averages more slabs: the error falls as (2m+1)^(-3/2).
  shear_rate_profile(z, v, se, 5, rate, rate_se);
  REQUIRE(rate_se[20] == Approx(1e-3 / dz / std::sqrt(110.0)).epsilon(1e-12));
}

namespace {

// A bed of known profiles on slabs of dz: φ = φ0 up to z_b (a slab face), 0 above; fluid from
// z = 0 to h. v grows as exp((z − z_p)/λ) up to z_p and relaxes above it, so that γ̇ peaks at
// z_p; P is the buoyant weight of the grains above; τ_p closes Eq. 12 exactly.
struct KnownBed {
  double dz = 1e-4, d = 6e-3, rho_p = 2500, rho_f = 1000, g = 9.81, slope = 0.1;
  double phi0 = 0.55, z_b = 0.03, h = 0.06, z_p = 0.0205, lambda = 0.003, u = 0.2;
  MeanProfiles p;
  RheologySettings s;
  std::vector<double> weight, rate;
  KnownBed() {
    s.diameter = d;
    s.particle_density = rho_p;
    s.fluid_density = rho_f;
    s.gravity = g;
    s.slope = slope;
    s.fluid_bottom = 0.0;
    s.surface_height = h;
    s.min_significance = 0.0;
    const double gs = g * std::sin(slope);
    for (int k = -50; k < 650; ++k) {  // from z = −5 mm (fixed grains, no fluid) to 6.5 cm
      const double z = (k + 0.5) * dz;
      const double phi = z < z_b ? phi0 : 0.0;
      p.z.push_back(z);
      p.phi.push_back(phi);
      const double x = (z - z_p) / lambda;
      p.velocity.push_back(z <= z_p ? u * std::exp(x) : u * (2.0 - std::exp(-x)));
      rate.push_back(u / lambda * std::exp(z <= z_p ? x : -x));
      // Weight of the mixture above z, in closed form.
      const double zc = std::max(z, 0.0);
      double w = rho_p * phi0 * std::max(0.0, z_b - z) + rho_f * std::max(0.0, h - zc) -
                 rho_f * phi0 * std::max(0.0, z_b - zc);
      if (z > h) w = 0.0;
      weight.push_back(gs * w);
      const double fluid = z > 0.0 && z < h ? 0.5 * gs * rho_f * (h - z) : 0.0;
      p.fluid_viscous_stress.push_back(0.01 * fluid);
      p.reynolds_stress.push_back(0.99 * fluid);
      p.particle_shear_stress.push_back(gs * w - fluid);
      p.particle_pressure.push_back(
          z < z_b ? (rho_p - rho_f) * phi0 * g * std::cos(slope) * (z_b - z) : 0.0);
    }
  }
};

}  // namespace

TEST_CASE("The Eq. 12 balance and the split at the shear-rate peak on known profiles") {
  KnownBed bed;
  const auto r = analyse(bed.p, bed.s);
  // The midpoint rule integrates the piecewise-constant density exactly: faces at z = 0, z_b, h.
  double worst = 0.0;
  for (std::size_t k = 0; k < bed.p.size(); ++k)
    worst = std::max(worst, std::abs(r.weight[k] - bed.weight[k]));
  REQUIRE(worst < 1e-10 * bed.weight.front());
  REQUIRE(r.max_relative_residual < 1e-10);
  const double tau_b = 0.5 * bed.g * std::sin(bed.slope) * bed.rho_f * (bed.h - 0.5 * bed.dz);
  REQUIRE(r.bed_shear_stress == Approx(tau_b).epsilon(1e-12));
  REQUIRE(r.shields ==
          Approx(tau_b / ((bed.rho_p - bed.rho_f) * bed.g * std::cos(bed.slope) * bed.d)));
  // γ̇ against the closed form: central differences are second order away from the kink.
  for (std::size_t k = 1; k + 1 < bed.p.size(); ++k) {
    if (std::abs(bed.p.z[k] - bed.z_p) < 2 * bed.dz) continue;
    REQUIRE(r.shear_rate[k] == Approx(bed.rate[k]).epsilon(1e-3));
    if (bed.p.particle_pressure[k] > 0.0) {
      const double i = bed.rate[k] * bed.d / std::sqrt(bed.p.particle_pressure[k] / bed.rho_p);
      REQUIRE(r.inertial_number[k] == Approx(i).epsilon(1e-3));
      REQUIRE(r.friction[k] ==
              Approx(bed.p.particle_shear_stress[k] / bed.p.particle_pressure[k]).epsilon(1e-12));
    }
  }
  // The peak is the slab holding z_p; below it (with fluid) is grain-dominated, above it, up to
  // the top of the grains, fluid-dominated; no part without grains or below the wall.
  REQUIRE(std::abs(r.peak_height - bed.z_p) <= 0.5 * bed.dz + 1e-12);
  for (std::size_t k = 0; k < bed.p.size(); ++k) {
    const double z = bed.p.z[k];
    const FlowPart expected = z < 0.0 || z > bed.z_b ? FlowPart::excluded
                              : z <= r.peak_height   ? FlowPart::grain
                                                     : FlowPart::fluid;
    INFO("z = " << z);
    REQUIRE(r.part[k] == expected);
  }
  // A 5% error in τ_p at one height shows up as a 5% residual.
  KnownBed broken;
  broken.p.particle_shear_stress[300] += 0.05 * tau_b;
  REQUIRE(analyse(broken.p, broken.s).max_relative_residual == Approx(0.05).epsilon(1e-9));
  // The fixed layer below one diameter above the wall is not judged.
  KnownBed below;
  below.p.particle_shear_stress[60] += 0.5 * tau_b;  // z = 1.05 mm < d
  REQUIRE(analyse(below.p, below.s).max_relative_residual < 1e-10);
}

TEST_CASE("Dense points: grain part only, creeping slabs and unresolved shear left out") {
  KnownBed bed;
  bed.s.min_significance = 2.0;
  bed.p.velocity_se.assign(bed.p.size(), 1e-4);
  const auto r = analyse(bed.p, bed.s);
  const auto points = dense_points(bed.p, r, 1e-3);
  REQUIRE_FALSE(points.empty());
  std::size_t grain = 0;
  for (std::size_t k = 0; k < r.part.size(); ++k) {
    if (r.part[k] != FlowPart::grain) continue;
    ++grain;
    REQUIRE(r.shear_rate[k] >= 2.0 * r.shear_rate_se[k]);
  }
  // Deep in the bed γ̇ falls under 2σ = 2·1e-4/(√2·1e-4) ≈ 1.4 /s: those slabs are not grain.
  std::size_t unresolved = 0;
  for (std::size_t k = 0; k < r.part.size(); ++k) {
    if (bed.p.z[k] > 0.0 && bed.p.z[k] < bed.z_p && r.part[k] == FlowPart::excluded) ++unresolved;
  }
  REQUIRE(unresolved > 0);
  for (const auto& pt : points) {
    REQUIRE(pt.inertial_number >= 1e-3);
    REQUIRE(pt.phi == bed.phi0);
  }
  REQUIRE(points.size() <= grain);
  BEDLOAD_REQUIRE_THROWS_NAMING(dense_points(bed.p, r, 0.0), "min_inertial_number");
}

TEST_CASE("Bad profiles and settings are refused by name") {
  KnownBed bed;
  auto p = bed.p;
  p.phi.pop_back();
  BEDLOAD_REQUIRE_THROWS_NAMING((void)analyse(p, bed.s), "profiles.phi.size");
  p = bed.p;
  p.velocity_se.assign(3, 0.0);
  BEDLOAD_REQUIRE_THROWS_NAMING((void)analyse(p, bed.s), "profiles.velocity_se.size");
  p = bed.p;
  p.z[10] += 0.3 * bed.dz;
  BEDLOAD_REQUIRE_THROWS_NAMING((void)analyse(p, bed.s), "profiles.z[10] - z[9]");
  auto s = bed.s;
  s.surface_height = -1.0;
  BEDLOAD_REQUIRE_THROWS_NAMING((void)analyse(bed.p, s), "surface_height");
  s = bed.s;
  s.slope = 2.0;
  BEDLOAD_REQUIRE_THROWS_NAMING((void)analyse(bed.p, s), "slope");
  s = bed.s;
  s.diameter = 0.0;
  BEDLOAD_REQUIRE_THROWS_NAMING((void)analyse(bed.p, s), "diameter");
}
