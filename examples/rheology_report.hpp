// The rheology report shared by bedload_rheometer (one run, at its end) and bedload_fit (any
// number of finished runs, read back from disk): the dense points of each run, the μ(I) and
// φ(I) fits, and their JSON and CSV forms.
#pragma once

#include <bedload/analysis/rheology.hpp>
#include <bedload/analysis/rheology_fit.hpp>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/averaging/time_average.hpp>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace bedload_report {

namespace analysis = bedload::analysis;

/// The rheology's input from a run's time averages: the grains' \p averaged profiles on
/// \p grid and the mean \p fluid column (Simulation::fluid_profile(), three blocks per slab).
inline analysis::MeanProfiles mean_profiles(const bedload::averaging::SlabGrid& grid,
                                            const bedload::averaging::AveragedProfiles& averaged,
                                            const std::vector<double>& fluid) {
  const std::size_t n = grid.size();
  const auto& m = averaged.mean;
  const auto& se = averaged.standard_error;
  analysis::MeanProfiles mean;
  for (std::size_t k = 0; k < n; ++k) {
    mean.z.push_back(grid.centre(k));
    mean.phi.push_back(m.phi[k]);
    mean.velocity.push_back(m.velocity[k].x());
    mean.particle_shear_stress.push_back(m.shear_stress(k));
    mean.particle_pressure.push_back(m.pressure(k));
    mean.fluid_viscous_stress.push_back(fluid[n + k]);
    mean.reynolds_stress.push_back(fluid[2 * n + k]);
    mean.phi_se.push_back(se.phi[k]);
    mean.velocity_se.push_back(se.velocity[k].x());
    mean.shear_stress_se.push_back(se.stress(k)(0, 2));
    mean.pressure_se.push_back(se.kinetic_stress[k](2, 2) + se.contact_stress[k](2, 2));
  }
  return mean;
}

/// The paper's constants (Fig. 3), printed next to ours.
inline double paper_value(const std::string& name) {
  if (name == "mu1") return 0.35;
  if (name == "mu2") return 0.97;
  if (name == "I0") return 0.69;
  if (name == "phi_max") return 0.6;
  if (name == "a") return 0.31;
  return 0.0;
}

/// Both fits over one set of dense points; a fit that cannot be made (too few points, no
/// convergence) is reported by its message instead of stopping the run's outputs.
struct Fits {
  std::size_t points = 0;
  std::optional<analysis::FitResult> mu;
  std::optional<analysis::FitResult> phi;
  std::string mu_error, phi_error;
};

inline Fits fit_all(std::span<const analysis::RheologyPoint> points) {
  Fits f;
  f.points = points.size();
  try {
    f.mu = analysis::fit_mu_of_i(points);
  } catch (const bedload::Error& e) {
    f.mu_error = e.what();
  }
  try {
    f.phi = analysis::fit_phi_of_i(points);
  } catch (const bedload::Error& e) {
    f.phi_error = e.what();
  }
  return f;
}

inline nlohmann::json fit_json(const std::optional<analysis::FitResult>& r,
                               const std::string& error) {
  nlohmann::json j;
  if (!r) {
    j["error"] = error;
    return j;
  }
  for (std::size_t i = 0; i < r->names.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    j["parameters"][r->names[i]] = {{"value", r->value[k]},
                                    {"standard_error", r->standard_error[k]},
                                    {"relative_error", r->relative_error(k)},
                                    {"paper", paper_value(r->names[i])}};
  }
  j["points"] = r->points;
  j["weighted"] = r->weighted;
  j["reduced_chi_square"] = r->reduced_chi_square();
  j["residual_correlation"] = r->residual_correlation;
  j["iterations"] = r->iterations;
  std::vector<std::vector<double>> cov;
  for (Eigen::Index a = 0; a < r->covariance.rows(); ++a) {
    cov.emplace_back();
    for (Eigen::Index b = 0; b < r->covariance.cols(); ++b)
      cov.back().push_back(r->covariance(a, b));
  }
  j["covariance"] = cov;
  return j;
}

inline nlohmann::json fits_json(const Fits& f) {
  return {{"dense_points", f.points},
          {"mu_of_I", fit_json(f.mu, f.mu_error)},
          {"phi_of_I", fit_json(f.phi, f.phi_error)}};
}

/// fit.csv rows: run,law,parameter,value,standard_error,relative_error,paper,points,
/// reduced_chi_square.
inline std::string fit_csv_header() {
  return "run,law,parameter,value,standard_error,relative_error,paper,points,reduced_chi_square\n";
}

inline std::string fit_csv_rows(const std::string& run, const Fits& f) {
  std::string out;
  auto rows = [&](const char* law, const std::optional<analysis::FitResult>& r) {
    if (!r) return;
    for (std::size_t i = 0; i < r->names.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      char line[512];
      std::snprintf(line, sizeof line, "%s,%s,%s,%.6g,%.3g,%.3g,%g,%zu,%.4g\n", run.c_str(), law,
                    r->names[i].c_str(), r->value[k], r->standard_error[k], r->relative_error(k),
                    paper_value(r->names[i]), r->points, r->reduced_chi_square());
      out += line;
    }
  };
  rows("mu(I)", f.mu);
  rows("phi(I)", f.phi);
  return out;
}

/// The balance and split summary of one analysed run.
inline nlohmann::json balance_json(const analysis::RheologyProfiles& r,
                                   const analysis::RheologySettings& s) {
  return {{"bed_shear_stress", r.bed_shear_stress},
          {"shields_from_mean_profile", r.shields},
          {"momentum_balance_max_residual", r.max_residual},
          {"momentum_balance_max_residual_over_bed_shear_stress", r.max_relative_residual},
          {"shear_rate_peak_height", r.peak_height},
          {"shear_rate_peak_height_over_d", r.peak_height / s.diameter},
          {"shear_rate_half_width", s.derivative_half_width},
          {"min_significance", s.min_significance},
          {"min_solid_fraction", s.min_solid_fraction}};
}

}  // namespace bedload_report
