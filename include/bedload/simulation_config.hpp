#pragma once
/// \file
/// \brief SimulationConfig: every physical and numerical parameter of a bedload run, and the
/// choices it names (simulation_choices.hpp, and the contact model, lubrication and velocity
/// fluctuations of their axes).

#include <algorithm>
#include <array>
#include <bedload/contact/law.hpp>
#include <bedload/contact/stokes_restitution.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/fluid_properties.hpp>
#include <bedload/coupling/concepts.hpp>
#include <bedload/coupling/discrete_random_walk.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/grain_sizes.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <bedload/simulation_choices.hpp>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

namespace bedload {

/// \brief Every physical and numerical parameter of a bedload run, SI units.
struct SimulationConfig {
  /// \brief Grain diameter d, m: of every grain of a bed of one size; of a mixture's fixed
  /// grains, and the unit of the lengths given in d (box, water depth, layers, dz, skin,
  /// kernel width). q*, θ and I use the mixture's diameter instead (mixture_diameter()).
  double diameter = 0.006;
  /// \brief Grain density ρ_p, kg/m³.
  double particle_density = 2500.0;
  /// \brief Normal restitution coefficient e_n ∈ (0, 1].
  double restitution = 0.5;
  /// \brief Coulomb friction coefficient μ ≥ 0.
  double friction = 0.4;
  /// \brief k_t/k_n.
  double tangential_stiffness_ratio = 0.5;
  /// \brief k_n, N/m; 0 chooses the rigid-grain rule k_n = 10⁴ P_max d with the buoyant weight.
  double normal_stiffness = 0.0;
  /// \brief Which library contact law the configuration is for: the law's normal part refuses
  /// another (the rheometer instantiates the law named).
  contact::ContactModel contact_model = contact::ContactModel::linear_spring_dashpot;
  /// \brief E* of contact::HertzMindlin, Pa; 0 chooses the modulus whose Hertz force equals the
  /// rigid-grain rule's at an overlap of 10⁻⁴ d (contact::HertzSpring::from_config).
  double effective_modulus = 0.0;
  /// \brief Whether the contact law has a lubrication part (contact::LubricationModel): the
  /// law's parts refuse a configuration that names another (the rheometer instantiates the
  /// law named).
  contact::LubricationModel lubrication = contact::LubricationModel::none;
  /// \brief Roughness ε_r of the lubrication film, m; 0 chooses 10⁻³ diameter.
  double lubrication_roughness = 0.0;
  /// \brief Reach of the lubrication film, h_c/R*, in (0, 1].
  double lubrication_range = 0.1;
  /// \brief With `lubrication = stokes_restitution`: the f of e = e_dry f(St)
  /// (contact::StokesRestitutionDamping).
  contact::StokesCorrelation stokes_correlation = contact::StokesCorrelation::exponential;
  /// \brief St_c of the lubrication-theory f = 1 − St_c/St (> 0).
  double critical_stokes = 10.0;
  /// \brief β of the exponential f = exp(−β/St) (> 0; Legendre et al. 2006: 35).
  double stokes_decay = 35.0;
  /// \brief Mobile layers N: N φ_max l_x l_y d/(π d³/6) mobile grains (unless mobile_grains is
  /// set); the free surface stands (layers + water_depth) d above z = 0.
  double layers = 10.0;
  /// \brief Mobile grains, if not 0 (0, the default: from layers). Maurin et al. (2015) count
  /// their flume's grains as layers × l_x/d, one per diameter of channel and layer.
  std::uint64_t mobile_grains = 0;
  /// \brief Size classes of the mobile grains: the leading slots with a diameter > 0 are
  /// used (none by default: one size). Their counts come from their layers or shares
  /// (dem::GrainClass), not from `layers` or `mobile_grains`; the mobile layers' thickness is
  /// then mobile_layers() d.
  std::array<dem::GrainClass, dem::SizeClasses::max_classes> grain_classes{};
  /// \brief A continuous distribution of the mobile diameters instead (none by default; its
  /// median, for `lognormal`, is `diameter`): grains are drawn until their volume is that of
  /// `layers` layers of d.
  dem::SizeDistribution size_distribution = dem::SizeDistribution::none;
  /// \brief Smallest diameter of the distribution, m.
  double size_min = 0.0;
  /// \brief Largest diameter of the distribution, m.
  double size_max = 0.0;
  /// \brief σ of ln d of a lognormal distribution.
  double size_sigma = 0.0;
  /// \brief φ_max, the packing fraction that counts the grains and sets P_max of the stiffness
  /// rule (and the Li & Sawamoto length unless mixing_phi_max is set).
  double phi_max = 0.61;
  /// \brief φ_max of the mixing length (Eq. 5), in (0, 1), for a mixing-length policy that has
  /// one; NaN (the default): phi_max. The published Yade runs count the grains with 0.61 and
  /// leave HydroForceEngine's φ_max at 0.64 (docs/validation.md, "Side by side with Yade").
  double mixing_phi_max = std::numeric_limits<double>::quiet_NaN();
  /// \brief Where the Li & Sawamoto integral starts (fluid::LiSawamoto::Start).
  fluid::LiSawamoto::Start mixing_start = fluid::LiSawamoto::Start::wall;
  /// \brief Von Kármán constant κ of the mixing length (> 0).
  double kappa = constants::von_karman;
  /// \brief Width of an averaging kernel that has one (averaging::Gaussian), in d (> 0).
  double kernel_width = 0.5;
  /// \brief Inertial constant a of Eq. 7, C_D = (a + b/Re_p)(1 − φ)^−n, for the
  /// DallavalleRichardsonZaki drag (the paper's 0.4; Yade's code has 0.44).
  double drag_inertial = 0.4;
  /// \brief Viscous constant b of Eq. 7.
  double drag_viscous = 24.4;
  /// \brief Hindrance exponent n of Eq. 7.
  double drag_exponent = 3.1;
  /// \brief How the rigid-grain rule sets k_n when normal_stiffness is 0: `pair` gives the
  /// pair k_n = 10⁴ P_max d (the paper); `grains_in_series` gives each grain that stiffness and
  /// a pair the two in series, k_n/2 (Yade's ViscElMat).
  StiffnessRule stiffness_rule = StiffnessRule::pair;
  /// \brief The fluid velocity at a grain: 0 (false) u(z) at its centre, linear between the
  /// column's nodes; 1 (true) the value of the cell holding the centre, as Yade's
  /// HydroForceEngine (a 64-bit flag, so that the configuration has no padding bytes).
  std::uint64_t cell_velocity = 0;
  /// \brief A flat floor at z = 0 under the rough bed (none by default; Yade's scripts put a
  /// box there).
  BedFloor floor = BedFloor::none;
  /// \brief How the fluid takes the grains' drag (exact by default).
  DragCoupling drag_coupling = DragCoupling::exact;
  /// \brief The drag closure of a drag::SelectableDrag (a Model with a drag of its own ignores
  /// it).
  DragChoice drag_choice = DragChoice::dallavalle_richardson_zaki;
  /// \brief The mixing length of a fluid::SelectableMixingLength.
  MixingLengthChoice mixing_length_choice = MixingLengthChoice::li_sawamoto;
  /// \brief The averaging kernel of an averaging::SelectableKernel.
  KernelChoice kernel_choice = KernelChoice::slab;
  /// \brief Periodic length l_x, m.
  double length_x = 30 * 0.006;
  /// \brief Width l_y, m: periodic, or between the side walls.
  double length_y = 30 * 0.006;
  /// \brief Side walls at y = 0 and y = length_y (none by default: y periodic). The averages are
  /// then over the channel between them.
  SideWalls side_walls = SideWalls::none;
  /// \brief With side walls: 1 (the default) puts their smooth-wall friction on the fluid
  /// (fluid::SideWallFriction), 2 the friction of Yade's HydroForceEngine
  /// (fluid::SideWallFriction::Law::yade), 0 leaves it out (for comparison; the grains still
  /// meet the walls). 64 bits, so that the configuration has no padding bytes.
  std::uint64_t side_wall_friction = 1;
  /// \brief The turbulent velocity fluctuations the grains feel (none by default; the Model's
  /// fluctuations slot draws them, coupling::DiscreteRandomWalk by default).
  coupling::Fluctuations fluctuations = coupling::Fluctuations::none;
  /// \brief Eddy lifetime of the fluctuations, s (≥ 0; 0: water depth / mean fluid velocity
  /// above the bed, at each draw).
  double fluctuation_lifetime = 0.0;
  /// \brief σ_u/u* of the fluctuations (coupling::DiscreteRandomWalkParameters).
  double fluctuation_streamwise = 1.4142135623730951;
  /// \brief σ_w/u*, normal to the bed.
  double fluctuation_normal = 1.0;
  /// \brief σ_v/u*, across the flow.
  double fluctuation_spanwise = 1.0;
  /// \brief The solid fraction that marks the bed surface, above which grains fluctuate.
  double fluctuation_bed_fraction = 0.5;
  /// \brief Fixed grains at random heights within ±roughness × d.
  double roughness = 0.5;
  /// \brief Seed of the bed and of the velocity fluctuations.
  std::uint64_t seed = 1;
  /// \brief The fluid.
  fluid::FluidProperties fluid{};
  /// \brief Water depth in d: the free surface is at (layers + water_depth) d above z = 0, the
  /// mean height of the fixed grains' centres (the convention of Maurin et al. 2015-2016).
  double water_depth = 7.5;
  /// \brief Slope α, rad.
  double slope = 0.1;
  /// \brief Gravity, m/s².
  double gravity = constants::standard_gravity;
  /// \brief Fluid cells and averaging slabs, m (the paper: d/30).
  double dz = 0.006 / 30;
  /// \brief Coupling period, s: the DEM advances this long with the fluid frozen, then the fluid.
  double coupling_period = 0.01;
  /// \brief DEM time step, s; 0 chooses contact time / steps_per_contact.
  double time_step = 0.0;
  /// \brief DEM steps per contact when time_step is 0 (≥ min_steps_per_contact).
  double steps_per_contact = 10.0;
  /// \brief Verlet skin of the neighbor list, m: the pairs closer than contact + skin are
  /// listed, and the list is rebuilt once a grain has moved half the skin. 0 chooses
  /// 0.25 × diameter (resolved_skin()): in the paper runs' flow as fast as the cheapest skin,
  /// 0.3 d, for 5% less memory (docs/performance.md, "The neighbor skin of a moving bed"); a
  /// settled bed is cheaper with less, a faster flow with more. Any skin gives the same
  /// contacts.
  double skin = 0.0;
  /// \brief Fluid time step, s (error against it: docs/fluid.md).
  double fluid_time_step = 1e-3;
  /// \brief Reorder the grains in memory by neighbor cell every this many neighbor-list builds
  /// (0: never). Grains keep their ParticleStore::id.
  std::size_t sort_interval = 20;
  /// \brief DEM steps between two spreadings of the grains' drag impulses over the fluid cells
  /// (≥ 1). Each grain's impulse is summed at every step and spread over the cells from its
  /// position at the end of the interval (and of the period), so the momentum handed to the
  /// fluid stays exact; only where it lands can be off, by a grain's travel over the interval
  /// (at 10 steps, below 1e-2 d for grains slower than 1 m/s at dt = 5e-6 s).
  std::size_t drag_spread_interval = 10;

