#pragma once
/// \file
/// \brief Gaussian coarse-graining in z: the step kernel smoothed by a truncated Gaussian.

#include <algorithm>
#include <array>
#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/core/error.hpp>
#include <cmath>

namespace bedload::averaging {

/// \brief Gaussian coarse-graining in z; an AveragingKernel.
///
/// The weight of a grain in a slab is the step kernel's (exact sphere volume in the slab)
/// averaged over shifts s of the slab with a Gaussian density of standard deviation
/// w = width × d (d the grain's diameter), truncated at ±3w and renormalised:
/// W = Σ_q ω_q V_slab(z_lo + s_q, z_hi + s_q) / Σ_q ω_q, with 24-point Gauss–Legendre nodes s_q on
/// [−3w, 3w] and ω_q their weights times the Gaussian. For every node the slab volumes of a grain
/// telescope to its volume, so a grain's weights sum to its volume to round-off; as w → 0 the
/// kernel becomes the step kernel. Branch vectors are shared the same way.
struct Gaussian {
  /// \brief Standard deviation of the Gaussian, in grain diameters (> 0).
  double width = 0.5;

  /// \brief Throw ParameterError for a non-positive width.
  void validate() const { require_positive("kernel_width", width); }

  /// \brief Half-height of the region a grain of radius \p r can count in, m.
  [[nodiscard]] double reach(double r) const noexcept { return r + 3.0 * width * 2.0 * r; }

  /// \brief Volume of the grain (centre \p zc, radius \p r) counted in [z_lo, z_hi), m³.
  [[nodiscard]] double volume(double zc, double r, double z_lo, double z_hi) const noexcept {
    const double w = width * 2.0 * r;
    double sum = 0.0;
    for (int q = 0; q < nodes; ++q) {
      const double s = 3.0 * w * abscissa()[q];
      sum += weight(q) * sphere_slab_volume(zc, r, z_lo + s, z_hi + s);
    }
    return sum / total_weight();
  }

  /// \brief Fraction of the branch segment from \p za to \p zb (between grains of mean radius
  /// \p r) counted in [z_lo, z_hi).
  [[nodiscard]] double segment(double za, double zb, double z_lo, double z_hi,
                               double r) const noexcept {
    const double w = width * 2.0 * r;
    double sum = 0.0;
    for (int q = 0; q < nodes; ++q) {
      const double s = 3.0 * w * abscissa()[q];
      sum += weight(q) * Slab{}.segment(za, zb, z_lo + s, z_hi + s, r);
    }
    return sum / total_weight();
  }

  /// \brief Number of quadrature nodes.
  static constexpr int nodes = 24;

 private:
  // Gauss–Legendre nodes and weights on [−1, 1], computed once by Newton's method.
  struct Rule {
    std::array<double, nodes> x{};
    std::array<double, nodes> w{};
    Rule() {
      for (int i = 0; i < nodes; ++i) {
        double t = std::cos(3.141592653589793 * (i + 0.75) / (nodes + 0.5));
        double dp = 0.0;
        for (int it = 0; it < 100; ++it) {
          double p0 = 1.0;
          double p1 = t;
          for (int k = 2; k <= nodes; ++k) {
            const double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
            p0 = p1;
            p1 = p2;
          }
          dp = nodes * (t * p1 - p0) / (t * t - 1.0);
          const double step = p1 / dp;
          t -= step;
          if (std::abs(step) < 1e-16) break;
        }
        x[i] = t;
        w[i] = 2.0 / ((1.0 - t * t) * dp * dp);
      }
    }
  };
  static const Rule& rule() {
    static const Rule r;
    return r;
  }
  static const std::array<double, nodes>& abscissa() { return rule().x; }
  // Gauss–Legendre weight times the standard Gaussian at s = 3 x (in units of w).
  static double weight(int q) {
    const double x = 3.0 * rule().x[q];
    return rule().w[q] * std::exp(-0.5 * x * x);
  }
  static double total_weight() {
    static const double total = [] {
      double t = 0.0;
      for (int q = 0; q < nodes; ++q)
        t += weight(q);
      return t;
    }();
    return total;
  }
};

}  // namespace bedload::averaging
