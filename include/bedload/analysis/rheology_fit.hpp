#pragma once
/// \file
/// \brief Nonlinear least-squares fits of the dense-flow laws μ(I) (paper Eq. 8) and φ(I)
/// (Eq. 9), with parameter uncertainties, by Eigen's Levenberg–Marquardt module.
///
/// A fit minimises Σ ((model(I_i) − y_i)/σ_i)² with σ_i the standard error of each point (all
/// 1 when any is unknown). The covariance of the parameters is (JᵀJ)⁻¹ s² τ:
/// - J is the Jacobian of the weighted residuals at the optimum;
/// - s² = χ²/(n − p), the reduced chi-square, so that the errors follow the actual scatter of
///   the points about the law (as SciPy's curve_fit does by default);
/// - τ ≥ 1 is the integrated autocorrelation of the residuals in the order the points are
///   given (1 + 2 Σ ρ_k over the initial positive run of the lag-k correlations ρ_k). Slabs of
///   d/30 are far thinner than a grain, so neighbouring points of a depth profile share most of
///   their grains and their errors; n/τ is the number of independent points they are worth.
///   dense_points() lists the points in height order for this reason.

#include <Eigen/Dense>
#include <algorithm>
#include <bedload/analysis/rheology.hpp>
#include <bedload/core/error.hpp>
#include <cmath>
#include <span>
#include <string>
#include <unsupported/Eigen/LevenbergMarquardt>
#include <vector>

namespace bedload::analysis {

/// \brief One slab of the dense flow: its inertial number, friction coefficient and solid
/// fraction, with standard errors (0: unknown).
struct RheologyPoint {
  double inertial_number = 0.0;  ///< \brief I.
  double friction = 0.0;         ///< \brief μ = τ^p_xz / P^p.
  double friction_se = 0.0;      ///< \brief Standard error of μ.
  double phi = 0.0;              ///< \brief Solid fraction φ.
  double phi_se = 0.0;           ///< \brief Standard error of φ.
};

/// \brief The points of the grain-dominated part of \p r with I ≥ \p min_inertial_number
/// (> 0). Below about 1e-3 the bed creeps and its μ, set by the load rather than by a local
/// rheology, is not a μ(I) point; the default keeps those out of the fits.
[[nodiscard]] inline std::vector<RheologyPoint> dense_points(const MeanProfiles& p,
                                                             const RheologyProfiles& r,
                                                             double min_inertial_number = 1e-3) {
  require_positive("min_inertial_number", min_inertial_number);
  std::vector<RheologyPoint> out;
  for (std::size_t k = 0; k < r.part.size(); ++k) {
    if (r.part[k] != FlowPart::grain || r.inertial_number[k] < min_inertial_number) continue;
    out.push_back({r.inertial_number[k], r.friction[k], r.friction_se[k], p.phi[k],
                   p.phi_se.empty() ? 0.0 : p.phi_se[k]});
  }
  return out;
}

/// \brief The outcome of one fit.
struct FitResult {
  std::vector<std::string> names;  ///< \brief Parameter names, in the order of value.
  Eigen::VectorXd value;           ///< \brief Best-fit parameters.
  Eigen::VectorXd standard_error;  ///< \brief √diag(covariance).
  Eigen::MatrixXd covariance;      ///< \brief (JᵀJ)⁻¹ χ²/(n − p) τ.
  double chi_square = 0.0;         ///< \brief Σ of the squared weighted residuals.
  /// \brief τ: integrated autocorrelation of the residuals in point order (≥ 1).
  double residual_correlation = 1.0;
  std::size_t points = 0;  ///< \brief Number of points fitted.
  bool weighted = false;   ///< \brief Whether the points' standard errors were used.
  int iterations = 0;      ///< \brief Levenberg–Marquardt iterations.
  int status = 0;          ///< \brief Eigen::LevenbergMarquardtSpace::Status.
  /// \brief χ² per degree of freedom.
  [[nodiscard]] double reduced_chi_square() const noexcept {
    return points > static_cast<std::size_t>(value.size())
               ? chi_square / static_cast<double>(points - static_cast<std::size_t>(value.size()))
               : 0.0;
  }
  /// \brief standard_error / |value| of parameter \p i.
  [[nodiscard]] double relative_error(Eigen::Index i) const {
    return standard_error[i] / std::abs(value[i]);
  }
  /// \brief The value of the parameter called \p name; throws if there is none.
  [[nodiscard]] double operator[](const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) return value[static_cast<Eigen::Index>(i)];
    }
    throw Error("FitResult: no parameter '" + name + "'");
  }
};

