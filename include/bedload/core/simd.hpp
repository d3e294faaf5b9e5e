#pragma once
/// \file
/// \brief A pack of doubles as wide as the target's vector registers, for the kernels that
/// evaluate several contacts per instruction (contact::ContactGeometryBatch).
///
/// With GCC or Clang on x86-64 a Pack is a GNU vector of 8 doubles (AVX-512F), 4 (AVX) or
/// 2 (SSE2, the baseline of every x86-64 build); elsewhere, or with another compiler, it is a
/// plain double. Kernels are written once as templates on the value type and run either on
/// doubles (one pair) or on Packs (width() pairs): +, −, ×, ÷ and the comparisons act lane by
/// lane, select() replaces the branches, and sqrt() is the packed square root. Every operation
/// is correctly rounded in both forms, so a kernel gives the same bits per lane as it does on
/// one double, provided the compiler does not fuse multiplies and adds (-ffp-contract=off).
///
/// Why not leave it to the auto-vectoriser: std::sqrt may set errno, which keeps GCC from
/// vectorising a loop that calls it unless the user compiles with -fno-math-errno.

#include <cmath>
#include <cstddef>
#include <cstring>

/// \def BEDLOAD_SIMD_WIDTH
/// \brief Doubles per simd::Pack on this target (8, 4, 2 or 1), set by the compiler's target
/// flags (-march=...).
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && defined(__SSE2__)
#include <immintrin.h>
#if defined(__AVX512F__)
#define BEDLOAD_SIMD_WIDTH 8
#elif defined(__AVX__)
#define BEDLOAD_SIMD_WIDTH 4
#else
#define BEDLOAD_SIMD_WIDTH 2
#endif
#else
#define BEDLOAD_SIMD_WIDTH 1
#endif

namespace bedload::simd {

/// \brief Doubles per Pack on this target: 8, 4, 2 or 1.
inline constexpr std::size_t width = BEDLOAD_SIMD_WIDTH;

#if BEDLOAD_SIMD_WIDTH > 1
/// \brief width doubles, one per lane.
using Pack = double __attribute__((vector_size(BEDLOAD_SIMD_WIDTH * sizeof(double))));

/// \brief The packed square root, lane by lane (no errno, a NaN for a negative lane).
[[gnu::always_inline]] inline Pack sqrt(Pack x) noexcept {
#if BEDLOAD_SIMD_WIDTH == 8
  // The all-lanes mask form: _mm512_sqrt_pd starts from an undefined register, which GCC 12
  // reports as maybe-uninitialised.
  return _mm512_mask_sqrt_pd(x, static_cast<__mmask8>(0xFF), x);
#elif BEDLOAD_SIMD_WIDTH == 4
  return _mm256_sqrt_pd(x);
#else
  return _mm_sqrt_pd(x);
#endif
}

/// \brief Each lane of \p yes where \p mask is set (all bits, as comparisons give), else of
/// \p no.
template <class Mask>
[[gnu::always_inline]] inline Pack select(Mask mask, Pack yes, Pack no) noexcept {
  return mask ? yes : no;
}
/// \brief select() with a constant for the unset lanes.
template <class Mask>
[[gnu::always_inline]] inline Pack select(Mask mask, Pack yes, double no) noexcept {
  return mask ? yes : Pack{} + no;
}

/// \brief Whether any lane of \p mask (a comparison's result) is set: lets a kernel skip work
/// (a square root, a division) that no lane of the pack needs.
template <class Mask>
[[gnu::always_inline]] inline bool any(Mask mask) noexcept {
#if BEDLOAD_SIMD_WIDTH == 8
  return _mm512_test_epi64_mask(reinterpret_cast<__m512i>(mask), reinterpret_cast<__m512i>(mask)) !=
         0;
#elif BEDLOAD_SIMD_WIDTH == 4
  return _mm256_movemask_pd(reinterpret_cast<__m256d>(mask)) != 0;
#else
  return _mm_movemask_pd(reinterpret_cast<__m128d>(mask)) != 0;
#endif
}

#else
/// \brief One double: no vector unit, or a compiler without GNU vectors.
using Pack = double;
#endif

/// \brief A T, one double or a Pack of width doubles, read from \p p: the kernels' templates
/// load their operands the same way in both forms.
template <class T>
inline T load(const double* p) noexcept {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
/// \brief Write \p v (one double or a Pack) to \p p.
template <class T>
inline void store(double* p, T v) noexcept {
  std::memcpy(p, &v, sizeof v);
}

/// \brief Lanes set in both masks.
template <class Mask>
[[gnu::always_inline]] inline Mask both(Mask a, Mask b) noexcept {
  return a & b;
}
/// \brief The condition itself (the scalar form of any()).
inline bool any(bool condition) noexcept {
  return condition;
}
/// \brief Both conditions (the scalar form of both()).
inline bool both(bool a, bool b) noexcept {
  return a && b;
}

/// \brief The square root of one double (the scalar form of the kernels).
inline double sqrt(double x) noexcept {
  return std::sqrt(x);
}
/// \brief \p yes if \p condition, else \p no (the scalar form of the kernels).
inline double select(bool condition, double yes, double no) noexcept {
  return condition ? yes : no;
}

}  // namespace bedload::simd