  /// \brief Fewest DEM steps per binary contact a run accepts. A dense bed is stiffer than a
  /// pair (several contacts per grain): the paper bed of 10 layers at 5 steps settles in 3.4 s
  /// of deposition, at 3.9 it never does, although a lone pair is stable down to about 2.
  static constexpr double min_steps_per_contact = 5.0;
  /// \brief Largest ratio of the largest to the smallest diameter of a mixture.
  static constexpr double max_size_ratio = 10.0;

  /// \brief The free-surface height (mobile_layers() + water_depth) d, m.
  [[nodiscard]] double surface_height() const noexcept {
    return (mobile_layers() + water_depth) * diameter;
  }

  /// \brief Number of size classes used (the leading grain_classes with a diameter > 0).
  [[nodiscard]] std::size_t grain_class_count() const noexcept {
    std::size_t n = 0;
    while (n < grain_classes.size() && grain_classes[n].diameter > 0.0)
      ++n;
    return n;
  }

  /// \brief The mobile layers' thickness at φ_max, in d: `layers`, or for classes that give
  /// layers Σ layers_i d_i / d.
  [[nodiscard]] double mobile_layers() const noexcept {
    return dem::mobile_thickness(used_classes(), layers, diameter);
  }

  /// \brief The largest mobile diameter, m.
  [[nodiscard]] double largest_diameter() const noexcept {
    return dem::largest_diameter(used_classes(), distribution(), diameter);
  }

