#include <bedload/core/error.hpp>
#include <limits>

#include "support/catch.hpp"

using bedload::Bounds;

TEST_CASE("parameter errors name the parameter, the value and the allowed range") {
  try {
    bedload::require_in_range("restitution", 1.5, 0.0, 1.0, Bounds::left_open);
    FAIL("no exception");
  } catch (const bedload::ParameterError& e) {
    REQUIRE(e.parameter() == "restitution");
    REQUIRE(e.value() == "1.5");
    REQUIRE(e.allowed() == "(0, 1]");
    REQUIRE(std::string(e.what()) ==
            "bedload: parameter 'restitution' = 1.5 is invalid; allowed: (0, 1]");
  }
}

TEST_CASE("range checks accept the bounds they include and refuse the others") {
  REQUIRE_NOTHROW(bedload::require_in_range("e", 1.0, 0.0, 1.0, Bounds::left_open));
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_in_range("e", 0.0, 0.0, 1.0, Bounds::left_open),
                                "e");
  REQUIRE_NOTHROW(bedload::require_in_range("f", 0.0, 0.0, 1.0, Bounds::right_open));
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_in_range("f", 1.0, 0.0, 1.0, Bounds::right_open),
                                "f");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_in_range("g", 2.0, 0.0, 1.0), "g");
  REQUIRE_NOTHROW(bedload::require_in_range("g", 0.5, 0.0, 1.0, Bounds::open));
}

TEST_CASE("NaN and infinity are refused by every check") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_positive("density", nan), "density");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_positive("density", inf), "density");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_non_negative("friction", nan), "friction");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_finite("x", inf), "x");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_in_range("e", nan, 0.0, 1.0), "e");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_positive("density", 0.0), "density");
  BEDLOAD_REQUIRE_THROWS_NAMING(bedload::require_non_negative("friction", -0.1), "friction");
  REQUIRE_NOTHROW(bedload::require_non_negative("friction", 0.0));
}
