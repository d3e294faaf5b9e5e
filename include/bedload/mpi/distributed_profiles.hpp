#pragma once
/// \file
/// \brief The slab profiles (φ, velocities, drag, kinetic and contact stress, Eq. 10) and the
/// drag impulse per fluid cell of a decomposed bed: each rank sums its own grains and contacts
/// exactly (ExactSums) and the ranks' sums are added as integers, so every rank gets the same
/// profiles, with the same bits for any number of ranks.

#include <algorithm>
#include <bedload/averaging/concepts.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/averaging/sphere_slab.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/exact_sum.hpp>
#include <bedload/mpi/distributed_system.hpp>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

namespace bedload::mpi {

/// \brief averaging::ProfileSampler's profiles for a DistributedSystem, with the contact stress
/// shared among the slabs by the grain-sized sphere slid along each branch
/// (averaging::ContactSharing::grain_volume, as bedload::Simulation samples). Each grain counts
/// in each slab with the volume the kernel gives it there; the sums are exact, so they are those
/// of ProfileSampler to within its round-off and the same bits on every rank count.
template <AveragingKernel Kernel>
class DistributedSampler {
 public:
  /// \brief Sample on \p grid over the periodic area \p area (m²).
  DistributedSampler(const averaging::SlabGrid& grid, double area, const Kernel& kernel = {},
                     bool include_fixed = true)
      : m_grid(grid), m_area(area), m_kernel(kernel), m_include_fixed(include_fixed) {
    require_positive("area", area);
    kernel.validate();
  }

  /// \brief The grid.
  [[nodiscard]] const averaging::SlabGrid& grid() const noexcept { return m_grid; }
  /// \brief The kernel.
  [[nodiscard]] const Kernel& kernel() const noexcept { return m_kernel; }

  /// \brief The profiles of the grains of \p system now, on every rank. \p drag_x: each owned
  /// grain's streamwise drag (N), or empty; with \p contacts, the contact stress of the last
  /// force evaluation. Throws StateError on every rank if a grain's reach leaves the grid.
  /// Collective.
  template <class Law>
  averaging::Profile sample(const DistributedSystem<Law>& system,
                            std::span<const double> drag_x = {}, bool contacts = true) const {
    const dem::ParticleStore& g = system.grains();
    const std::size_t owned = system.owned_count();
    const std::size_t n = m_grid.size();
    const double slab_volume = m_area * m_grid.dz();
    bool outside = false;
    for (std::size_t i = 0; i < owned; ++i) {
      const double reach = m_kernel.reach(g.radius[i]);
      const double z = g.position.z[i];
      outside |= !(z - reach >= m_grid.bottom() && z + reach <= m_grid.top());
    }
    if (system.communicator().any(outside)) {
      throw StateError("bedload: a grain's averaging reach leaves the grid (z from " +
                       bedload::detail::format_value(m_grid.bottom()) + " to " +
                       bedload::detail::format_value(m_grid.top()) + " m)");
    }
    // 1. Centres, volume, volume × velocity and volume × drag per unit volume.
    enum { centres, volume, vx, vy, vz, drag, first_fields };
    ExactSums& first = m_first;
    first.reset(first_fields * n);
    for (std::size_t i = 0; i < owned; ++i) {
      if (g.fixed[i] && !m_include_fixed) continue;
      const double z = g.position.z[i];
      const double r = g.radius[i];
      const Vec3 v = g.velocity[i];
      const double f = drag_x.empty() ? 0.0 : drag_x[i] / constants::sphere_volume(r);
      first.add(first_fields * m_grid.index(z) + centres, 1.0);
      for_slabs(z, r, [&](std::size_t k, double w) {
        first.add(first_fields * k + volume, w);
        first.add(first_fields * k + vx, w * v.x());
        first.add(first_fields * k + vy, w * v.y());
        first.add(first_fields * k + vz, w * v.z());
        first.add(first_fields * k + drag, w * f);
      });
    }
    system.reduce(first);
    averaging::Profile out(n);
    for (std::size_t k = 0; k < n; ++k) {
      out.centres[k] = first.value(first_fields * k + centres);
      out.volume[k] = first.value(first_fields * k + volume);
      out.phi[k] = out.volume[k] / slab_volume;
      out.drag[k] = first.value(first_fields * k + drag) / slab_volume;
      const Vec3 momentum(first.value(first_fields * k + vx), first.value(first_fields * k + vy),
                          first.value(first_fields * k + vz));
      out.velocity[k] = out.volume[k] > 0.0 ? Vec3(momentum / out.volume[k]) : momentum;
    }
    // 2. Fluctuations about the mean velocity at each grain's height, the kinetic stress and the
    // contact stress: 9 + 9 + 9 sums per slab.
    constexpr std::size_t second_fields = 27;
    ExactSums& second = m_second;
    second.reset(second_fields * n);
    for (std::size_t i = 0; i < owned; ++i) {
      if (g.fixed[i] && !m_include_fixed) continue;
      const double z = g.position.z[i];
      const double r = g.radius[i];
      const Vec3 vp = g.velocity[i] - averaging::mean_velocity_at(m_grid, out, z);
      const averaging::Tensor vv = vp * vp.transpose();
      const double scale = g.mass[i] / (constants::sphere_volume(r) * slab_volume);
      for_slabs(z, r, [&](std::size_t k, double w) {
        for (int a = 0; a < 9; ++a) {
          second.add(second_fields * k + static_cast<std::size_t>(a), w * vv(a % 3, a / 3));
          second.add(second_fields * k + 9 + static_cast<std::size_t>(a),
                     -((w * scale) * vv(a % 3, a / 3)));
        }
      });
    }
    if (contacts) {
      system.for_each_contact(
          [&](std::size_t a, std::size_t b, const Vec3& branch, const Vec3& force) {
            add_contact(g, a, b, branch, force, second);
          });
    }
    system.reduce(second);
    for (std::size_t k = 0; k < n; ++k) {
      for (int a = 0; a < 9; ++a) {
        const std::size_t at = second_fields * k + static_cast<std::size_t>(a);
        out.fluctuation[k](a % 3, a / 3) = second.value(at);
        out.kinetic_stress[k](a % 3, a / 3) = second.value(at + 9);
        out.contact_stress[k](a % 3, a / 3) = second.value(at + 18);
      }
      if (out.volume[k] > 0.0) out.fluctuation[k] /= out.volume[k];
    }
    return out;
  }