  /// \brief The smallest mobile diameter, m: of the classes, the distribution's lower bound,
  /// or `diameter`.
  [[nodiscard]] double smallest_mobile_diameter() const noexcept {
    if (grain_class_count() > 0) {
      double d = grain_classes[0].diameter;
      for (const dem::GrainClass& g : used_classes())
        d = std::min(d, g.diameter);
      return d;
    }
    return size_distribution != dem::SizeDistribution::none ? size_min : diameter;
  }

  /// \brief The longest DEM step the lubrication film allows, s (infinite without one): the
  /// bound dem::System applies, m/r² of the smallest mobile grain, halved by Yade's
  /// half-mass walls.
  [[nodiscard]] double lubrication_time_step() const noexcept {
    if (lubrication != contact::LubricationModel::film) {
      return std::numeric_limits<double>::infinity();
    }
    const double r = 0.5 * smallest_mobile_diameter();
    const bool half = floor == BedFloor::wall_half_mass || side_walls == SideWalls::walls_half_mass;
    const double mass_over_radius2 =
        (half ? 0.5 : 1.0) * particle_density * (4.0 / 3.0) * std::numbers::pi * r;
    const contact::NormalLubrication film{fluid.density * fluid.kinematic_viscosity,
                                          resolved_lubrication_roughness(), lubrication_range};
    return film.max_stable_time_step(mass_over_radius2);
  }

