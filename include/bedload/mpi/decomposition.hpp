#pragma once
/// \file
/// \brief The cut of the periodic bed into one slab per rank along x: even, or balanced by a
/// measured cost per column of the bed.
///
/// Plain arithmetic, no MPI: every rank computes the same cut from the same inputs.

#include <algorithm>
#include <bedload/core/error.hpp>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace bedload::mpi {

/// \brief Slabs [cuts[r], cuts[r + 1]) of a periodic length (l_x, or l_y for a cut in y), one per
/// rank along it, each at least `min_width` wide so that a grain's partners lie in its own slab
/// or a neighbouring one.
class Decomposition {
 public:
  /// \brief \p ranks equal slabs of \p length_x. Throws ParameterError naming \p parameter
  /// (`ranks`, or `ranks_y` for the cut in y) when the bed holds fewer than \p ranks slabs of
  /// \p min_width (the interaction range the ghosts must cover) along \p axis.
  Decomposition(double length_x, int ranks, double min_width, const char* parameter = "ranks",
                const char* axis = "length_x")
      : m_length(length_x), m_min_width(min_width) {
    require_positive(axis, length_x);
    require_positive("min_width", min_width);
    require_ranks(length_x, ranks, min_width, parameter, axis);
    m_cuts.resize(static_cast<std::size_t>(ranks) + 1);
    for (int r = 0; r <= ranks; ++r)
      m_cuts[static_cast<std::size_t>(r)] = length_x * r / ranks;
    m_cuts.back() = length_x;
  }

  /// \brief The most ranks a bed of length \p length_x can be cut into with slabs of at least
  /// \p min_width.
  [[nodiscard]] static int max_ranks(double length_x, double min_width) noexcept {
    return static_cast<int>(std::max(1.0, std::floor(length_x / min_width)));
  }

  /// \brief Throw ParameterError naming \p parameter if \p ranks slabs of \p min_width do not
  /// fit in \p length_x (named \p axis).
  static void require_ranks(double length_x, int ranks, double min_width,
                            const char* parameter = "ranks", const char* axis = "length_x") {
    const int most = max_ranks(length_x, min_width);
    if (ranks < 1 || ranks > most) {
      throw ParameterError(
          parameter, std::to_string(ranks),
          "1 ... " + std::to_string(most) + ": each rank's slab of the bed must be at least " +
              bedload::detail::format_value(min_width) +
              " m wide (2 r_max + reach + 3 skin, the range its " + "ghost grains cover), and " +
              axis + " = " + bedload::detail::format_value(length_x) + " m");
    }
  }

  /// \brief Number of slabs.
  [[nodiscard]] int ranks() const noexcept { return static_cast<int>(m_cuts.size()) - 1; }
  /// \brief The cuts, cuts()[0] = 0 … cuts()[ranks()] = l_x.
  [[nodiscard]] const std::vector<double>& cuts() const noexcept { return m_cuts; }
  /// \brief Start of slab \p r, m.
  [[nodiscard]] double begin(int r) const noexcept { return m_cuts[static_cast<std::size_t>(r)]; }
  /// \brief End of slab \p r, m.
  [[nodiscard]] double end(int r) const noexcept { return m_cuts[static_cast<std::size_t>(r) + 1]; }
  /// \brief The smallest slab width allowed, m.
  [[nodiscard]] double min_width() const noexcept { return m_min_width; }
  /// \brief l_x, m.
  [[nodiscard]] double length_x() const noexcept { return m_length; }

  /// \brief The rank whose slab holds \p x (wrapped into [0, l_x) first).
  [[nodiscard]] int owner(double x) const noexcept {
    double w = x - m_length * std::floor(x / m_length);
    if (!(w < m_length)) w = 0.0;  // -tiny wraps to l_x
    const auto at = std::upper_bound(m_cuts.begin() + 1, m_cuts.end() - 1, w);
    return static_cast<int>(at - (m_cuts.begin() + 1));
  }

  /// \brief Move the cuts so that each slab holds an equal share of \p column_cost, the cost of
  /// each of column_cost.size() equal columns of the bed (grains × the measured seconds per
  /// grain of the rank that holds them, say), keeping every slab at least min_width() wide. The
  /// physics does not depend on the cut, so neither do the results.
  void balance(const std::vector<double>& column_cost) {
    const int ranks = this->ranks();
    const std::size_t columns = column_cost.size();
    if (ranks == 1 || columns == 0) return;
    double total = 0.0;
    for (double c : column_cost)
      total += std::max(c, 0.0);
    if (!(total > 0.0)) return;
    const double width = m_length / static_cast<double>(columns);
    std::vector<double> cuts(m_cuts.size());
    cuts.front() = 0.0;
    cuts.back() = m_length;
    double running = 0.0;
    std::size_t column = 0;
    for (int r = 1; r < ranks; ++r) {
      const double target = total * r / ranks;
      while (column < columns && running + std::max(column_cost[column], 0.0) <= target) {
        running += std::max(column_cost[column], 0.0);
        ++column;
      }
      double cut = static_cast<double>(column) * width;
      if (column < columns && column_cost[column] > 0.0)  // inside the column, by its share
        cut += width * (target - running) / column_cost[column];
      cuts[static_cast<std::size_t>(r)] = cut;
    }
    // Widen the narrow slabs: forward from the left, then back from the right.
    for (int r = 1; r < ranks; ++r) {
      auto k = static_cast<std::size_t>(r);
      cuts[k] = std::max(cuts[k], cuts[k - 1] + m_min_width);
    }
    for (int r = ranks - 1; r >= 1; --r) {
      auto k = static_cast<std::size_t>(r);
      cuts[k] = std::min(cuts[k], cuts[k + 1] - m_min_width);
    }
    m_cuts = cuts;
  }

 private:
  double m_length;
  double m_min_width;
  std::vector<double> m_cuts;
};

}  // namespace bedload::mpi
