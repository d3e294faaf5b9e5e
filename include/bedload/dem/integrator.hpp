#pragma once
/// \file
/// \brief The velocity-Verlet steps over a block of grains of a ParticleStore: the half kick,
/// the drift, the weight and the local damping, element-wise, so any split into blocks gives the
/// same bits.

#include <bedload/core/parallel.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace bedload::dem {

/// \brief Half kick of grains [begin, end): v += dt/2 F/m, ω += dt/2 T/I (\p Kicks 2: two half
/// kicks with the same forces). With \p Clear, the forces and torques are set to 0 once read,
/// for the next contact pass to add to (while their cache lines are at hand, instead of a
/// pass of its own). Element-wise, so threads change nothing.
template <int Kicks = 1, bool Clear = false>
void kick_rows(ParticleStore& p, double dt, std::size_t begin, std::size_t end) noexcept {
  static_assert(Kicks == 1 || Kicks == 2);
  const double h = 0.5 * dt;
  double* vx = p.velocity.x.data();
  double* vy = p.velocity.y.data();
  double* vz = p.velocity.z.data();
  double* wx = p.angular_velocity.x.data();
  double* wy = p.angular_velocity.y.data();
  double* wz = p.angular_velocity.z.data();
  double* fx = p.force.x.data();
  double* fy = p.force.y.data();
  double* fz = p.force.z.data();
  double* tx = p.torque.x.data();
  double* ty = p.torque.y.data();
  double* tz = p.torque.z.data();
  const double* im = p.inverse_mass.data();
  const double* ii = p.inverse_inertia.data();
  // With two kicks, a step's closing kick and the next one's opening kick, with the same
  // forces: the same two additions as two passes of one kick.
  auto kick = [h](double& v, double& f, double inverse) {
    const double dv = h * f * inverse;
    if constexpr (Kicks == 2) {
      v = (v + dv) + dv;
    } else {
      v += dv;
    }
    if constexpr (Clear) f = 0.0;
  };
  BEDLOAD_OMP(simd)
  for (std::size_t i = begin; i < end; ++i) {
    kick(vx[i], fx[i], im[i]);
    kick(vy[i], fy[i], im[i]);
    kick(vz[i], fz[i], im[i]);
    kick(wx[i], tx[i], ii[i]);
    kick(wy[i], ty[i], ii[i]);
    kick(wz[i], tz[i], ii[i]);
  }
}

/// \brief Drift of grains [begin, end): x += dt v.
inline void drift_rows(ParticleStore& p, double dt, std::size_t begin, std::size_t end) noexcept {
  double* x = p.position.x.data();
  double* y = p.position.y.data();
  double* z = p.position.z.data();
  const double* vx = p.velocity.x.data();
  const double* vy = p.velocity.y.data();
  const double* vz = p.velocity.z.data();
  BEDLOAD_OMP(simd)
  for (std::size_t i = begin; i < end; ++i) {
    x[i] += dt * vx[i];
    y[i] += dt * vy[i];
    z[i] += dt * vz[i];
  }
}

/// \brief The weight m g added to the forces of grains [begin, end) (none on a fixed grain).
inline void add_weight_rows(ParticleStore& p, const Vec3& g, std::size_t begin,
                            std::size_t end) noexcept {
  const double* m = p.mass.data();
  const std::uint8_t* fixed = p.fixed.data();
  double* fx = p.force.x.data();
  double* fy = p.force.y.data();
  double* fz = p.force.z.data();
  const double gx = g.x();
  const double gy = g.y();
  const double gz = g.z();
  BEDLOAD_OMP(simd)
  for (std::size_t j = begin; j < end; ++j) {
    const double weight = fixed[j] ? 0.0 : m[j];
    fx[j] += weight * gx;
    fy[j] += weight * gy;
    fz[j] += weight * gz;
  }
}

/// \brief Local damping of grains [begin, end): each force and torque component loses λ|F| against
// the matching velocity component.
inline void damp_rows(ParticleStore& p, double lambda, std::size_t begin,
                      std::size_t end) noexcept {
  auto damp = [lambda](double& f, double v) {
    f -= lambda * std::abs(f) * (v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0));
  };
  for (std::size_t i = begin; i < end; ++i) {
    damp(p.force.x[i], p.velocity.x[i]);
    damp(p.force.y[i], p.velocity.y[i]);
    damp(p.force.z[i], p.velocity.z[i]);
    damp(p.torque.x[i], p.angular_velocity.x[i]);
    damp(p.torque.y[i], p.angular_velocity.y[i]);
    damp(p.torque.z[i], p.angular_velocity.z[i]);
  }
}

}  // namespace bedload::dem
