#pragma once
/// \file
/// \brief Depth profiles of one instant (paper §2.3 and Eq. 10): solid fraction, grain
/// velocity, drag, velocity fluctuations and the particle stress tensor, per slab.

#include <Eigen/Core>
#include <algorithm>
#include <bedload/averaging/concepts.hpp>
#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/simd.hpp>
#include <bedload/dem/grain_sizes.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

BEDLOAD_SIMD_KERNELS_BEGIN

namespace bedload::averaging {

/// \brief A 3×3 tensor, SI units.
using Tensor = Eigen::Matrix3d;

/// \brief Per-slab fields; an instantaneous sample, a time average or its standard error.
///
/// Sign convention (one everywhere): σ is the particle stress tensor of Eq. 10, negative in
/// compression; the granular pressure is P = −σ_zz > 0 and the shear stress τ_xz = σ_xz, which is
/// positive when the layers above are dragged downstream (+x) over those below (paper, Fig. 1).
struct Profile {
  /// \brief Solid volume in each slab, m³.
  std::vector<double> volume;
  /// \brief Solid fraction φ.
  std::vector<double> phi;
  /// \brief Volume-weighted grain velocity ⟨v⟩ˢ, m/s.
  std::vector<Vec3> velocity;
  /// \brief Streamwise drag per unit volume n⟨f_x⟩ˢ, N/m³.
  std::vector<double> drag;
  /// \brief Volume-weighted velocity fluctuations ⟨v′v′⟩, m²/s² (its trace/3 is the granular
  /// temperature).
  std::vector<Tensor> fluctuation;
  /// \brief Number of grain centres in each slab.
  std::vector<double> centres;
  /// \brief Kinetic part of σ, −(1/V) Σ m v′v′, Pa.
  std::vector<Tensor> kinetic_stress;
  /// \brief Contact part of σ, −(1/V) Σ f b, Pa.
  std::vector<Tensor> contact_stress;

  /// \brief Empty fields for \p n slabs.
  explicit Profile(std::size_t n = 0) { reset(n); }

  /// \brief Every field zero for \p n slabs, keeping the arrays' memory where it suffices.
  void reset(std::size_t n) {
    volume.assign(n, 0.0);
    phi.assign(n, 0.0);
    velocity.assign(n, Vec3::Zero());
    drag.assign(n, 0.0);
    fluctuation.assign(n, Tensor::Zero());
    centres.assign(n, 0.0);
    kinetic_stress.assign(n, Tensor::Zero());
    contact_stress.assign(n, Tensor::Zero());
  }

  /// \brief Number of slabs.
  [[nodiscard]] std::size_t size() const noexcept { return phi.size(); }
  /// \brief Total stress σ of slab \p k, Pa.
  [[nodiscard]] Tensor stress(std::size_t k) const { return kinetic_stress[k] + contact_stress[k]; }
  /// \brief Granular pressure P = −σ_zz of slab \p k, Pa.
  [[nodiscard]] double pressure(std::size_t k) const { return 0.0 - stress(k)(2, 2); }
  /// \brief Shear stress τ_xz = σ_xz of slab \p k, Pa.
  [[nodiscard]] double shear_stress(std::size_t k) const { return stress(k)(0, 2); }

