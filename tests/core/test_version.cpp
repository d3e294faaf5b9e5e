#include <bedload/version.hpp>
#include <string>

#include "support/catch.hpp"

TEST_CASE("the header version matches the CMake project version") {
  REQUIRE(std::string(bedload::version_string) == BEDLOAD_EXPECTED_VERSION);
  REQUIRE(std::to_string(bedload::version_major) + "." + std::to_string(bedload::version_minor) +
              "." + std::to_string(bedload::version_patch) ==
          BEDLOAD_EXPECTED_VERSION);
}