/// \brief Eq. 8: μ(I) = μ₁ + (μ₂ − μ₁) / (I₀/I + 1).
[[nodiscard]] inline double mu_of_i(double i, double mu1, double mu2, double i0) noexcept {
  return mu1 + (mu2 - mu1) * i / (i0 + i);
}

/// \brief Eq. 9: φ(I) = φ_max / (1 + a I).
[[nodiscard]] inline double phi_of_i(double i, double phi_max, double a) noexcept {
  return phi_max / (1.0 + a * i);
}

namespace detail {

/// \brief Weighted residuals of one law over a set of (x, y, σ) and their Jacobian.
template <class Law>
struct LawFunctor : Eigen::DenseFunctor<double> {
  const std::vector<double>& x;
  const std::vector<double>& y;
  const std::vector<double>& w;  // 1/σ
  Law law;
  LawFunctor(const std::vector<double>& x_, const std::vector<double>& y_,
             const std::vector<double>& w_, Law l)
      : Eigen::DenseFunctor<double>(Law::parameters, static_cast<int>(x_.size())),
        x(x_),
        y(y_),
        w(w_),
        law(l) {}
  int operator()(const InputType& p, ValueType& f) const {
    for (std::size_t i = 0; i < x.size(); ++i)
      f[static_cast<Eigen::Index>(i)] = (law.value(x[i], p) - y[i]) * w[i];
    return 0;
  }
  int df(const InputType& p, JacobianType& j) const {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const auto row = static_cast<Eigen::Index>(i);
      law.gradient(x[i], p, j, row);
      j.row(row) *= w[i];
    }
    return 0;
  }
};

struct MuLaw {
  static constexpr int parameters = 3;
  double value(double i, const Eigen::VectorXd& p) const { return mu_of_i(i, p[0], p[1], p[2]); }
  void gradient(double i, const Eigen::VectorXd& p, Eigen::MatrixXd& j, Eigen::Index row) const {
    const double s = 1.0 / (p[2] + i);
    j(row, 0) = p[2] * s;
    j(row, 1) = i * s;
    j(row, 2) = -(p[1] - p[0]) * i * s * s;
  }
};

struct PhiLaw {
  static constexpr int parameters = 2;
  double value(double i, const Eigen::VectorXd& p) const { return phi_of_i(i, p[0], p[1]); }
  void gradient(double i, const Eigen::VectorXd& p, Eigen::MatrixXd& j, Eigen::Index row) const {
    const double s = 1.0 / (1.0 + p[1] * i);
    j(row, 0) = s;
    j(row, 1) = -p[0] * i * s * s;
  }
};