  /// \brief Write every field to a checkpoint.
  template <class Writer>
  void save(Writer& w) const {
    w.put(volume);
    w.put(phi);
    w.put_raw(velocity);
    w.put(drag);
    w.put_raw(fluctuation);
    w.put(centres);
    w.put_raw(kinetic_stress);
    w.put_raw(contact_stress);
  }
  /// \brief Restore what save() wrote; throws Error unless every field has \p slabs slabs.
  template <class Reader>
  void load(Reader& r, std::size_t slabs) {
    r.get(volume);
    r.get(phi);
    r.get_raw(velocity);
    r.get(drag);
    r.get_raw(fluctuation);
    r.get(centres);
    r.get_raw(kinetic_stress);
    r.get_raw(contact_stress);
    for (std::size_t n :
         {volume.size(), phi.size(), velocity.size(), drag.size(), fluctuation.size(),
          centres.size(), kinetic_stress.size(), contact_stress.size()}) {
      if (n != slabs) throw Error("bedload: checkpoint's profile does not match this run's grid");
    }
  }
};

/// \brief The mean grain velocity of \p p (on \p grid) at height \p z: linear between the slab
/// centres, the end slabs' below the first centre and above the last.
[[nodiscard]] inline Vec3 mean_velocity_at(const SlabGrid& grid, const Profile& p,
                                           double z) noexcept {
  const std::size_t n = grid.size();
  const double s = (z - grid.bottom()) / grid.dz() - 0.5;
  if (s <= 0.0 || n == 1) return p.velocity[0];
  const auto k = static_cast<std::size_t>(s);
  if (k + 1 >= n) return p.velocity[n - 1];
  const double t = s - static_cast<double>(k);
  return (1.0 - t) * p.velocity[k] + t * p.velocity[k + 1];
}

/// \brief How a contact's f b is shared among the slabs.
enum class ContactSharing {
  /// \brief In proportion to the length of the branch vector inside each slab (the classic
  /// choice; exact for the step kernel).
  branch_length,
  /// \brief By the kernel's own weight of a grain-sized sphere slid along the branch,
  /// ∫₀¹ W(z₁ + s b_z)/V ds: the same weighting as the grains' mass and body forces, so the
  /// divergence of the averaged stress balances the averaged forces exactly, and the mixture
  /// momentum balance (Eq. 12) closes without the O(d²) smoothing mismatch that the length share
  /// leaves where the profiles bend (about 1 Pa at the bed surface of a θ ≈ 0.25 run).
  grain_volume
};

/// \brief Computes the Profile of one instant with an AveragingKernel.
///
/// Every grain counts in each slab with the volume the kernel gives it there (fixed grains too,
/// unless `include_fixed` is off: they are part of the packing the fluid flows through). The
/// velocity of a slab is the volume-weighted mean of the grains in it; the fluctuation v′ of a
/// grain is taken relative to the mean velocity at the grain's own height (linear between slab
/// centres). A contact's f b is shared among the slabs its branch vector crosses, in proportion
/// to the length inside each (kernel-weighted for a smooth kernel).
template <AveragingKernel Kernel>
class ProfileSampler {
 public:
  /// \brief Sample on \p grid over the periodic area \p area (m²).
  ProfileSampler(const SlabGrid& grid, double area, const Kernel& kernel = {},
                 bool include_fixed = true, ContactSharing sharing = ContactSharing::branch_length)
      : m_grid(grid),
        m_area(area),
        m_kernel(kernel),
        m_include_fixed(include_fixed),
        m_sharing(sharing) {
    require_positive("area", area);
    kernel.validate();
  }

  /// \brief The grid.
  [[nodiscard]] const SlabGrid& grid() const noexcept { return m_grid; }
  /// \brief The kernel.
  [[nodiscard]] const Kernel& kernel() const noexcept { return m_kernel; }

  /// \brief The profiles of \p grains now. \p drag_x: each grain's streamwise drag (N), or
  /// empty; \p contacts: the contacts of this instant, or null for no contact stress. Throws
  /// ParameterError if a grain's reach leaves the grid.
  Profile sample(const dem::ParticleStore& grains, std::span<const double> drag_x = {},
                 const ContactRecorder* contacts = nullptr) const {
    return sample_of<false>(grains, drag_x, contacts, nullptr);
  }

