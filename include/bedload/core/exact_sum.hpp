#pragma once
/// \file
/// \brief ExactSums: sums of doubles kept exactly, as integers, so that their value does not
/// depend on the order of the terms, nor on how they are split among threads or MPI ranks.
///
/// A decomposed run sums each slab's grains on the rank that owns them; with double sums the
/// partial sums, and so the last bits, would depend on the cut. Held as integers, the sum of the
/// parts is the sum of the whole whatever the parts, and the integers add exactly in any order
/// (an MPI_SUM of 64-bit integers included).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace bedload {

/// \brief An array of exact sums of doubles (fixed point over the whole double range, in 32-bit
/// digits held by 64-bit integers).
///
/// add(k, x) adds x exactly to sum k; value(k) is the sum rounded to a double (within one unit in
/// the last place), a function of the exact sum alone. A NaN or infinite term makes its sum NaN.
///
/// The digits may cover a window of the double range instead of all of it (fewer digits, less to
/// clear and exchange): the bits of a term below the window's lowest power are dropped (the term
/// truncated toward zero, the same way whatever the order, so the sums still do not depend on
/// it), and a sum that outgrows the window's top is NaN.
/// The digits of a sum are normalised (each in [0, 2³²), the top one signed) every 2³⁰ additions
/// and before it is read, so they never overflow, and merge() or an integer MPI_SUM of
/// normalised digits (digits()) adds whole sums.
class ExactSums {
 public:
  /// \brief 32-bit digits per sum over the whole range: from 2⁻¹⁰⁷⁴ (the smallest subnormal)
  /// past 2¹⁰²⁴, with room for carries.
  static constexpr std::size_t full_digits = 70;

  /// \brief \p count sums, all zero, of \p digits 32-bit digits from 2^\p lowest_power (≥ −1074;
  /// the default: the whole double range).
  explicit ExactSums(std::size_t count = 0, int lowest_power = -1074,
                     std::size_t digits = full_digits)
      : m_lowest(lowest_power + 1074), m_digits_per_sum(std::max<std::size_t>(digits, 4)) {
    reset(count);
  }

  /// \brief \p count sums, all zero (the memory kept where it suffices).
  void reset(std::size_t count) {
    m_digits.assign(count * stride(), 0);
    m_count = count;
    m_adds = 0;
  }

  /// \brief Number of sums.
  [[nodiscard]] std::size_t size() const noexcept { return m_count; }

  /// \brief Add \p x to sum \p k.
  void add(std::size_t k, double x) noexcept {
    if (x == 0.0) return;
    std::uint64_t bits = 0;
    std::memcpy(&bits, &x, sizeof bits);
    const auto exponent = static_cast<int>((bits >> 52) & 0x7ff);
    std::int64_t* d = m_digits.data() + k * stride();
    if (exponent == 0x7ff) {  // NaN or infinity: the sum is not a number
      d[m_digits_per_sum] = 1;
      return;
    }
    std::uint64_t mantissa = bits & ((std::uint64_t{1} << 52) - 1);
    int shift = 0;  // of the mantissa's lowest bit above 2⁻¹⁰⁷⁴
    if (exponent == 0) {
      shift = 0;  // subnormal
    } else {
      mantissa |= std::uint64_t{1} << 52;
      shift = exponent - 1;
    }
    shift -= m_lowest;  // from the window's lowest bit
    if (shift < 0) {    // bits below the window: dropped
      if (shift <= -53) return;
      mantissa >>= -shift;
      shift = 0;
    }
    const auto place = static_cast<std::size_t>(shift / 32);
    if (place + 3 >= m_digits_per_sum) {  // past the window's top (one digit kept for carries)
      d[m_digits_per_sum] = 1;
      return;
    }
    const unsigned offset = static_cast<unsigned>(shift % 32);
    // The mantissa shifted by offset spans up to 85 bits: three digits.
    const std::uint64_t shifted = mantissa << offset;  // its low 64 bits
    const auto low = static_cast<std::int64_t>(shifted & 0xffffffffu);
    const auto mid = static_cast<std::int64_t>(shifted >> 32);
    const auto high = static_cast<std::int64_t>(offset == 0 ? 0 : mantissa >> (64 - offset));
    if ((bits >> 63) != 0) {
      d[place] -= low;
      d[place + 1] -= mid;
      d[place + 2] -= high;
    } else {
      d[place] += low;
      d[place + 1] += mid;
      d[place + 2] += high;
    }
    if (++m_adds >= (std::uint64_t{1} << 30)) normalise();
  }

  /// \brief Add every sum of \p other (of the same size) to this one's.
  void merge(const ExactSums& other) noexcept {
    normalise();
    ExactSums copy = other;
    copy.normalise();
    for (std::size_t i = 0; i < m_digits.size(); ++i)
      m_digits[i] += copy.m_digits[i];
    normalise();
  }

  /// \brief The normalised digits, digits (+ 1 flag) per sum: for an exchange that adds
  /// them as integers (then set_digits() and value()).
  [[nodiscard]] std::vector<std::int64_t>& digits() noexcept {
    normalise();
    return m_digits;
  }
  /// \brief Take \p digits (as digits() gave them, summed over ranks, say) as the sums.
  void set_digits(std::vector<std::int64_t> digits) {
    m_digits = std::move(digits);
    m_count = m_digits.size() / stride();
    m_adds = 0;
    normalise();
  }

  /// \brief Sum \p k rounded to a double.
  [[nodiscard]] double value(std::size_t k) {
    if (m_adds > 0) normalise();
    const std::int64_t* d = m_digits.data() + k * stride();
    if (d[m_digits_per_sum] != 0) return std::nan("");
    // Sign and magnitude: the digits of a negative sum negated, then carried again.
    std::int64_t m[full_digits];
    const bool negative = d[m_digits_per_sum - 1] < 0;
    for (std::size_t i = 0; i < m_digits_per_sum; ++i)
      m[i] = negative ? -d[i] : d[i];
    carry(m, m_digits_per_sum);
    std::size_t top = m_digits_per_sum;
    while (top > 0 && m[top - 1] == 0)
      --top;
    if (top == 0) return 0.0;
    // The three leading digits (96 bits) in extended precision, then rounded once more.
    long double v = 0.0L;
    for (std::size_t i = top; i-- > (top >= 3 ? top - 3 : 0);)
      v += std::ldexp(static_cast<long double>(m[i]), static_cast<int>(32 * i) + m_lowest - 1074);
    const auto result = static_cast<double>(v);
    return negative ? -result : result;
  }

  /// \brief Carry every sum's digits (done by value(), digits() and merge() when needed).
  void normalise() noexcept {
    for (std::size_t k = 0; k < m_count; ++k)
      carry(m_digits.data() + k * stride(), m_digits_per_sum);
    m_adds = 0;
  }

 private:
  // Digits and the NaN flag of one sum.
  [[nodiscard]] std::size_t stride() const noexcept { return m_digits_per_sum + 1; }

  // Each of the \p n digits but the top one into [0, 2³²), its excess carried up (arithmetic
  // shifts: floor).
  static void carry(std::int64_t* d, std::size_t n) noexcept {
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::int64_t up = d[i] >> 32;
      d[i] -= up * (std::int64_t{1} << 32);
      d[i + 1] += up;
    }
  }

  int m_lowest = 0;  // the window's lowest bit, counted from 2⁻¹⁰⁷⁴
  std::size_t m_digits_per_sum = full_digits;
  std::vector<std::int64_t> m_digits;
  std::size_t m_count = 0;
  std::uint64_t m_adds = 0;
};

}  // namespace bedload
