#pragma once
/// \file
/// \brief Grains stored as a structure of arrays.

#include <algorithm>
#include <array>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/types.hpp>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace bedload::dem {

/// \brief Reorder \p values so that element k becomes the old element \p order[k]; \p order
/// is a permutation of [0, values.size()), e.g. NeighborList::permutation(). Any per-grain
/// array a caller keeps can follow a spatial sort this way. The values are copied back into
/// \p values' own storage, so that a pointer to its data (a numpy view of the Python module)
/// stays valid across sorts.
template <class T>
void permute(std::vector<T>& values, const std::vector<std::int32_t>& order) {
  std::vector<T> reordered(values.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    reordered[k] = values[static_cast<std::size_t>(order[k])];
  std::copy(reordered.begin(), reordered.end(), values.begin());
}

/// \brief Three contiguous arrays, one per Cartesian component, so that loops over grains
/// stream and vectorise.
struct Vec3Array {
  /// \brief x components.
  std::vector<double> x;
  /// \brief y components.
  std::vector<double> y;
  /// \brief z components.
  std::vector<double> z;

  /// \brief Element \p i as a vector.
  [[nodiscard]] Vec3 operator[](std::size_t i) const { return {x[i], y[i], z[i]}; }
  /// \brief Overwrite element \p i.
  void set(std::size_t i, const Vec3& v) {
    x[i] = v.x();
    y[i] = v.y();
    z[i] = v.z();
  }
  /// \brief Add \p v to element \p i.
  void add(std::size_t i, const Vec3& v) {
    x[i] += v.x();
    y[i] += v.y();
    z[i] += v.z();
  }
  /// \brief Append an element.
  void push_back(const Vec3& v) {
    x.push_back(v.x());
    y.push_back(v.y());
    z.push_back(v.z());
  }
  /// \brief Set every element to zero.
  void zero() {
    std::fill(x.begin(), x.end(), 0.0);
    std::fill(y.begin(), y.end(), 0.0);
    std::fill(z.begin(), z.end(), 0.0);
  }
  /// \brief Reserve room for \p n elements.
  void reserve(std::size_t n) {
    x.reserve(n);
    y.reserve(n);
    z.reserve(n);
  }
  /// \brief Reorder: element k becomes the old element \p order[k] (a permutation of [0, size)).
  void permute(const std::vector<std::int32_t>& order) {
    dem::permute(x, order);
    dem::permute(y, order);
    dem::permute(z, order);
  }
  /// \brief Bytes held (capacity, not size).
  [[nodiscard]] std::size_t bytes() const noexcept {
    return (x.capacity() + y.capacity() + z.capacity()) * sizeof(double);
  }
};

/// \brief Solid spheres: state, properties and accumulated forces, one entry per grain.
///
/// Radius and density are per grain, so polydisperse beds work. Fixed grains (the rough bed)
/// are stored with the others; they carry zero inverse mass and inverse inertia, so the
/// integrator needs no branch to keep them still. The index of a grain may change when the
/// store is reordered; `id` never does.
class ParticleStore {
 public:
  /// \brief Positions of the centres, m.
  Vec3Array position;
  /// \brief Translational velocities, m/s.
  Vec3Array velocity;
  /// \brief Angular velocities, rad/s.
  Vec3Array angular_velocity;
  /// \brief Forces accumulated during the current step, N.
  Vec3Array force;
  /// \brief Torques accumulated during the current step, N m.
  Vec3Array torque;
  /// \brief Radii, m.
  std::vector<double> radius;
  /// \brief Masses, kg.
  std::vector<double> mass;
  /// \brief 1/m, 1/kg; zero for a fixed grain.
  std::vector<double> inverse_mass;
  /// \brief Moments of inertia 2/5 m r², kg m².
  std::vector<double> inertia;
  /// \brief 1/I; zero for a fixed grain.
  std::vector<double> inverse_inertia;
  /// \brief 1 for a fixed grain, 0 for a mobile one.
  std::vector<std::uint8_t> fixed;
  /// \brief Stable identity, the insertion order.
  std::vector<std::int64_t> id;

  /// \brief Number of grains.
  [[nodiscard]] std::size_t size() const noexcept { return radius.size(); }
  /// \brief Number of mobile (not fixed) grains.
  [[nodiscard]] std::size_t mobile_count() const noexcept {
    std::size_t n = 0;
    for (auto f : fixed)
      n += f == 0 ? 1 : 0;
    return n;
  }

  /// \brief Reserve room for \p n grains.
  void reserve(std::size_t n) {
    for (Vec3Array* a : {&position, &velocity, &angular_velocity, &force, &torque})
      a->reserve(n);
    for (std::vector<double>* a : {&radius, &mass, &inverse_mass, &inertia, &inverse_inertia}) {
      a->reserve(n);
    }
    fixed.reserve(n);
    id.reserve(n);
  }

  /// \brief Append a grain; returns its index. Throws ParameterError for a non-positive or
  /// non-finite radius or density, or a non-finite position or velocity.
  Index add(const Vec3& centre, double grain_radius, double density, bool is_fixed = false,
            const Vec3& v = Vec3::Zero(), const Vec3& omega = Vec3::Zero()) {
    require_positive("radius", grain_radius);
    require_positive("density", density);
    for (int k = 0; k < 3; ++k) {
      require_finite(std::string("position.") + "xyz"[k], centre[k]);
      require_finite(std::string("velocity.") + "xyz"[k], v[k]);
      require_finite(std::string("angular_velocity.") + "xyz"[k], omega[k]);
    }
    const double m = density * constants::sphere_volume(grain_radius);
    const double inertia_value = 0.4 * m * grain_radius * grain_radius;
    position.push_back(centre);
    velocity.push_back(is_fixed ? Vec3::Zero() : v);
    angular_velocity.push_back(is_fixed ? Vec3::Zero() : omega);
    force.push_back(Vec3::Zero());
    torque.push_back(Vec3::Zero());
    radius.push_back(grain_radius);
    mass.push_back(m);
    inverse_mass.push_back(is_fixed ? 0.0 : 1.0 / m);
    inertia.push_back(inertia_value);
    inverse_inertia.push_back(is_fixed ? 0.0 : 1.0 / inertia_value);
    fixed.push_back(is_fixed ? 1 : 0);
    id.push_back(static_cast<std::int64_t>(radius.size()) - 1);
    return static_cast<Index>(radius.size() - 1);
  }

  /// \brief Largest radius, m (0 for an empty store).
  /// \brief Reorder every array: grain k becomes the old grain \p order[k], which must be a
  /// permutation of [0, size()). Identities (id) travel with the grains.
  void permute(const std::vector<std::int32_t>& order) {
    for (Vec3Array* a : {&position, &velocity, &angular_velocity, &force, &torque})
      a->permute(order);
    for (std::vector<double>* a : {&radius, &mass, &inverse_mass, &inertia, &inverse_inertia})
      dem::permute(*a, order);
    dem::permute(fixed, order);
    dem::permute(id, order);
  }

  /// \brief The largest radius of the store (0 when empty), m.
  [[nodiscard]] double max_radius() const noexcept {
    double r = 0.0;
    for (double value : radius)
      r = value > r ? value : r;
    return r;
  }

  /// \brief Translational plus rotational kinetic energy of the mobile grains, J.
  [[nodiscard]] double kinetic_energy() const noexcept {
    double e = 0.0;
    for (std::size_t i = 0; i < size(); ++i) {
      const double v2 = velocity.x[i] * velocity.x[i] + velocity.y[i] * velocity.y[i] +
                        velocity.z[i] * velocity.z[i];
      const double w2 = angular_velocity.x[i] * angular_velocity.x[i] +
                        angular_velocity.y[i] * angular_velocity.y[i] +
                        angular_velocity.z[i] * angular_velocity.z[i];
      e += 0.5 * (mass[i] * v2 + inertia[i] * w2) * (fixed[i] ? 0.0 : 1.0);
    }
    return e;
  }

  /// \brief Total linear momentum of the mobile grains, kg m/s.
  [[nodiscard]] Vec3 momentum() const noexcept {
    Vec3 p = Vec3::Zero();
    for (std::size_t i = 0; i < size(); ++i) {
      if (!fixed[i]) p += mass[i] * velocity[i];
    }
    return p;
  }

  /// \brief Bytes held by the arrays.
  [[nodiscard]] std::size_t bytes() const noexcept {
    std::size_t b = 0;
    for (const Vec3Array* a : {&position, &velocity, &angular_velocity, &force, &torque}) {
      b += a->bytes();
    }
    for (const std::vector<double>* a :
         {&radius, &mass, &inverse_mass, &inertia, &inverse_inertia}) {
      b += a->capacity() * sizeof(double);
    }
    return b + fixed.capacity() + id.capacity() * sizeof(std::int64_t);
  }
};

/// \brief The masses of the two lightest mobile grains among the first \p count of \p p, lightest
/// first (infinity for each that is missing): the pair whose contact time sets the time step.
[[nodiscard]] inline std::array<double, 2> two_lightest_mobile(const ParticleStore& p,
                                                               std::size_t count) {
  std::array<double, 2> light{std::numeric_limits<double>::infinity(),
                              std::numeric_limits<double>::infinity()};
  for (std::size_t i = 0; i < count; ++i) {
    if (p.fixed[i]) continue;
    if (p.mass[i] < light[0]) {
      light[1] = light[0];
      light[0] = p.mass[i];
    } else if (p.mass[i] < light[1]) {
      light[1] = p.mass[i];
    }
  }
  return light;
}

}  // namespace bedload::dem