  /// \brief The profiles of the mobile grains of size class \p k of \p classes now, beside the
  /// mixture's \p mixture (sample() of the same instant): φ_k, ⟨v⟩_k (the class's own mean),
  /// its drag, and its part of the stress. The kinetic stress and ⟨v′v′⟩_k take v′ about the
  /// mixture's mean velocity, and a contact counts half for each of its grains in the class
  /// (the contacts recorded with ContactRecorder::set_classes(&classes)), so that the classes'
  /// φ, drag and stresses sum to those of sample() without the fixed grains.
  Profile sample_class(const dem::ParticleStore& grains, std::span<const double> drag_x,
                       const ContactRecorder* contacts, const dem::SizeClasses& classes,
                       std::size_t k, const Profile& mixture) const {
    if (contacts && contacts->labels().size() != contacts->records().size()) {
      throw ParameterError("contacts", "recorded without classes",
                           "recorded with ContactRecorder::set_classes()");
    }
    const Selection s{&classes, static_cast<std::uint8_t>(k), &mixture};
    return sample_of<true>(grains, drag_x, contacts, &s);
  }

 private:
  // The grains of one class, and the mixture's profile their fluctuations are taken about.
  struct Selection {
    const dem::SizeClasses* classes;
    std::uint8_t k;
    const Profile* mixture;
  };

