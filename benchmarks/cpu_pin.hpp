#pragma once
// Pinning a benchmark's calling thread to one CPU, for the *_thread_scaling rows, which time one
// thread on each CPU in turn (the development VM's two CPUs run at different speeds, see
// docs/performance.md, "Comparing two builds on this machine").
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <thread>
#include <vector>

#if defined(__linux__)
#include <sched.h>
#endif

namespace bedload_bench {

// The CPUs this process may run on (all of them where that cannot be asked), and pinning of
// the calling thread to one of them or back to all.
class CpuPin {
 public:
  CpuPin() {
#if defined(__linux__)
    if (sched_getaffinity(0, sizeof(m_all), &m_all) == 0) {
      for (int c = 0; c < CPU_SETSIZE; ++c)
        if (CPU_ISSET(c, &m_all)) m_cpus.push_back(c);
    }
#endif
  }
  [[nodiscard]] const std::vector<int>& cpus() const noexcept {
    return m_cpus;
  }
  // Run the calling thread on CPU \p cpu only (false where that is not possible).
  [[nodiscard]] bool pin(int cpu) const noexcept {
#if defined(__linux__)
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    return sched_setaffinity(0, sizeof(one), &one) == 0;
#else
    (void)cpu;
    return false;
#endif
  }
  void release() const noexcept {
#if defined(__linux__)
    (void)sched_setaffinity(0, sizeof(m_all), &m_all);
#endif
  }

 private:
#if defined(__linux__)
  cpu_set_t m_all{};
#endif
  std::vector<int> m_cpus;
};

// The time a cache line takes to go from CPU \p a to CPU \p b and back, ns: one thread pinned
// to each passes a counter back and forth \p rounds times (0 where the CPUs cannot be pinned).
// On a virtual machine it tells where the host put the two virtual CPUs: about 100 ns on the
// development VM when they shared a level-3 cache, more when they did not, and what a
// two-thread run of a small bed loses to the grains both threads touch grows with it
// (docs/performance.md).
inline double round_trip_ns(const CpuPin& pins, int a, int b, int rounds = 10000) {
  alignas(64) std::atomic<int> ball{0};
  std::atomic<int> partner_pinned{-1};  // -1 until the partner has tried
  std::thread partner([&] {
    partner_pinned.store(pins.pin(b) ? 1 : 0, std::memory_order_release);
    for (int i = 0; i < rounds; ++i) {
      while (ball.load(std::memory_order_acquire) != 2 * i + 1) {
      }
      ball.store(2 * i + 2, std::memory_order_release);
    }
  });
  while (partner_pinned.load(std::memory_order_acquire) < 0) {
  }
  const bool pinned = partner_pinned.load(std::memory_order_acquire) == 1 && pins.pin(a);
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < rounds; ++i) {
    ball.store(2 * i + 1, std::memory_order_release);
    while (ball.load(std::memory_order_acquire) != 2 * i + 2) {
    }
  }
  const auto stop = std::chrono::steady_clock::now();
  partner.join();
  pins.release();
  return pinned ? std::chrono::duration<double, std::nano>(stop - start).count() / rounds : 0.0;
}

// The round trips of a thread-scaling row, one per round: their mean and largest.
struct RoundTrips {
  double sum = 0.0;
  double max = 0.0;
  std::size_t count = 0;
  // Time one between the first two CPUs of \p pins (where the row pinned its turns).
  void measure(const CpuPin& pins) {
    if (pins.cpus().size() < 2) return;
    const double trip = round_trip_ns(pins, pins.cpus()[0], pins.cpus()[1]);
    if (trip <= 0.0) return;
    sum += trip;
    max = std::max(max, trip);
    ++count;
  }
  [[nodiscard]] double mean() const noexcept {
    return count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
};

}  // namespace bedload_bench