 private:
  // visit(k, w) for each slab k in which the grain at \p z of radius \p r has volume w > 0.
  template <class Visit>
  void for_slabs(double z, double r, Visit&& visit) const {
    const double reach = m_kernel.reach(r);
    const std::size_t last = m_grid.index(z + reach);
    for (std::size_t k = m_grid.index(z - reach); k <= last; ++k) {
      const double w = m_kernel.volume(z, r, m_grid.lower(k), m_grid.lower(k) + m_grid.dz());
      if (w != 0.0) visit(k, w);
    }
  }

  // A contact's −f ⊗ b / V_slab, shared among the slabs by the 8-point Gauss–Legendre average
  // of a sphere of the pair's mean radius slid along the branch (the shares sum to 1).
  void add_contact(const dem::ParticleStore& g, std::size_t a, std::size_t b, const Vec3& branch,
                   const Vec3& force_on_a, ExactSums& second) const {
    static constexpr double nodes[8] = {0.0198550717512319, 0.1016667612931866, 0.2372337950418355,
                                        0.4082826787521751, 0.5917173212478249, 0.7627662049581645,
                                        0.8983332387068134, 0.9801449282487681};
    static constexpr double weights[8] = {
        0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810,
        0.1813418916891810, 0.1568533229389436, 0.1111905172266872, 0.0506142681451881};
    const double slab_volume = m_area * m_grid.dz();
    const double radius = 0.5 * (g.radius[a] + g.radius[b]);
    const double za = g.position.z[a];
    const double zb = za + branch.z();
    const averaging::Tensor fb = (-force_on_a) * branch.transpose() / slab_volume;
    const double margin = m_kernel.reach(radius);
    const std::size_t lo = m_grid.index(std::min(za, zb) - margin);
    const std::size_t hi = m_grid.index(std::max(za, zb) + margin);
    const double v = constants::sphere_volume(radius);
    for (std::size_t k = lo; k <= hi; ++k) {
      double share = 0.0;
      for (int q = 0; q < 8; ++q) {
        share += weights[q] *
                 m_kernel.volume(za + nodes[q] * (zb - za), radius, m_grid.lower(k),
                                 m_grid.lower(k) + m_grid.dz()) /
                 v;
      }
      if (share == 0.0) continue;
      for (int c = 0; c < 9; ++c)
        second.add(27 * k + 18 + static_cast<std::size_t>(c), -(share * fb(c % 3, c / 3)));
    }
  }

  averaging::SlabGrid m_grid;
  double m_area;
  Kernel m_kernel;
  bool m_include_fixed;
  // The sums, kept from sample to sample (their memory with them). Their window, 2⁻²⁰⁰ to
  // 2¹²⁰, holds every volume (m³), velocity product and stress (Pa) a bed has by far; a term's
  // bits below 2⁻²⁰⁰ (1e-60) are dropped, alike in any order.
  mutable ExactSums m_first{0, -200, 10};
  mutable ExactSums m_second{0, -200, 10};
};

/// \brief The drag impulse each fluid cell of height \p dz (\p cells of them, from z = 0) hands
/// to the grains of \p system whose impulses are \p impulse (one per owned grain, N s), shared
/// by each grain's volume in the cell (the step kernel: the part of the grain below z = 0 counts
/// in the first cell, the part above the top in the last), summed exactly over the ranks: the
/// same on every rank and for any number of ranks. Collective.
template <class Law>
std::vector<double> cell_impulses(const DistributedSystem<Law>& system,
                                  std::span<const double> impulse, std::size_t cells, double dz) {
  const dem::ParticleStore& g = system.grains();
  ExactSums sums(cells, -200, 10);  // impulses of N s: see DistributedSampler's window
  for (std::size_t i = 0; i < system.owned_count(); ++i) {
    if (impulse[i] == 0.0) continue;
    const double z = g.position.z[i];
    const double r = g.radius[i];
    const double scale = impulse[i] / constants::sphere_volume(r);
    const auto first = static_cast<std::size_t>(
        std::clamp(std::floor((z - r) / dz), 0.0, static_cast<double>(cells) - 1.0));
    const auto last = static_cast<std::size_t>(
        std::clamp(std::floor((z + r) / dz), 0.0, static_cast<double>(cells) - 1.0));
    double below = 0.0;  // all of the grain below the first cell's top goes to the first cell
    for (std::size_t c = first; c < last; ++c) {
      const double cap = averaging::sphere_volume_below(z, r, static_cast<double>(c + 1) * dz);
      sums.add(c, (cap - below) * scale);
      below = cap;
    }
    sums.add(last, (constants::sphere_volume(r) - below) * scale);
  }
  system.reduce(sums);
  std::vector<double> out(cells);
  for (std::size_t c = 0; c < cells; ++c)
    out[c] = sums.value(c);
  return out;
}

}  // namespace bedload::mpi
