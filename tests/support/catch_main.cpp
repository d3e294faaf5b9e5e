// The Catch2 v2 runner's main(); with Catch2 v3 the Catch2WithMain target provides it instead.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