  // Selected: whether \p selection picks a class (compiled out of the mixture's pass).
  template <bool Selected>
  Profile sample_of(const dem::ParticleStore& grains, std::span<const double> drag_x,
                    const ContactRecorder* contacts, const Selection* selection) const {
    const std::size_t n = m_grid.size();
    const double slab_volume = m_area * m_grid.dz();
    check_coverage(grains);
    // The grains (then the contacts) are cut into chunks, a number set by the grain count alone
    // (parallel::reduction_chunks()); each chunk sums into fields of its own and the chunks are
    // added in chunk order, so any thread count gives the same bits. The threads take whole
    // chunks.
    const int chunks = parallel::reduction_chunks(grains.size());
    const int threads = std::min(parallel::threads_for(grains.size()), chunks);
    m_parts.resize(static_cast<std::size_t>(chunks));
    const auto chunk_count = static_cast<std::size_t>(chunks);
    // Calls chunk(c) for the chunks of the calling thread.
    auto for_own_chunks = [&](auto&& chunk) {
      const int t = parallel::thread_index();
      const int team = parallel::team_size();
      const auto last = static_cast<int>(parallel::block_begin(chunk_count, t + 1, team));
      for (auto c = static_cast<int>(parallel::block_begin(chunk_count, t, team)); c < last; ++c)
        chunk(c);
    };
    BEDLOAD_OMP(parallel num_threads(threads)) {
      for_own_chunks([&](int c) {
        Profile& part = m_parts[static_cast<std::size_t>(c)].profile;
        part.reset(n);
        std::vector<Weight>& weights = m_parts[static_cast<std::size_t>(c)].weights;
        weights.clear();
        const std::size_t end = parallel::block_begin(grains.size(), c + 1, chunks);
        for (std::size_t i = parallel::block_begin(grains.size(), c, chunks); i < end; ++i) {
          if (grains.fixed[i] && !m_include_fixed) continue;
          if constexpr (Selected) {
            if (selection->classes->label(grains.radius[i], grains.fixed[i] != 0) != selection->k)
              continue;
          }
          const double z = grains.position.z[i];
          const double r = grains.radius[i];
          const double reach = m_kernel.reach(r);
          const Vec3 v = grains.velocity[i];
          // The grain's drag per unit of its volume, shared by the volume in each slab.
          const double f = drag_x.empty() ? 0.0 : drag_x[i] / constants::sphere_volume(r);
          part.centres[m_grid.index(z)] += 1.0;
          const std::size_t k_first = m_grid.index(z - reach);
          double below = cumulative_volume(z, r, m_grid.lower(k_first));
          for (std::size_t k = k_first; k <= m_grid.index(z + reach); ++k) {
            double w;
            if constexpr (has_cumulative_volume) {
              // Walk the boundaries once: the weight is the difference of the cumulative volumes.
              const double next = m_kernel.volume_below(z, r, m_grid.lower(k) + m_grid.dz());
              w = next - below;
              below = next;
            } else {
              w = m_kernel.volume(z, r, m_grid.lower(k), m_grid.lower(k) + m_grid.dz());
            }
            if (w == 0.0) continue;
            weights.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(k), w});
            part.volume[k] += w;
            part.velocity[k] += w * v;
            part.drag[k] += w * f;
          }
        }
      });
    }
    Profile out(n);
    for (const ChunkPart& chunk : m_parts) {
      const Profile& part = chunk.profile;
      for (std::size_t k = 0; k < n; ++k) {
        out.centres[k] += part.centres[k];
        out.volume[k] += part.volume[k];
        out.velocity[k] += part.velocity[k];
        out.drag[k] += part.drag[k];
      }
    }
    for (std::size_t k = 0; k < n; ++k) {
      out.phi[k] = out.volume[k] / slab_volume;
      out.drag[k] /= slab_volume;
      if (out.volume[k] > 0.0) out.velocity[k] /= out.volume[k];
    }
    // Fluctuations about the mean velocity at each grain's height, and the contact stress (the
    // records cut into as many chunks, each added to the fields of the grains' chunk of its
    // index).
    const std::size_t records = contacts ? contacts->records().size() : 0;
    BEDLOAD_OMP(parallel num_threads(threads)) {
      for_own_chunks([&](int c) {
        ChunkPart& chunk = m_parts[static_cast<std::size_t>(c)];
        Profile& part = chunk.profile;
        // A grain's weights are consecutive: its v′ ⊗ v′ and m/(V_p V_slab) are formed once.
        std::size_t grain = std::numeric_limits<std::size_t>::max();
        Tensor vv = Tensor::Zero();
        double kinetic_scale = 0.0;
        for (const auto& [i, k, w] : chunk.weights) {
          if (i != grain) {
            grain = i;
            const Vec3 vp =
                grains.velocity[i] -
                mean_velocity_at(Selected ? *selection->mixture : out, grains.position.z[i]);
            vv = vp * vp.transpose();
            kinetic_scale =
                grains.mass[i] / (constants::sphere_volume(grains.radius[i]) * slab_volume);
          }
          part.fluctuation[k] += w * vv;
          part.kinetic_stress[k] -= (w * kinetic_scale) * vv;
        }
        if (contacts) {
          add_contact_stress<Selected>(*contacts, parallel::block_begin(records, c, chunks),
                                       parallel::block_begin(records, c + 1, chunks), part,
                                       slab_volume, selection);
        }
      });
    }
    for (const ChunkPart& chunk : m_parts) {
      const Profile& part = chunk.profile;
      for (std::size_t k = 0; k < n; ++k) {
        out.fluctuation[k] += part.fluctuation[k];
        out.kinetic_stress[k] += part.kinetic_stress[k];
        out.contact_stress[k] += part.contact_stress[k];
      }
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (out.volume[k] > 0.0) out.fluctuation[k] /= out.volume[k];
    }
    return out;
  }

  // A grain's volume in a slab (16 bytes: a sample of the paper bed holds about 3.5e5).
  struct Weight {
    std::uint32_t grain;
    std::uint32_t slab;
    double volume;
  };

  // One chunk's share of a sample, on cache lines of its own: each push_back of a chunk's
  // weights writes the vector's end pointer, and with the threads' vectors side by side in one
  // array two cores take that line from each other at every slab (false sharing, enough to
  // make two threads slower than one).
  struct alignas(64) ChunkPart {
    Profile profile;
    std::vector<Weight> weights;
  };

  static constexpr bool has_cumulative_volume = requires(const Kernel& k, double z) {
    k.volume_below(z, z, z);
  };
  static constexpr bool has_packed_volume = requires(const Kernel& k, double z, simd::Pack p) {
    k.volume_below_lanes(z, z, p, p);
  };
  static constexpr bool has_cumulative_segment = requires(const Kernel& k, double z) {
    k.segment_below(z, z, z, z);
  };

  [[nodiscard]] double cumulative_volume(double z, double r, double at) const noexcept {
    if constexpr (has_cumulative_volume) {
      return m_kernel.volume_below(z, r, at);
    } else {
      return 0.0;
    }
  }

  void check_coverage(const dem::ParticleStore& grains) const {
    for (std::size_t i = 0; i < grains.size(); ++i) {
      if (grains.fixed[i] && !m_include_fixed) continue;
      const double z = grains.position.z[i];
      const double reach = m_kernel.reach(grains.radius[i]);
      if (!(z - reach >= m_grid.bottom() && z + reach <= m_grid.top())) {
        throw ParameterError("slab grid",
                             "[" + detail::format_value(m_grid.bottom()) + ", " +
                                 detail::format_value(m_grid.top()) + "] m",
                             "covering grain " + std::to_string(grains.id[i]) +
                                 " at z = " + detail::format_value(z) + " m (reach " +
                                 detail::format_value(reach) + " m)");
      }
    }
  }

  [[nodiscard]] Vec3 mean_velocity_at(const Profile& p, double z) const noexcept {
    return averaging::mean_velocity_at(m_grid, p, z);
  }

  // Nodes and weights of the 8-point Gauss–Legendre rule on [0, 1].
  static constexpr double gauss_nodes[8] = {
      0.0198550717512319, 0.1016667612931866, 0.2372337950418355, 0.4082826787521751,
      0.5917173212478249, 0.7627662049581645, 0.8983332387068134, 0.9801449282487681};
  static constexpr double gauss_weights[8] = {
      0.0506142681451881, 0.1111905172266872, 0.1568533229389436, 0.1813418916891810,
      0.1813418916891810, 0.1568533229389436, 0.1111905172266872, 0.0506142681451881};

  // The slab shares of the sphere of radius \p radius centred at \p zq, times \p scale, added to
  // share[0 …] for slabs k_first … k_last: each the kernel's volume below the slab's top minus
  // that below its bottom, with width_of<T> slabs at a time when the kernel can take packs
  // (T = double: one at a time), the same bits either way.
  template <class T>
  void walk_node(double zq, double radius, double scale, std::size_t k_first, std::size_t k_last,
                 double* share) const noexcept {
    const auto walk = [&](const auto& cap) noexcept {
      double first_bottom;
      cap(m_grid.lower(k_first), first_bottom);
      add_slab_differences<T>(cap, m_grid.bottom(), m_grid.dz(), k_first, k_last + 1, first_bottom,
                              scale, share);
    };
    if constexpr (has_packed_volume) {
      walk(PackedCap{m_kernel, zq, radius});
    } else {
      walk([&](double plane, double& v) noexcept { v = m_kernel.volume_below(zq, radius, plane); });
    }
  }

  // The kernel's volume below planes in lanes, of the sphere of radius r centred at zc.
  // Always inlined, unlike a lambda: GCC would otherwise keep the packs' selects out of line
  // in the dispatched copy, a call per slab boundary.
  struct PackedCap {
    const Kernel& kernel;
    double zc;
    double r;
    template <class U>
    BEDLOAD_INLINE void operator()(const U& plane, U& v) const noexcept {
      kernel.volume_below_lanes(zc, r, plane, v);
    }
  };

  // Half a contact for each of its grains in class \p k.
  static double class_part(const ContactRecorder& contacts, std::size_t r, std::uint8_t k) {
    const auto& ab = contacts.labels()[r];
    return 0.5 * ((ab[0] == k ? 1.0 : 0.0) + (ab[1] == k ? 1.0 : 0.0));
  }

  template <bool Selected>
  void add_contact_stress(const ContactRecorder& contacts, std::size_t first, std::size_t last,
                          Profile& out, double slab_volume, const Selection* selection) const {
    std::vector<double> share_scratch;
    const std::size_t width = simd::dispatch_width();
    for (std::size_t r = first; r < last; ++r) {
      const ContactRecord& c = contacts.records()[r];
      // A class's part: half the contact for each of its grains in the class.
      const double part = Selected ? class_part(contacts, r, selection->k) : 1.0;
      if (Selected && part == 0.0) continue;
      const double za = c.z1;
      const double zb = c.z1 + c.branch.z();
      const bool by_volume = m_sharing == ContactSharing::grain_volume;
      const double margin =
          by_volume ? m_kernel.reach(c.radius) : m_kernel.reach(c.radius) - c.radius;
      // f ⊗ b over the slab volume, formed once per contact (not once per slab it reaches).
      const Tensor fb = Selected ? Tensor(part * c.force * c.branch.transpose() / slab_volume)
                                 : Tensor(c.force * c.branch.transpose() / slab_volume);
      const std::size_t k_lo = m_grid.index(std::min(za, zb) - margin);
      const std::size_t k_hi = m_grid.index(std::max(za, zb) + margin);
      if constexpr (has_cumulative_volume) {
        if (by_volume) {
          // 8-point Gauss–Legendre along the branch; for every node the slab weights of the
          // sliding sphere sum to its volume, so the shares sum to 1 exactly. Each node's
          // sphere is walked over the slabs it reaches only, boundary by boundary.
          share_scratch.assign(k_hi - k_lo + 1, 0.0);
          const double v = constants::sphere_volume(c.radius);
          const double reach = m_kernel.reach(c.radius);
          for (int q = 0; q < 8; ++q) {
            const double zq = za + gauss_nodes[q] * (zb - za);
            const std::size_t k_first = std::max(k_lo, m_grid.index(zq - reach));
            const std::size_t k_last = std::min(k_hi, m_grid.index(zq + reach));
            const double scale = gauss_weights[q] / v;
            double* share = share_scratch.data() + (k_first - k_lo);
            if constexpr (has_packed_volume) {
              simd::dispatch(width, [&]<class T>() noexcept {
                walk_node<T>(zq, c.radius, scale, k_first, k_last, share);
              });
            } else {
              walk_node<double>(zq, c.radius, scale, k_first, k_last, share);
            }
          }
          for (std::size_t k = k_lo; k <= k_hi; ++k) {
            const double share = share_scratch[k - k_lo];
            if (share != 0.0) out.contact_stress[k] -= share * fb;
          }
          continue;
        }
      }
      double segment_below = 0.0;
      if constexpr (has_cumulative_segment) {
        segment_below = m_kernel.segment_below(za, zb, m_grid.lower(k_lo), c.radius);
      }
      for (std::size_t k = k_lo; k <= k_hi; ++k) {
        const double lo = m_grid.lower(k);
        const double hi = lo + m_grid.dz();
        double share = 0.0;
        if (by_volume) {
          // 8-point Gauss–Legendre along the branch; for every node the slab weights of the
          // sliding sphere sum to its volume, so the shares sum to 1 exactly.
          const double v = constants::sphere_volume(c.radius);
          for (int q = 0; q < 8; ++q)
            share += gauss_weights[q] *
                     m_kernel.volume(za + gauss_nodes[q] * (zb - za), c.radius, lo, hi) / v;
        } else if constexpr (has_cumulative_segment) {
          const double next = m_kernel.segment_below(za, zb, hi, c.radius);
          share = next - segment_below;
          segment_below = next;
        } else {
          share = m_kernel.segment(za, zb, lo, hi, c.radius);
        }
        if (share != 0.0) out.contact_stress[k] -= share * fb;
      }
    }
  }

  SlabGrid m_grid;
  double m_area;
  Kernel m_kernel;
  bool m_include_fixed;
  ContactSharing m_sharing;
  mutable std::vector<ChunkPart> m_parts;
};

}  // namespace bedload::averaging

BEDLOAD_SIMD_KERNELS_END
