#pragma once
// Pinning a benchmark's calling thread to one CPU, for the *_thread_scaling rows, which time one
// thread on each CPU in turn (the development VM's two CPUs run at different speeds, see
// docs/performance.md, "Comparing two builds on this machine").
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

}  // namespace bedload_bench
