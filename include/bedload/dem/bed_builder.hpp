#pragma once
/// \file
/// \brief The paper's initial state: a rough bed of fixed grains, a loose cloud of mobile
/// grains above it, and their deposition under gravity.

#include <algorithm>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/random.hpp>
#include <bedload/dem/grain_sizes.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

namespace bedload::dem {

/// \brief What build_bed() makes. Lengths in m.
struct BedParameters {
  /// \brief Grain diameter d, m: of the fixed grains, of the mobile ones unless classes or a
  /// distribution are given, and the unit of `layers` (the median of a lognormal distribution).
  double diameter = 0.006;
  /// \brief Grain density ρ_p, kg/m³.
  double density = 2500.0;
  /// \brief Periodic length l_x, m.
  double length_x = 30 * 0.006;
  /// \brief Periodic length l_y, m.
  double length_y = 30 * 0.006;
  /// \brief Number of mobile layers N (may be fractional).
  double layers = 10.0;
  /// \brief Packing fraction φ_max used to turn layers into a grain count.
  double phi_max = 0.61;
  /// \brief Mobile grains, if not 0; 0 (the default) counts them from the layers.
  std::uint64_t mobile_grains = 0;
  /// \brief Fixed grains sit at a random height within ±roughness × d about z = 0.
  double roughness = 0.5;
  /// \brief Mobile diameters are uniform in d (1 ± diameter_spread); 0 for a monodisperse bed.
  /// The fixed grains keep the mean diameter.
  double diameter_spread = 0.0;
  /// \brief Size classes of the mobile grains (grain_sizes.hpp); empty for one size. Their
  /// counts come from their layers or shares (GrainClass), not from `layers` or `mobile_grains`.
  std::vector<GrainClass> classes;
  /// \brief A continuous distribution of the mobile diameters instead (none by default): grains
  /// are drawn until their volume is that of `layers` layers of d.
  SizeDistributionParameters distribution;
  /// \brief Spacing of the loose cloud's lattice, in largest diameters (> 1).
  double cloud_spacing = 1.2;
  /// \brief Seed of every random choice; record it with the results.
  std::uint64_t seed = 1;
};

/// \brief Number of grains of each class of \p p (GrainClass), in the order of p.classes.
inline std::vector<std::size_t> class_grain_counts(const BedParameters& p) {
  std::vector<std::size_t> counts;
  const double area = p.phi_max * p.length_x * p.length_y;
  for (const GrainClass& c : p.classes) {
    const double volume =
        c.share > 0.0 ? c.share * p.layers * area * p.diameter : c.layers * area * c.diameter;
    counts.push_back(static_cast<std::size_t>(
        std::llround(volume / (constants::pi * c.diameter * c.diameter * c.diameter / 6.0))));
  }
  return counts;
}

/// \brief The mobile grains' thickness at φ_max, in d: p.layers, or for classes that give
/// layers Σ layers_i d_i / d (mobile_thickness()).
inline double mobile_layers(const BedParameters& p) {
  return mobile_thickness(p.classes, p.layers, p.diameter);
}

/// \brief Whether \p p's mobile grains come from size classes or a distribution.
inline bool sized(const BedParameters& p) noexcept {
  return !p.classes.empty() || p.distribution.kind != SizeDistribution::none;
}

/// \brief The mobile grains' diameters of \p p, in groups that fill the cloud from the bottom,
/// each from a new lattice layer: for classes, the `mixed` ones shuffled together, then each
/// `top` class in turn (its grains shuffled); for a distribution, one group of diameters drawn
/// until their volume first reaches layers φ_max l_x l_y d (to the nearest half grain); none
/// for a bed of one size. Seeded by p.seed, on a stream of its own.
inline std::vector<std::vector<double>> mobile_diameter_groups(const BedParameters& p) {
  std::vector<std::vector<double>> groups;
  Random rng(p.seed ^ 0x5EED5EED5EED5EEDull);
  auto shuffle = [&](std::vector<double>& g) {
    for (std::size_t k = g.size(); k > 1; --k)
      std::swap(g[k - 1], g[rng.below(k)]);
  };
  if (!p.classes.empty()) {
    const std::vector<std::size_t> counts = class_grain_counts(p);
    std::vector<double> mixed;
    for (std::size_t k = 0; k < p.classes.size(); ++k) {
      if (p.classes[k].placement == Placement::mixed)
        mixed.insert(mixed.end(), counts[k], p.classes[k].diameter);
    }
    if (!mixed.empty()) shuffle(groups.emplace_back(std::move(mixed)));
    for (std::size_t k = 0; k < p.classes.size(); ++k) {
      if (p.classes[k].placement == Placement::top && counts[k] > 0)
        groups.emplace_back(counts[k], p.classes[k].diameter);
    }
    return groups;
  }
  if (p.distribution.kind != SizeDistribution::none) {
    const double target = p.layers * p.phi_max * p.length_x * p.length_y * p.diameter;
    std::vector<double>& g = groups.emplace_back();
    double volume = 0.0;
    for (;;) {
      const double d = draw_diameter(p.distribution, p.diameter, rng);
      const double v = constants::pi * d * d * d / 6.0;
      if (volume + 0.5 * v > target) break;
      g.push_back(d);
      volume += v;
    }
  }
  return groups;
}

/// \brief All of mobile_diameter_groups(), in order.
inline std::vector<double> mobile_diameters(const BedParameters& p) {
  std::vector<double> out;
  for (const auto& g : mobile_diameter_groups(p))
    out.insert(out.end(), g.begin(), g.end());
  return out;
}

/// \brief Number of mobile grains for \p p: its mobile_grains if set, else
/// N φ_max l_x l_y d / (π d³/6), rounded; for classes or a distribution, their count
/// (mobile_diameters()).
inline std::size_t mobile_grain_count(const BedParameters& p) {
  if (sized(p)) return mobile_diameters(p).size();
  if (p.mobile_grains > 0) return static_cast<std::size_t>(p.mobile_grains);
  const double d = p.diameter;
  return static_cast<std::size_t>(std::llround(p.layers * p.phi_max * p.length_x * p.length_y * d /
                                               (constants::pi * d * d * d / 6.0)));
}

/// \brief Validate \p p; throws ParameterError naming the first bad parameter.
inline void validate(const BedParameters& p) {
  require_positive("diameter", p.diameter);
  require_positive("density", p.density);
  require_positive("length_x", p.length_x);
  require_positive("length_y", p.length_y);
  require_non_negative("layers", p.layers);
  require_in_range("phi_max", p.phi_max, 0.0, 1.0, Bounds::open);
  require_in_range("roughness", p.roughness, 0.0, 0.5);
  require_in_range("diameter_spread", p.diameter_spread, 0.0, 1.0, Bounds::right_open);
  if (!(p.cloud_spacing > 1.0 && std::isfinite(p.cloud_spacing))) {
    throw_parameter_error("cloud_spacing", p.cloud_spacing, "> 1 (largest diameters)");
  }
  if (p.length_x < p.diameter) throw_parameter_error("length_x", p.length_x, ">= diameter");
  if (p.length_y < p.diameter) throw_parameter_error("length_y", p.length_y, ">= diameter");
  if (p.classes.size() > SizeClasses::max_classes) {
    throw_parameter_error("classes", static_cast<double>(p.classes.size()),
                          "at most " + std::to_string(SizeClasses::max_classes));
  }
  validate_sizes(p.classes, p.distribution, "classes");
  if (p.diameter_spread > 0.0 && sized(p)) {
    throw_parameter_error("diameter_spread", p.diameter_spread,
                          "0 with grain classes or a size distribution");
  }
}

/// \brief The largest mobile diameter \p p can give, m.
inline double largest_diameter(const BedParameters& p) {
  return largest_diameter(p.classes, p.distribution, p.diameter * (1.0 + p.diameter_spread));
}

/// \brief Build the rough bed and the loose cloud.
///
/// Rough bed: the periodic area is cut into squares of side close to d (round(l/d) per
/// direction) and each holds one fixed grain of diameter d at its centre in x and y and at a
/// random height within ±roughness × d. Adjacent fixed grains are at least one square apart,
/// so they never overlap, and a mobile grain of diameter d cannot fall between them.
/// Cloud: the mobile grains sit on a cubic lattice of spacing cloud_spacing × the largest
/// diameter, filled layer by layer upwards from one diameter above the highest fixed grain,
/// in a random order of lattice sites and with a random jitter that leaves every pair apart.
/// Each group of mobile_diameter_groups() (a `top` class) starts a lattice layer of its own, so
/// that it falls onto the grains below it.
///
/// \p keep(index, centre, fixed) is asked of every grain in turn, in the order of the whole
/// bed: the store holds only those it keeps, each with its index in the whole bed as its id, so
/// that each rank of a decomposed run builds its share of a bed too large for one memory, with
/// the bits of the whole one.
template <class Keep>
ParticleStore build_bed(const BedParameters& p, Keep&& keep);

/// \brief The filter of the whole bed (a filter with a true `every_grain` keeps every grain, and
/// build_bed() reserves the whole bed's memory for it).
struct KeepEveryGrain {
  /// \brief Every grain is kept.
  static constexpr bool every_grain = true;
  /// \brief Every grain.
  constexpr bool operator()(std::int64_t /*index*/, const Vec3& /*centre*/,
                            bool /*fixed*/) const noexcept {
    return true;
  }
};

template <class Keep>
ParticleStore build_bed(const BedParameters& p, Keep&& keep) {
  validate(p);
  Random rng(p.seed);
  const double d = p.diameter;
  const bool by_size = sized(p);
  const auto groups = by_size ? mobile_diameter_groups(p) : std::vector<std::vector<double>>{};
  std::size_t n_mobile = by_size ? 0 : mobile_grain_count(p);
  for (const auto& g : groups)
    n_mobile += g.size();
  const std::size_t nx_fixed = std::max<std::size_t>(1, std::llround(p.length_x / d));
  const std::size_t ny_fixed = std::max<std::size_t>(1, std::llround(p.length_y / d));
  ParticleStore store;
  if constexpr (requires { std::decay_t<Keep>::every_grain; }) {
    if (std::decay_t<Keep>::every_grain) store.reserve(nx_fixed * ny_fixed + n_mobile);
  }
  std::int64_t index = 0;  // in the whole bed
  const auto add = [&](const Vec3& centre, double radius, bool is_fixed) {
    if (keep(index, centre, is_fixed)) {
      store.add(centre, radius, p.density, is_fixed);
      store.id.back() = index;
    }
    ++index;
  };

  const double sx = p.length_x / nx_fixed;
  const double sy = p.length_y / ny_fixed;
  double top = -1e300;
  for (std::size_t j = 0; j < ny_fixed; ++j) {
    for (std::size_t i = 0; i < nx_fixed; ++i) {
      const double z = rng.uniform(-p.roughness, p.roughness) * d;
      add(Vec3((i + 0.5) * sx, (j + 0.5) * sy, z), 0.5 * d, true);
      top = std::max(top, z);
    }
  }

  const double d_max = largest_diameter(p);
  const double spacing = p.cloud_spacing * d_max;
  const std::size_t nx = std::max<std::size_t>(1, static_cast<std::size_t>(p.length_x / spacing));
  const std::size_t ny = std::max<std::size_t>(1, static_cast<std::size_t>(p.length_y / spacing));
  const double cx = p.length_x / nx;
  const double cy = p.length_y / ny;
  // Jitter of each centre: a quarter of the free room on each side keeps all pairs apart.
  const double jitter_x = 0.25 * (cx - d_max);
  const double jitter_y = 0.25 * (cy - d_max);
  const double jitter_z = 0.25 * (spacing - d_max);
  const std::size_t per_layer = nx * ny;
  std::vector<std::size_t> order(per_layer);
  const double z0 = top + d + 0.5 * d_max;
  // Fills whole lattice layers from the next one up with \p count grains of \p diameters (null:
  // the bed's one size, with its spread).
  std::size_t layer = 0;
  auto fill = [&](std::size_t count, const double* diameters) {
    for (std::size_t placed = 0; placed < count; ++layer) {
      for (std::size_t k = 0; k < per_layer; ++k)
        order[k] = k;
      for (std::size_t k = per_layer; k > 1; --k)
        std::swap(order[k - 1], order[rng.below(k)]);
      for (std::size_t k = 0; k < per_layer && placed < count; ++k, ++placed) {
        const std::size_t site = order[k];
        const double x = (site % nx + 0.5) * cx + rng.uniform(-jitter_x, jitter_x);
        const double y = (site / nx + 0.5) * cy + rng.uniform(-jitter_y, jitter_y);
        const double z = z0 + layer * spacing + rng.uniform(-jitter_z, jitter_z);
        const double diameter =
            diameters ? diameters[placed] : d * (1.0 + p.diameter_spread * rng.uniform(-1.0, 1.0));
        add(Vec3(x, y, z), 0.5 * diameter, false);
      }
    }
  };
  if (by_size) {
    for (const std::vector<double>& group : groups)
      fill(group.size(), group.data());
  } else {
    fill(n_mobile, nullptr);
  }
  return store;
}

/// \brief The whole bed of \p p (see the filtered build_bed()).
inline ParticleStore build_bed(const BedParameters& p) {
  return build_bed(p, KeepEveryGrain{});
}

/// \brief Static granular pressure at the bottom of \p layers mobile layers of packing
/// \p phi_max: (ρ_p − ρ_f) φ_max N d g cos α, Pa (ρ_f = 0 for a dry bed).
inline double bottom_pressure(double layers, double phi_max, double diameter, double density,
                              double fluid_density, double gravity, double slope) {
  return (density - fluid_density) * phi_max * layers * diameter * gravity * std::cos(slope);
}

/// \brief The default normal stiffness of a bed: the rigid-grain rule
/// k_n = 10⁴ P_max d (contact::rigid_grain_stiffness), with P_max the static pressure at the
/// bottom of the mobile layers of \p bed (bottom_pressure()). \p fluid_density is 0 for a dry
/// bed; gravity in m/s², slope in rad.
inline double default_normal_stiffness(const BedParameters& bed, double fluid_density = 0.0,
                                       double gravity = constants::standard_gravity,
                                       double slope = 0.0) {
  validate(bed);
  require_non_negative("fluid_density", fluid_density);
  if (!(fluid_density < bed.density)) {
    throw_parameter_error("fluid_density", fluid_density,
                          "< grain density " + detail::format_value(bed.density) + " kg/m^3");
  }
  const double thickness = mobile_layers(bed);
  const double layers = thickness > 1.0 ? thickness : 1.0;  // one layer at least
  return contact::rigid_grain_stiffness(bottom_pressure(layers, bed.phi_max, bed.diameter,
                                                        bed.density, fluid_density, gravity, slope),
                                        bed.diameter);
}

/// \brief How deposit() settles the cloud.
struct DepositionParameters {
  /// \brief Numerical damping λ during the first phase (the peer notes' 0.2).
  double damping = 0.2;
  /// \brief The bed counts as settled when the mean kinetic energy per mobile grain is below
  /// threshold × m g d (m and d of the mean grain).
  double kinetic_energy_threshold = 1e-6;
  /// \brief Longest simulated time allowed for each phase, s.
  double max_time = 10.0;
  /// \brief Simulated time between two checks of the kinetic energy, s.
  double check_interval = 0.01;
  /// \brief > 0: the damped phase lasts exactly this long, s, and no settling is waited for
  /// (no undamped phase): the protocol of the published Yade scripts, whose grains fall with
  /// damping 0.2 for √(2H/(g cos α)), H the fluid height, before the flow starts on a bed not
  /// yet at rest. 0 (the default): each phase lasts until the bed has settled.
  double damped_duration = 0.0;
};

/// \brief What deposit() did.
struct DepositionReport {
  /// \brief Simulated time spent with damping, s.
  double damped_time = 0.0;
  /// \brief Simulated time spent without damping, s.
  double undamped_time = 0.0;
  /// \brief Mean kinetic energy per mobile grain at the end, J.
  double final_kinetic_energy = 0.0;
};

/// \brief Let the grains of \p system fall and settle: first with numerical damping until
/// the kinetic energy is below the threshold, then with the damping off until it is below
/// the threshold again. \p external adds forces each step as in System::step() (for example
/// buoyancy and drag in still water). Throws StateError if either phase exceeds max_time.
template <class System, class External = NoExternalForce>
DepositionReport deposit(System& system, const DepositionParameters& p = {},
                         External&& external = {}) {
  require_in_range("damping", p.damping, 0.0, 1.0, Bounds::right_open);
  require_positive("kinetic_energy_threshold", p.kinetic_energy_threshold);
  require_positive("max_time", p.max_time);
  require_positive("check_interval", p.check_interval);
  require_non_negative("damped_duration", p.damped_duration);
  const ParticleStore& grains = system.particles();
  const std::size_t n_mobile = std::max<std::size_t>(1, grains.mobile_count());
  double mass = 0.0;
  double diameter = 0.0;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    if (grains.fixed[i]) continue;
    mass += grains.mass[i];
    diameter += 2.0 * grains.radius[i];
  }
  mass /= n_mobile;
  diameter /= n_mobile;
  const double g = std::max(system.domain().gravity_magnitude(), 1e-300);
  const double threshold = p.kinetic_energy_threshold * mass * g * diameter;
  const auto steps_per_check =
      static_cast<std::size_t>(std::max(1.0, std::ceil(p.check_interval / system.time_step())));