  /// \brief The classes used (the leading grain_classes with a diameter > 0).
  [[nodiscard]] std::span<const dem::GrainClass> used_classes() const noexcept {
    return {grain_classes.data(), grain_class_count()};
  }

  /// \brief The size distribution of size_distribution, size_min, size_max and size_sigma.
  [[nodiscard]] dem::SizeDistributionParameters distribution() const noexcept {
    return {size_distribution, size_min, size_max, size_sigma};
  }

  /// \brief Whether the mobile grains have more than one size (classes or a distribution).
  [[nodiscard]] bool polydisperse() const noexcept {
    return grain_class_count() > 0 || size_distribution != dem::SizeDistribution::none;
  }

  /// \brief The classes the averages tell apart: those of grain_classes, or one.
  [[nodiscard]] dem::SizeClasses size_classes() const {
    std::vector<double> d;
    for (std::size_t k = 0; k < grain_class_count(); ++k)
      d.push_back(grain_classes[k].diameter);
    return dem::SizeClasses(d);
  }

  /// \brief Validate every parameter and their interactions; throws ParameterError naming the
  /// first one that is wrong. Called by Simulation before anything is built.
  void validate() const {
    require_positive("diameter", diameter);
    require_positive("particle_density", particle_density);
    fluid.validate();
    if (!(particle_density > fluid.density)) {
      throw_parameter_error("particle_density", particle_density,
                            "> fluid density " + detail::format_value(fluid.density) + " kg/m^3");
    }
    require_in_range("restitution", restitution, 0.0, 1.0, Bounds::left_open);
    require_non_negative("friction", friction);
    require_positive("tangential_stiffness_ratio", tangential_stiffness_ratio);
    require_non_negative("normal_stiffness", normal_stiffness);
    if (contact_model != contact::ContactModel::linear_spring_dashpot &&
        contact_model != contact::ContactModel::hertz_mindlin) {
      throw_parameter_error("contact_model", static_cast<double>(contact_model),
                            "linear_spring_dashpot (0) or hertz_mindlin (1)");
    }
    require_non_negative("effective_modulus", effective_modulus);
    if (lubrication != contact::LubricationModel::none &&
        lubrication != contact::LubricationModel::film &&
        lubrication != contact::LubricationModel::stokes_restitution) {
      throw_parameter_error("lubrication", static_cast<double>(lubrication),
                            "none (0), film (1) or stokes_restitution (2)");
    }
    if (stokes_correlation != contact::StokesCorrelation::lubrication_theory &&
        stokes_correlation != contact::StokesCorrelation::exponential) {
      throw_parameter_error("stokes_correlation", static_cast<double>(stokes_correlation),
                            "lubrication_theory (0) or exponential (1)");
    }
    require_positive("critical_stokes", critical_stokes);
    require_positive("stokes_decay", stokes_decay);
    require_non_negative("lubrication_roughness", lubrication_roughness);
    require_in_range("lubrication_range", lubrication_range, 0.0, 1.0, Bounds::left_open);
    require_positive("kappa", kappa);
    require_positive("kernel_width", kernel_width);
    require_positive("layers", layers);
    const std::size_t classes = grain_class_count();
    for (std::size_t k = classes; k < grain_classes.size(); ++k) {
      if (grain_classes[k].diameter != 0.0 || grain_classes[k].layers != 0.0 ||
          grain_classes[k].share != 0.0) {
        throw_parameter_error(
            "grain_classes[" + std::to_string(k + 1) + "].diameter", grain_classes[k].diameter,
            "> 0 m (the classes used are the leading ones, each with a diameter)");
      }
    }
    dem::validate_sizes(used_classes(), distribution(), "grain_classes");
    // The widest mixture: the DEM step follows the lightest pair's contact time (∝ d^1.5 at one
    // stiffness, 32 times shorter at a size ratio of 10) and the neighbor cells the largest
    // grain (a cell then holds some 10³ of the smallest).
    if (size_distribution != dem::SizeDistribution::none && size_max > max_size_ratio * size_min) {
      throw_parameter_error("size_min", size_min,
                            ">= size_max / " + detail::format_value(max_size_ratio) + " = " +
                                detail::format_value(size_max / max_size_ratio) +
                                " m (the time step follows the smallest grains)");
    }
    if (classes > 0) {
      double smallest = grain_classes[0].diameter, largest = smallest;
      for (std::size_t k = 0; k < classes; ++k) {
        smallest = std::min(smallest, grain_classes[k].diameter);
        largest = std::max(largest, grain_classes[k].diameter);
      }
      for (std::size_t k = 0; k < classes; ++k) {
        if (grain_classes[k].diameter * max_size_ratio < largest) {
          throw_parameter_error("grain_classes[" + std::to_string(k + 1) + "].diameter",
                                grain_classes[k].diameter,
                                ">= the largest class's / " + detail::format_value(max_size_ratio) +
                                    " = " + detail::format_value(largest / max_size_ratio) +
                                    " m (the time step follows the smallest grains)");
        }
      }
    }
    if (polydisperse() && mobile_grains != 0) {
      throw_parameter_error("mobile_grains", static_cast<double>(mobile_grains),
                            "0 with grain classes or a size distribution (their layers count "
                            "the grains)");
    }
    require_in_range("phi_max", phi_max, 0.0, 1.0, Bounds::open);
    if (!std::isnan(mixing_phi_max)) {
      require_in_range("mixing_phi_max", mixing_phi_max, 0.0, 1.0, Bounds::open);
    }
    if (mixing_start != fluid::LiSawamoto::Start::wall &&
        mixing_start != fluid::LiSawamoto::Start::above_packed) {
      throw_parameter_error("mixing_start", static_cast<double>(mixing_start),
                            "wall (0) or above_packed (1)");
    }
    drag::DallavalleRichardsonZaki{drag_inertial, drag_viscous, drag_exponent}.validate();
    if (stiffness_rule != StiffnessRule::pair &&
        stiffness_rule != StiffnessRule::grains_in_series) {
      throw_parameter_error("stiffness_rule", static_cast<double>(stiffness_rule),
                            "pair (0) or grains_in_series (1)");
    }
    if (cell_velocity > 1)
      throw_parameter_error("cell_velocity", static_cast<double>(cell_velocity), "0 or 1");
    if (drag_choice > DragChoice::stokes) {
      throw_parameter_error("drag_choice", static_cast<double>(drag_choice),
                            "dallavalle_richardson_zaki (0), di_felice (1), schiller_naumann (2) "
                            "or stokes (3)");
    }
    if (mixing_length_choice > MixingLengthChoice::laminar) {
      throw_parameter_error("mixing_length_choice", static_cast<double>(mixing_length_choice),
                            "li_sawamoto (0), prandtl (1) or laminar (2)");
    }
    if (kernel_choice > KernelChoice::gaussian) {
      throw_parameter_error("kernel_choice", static_cast<double>(kernel_choice),
                            "slab (0) or gaussian (1)");
    }
    if (drag_coupling != DragCoupling::exact && drag_coupling != DragCoupling::yade) {
      throw_parameter_error("drag_coupling", static_cast<double>(drag_coupling),
                            "exact (0) or yade (1)");
    }
    if (floor != BedFloor::none && floor != BedFloor::wall && floor != BedFloor::wall_half_mass) {
      throw_parameter_error("floor", static_cast<double>(floor),
                            "none (0), wall (1) or wall_half_mass (2)");
    }
    if (side_walls != SideWalls::none && side_walls != SideWalls::walls &&
        side_walls != SideWalls::walls_half_mass) {
      throw_parameter_error("side_walls", static_cast<double>(side_walls),
                            "none (0), walls (1) or walls_half_mass (2)");
    }
    if (side_wall_friction > 2) {
      throw_parameter_error("side_wall_friction", static_cast<double>(side_wall_friction),
                            "0 (off), 1 (smooth) or 2 (yade)");
    }
    if (fluctuations != coupling::Fluctuations::none &&
        fluctuations != coupling::Fluctuations::discrete_random_walk) {
      throw_parameter_error("fluctuations", static_cast<double>(fluctuations),
                            "none (0) or discrete_random_walk (1)");
    }
    coupling::DiscreteRandomWalkParameters{.lifetime = fluctuation_lifetime,
                                           .streamwise_intensity = fluctuation_streamwise,
                                           .normal_intensity = fluctuation_normal,
                                           .spanwise_intensity = fluctuation_spanwise,
                                           .bed_fraction = fluctuation_bed_fraction}
        .validate();
    require_in_range("roughness", roughness, 0.0, 0.5);
    // The free surface must stand clear of the bed: at least one diameter of water above it.
    require_in_range("water_depth", water_depth, 1.0, 1e6);
    require_in_range("slope", slope, 0.0, constants::pi / 2, Bounds::right_open);
    require_positive("gravity", gravity);
    require_positive("dz", dz);
    if (dz > diameter || dz < diameter / 100) {
      throw_parameter_error("dz", dz,
                            "[diameter/100, diameter] = [" + detail::format_value(diameter / 100) +
                                ", " + detail::format_value(diameter) + "] m");
    }
    require_positive("coupling_period", coupling_period);
    require_non_negative("time_step", time_step);
    require_in_range("steps_per_contact", steps_per_contact, min_steps_per_contact, 1e6);
    if (!(skin >= 0.0 && skin <= diameter)) {
      throw_parameter_error(
          "skin", skin,
          "[0, diameter = " + detail::format_value(diameter) + "] m (0: 0.25 diameter)");
    }
    require_positive("fluid_time_step", fluid_time_step);
    if (fluid_time_step > coupling_period) {
      throw_parameter_error("fluid_time_step", fluid_time_step,
                            "(0, coupling_period = " + detail::format_value(coupling_period) +
                                "] s: the fluid advances whole periods");
    }
    if (time_step > 0.0 && time_step > lubrication_time_step()) {
      throw_parameter_error("time_step", time_step,
                            "[0, " + detail::format_value(lubrication_time_step()) +
                                "] s (the lubrication film's stability limit; 0: chosen)");
    }
    if (time_step > coupling_period) {
      throw_parameter_error("time_step", time_step,
                            "[0, coupling_period = " + detail::format_value(coupling_period) +
                                "] s (0: from the contact time)");
    }
    if (drag_spread_interval < 1) throw_parameter_error("drag_spread_interval", 0, ">= 1");
    // A periodic length must hold at least two interaction ranges (d + skin) of a grain; the
    // width between side walls, one grain.
    const double least = 2.0 * (largest_diameter() + resolved_skin());
    const std::string rule =
        ">= 2 (largest diameter + skin) = " + detail::format_value(least) + " m";
    if (length_x < least) throw_parameter_error("length_x", length_x, rule);
    if (side_walls == SideWalls::none && length_y < least) {
      throw_parameter_error("length_y", length_y, rule);
    }
    if (side_walls != SideWalls::none &&
        !(length_y >= largest_diameter() && std::isfinite(length_y))) {
      throw_parameter_error(
          "length_y", length_y,
          ">= the largest diameter = " + detail::format_value(largest_diameter()) +
              " m (the width between the side walls)");
    }
  }

