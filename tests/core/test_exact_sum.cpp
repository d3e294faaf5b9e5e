// ExactSums: the exact sum of doubles in any order and any split, rounded once.
#include <algorithm>
#include <bedload/core/exact_sum.hpp>
#include <bedload/core/random.hpp>
#include <cmath>
#include <limits>
#include <support/catch.hpp>
#include <vector>

using bedload::ExactSums;

TEST_CASE("exact sums do not depend on the order or the split of their terms") {
  // Terms over 40 orders of magnitude and both signs: double sums in two orders differ in the
  // last bits (checked), the exact sums do not.
  bedload::Random rng(11);
  std::vector<double> terms;
  for (int i = 0; i < 20000; ++i) {
    const double magnitude = std::pow(10.0, rng.uniform(-20.0, 20.0));
    terms.push_back((rng.uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0) * magnitude);
  }
  std::vector<double> reversed(terms.rbegin(), terms.rend());
  double forward_double = 0.0, backward_double = 0.0;
  for (double t : terms)
    forward_double += t;
  for (double t : reversed)
    backward_double += t;
  CHECK(forward_double != backward_double);
  ExactSums forward(1), backward(1), first_half(1), second_half(1);
  for (double t : terms)
    forward.add(0, t);
  for (double t : reversed)
    backward.add(0, t);
  for (std::size_t i = 0; i < terms.size(); ++i)
    (i % 3 == 0 ? first_half : second_half).add(0, terms[i]);
  first_half.merge(second_half);
  REQUIRE(forward.value(0) == backward.value(0));
  REQUIRE(forward.value(0) == first_half.value(0));
  // The exact sum of the terms in long double (64-bit mantissa) agrees to its own accuracy:
  // the largest partial sums reach 1e20, so about 1e20 × 2⁻⁶⁴ × 2e4 terms = 1e5 off at most.
  long double wide = 0.0L;
  for (double t : terms)
    wide += t;
  REQUIRE(std::abs(static_cast<double>(wide) - forward.value(0)) < 2e5);
}

TEST_CASE("exact sums keep what double sums lose, down to subnormals") {
  ExactSums s(4);
  s.add(0, 1e16);
  s.add(0, 1.0);
  s.add(0, -1e16);
  REQUIRE(s.value(0) == 1.0);  // a double sum gives 0
  const double tiny = std::numeric_limits<double>::denorm_min();
  s.add(1, 1e300);
  s.add(1, tiny);
  s.add(1, -1e300);
  s.add(1, tiny);
  REQUIRE(s.value(1) == 2 * tiny);
  s.add(2, -0.5);
  s.add(2, 0x1p-60);
  s.add(2, -0.25);
  REQUIRE(s.value(2) == -0.75 + 0x1p-60);  // exact, and representable
  REQUIRE(s.value(3) == 0.0);
  s.add(3, std::numeric_limits<double>::quiet_NaN());
  REQUIRE(std::isnan(s.value(3)));
  REQUIRE(s.value(0) == 1.0);  // a NaN marks its own sum only
  s.add(0, std::numeric_limits<double>::max());
  s.add(0, std::numeric_limits<double>::max());
  s.add(0, -std::numeric_limits<double>::max());
  REQUIRE(s.value(0) == std::numeric_limits<double>::max());  // past the range on the way
  // The digits add as integers: the sum of two arrays' digits is the sum of the terms.
  ExactSums a(1), b(1);
  a.add(0, 0.75);
  b.add(0, -2.5);
  std::vector<std::int64_t> sum = a.digits();
  const std::vector<std::int64_t>& other = b.digits();
  for (std::size_t i = 0; i < sum.size(); ++i)
    sum[i] += other[i];
  ExactSums c;
  c.set_digits(sum);
  REQUIRE(c.value(0) == -1.75);
}

TEST_CASE("exact sums over a window drop the bits below it alike in any order") {
  // A window from 2^-40 with 4 digits: terms down to 2^-40 are kept exactly, smaller bits are
  // dropped (truncated toward zero), and a sum past the window's top (2^40 here, one digit
  // kept for carries) is NaN.
  ExactSums a(2, -40, 4), b(2, -40, 4);
  const double terms[] = {1.0, 0x1p-40, 0x1p-41, -0x1.8p-40, 3.0 + 0x1p-45};
  for (double t : terms)
    a.add(0, t);
  for (int i = 4; i >= 0; --i)
    b.add(0, terms[i]);
  REQUIRE(a.value(0) == b.value(0));
  // 1 + 2^-40 + 0 (dropped) − 2^-40 (−1.5 × 2^-40 truncated toward zero) + 3 (2^-45 dropped).
  REQUIRE(a.value(0) == 4.0);
  a.add(1, 0x1p50);
  REQUIRE(std::isnan(a.value(1)));
}
