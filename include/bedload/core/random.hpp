#pragma once
/// \file
/// \brief Seeded random numbers that are identical on every platform and compiler.

#include <cstdint>
#include <random>

namespace bedload {

/// \brief A seeded generator. std::mt19937_64 is specified bit for bit by the standard, but
/// std::uniform_real_distribution is not (libstdc++ and libc++ differ), so the conversions to
/// real numbers are written here: the same seed gives the same bed everywhere.
class Random {
 public:
  /// \brief Start the sequence of \p seed.
  explicit Random(std::uint64_t seed) : m_engine(seed), m_seed(seed) {}

  /// \brief The seed this generator started from (record it in every output).
  [[nodiscard]] std::uint64_t seed() const noexcept { return m_seed; }

  /// \brief Uniform in [0, 1), 53 random bits.
  double uniform() noexcept { return static_cast<double>(m_engine() >> 11) * 0x1.0p-53; }

  /// \brief Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// \brief Uniform integer in [0, n), n > 0 (rejection sampling: exactly uniform).
  std::uint64_t below(std::uint64_t n) noexcept {
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % n;
    std::uint64_t value = m_engine();
    while (value >= limit)
      value = m_engine();
    return value % n;
  }

 private:
  std::mt19937_64 m_engine;
  std::uint64_t m_seed;
};

}  // namespace bedload