  /// \brief The mixing length's φ_max: mixing_phi_max, or phi_max if it is NaN.
  [[nodiscard]] double resolved_mixing_phi_max() const noexcept {
    return std::isnan(mixing_phi_max) ? phi_max : mixing_phi_max;
  }

  /// \brief The bed this configuration builds (dem::build_bed()).
  [[nodiscard]] dem::BedParameters bed_parameters() const {
    dem::BedParameters bp;
    bp.diameter = diameter;
    bp.density = particle_density;
    bp.length_x = length_x;
    bp.length_y = length_y;
    bp.layers = layers;
    bp.phi_max = phi_max;
    bp.mobile_grains = mobile_grains;
    bp.roughness = roughness;
    bp.seed = seed;
    bp.classes.assign(used_classes().begin(), used_classes().end());
    bp.distribution = distribution();
    return bp;
  }

  /// \brief k_n of the rigid-grain rule for a pair, N/m: 10⁴ P_max d with P_max the buoyant
  /// weight of the mobile layers per area, halved for `grains_in_series` (stiffness_rule).
  [[nodiscard]] double rigid_grain_stiffness() const {
    const double k = dem::default_normal_stiffness(bed_parameters(), fluid.density, gravity, slope);
    return stiffness_rule == StiffnessRule::grains_in_series ? 0.5 * k : k;
  }