  DepositionReport report;
  auto settle = [&](double& elapsed) {
    const double start = system.time();
    // At least one check interval, so that a cloud released at rest has started to fall.
    do {
      system.run(steps_per_check, external);
      system.check_state();
      elapsed = system.time() - start;
      if (elapsed > p.max_time) {
        throw StateError("bedload: the bed did not settle within max_time = " +
                         detail::format_value(p.max_time) + " s (kinetic energy per grain " +
                         detail::format_value(system.particles().kinetic_energy() / n_mobile) +
                         " J, threshold " + detail::format_value(threshold) + " J)");
      }
    } while (system.particles().kinetic_energy() / n_mobile > threshold);
  };
  const double previous = system.local_damping();
  system.set_local_damping(p.damping);
  if (p.damped_duration > 0.0) {
    const double start = system.time();
    const auto steps =
        static_cast<std::size_t>(std::llround(p.damped_duration / system.time_step()));
    system.run(std::max<std::size_t>(1, steps), external);
    system.check_state();
    system.set_local_damping(previous);
    report.damped_time = system.time() - start;
    report.final_kinetic_energy = system.particles().kinetic_energy() / n_mobile;
    return report;
  }
  settle(report.damped_time);
  system.set_local_damping(0.0);
  settle(report.undamped_time);
  system.set_local_damping(previous);
  report.final_kinetic_energy = system.particles().kinetic_energy() / n_mobile;
  return report;
}

}  // namespace bedload::dem
