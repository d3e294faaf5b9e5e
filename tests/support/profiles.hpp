#pragma once
// Comparisons of averaged profiles for the tests.
#include <bedload/averaging/profiles.hpp>

#include "catch.hpp"

namespace bedload_test {

// Requires the same bits in every field of \p a and \p b that the grains alone give (all but
// the contact stress, which the caller compares where both profiles have it).
inline void require_same_grain_fields(const bedload::averaging::Profile& a,
                                      const bedload::averaging::Profile& b) {
  REQUIRE(a.volume == b.volume);
  REQUIRE(a.phi == b.phi);
  REQUIRE(a.velocity == b.velocity);
  REQUIRE(a.drag == b.drag);
  REQUIRE(a.fluctuation == b.fluctuation);
  REQUIRE(a.centres == b.centres);
  REQUIRE(a.kinetic_stress == b.kinetic_stress);
}

}  // namespace bedload_test
