#pragma once
// What the tests of threads and checkpoints compare: the whole grain state in order of id, and
// a scoped thread count.

#include <bedload/core/parallel.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cstddef>
#include <vector>

namespace bedload_test {

// Positions, velocities, angular velocities, forces and torques, grain by grain in order of id
// (a spatial sort changes the indices, not the ids).
inline std::vector<double> state_by_id(const bedload::dem::ParticleStore& p) {
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    order[static_cast<std::size_t>(p.id[i])] = i;
  std::vector<double> s;
  for (std::size_t i : order) {
    for (const bedload::dem::Vec3Array* a :
         {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque}) {
      s.push_back(a->x[i]);
      s.push_back(a->y[i]);
      s.push_back(a->z[i]);
    }
  }
  return s;
}

// The thread count, set for the life of this object.
struct ThreadCount {
  int saved = bedload::parallel::thread_count();
  explicit ThreadCount(int n) { bedload::parallel::set_thread_count(n); }
  ~ThreadCount() { bedload::parallel::set_thread_count(saved); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;
};

}  // namespace bedload_test
