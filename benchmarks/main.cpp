// The one main() shared by every benchmark executable.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
