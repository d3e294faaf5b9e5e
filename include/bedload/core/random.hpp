#pragma once
/// \file
/// \brief Seeded random numbers that are identical on every platform and compiler.

#include <cmath>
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

/// \brief Random numbers that are a pure function of a key: the seed and two counters (a draw
/// number and a grain's id, say). What a grain draws then depends neither on the order the grains
/// are visited in nor on the number of threads. The stream is SplitMix64 (Steele, Lea & Flood
/// 2014) started from the key's hash; normal deviates come from the Box–Muller transform, so
/// they go through the platform's log, sin and cos (the same bits on one platform).
class KeyedRandom {
 public:
  /// \brief The stream of key (\p seed, \p a, \p b).
  KeyedRandom(std::uint64_t seed, std::uint64_t a, std::uint64_t b) noexcept
      : m_state(mix(seed ^ mix(a + mix(b ^ 0xD1B54A32D192ED03ULL)))) {}

  /// \brief The next 64 random bits.
  std::uint64_t bits() noexcept {
    m_state += 0x9E3779B97F4A7C15ULL;
    return mix(m_state);
  }
  /// \brief Uniform in (0, 1], 53 random bits (never 0, so that log() is finite).
  double uniform_open() noexcept { return static_cast<double>((bits() >> 11) + 1) * 0x1.0p-53; }
  /// \brief Two independent standard normal deviates.
  void normal_pair(double& n1, double& n2) noexcept {
    const double r = std::sqrt(-2.0 * std::log(uniform_open()));
    const double angle = 6.283185307179586 * uniform_open();
    n1 = r * std::cos(angle);
    n2 = r * std::sin(angle);
  }

  /// \brief SplitMix64's finaliser: a bijection of 64-bit words that mixes every bit.
  static constexpr std::uint64_t mix(std::uint64_t z) noexcept {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t m_state;
};

}  // namespace bedload
