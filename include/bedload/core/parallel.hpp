#pragma once
/// \file
/// \brief Threading: OpenMP when the compiler has it, a serial build otherwise, with the same
/// results either way.
///
/// The library's loops are split into contiguous blocks of grains (or pairs), one block per
/// thread. The DEM step does not depend on the thread count: every sum is taken in an order
/// fixed by the grain and pair indices, never by the threads. The averaging reduces
/// thread-private accumulators in thread order, which is reproducible for a given thread count.

#include <cstddef>

#if defined(_OPENMP)
#include <omp.h>
/// \brief Expands to an OpenMP directive, e.g. BEDLOAD_OMP(parallel for), or to nothing.
#define BEDLOAD_OMP(directive) _Pragma(BEDLOAD_OMP_STRINGIFY(omp directive))
/// \brief Helper of BEDLOAD_OMP.
#define BEDLOAD_OMP_STRINGIFY(text) #text
#else
/// \brief Expands to an OpenMP directive, e.g. BEDLOAD_OMP(parallel for), or to nothing.
#define BEDLOAD_OMP(directive)
#endif

namespace bedload::parallel {

/// \brief Whether the library was compiled with OpenMP.
[[nodiscard]] constexpr bool enabled() noexcept {
#if defined(_OPENMP)
  return true;
#else
  return false;
#endif
}

/// \brief Threads the next parallel loop will use (1 without OpenMP).
[[nodiscard]] inline int thread_count() noexcept {
#if defined(_OPENMP)
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// \brief Use \p threads threads (≥ 1) from now on; ignored without OpenMP.
inline void set_thread_count(int threads) noexcept {
#if defined(_OPENMP)
  omp_set_num_threads(threads > 0 ? threads : 1);
#else
  (void)threads;
#endif
}

/// \brief Index of the calling thread within a parallel region (0 outside one).
[[nodiscard]] inline int thread_index() noexcept {
#if defined(_OPENMP)
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// \brief Threads of the enclosing parallel region (1 outside one).
[[nodiscard]] inline int team_size() noexcept {
#if defined(_OPENMP)
  return omp_get_num_threads();
#else
  return 1;
#endif
}

/// \brief Below this many items (grains, pairs) a loop runs on one thread: starting a parallel
/// region costs microseconds, more than a few thousand grains' worth of work.
inline constexpr std::ptrdiff_t min_parallel_items = 4096;

/// \brief Threads worth using for \p items items: thread_count(), or 1 for a small loop.
[[nodiscard]] inline int threads_for(std::size_t items) noexcept {
  return items >= static_cast<std::size_t>(min_parallel_items) ? thread_count() : 1;
}

/// \brief First index of block \p block of \p blocks equal blocks of [0, n).
[[nodiscard]] constexpr std::size_t block_begin(std::size_t n, int block, int blocks) noexcept {
  return n * static_cast<std::size_t>(block) / static_cast<std::size_t>(blocks);
}

}  // namespace bedload::parallel
