#pragma once
// A deposited bed for the benchmarks, built once and cached next to the benchmark binary's
// working directory, since depositing 10^4 grains takes about a minute.

#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <cstdio>
#include <fstream>
#include <string>

namespace bedload_bench {

using Law = bedload::contact::LinearSpringDashpot;

inline constexpr double diameter = 0.006;

// The paper's contact law for a submerged bed of `layers` layers on the slope 0.1.
inline Law paper_law(double layers) {
  bedload::dem::BedParameters bed;
  bed.layers = layers;
  bedload::contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = bedload::dem::default_normal_stiffness(bed, 1000.0, 9.81, 0.1);
  return Law(lp);
}

// A settled bed of `layers` mobile layers on a `cells` d x `cells` d rough bottom.
inline bedload::dem::ParticleStore settled_bed(double cells, double layers) {
  using namespace bedload;
  const std::string cache = "bedload_settled_bed_" + std::to_string(static_cast<int>(cells)) + "x" +
                            std::to_string(static_cast<int>(layers)) + ".bin";
  dem::BedParameters bp;
  bp.length_x = bp.length_y = cells * diameter;
  bp.layers = layers;
  bp.seed = 2026;
  dem::ParticleStore store = dem::build_bed(bp);
  std::ifstream in(cache, std::ios::binary);
  if (in) {
    for (std::size_t i = 0; i < store.size(); ++i) {
      double xyz[3];
      in.read(reinterpret_cast<char*>(xyz), sizeof xyz);
      store.position.set(i, Vec3(xyz[0], xyz[1], xyz[2]));
    }
    if (in) return store;
    store = dem::build_bed(bp);
  }
  std::fprintf(stderr, "depositing %zu grains for the benchmark (cached in %s)...\n", store.size(),
               cache.c_str());
  dem::System<Law> sys(std::move(store), dem::Domain(bp.length_x, bp.length_y), paper_law(layers));
  dem::DepositionParameters dp;
  dp.kinetic_energy_threshold = 1e-4;
  dem::deposit(sys, dp);
  std::ofstream out(cache, std::ios::binary);
  const auto& p = sys.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double xyz[3] = {p.position.x[i], p.position.y[i], p.position.z[i]};
    out.write(reinterpret_cast<const char*>(xyz), sizeof xyz);
  }
  dem::ParticleStore settled = p;
  settled.velocity.zero();
  settled.angular_velocity.zero();
  return settled;
}

// \p tiles_x x \p tiles_y copies of a periodic bed of side \p side, side by side: a settled
// bed of tiles_x tiles_y times the grains (the copies fit seamlessly, since the bed is periodic).
inline bedload::dem::ParticleStore tiled(const bedload::dem::ParticleStore& bed, double side,
                                         std::size_t tiles_x, std::size_t tiles_y) {
  using namespace bedload;
  dem::ParticleStore out;
  out.reserve(bed.size() * tiles_x * tiles_y);
  for (std::size_t ty = 0; ty < tiles_y; ++ty) {
    for (std::size_t tx = 0; tx < tiles_x; ++tx) {
      const Vec3 shift(tx * side, ty * side, 0.0);
      for (std::size_t i = 0; i < bed.size(); ++i) {
        const double density = bed.mass[i] / constants::sphere_volume(bed.radius[i]);
        out.add(bed.position[i] + shift, bed.radius[i], density, bed.fixed[i] != 0);
      }
    }
  }
  return out;
}

// \p tiles x \p tiles copies of the bed (tiles² times the grains).
inline bedload::dem::ParticleStore tiled(const bedload::dem::ParticleStore& bed, double side,
                                         std::size_t tiles) {
  return tiled(bed, side, tiles, tiles);
}

}  // namespace bedload_bench
