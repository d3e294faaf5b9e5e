#pragma once
// Random non-overlapping grains in a periodic slab, for tests that need a gas or a packing.

#include <bedload/core/random.hpp>
#include <bedload/dem/domain.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cstddef>

namespace bedload_test {

struct GasParameters {
  std::size_t count = 300;
  double length = 0.06;        // periodic lengths l_x = l_y, m
  double height = 0.05;        // centres in [0, height], m
  double radius = 0.003;       // mean radius, m
  double radius_spread = 0.0;  // radii uniform in r (1 ± spread)
  double speed = 0.0;          // velocity components uniform in ±speed, m/s
  double fixed_fraction = 0.0;
  double min_gap = 0.0;  // smallest allowed surface gap, m
  std::uint64_t seed = 1;
  double width = 0.0;  // > 0: l_y between two side walls (y not periodic), every grain inside
};

inline bedload::dem::ParticleStore random_gas(const GasParameters& g) {
  using bedload::Vec3;
  bedload::Random rng(g.seed);
  const bool walls = g.width > 0.0;
  bedload::dem::Domain box(
      g.length, walls ? g.width : g.length, 0.0, 9.81,
      walls ? bedload::dem::Spanwise::walls : bedload::dem::Spanwise::periodic);
  bedload::dem::ParticleStore p;
  for (std::size_t attempts = 0; p.size() < g.count; ++attempts) {
    if (attempts > 1000000) throw bedload::Error("random_gas: too dense to place the grains");
    Vec3 c(rng.uniform(0, g.length), rng.uniform(0, g.length), rng.uniform(0, g.height));
    const double r = g.radius * (1.0 + g.radius_spread * rng.uniform(-1.0, 1.0));
    if (walls) {  // y drawn again, between the walls
      c.y() = rng.uniform(r + g.min_gap, g.width - r - g.min_gap);
    }
    bool free = true;
    for (std::size_t j = 0; j < p.size() && free; ++j) {
      free = box.minimum_image(p.position[j] - c).norm() >= r + p.radius[j] + g.min_gap;
    }
    if (!free) continue;
    const bool fixed = rng.uniform() < g.fixed_fraction;
    const Vec3 v(rng.uniform(-g.speed, g.speed), rng.uniform(-g.speed, g.speed),
                 rng.uniform(-g.speed, g.speed));
    p.add(c, r, 2500.0, fixed, v);
  }
  return p;
}

}  // namespace bedload_test
