#pragma once
/// \file
/// \brief The grains' part of a checkpoint, as free functions: every per-grain array of a
/// ParticleStore written and read back bit for bit (through any Writer and Reader with put() and
/// get() of numbers and vectors, as io::BinaryWriter and io::BinaryReader), and the check that a
/// restored bed holds a run's grains.

#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bedload::dem {

/// \brief Write every per-grain array of \p p: positions, velocities, angular velocities,
/// forces, torques, radii, masses, inertias and their inverses, the fixed flags and the ids.
template <class Writer>
void save_grains(const ParticleStore& p, Writer& w) {
  for (const Vec3Array* a : {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque}) {
    w.put(a->x);
    w.put(a->y);
    w.put(a->z);
  }
  for (const std::vector<double>* a :
       {&p.radius, &p.mass, &p.inverse_mass, &p.inertia, &p.inverse_inertia})
    w.put(*a);
  w.put(p.fixed);
  w.put(p.id);
}

/// \brief Read what save_grains() wrote into \p p, and check that every array holds \p p's
/// grain count as it was before the read: a crafted or damaged file is refused (Error) rather
/// than read out of bounds later. On a throw \p p is partly overwritten.
template <class Reader>
void load_grains(ParticleStore& p, Reader& r) {
  const std::size_t grains = p.size();
  for (Vec3Array* a : {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque}) {
    r.get(a->x);
    r.get(a->y);
    r.get(a->z);
  }
  for (std::vector<double>* a :
       {&p.radius, &p.mass, &p.inverse_mass, &p.inertia, &p.inverse_inertia})
    r.get(*a);
  r.get(p.fixed);
  r.get(p.id);
  auto check = [grains](std::size_t size) {
    if (size != grains) {
      throw Error("bedload: checkpoint is malformed (a grain array holds " + std::to_string(size) +
                  " grains, this run " + std::to_string(grains) + ")");
    }
  };
  for (const Vec3Array* a : {&p.position, &p.velocity, &p.angular_velocity, &p.force, &p.torque}) {
    check(a->x.size());
    check(a->y.size());
    check(a->z.size());
  }
  for (std::size_t size : {p.radius.size(), p.mass.size(), p.inverse_mass.size(), p.inertia.size(),
                           p.inverse_inertia.size(), p.fixed.size(), p.id.size()})
    check(size);
}

/// \brief Throw Error unless \p loaded holds the grains of \p now, perhaps reordered (by the
/// spatial sort): the same ids, each with the same radius, mass, inertia, inverses and fixed
/// flag; \p source names where \p loaded came from in the message ("checkpoint 'run.bin'").
/// \p now's ids must be 0 to N − 1.
inline void require_same_grains(const ParticleStore& now, const ParticleStore& loaded,
                                const std::string& source) {
  std::vector<std::int64_t> index(now.size(), -1);
  auto fail = [&](const std::string& why) {
    throw Error("bedload: " + source + " holds other grains (" + why + ")");
  };
  for (std::size_t i = 0; i < now.size(); ++i) {
    const auto id = now.id[i];
    if (id < 0 || static_cast<std::size_t>(id) >= now.size()) {
      fail("this run's ids are not 0 to N-1");
    }
    index[static_cast<std::size_t>(id)] = static_cast<std::int64_t>(i);
  }
  std::vector<std::uint8_t> seen(now.size(), 0);
  for (std::size_t k = 0; k < loaded.size(); ++k) {
    const auto id = loaded.id[k];
    if (id < 0 || static_cast<std::size_t>(id) >= now.size() ||
        seen[static_cast<std::size_t>(id)]) {
      fail("grain id " + std::to_string(id) + " unknown or repeated");
    }
    seen[static_cast<std::size_t>(id)] = 1;
    const auto i = static_cast<std::size_t>(index[static_cast<std::size_t>(id)]);
    if (loaded.radius[k] != now.radius[i] || loaded.mass[k] != now.mass[i] ||
        loaded.inverse_mass[k] != now.inverse_mass[i] || loaded.inertia[k] != now.inertia[i] ||
        loaded.inverse_inertia[k] != now.inverse_inertia[i] || loaded.fixed[k] != now.fixed[i]) {
      fail("grain " + std::to_string(id) + " has another size, mass or fixed flag");
    }
  }
}

}  // namespace bedload::dem
