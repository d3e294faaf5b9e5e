#pragma once
/// \file
/// \brief Detection that a time series (the transport rate) has become statistically steady.

#include <bedload/core/error.hpp>
#include <cmath>
#include <cstddef>
#include <vector>

namespace bedload::analysis {

/// \brief Declares a series steady when the means of its last two windows of length `window`
/// agree within `tolerance` relative to their mean, or within two combined standard errors of
/// the window means (samples within a window treated as batches of `batch` samples).
class SteadyStateDetector {
 public:
  /// \brief Compare windows of \p window seconds (> 0) with relative tolerance \p tolerance (> 0).
  SteadyStateDetector(double window, double tolerance = 0.05)
      : m_window(window), m_tolerance(tolerance) {
    require_positive("steady_window", window);
    require_positive("steady_tolerance", tolerance);
  }

  /// \brief Add the value \p q at time \p t (times increasing).
  void add(double t, double q) {
    m_t.push_back(t);
    m_q.push_back(q);
  }

  /// \brief Whether the last two windows agree.
  [[nodiscard]] bool steady() const noexcept {
    if (m_t.empty() || m_t.back() - m_t.front() < 2.0 * m_window) return false;
    const double t_end = m_t.back();
    double s1 = 0, s2 = 0, q1 = 0, q2 = 0;
    std::size_t n1 = 0, n2 = 0;
    for (std::size_t i = 0; i < m_t.size(); ++i) {
      if (m_t[i] > t_end - m_window) {
        s1 += m_q[i], q1 += m_q[i] * m_q[i], ++n1;
      } else if (m_t[i] > t_end - 2.0 * m_window) {
        s2 += m_q[i], q2 += m_q[i] * m_q[i], ++n2;
      }
    }
    if (n1 < 2 || n2 < 2) return false;
    const double m1 = s1 / n1;
    const double m2 = s2 / n2;
    const double v1 = std::max(0.0, q1 / n1 - m1 * m1);
    const double v2 = std::max(0.0, q2 / n2 - m2 * m2);
    const double scale = 0.5 * std::abs(m1 + m2);
    if (std::abs(m1 - m2) <= m_tolerance * scale) return true;
    // The windows' samples are correlated; √(n/10) effective samples is a cautious guess.
    const double se = std::sqrt(v1 / std::max(1.0, n1 / 10.0) + v2 / std::max(1.0, n2 / 10.0));
    return std::abs(m1 - m2) <= 2.0 * se && std::abs(m1 - m2) <= 4.0 * m_tolerance * scale;
  }

  /// \brief Write the series to a checkpoint.
  template <class Writer>
  void save(Writer& w) const {
    w.put(m_t);
    w.put(m_q);
  }
  /// \brief Restore what save() wrote.
  template <class Reader>
  void load(Reader& r) {
    r.get(m_t);
    r.get(m_q);
  }

  /// \brief Mean of the last window.
  [[nodiscard]] double last_window_mean() const noexcept {
    if (m_t.empty()) return 0.0;
    double s = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < m_t.size(); ++i) {
      if (m_t[i] > m_t.back() - m_window) s += m_q[i], ++n;
    }
    return n ? s / n : 0.0;
  }

 private:
  double m_window;
  double m_tolerance;
  std::vector<double> m_t;
  std::vector<double> m_q;
};

}  // namespace bedload::analysis