template <class Law>
FitResult fit_law(const char* what, const std::vector<double>& x, const std::vector<double>& y,
                  const std::vector<double>& sigma, Eigen::VectorXd start,
                  std::vector<std::string> names) {
  const std::size_t n = x.size();
  if (n <= static_cast<std::size_t>(Law::parameters)) {
    throw_parameter_error(std::string(what) + ".points", static_cast<double>(n),
                          "> " + std::to_string(Law::parameters) + " points to fit " +
                              std::to_string(Law::parameters) + " parameters");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      throw_parameter_error(std::string(what) + ".point[" + std::to_string(i) + "]",
                            std::isfinite(x[i]) ? y[i] : x[i], "a finite number");
    }
  }
  const bool weighted =
      std::all_of(sigma.begin(), sigma.end(), [](double s) { return std::isfinite(s) && s > 0.0; });
  std::vector<double> w(n, 1.0);
  if (weighted) {
    for (std::size_t i = 0; i < n; ++i)
      w[i] = 1.0 / sigma[i];
  }
  LawFunctor<Law> functor(x, y, w, Law{});
  Eigen::LevenbergMarquardt<LawFunctor<Law>> lm(functor);
  lm.setMaxfev(2000);
  lm.setXtol(1e-12);
  lm.setFtol(1e-12);
  const auto status = lm.minimize(start);
  FitResult r;
  r.names = std::move(names);
  r.value = start;
  r.points = n;
  r.weighted = weighted;
  r.iterations = static_cast<int>(lm.iterations());
  r.status = static_cast<int>(status);
  if (status == Eigen::LevenbergMarquardtSpace::ImproperInputParameters || !start.allFinite()) {
    throw StateError(std::string(what) + ": the Levenberg-Marquardt fit failed (status " +
                     std::to_string(r.status) + ")");
  }
  Eigen::VectorXd f(static_cast<Eigen::Index>(n));
  Eigen::MatrixXd j(static_cast<Eigen::Index>(n), Law::parameters);
  functor(start, f);
  functor.df(start, j);
  r.chi_square = f.squaredNorm();
  const Eigen::MatrixXd normal = j.transpose() * j;
  const Eigen::MatrixXd inverse =
      normal.completeOrthogonalDecomposition().pseudoInverse();  // safe if nearly singular
  // τ from the residuals' autocorrelation, summed while it stays positive (at most n/2 lags).
  const double f2 = f.squaredNorm();
  double tau = 1.0;
  if (f2 > 0.0) {
    const auto m = static_cast<Eigen::Index>(n);
    for (Eigen::Index lag = 1; lag < m / 2; ++lag) {
      const double rho = f.head(m - lag).dot(f.tail(m - lag)) / f2;
      if (!(rho > 0.0)) break;
      tau += 2.0 * rho;
    }
  }
  r.residual_correlation = tau;
  r.covariance = inverse * (r.reduced_chi_square() * tau);
  r.standard_error = r.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  return r;
}

}  // namespace detail

/// \brief Fit Eq. 8 (μ₁, μ₂, I₀) to \p points. The start is taken from the data: μ₁ the mean μ
/// of the lowest tenth in I, μ₂ 1.5 × the largest μ, I₀ the median I.
[[nodiscard]] inline FitResult fit_mu_of_i(std::span<const RheologyPoint> points) {
  std::vector<double> x, y, s;
  for (const auto& p : points)
    x.push_back(p.inertial_number), y.push_back(p.friction), s.push_back(p.friction_se);
  Eigen::VectorXd start(3);
  if (!points.empty()) {
    std::vector<std::size_t> order(points.size());
    for (std::size_t i = 0; i < order.size(); ++i)
      order[i] = i;
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return x[a] < x[b]; });
    const std::size_t low = std::max<std::size_t>(1, order.size() / 10);
    double mu_low = 0.0;
    for (std::size_t i = 0; i < low; ++i)
      mu_low += y[order[i]];
    start << mu_low / static_cast<double>(low), 1.5 * *std::max_element(y.begin(), y.end()),
        x[order[order.size() / 2]];
  }
  return detail::fit_law<detail::MuLaw>("mu(I) fit", x, y, s, start, {"mu1", "mu2", "I0"});
}

/// \brief Fit Eq. 9 (φ_max, a) to \p points, starting from the largest φ and a = 0.5.
[[nodiscard]] inline FitResult fit_phi_of_i(std::span<const RheologyPoint> points) {
  std::vector<double> x, y, s;
  for (const auto& p : points)
    x.push_back(p.inertial_number), y.push_back(p.phi), s.push_back(p.phi_se);
  Eigen::VectorXd start(2);
  start << (y.empty() ? 0.6 : *std::max_element(y.begin(), y.end())), 0.5;
  return detail::fit_law<detail::PhiLaw>("phi(I) fit", x, y, s, start, {"phi_max", "a"});
}

}  // namespace bedload::analysis