  /// \brief Call \p visit(name, value) for every field, in declaration order (the fluid's two
  /// as `fluid_density` and `viscosity`); how checkpoints compare configurations.
  template <class Visitor>
  void for_each_field(Visitor&& visit) const {
    visit("diameter", diameter);
    visit("particle_density", particle_density);
    visit("restitution", restitution);
    visit("friction", friction);
    visit("tangential_stiffness_ratio", tangential_stiffness_ratio);
    visit("normal_stiffness", normal_stiffness);
    visit("contact_model", static_cast<std::uint64_t>(contact_model));
    visit("effective_modulus", effective_modulus);
    visit("lubrication", static_cast<std::uint64_t>(lubrication));
    visit("lubrication_roughness", lubrication_roughness);
    visit("lubrication_range", lubrication_range);
    visit("stokes_correlation", static_cast<std::uint64_t>(stokes_correlation));
    visit("critical_stokes", critical_stokes);
    visit("stokes_decay", stokes_decay);
    visit("layers", layers);
    visit("mobile_grains", mobile_grains);
    for (std::size_t k = 0; k < grain_classes.size(); ++k) {
      static constexpr const char* names[][4] = {{"grain_class1_diameter", "grain_class1_layers",
                                                  "grain_class1_share", "grain_class1_placement"},
                                                 {"grain_class2_diameter", "grain_class2_layers",
                                                  "grain_class2_share", "grain_class2_placement"},
                                                 {"grain_class3_diameter", "grain_class3_layers",
                                                  "grain_class3_share", "grain_class3_placement"},
                                                 {"grain_class4_diameter", "grain_class4_layers",
                                                  "grain_class4_share", "grain_class4_placement"},
                                                 {"grain_class5_diameter", "grain_class5_layers",
                                                  "grain_class5_share", "grain_class5_placement"},
                                                 {"grain_class6_diameter", "grain_class6_layers",
                                                  "grain_class6_share", "grain_class6_placement"},
                                                 {"grain_class7_diameter", "grain_class7_layers",
                                                  "grain_class7_share", "grain_class7_placement"},
                                                 {"grain_class8_diameter", "grain_class8_layers",
                                                  "grain_class8_share", "grain_class8_placement"}};
      static_assert(std::size(names) == dem::SizeClasses::max_classes);
      visit(names[k][0], grain_classes[k].diameter);
      visit(names[k][1], grain_classes[k].layers);
      visit(names[k][2], grain_classes[k].share);
      visit(names[k][3], static_cast<std::uint64_t>(grain_classes[k].placement));
    }
    visit("size_distribution", static_cast<std::uint64_t>(size_distribution));
    visit("size_min", size_min);
    visit("size_max", size_max);
    visit("size_sigma", size_sigma);
    visit("phi_max", phi_max);
    visit("mixing_phi_max", mixing_phi_max);
    visit("mixing_start", static_cast<std::uint64_t>(mixing_start));
    visit("kappa", kappa);
    visit("kernel_width", kernel_width);
    visit("drag_inertial", drag_inertial);
    visit("drag_viscous", drag_viscous);
    visit("drag_exponent", drag_exponent);
    visit("stiffness_rule", static_cast<std::uint64_t>(stiffness_rule));
    visit("cell_velocity", cell_velocity);
    visit("floor", static_cast<std::uint64_t>(floor));
    visit("drag_coupling", static_cast<std::uint64_t>(drag_coupling));
    visit("drag_choice", static_cast<std::uint64_t>(drag_choice));
    visit("mixing_length_choice", static_cast<std::uint64_t>(mixing_length_choice));
    visit("kernel_choice", static_cast<std::uint64_t>(kernel_choice));
    visit("length_x", length_x);
    visit("length_y", length_y);
    visit("side_walls", static_cast<std::uint64_t>(side_walls));
    visit("side_wall_friction", side_wall_friction);
    visit("fluctuations", static_cast<std::uint64_t>(fluctuations));
    visit("fluctuation_lifetime", fluctuation_lifetime);
    visit("fluctuation_streamwise", fluctuation_streamwise);
    visit("fluctuation_normal", fluctuation_normal);
    visit("fluctuation_spanwise", fluctuation_spanwise);
    visit("fluctuation_bed_fraction", fluctuation_bed_fraction);
    visit("roughness", roughness);
    visit("seed", seed);
    visit("fluid_density", fluid.density);
    visit("viscosity", fluid.kinematic_viscosity);
    visit("water_depth", water_depth);
    visit("slope", slope);
    visit("gravity", gravity);
    visit("dz", dz);
    visit("coupling_period", coupling_period);
    visit("time_step", time_step);
    visit("steps_per_contact", steps_per_contact);
    visit("skin", skin);
    visit("fluid_time_step", fluid_time_step);
    visit("sort_interval", static_cast<std::uint64_t>(sort_interval));
    visit("drag_spread_interval", static_cast<std::uint64_t>(drag_spread_interval));
  }

