// The named comparisons of simd.hpp (greater, greater_equal, less, equal) at every pack width
// this CPU runs, against the comparison operators on one double: the same lanes set, with all
// bits set (what select() needs), for ordinary values, signed zeros, infinities and NaN.
#include <bedload/core/simd.hpp>

#include <cstddef>
#include <limits>
#include <vector>

#include "support/catch.hpp"

namespace {

using namespace bedload;

constexpr int kinds = 5;  // greater (pack, pack), greater (pack, double), ≥, <, =

// Every (a, b) pair of a set of awkward values.
struct Pairs {
  std::vector<double> a, b;
  Pairs() {
    const double values[] = {-1.0,
                             -0.0,
                             0.0,
                             std::numeric_limits<double>::denorm_min(),
                             1e-4,
                             1.0,
                             2.0,
                             std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN()};
    for (double x : values) {
      for (double y : values) {
        a.push_back(x);
        b.push_back(y);
      }
    }
  }
};

// A lane of a comparison's result as 0 or 1, and whether it had all bits or none set.
inline bool lane(bool m, std::size_t, bool& whole) {
  whole = true;
  return m;
}
template <class Mask>
bool lane(const Mask& m, std::size_t i, bool& whole) {
  whole = m[i] == 0 || m[i] == -1;
  return m[i] != 0;
}

BEDLOAD_SIMD_KERNELS_BEGIN

// The kernel, written as the contact kernels are: a default-target template inlined into a
// function that carries the pack's target. Writes kinds results per pair, and −1 for a lane
// whose mask had neither all bits nor none set.
template <class T>
[[gnu::always_inline]] inline void compare(const Pairs& p, std::vector<int>& out) {
  constexpr std::size_t w = simd::width_of<T>;
  const std::size_t n = p.a.size() - p.a.size() % w;
  out.assign(kinds * p.a.size(), 0);
  for (std::size_t k = 0; k < n; k += w) {
    const T a = simd::load<T>(p.a.data() + k);
    const T b = simd::load<T>(p.b.data() + k);
    for (std::size_t i = 0; i < w; ++i) {
      const double bi = p.b[k + i];
      // The pack-with-constant forms take one b per lane: compare lane i's a with it.
      const auto results = {simd::greater(a, b), simd::greater(a, bi), simd::greater_equal(a, bi),
                            simd::less(a, bi), simd::equal(a, bi)};
      int kind = 0;
      for (const auto& m : results) {
        bool whole = false;
        const bool set = lane(m, i, whole);
        out[kinds * (k + i) + static_cast<std::size_t>(kind)] = whole ? (set ? 1 : 0) : -1;
        ++kind;
      }
    }
  }
}

void compare_scalar(const Pairs& p, std::vector<int>& out) {
  out.assign(kinds * p.a.size(), 0);
  for (std::size_t k = 0; k < p.a.size(); ++k) {
    const double a = p.a[k];
    const double b = p.b[k];
    const bool results[] = {a > b, a > b, a >= b, a < b, a == b};
    for (int kind = 0; kind < kinds; ++kind)
      out[kinds * k + static_cast<std::size_t>(kind)] = results[kind] ? 1 : 0;
  }
}

#if BEDLOAD_SIMD_PACKS
void compare_2(const Pairs& p, std::vector<int>& out) {
  compare<simd::Pack2>(p, out);
}
// The wider kernels exist where the library runs them: with run-time dispatch (GCC), or up to
// the compile-time width (Clang needs the target on the whole call chain).
#if BEDLOAD_SIMD_DISPATCH || BEDLOAD_SIMD_WIDTH >= 4
#define BEDLOAD_TEST_WIDTH_4 1
[[gnu::target("avx")]] void compare_4(const Pairs& p, std::vector<int>& out) {
  compare<simd::Pack4>(p, out);
}
#endif
#if BEDLOAD_SIMD_DISPATCH || BEDLOAD_SIMD_WIDTH >= 8
#define BEDLOAD_TEST_WIDTH_8 1
[[gnu::target("avx512f")]] void compare_8(const Pairs& p, std::vector<int>& out) {
  compare<simd::Pack8>(p, out);
}
#endif
#endif

BEDLOAD_SIMD_KERNELS_END

}  // namespace

TEST_CASE("the named comparisons set the lanes the scalar comparisons would, at every width") {
  const Pairs p;
  std::vector<int> expected;
  compare_scalar(p, expected);
  std::vector<int> got;
  compare<double>(p, got);
  CHECK(got == expected);
#if BEDLOAD_SIMD_PACKS
  INFO("this CPU runs " << simd::supported_width() << " lanes");
  std::vector<std::size_t> widths = {2};
#ifdef BEDLOAD_TEST_WIDTH_4
  if (simd::supported_width() >= 4) widths.push_back(4);
#endif
#ifdef BEDLOAD_TEST_WIDTH_8
  if (simd::supported_width() >= 8) widths.push_back(8);
#endif
  for (std::size_t w : widths) {
    INFO("width " << w);
    if (w == 2) compare_2(p, got);
#ifdef BEDLOAD_TEST_WIDTH_4
    if (w == 4) compare_4(p, got);
#endif
#ifdef BEDLOAD_TEST_WIDTH_8
    if (w == 8) compare_8(p, got);
#endif
    const std::size_t n = (p.a.size() - p.a.size() % w) * kinds;
    REQUIRE(n > 0);
    CHECK(std::vector<int>(got.begin(), got.begin() + static_cast<std::ptrdiff_t>(n)) ==
          std::vector<int>(expected.begin(), expected.begin() + static_cast<std::ptrdiff_t>(n)));
  }
#endif
}