  /// \brief The first field in which \p other differs from this configuration (bit for bit,
  /// so a NaN equals itself), or an empty string if none does.
  [[nodiscard]] std::string first_difference(const SimulationConfig& other) const {
    std::vector<std::uint64_t> mine;
    for_each_field([&](const char*, auto value) { mine.push_back(bits_of(value)); });
    std::string differs;
    std::size_t k = 0;
    other.for_each_field([&](const char* name, auto value) {
      if (differs.empty() && bits_of(value) != mine[k]) differs = name;
      ++k;
    });
    return differs;
  }

  /// \brief The lubrication film's roughness: lubrication_roughness, or 10⁻³ diameter if it
  /// is 0.
  [[nodiscard]] double resolved_lubrication_roughness() const noexcept {
    return lubrication_roughness > 0.0 ? lubrication_roughness : 1e-3 * diameter;
  }

  /// \brief The skin the neighbor list uses: skin, or 0.25 × diameter if skin is 0.
  [[nodiscard]] double resolved_skin() const noexcept {
    return skin > 0.0 ? skin : 0.25 * diameter;
  }

 private:
  static std::uint64_t bits_of(double v) noexcept { return std::bit_cast<std::uint64_t>(v); }
  static std::uint64_t bits_of(std::uint64_t v) noexcept { return v; }
};

}  // namespace bedload
