#pragma once
/// \file
/// \brief Simulation<Model>: the coupled DEM / 1D-RANS system of the paper, composed from the
/// four policies of a Model bundle.

#include <algorithm>
#include <bedload/analysis/rheology.hpp>
#include <bedload/averaging/concepts.hpp>
#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/size_classes.hpp>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/contact/concepts.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/parallel.hpp>
#include <bedload/core/watchdog.hpp>
#include <bedload/coupling/concepts.hpp>
#include <bedload/coupling/drag_accumulator.hpp>
#include <bedload/coupling/fluid_forces.hpp>
#include <bedload/coupling/forces_and_impulse.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/dem/watchdog.hpp>
#include <bedload/drag/concepts.hpp>
#include <bedload/drag/dallavalle_richardson_zaki.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/concepts.hpp>
#include <bedload/fluid/implicit_drag.hpp>
#include <bedload/fluid/laminar.hpp>
#include <bedload/fluid/li_sawamoto.hpp>
#include <bedload/io/binary.hpp>
#include <bedload/model.hpp>
#include <bedload/policies.hpp>
#include <bedload/simulation_config.hpp>
#include <bedload/simulation_setup.hpp>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace bedload {

/// \brief The coupled DEM / fluid system, specialised at compile time on a Model bundle.
///
/// Coupling loop, one period T: the fluctuation model draws what is due; the DEM advances T with
/// the fluid velocity frozen, each grain feeling drag, buoyancy (and optionally lift) with its
/// velocity fluctuation, if any; the drag impulses are collected per fluid cell;
/// then the grains are averaged (φ for the fluid) and the fluid advances T with the new φ and,
/// as its sink, exactly the drag the grains received (momentum is conserved to round-off).
/// Observers are plain callables `void(const Simulation&)` run after each period.
template <class ModelT>
class Simulation {
  using Checked = detail::CheckedModel<ModelT>;

 public:
  /// \brief The bundle.
  using Model = ModelT;
  /// \brief Contact law type.
  using ContactLawType = typename Checked::contact_law;
  /// \brief Drag closure type.
  using DragType = typename Checked::drag;
  /// \brief Mixing-length type.
  using MixingLengthType = typename Checked::mixing_length;
  /// \brief Averaging kernel type.
  using KernelType = typename Checked::kernel;
  /// \brief Velocity-fluctuation type.
  using FluctuationsType = typename Checked::fluctuations;

  /// \brief Build the bed and the column from \p config (validated first), each policy from
  /// it (its `from_config`).
  explicit Simulation(const SimulationConfig& config)
      : Simulation(config, ContactLawType::from_config(validated(config)),
                   DragType::from_config(config), MixingLengthType::from_config(config),
                   KernelType::from_config(config)) {}

  /// \brief As above with the drag closure instance \p drag.
  Simulation(const SimulationConfig& config, const DragType& drag)
      : Simulation(config, ContactLawType::from_config(validated(config)), drag,
                   MixingLengthType::from_config(config), KernelType::from_config(config)) {}

  /// \brief With the four policy instances as given (the configuration's contact, drag,
  /// mixing-length and kernel parameters are then not read); the fluctuations from the
  /// configuration.
  Simulation(const SimulationConfig& config, const ContactLawType& law, const DragType& drag,
             const MixingLengthType& mixing, const KernelType& kernel)
      : m_config(validated(config)),
        m_dem(detail::make_bed(config),
              dem::Domain(config.length_x, config.length_y, config.slope, config.gravity,
                          config.side_walls == SideWalls::none ? dem::Spanwise::periodic
                                                               : dem::Spanwise::walls),
              law, detail::dem_parameters(config)),
        m_column(detail::column_parameters(config), mixing),
        m_forces(drag, {.fluid = config.fluid, .cell_velocity = config.cell_velocity != 0}),
        m_drag(m_column.cells(), m_column.cell_size(), config.length_x * config.length_y),
        m_grid(detail::make_grid(config, kernel)),
        m_sampler(m_grid, config.length_x * config.length_y, kernel, true,
                  averaging::ContactSharing::grain_volume),
        m_contacts(m_dem.particles()),
        m_fluctuations(FluctuationsType::from_config(config)),
        m_classes(config.size_classes()) {
    if (m_fluctuations.active() && !fluid::turbulent_v<MixingLengthType>) {
      throw_parameter_error("fluctuations", static_cast<double>(config.fluctuations),
                            "none (0): the fluctuations follow the Reynolds stress, and this "
                            "Model's mixing length has no turbulence");
    }
    m_first_fluid_slab = static_cast<std::size_t>(std::llround(-m_grid.bottom() / m_grid.dz()));
    m_grain_drag.assign(m_dem.particles().size(), 0.0);  // no drag before the first period
    detail::check_time_step(config, m_dem.contact_time(), m_dem.time_step());
    if (m_classes.size() > 1) m_contacts.set_classes(&m_classes);
    m_mixture_diameter =
        config.polydisperse() ? averaging::mixture_diameter(m_dem.particles()) : config.diameter;
  }

  /// \brief The validated configuration.
  [[nodiscard]] const SimulationConfig& config() const noexcept { return m_config; }
  /// \brief The grain phase.
  [[nodiscard]] dem::System<ContactLawType>& grains() noexcept { return m_dem; }
  /// \brief The grain phase.
  [[nodiscard]] const dem::System<ContactLawType>& grains() const noexcept { return m_dem; }
  /// \brief The drag closure the fluid forces use (with the configuration's constants).
  [[nodiscard]] const DragType& drag() const noexcept { return m_forces.drag(); }
  /// \brief The velocity fluctuations the grains feel.
  [[nodiscard]] const FluctuationsType& fluctuations() const noexcept { return m_fluctuations; }
  /// \brief The fluid column.
  [[nodiscard]] fluid::Column<MixingLengthType>& column() noexcept { return m_column; }
  /// \brief The fluid column.
  [[nodiscard]] const fluid::Column<MixingLengthType>& column() const noexcept { return m_column; }
  /// \brief The averaging grid: from below the rough bed to above the free surface; the fluid
  /// cells are its slabs first_fluid_slab() … first_fluid_slab() + cells − 1.
  [[nodiscard]] const averaging::SlabGrid& grid() const noexcept { return m_grid; }
  /// \brief Index of the slab that is the bottom fluid cell.
  [[nodiscard]] std::size_t first_fluid_slab() const noexcept { return m_first_fluid_slab; }
  /// \brief The profile sampler on grid().
  [[nodiscard]] const averaging::ProfileSampler<KernelType>& sampler() const noexcept {
    return m_sampler;
  }
  /// \brief Simulated time, s.
  [[nodiscard]] double time() const noexcept { return m_dem.time(); }
  /// \brief The profiles at the end of the last period (with the contact stress of its last step).
  [[nodiscard]] const averaging::Profile& profile() const noexcept { return m_profile; }
  /// \brief Each grain's streamwise drag at the last DEM step, N.
  [[nodiscard]] const std::vector<double>& grain_drag() const noexcept { return m_grain_drag; }
  /// \brief Total drag impulse the grains received since construction, N s.
  [[nodiscard]] double drag_impulse_to_grains() const noexcept { return m_drag_to_grains; }
  /// \brief Total drag impulse the fluid lost since construction, N s.
  [[nodiscard]] double drag_impulse_from_fluid() const noexcept { return m_drag_from_fluid; }

  /// \brief Let the cloud settle in still water (drag and buoyancy, fluid at rest), with
  /// numerical damping first, as dem::deposit().
  dem::DepositionReport deposit(const dem::DepositionParameters& p = {}) {
    auto still = [this](dem::ParticleStore& g) {
      m_forces.apply(g, m_dem.domain(), coupling::UniformFluid{.surface = m_column.height()},
                     nullptr, m_dem.grain_blocks());
    };
    auto report = dem::deposit(m_dem, p, still);
    check_health();
    sample_and_update_phi(false);
    return report;
  }

  /// \brief Advance the fluid alone for \p duration s with the grains held where they are, as the
  /// published Yade scripts do once after the deposition (one second there): each grain's
  /// momentum-exchange coefficient β is taken from its velocity relative to the fluid now and
  /// frozen, and the column feels Σ β (u − v_x) per unit volume, shared among the cells by the
  /// grains' volumes, implicitly. The grains receive nothing and do not move, so this is no
  /// exchange of momentum: the drag impulses are not counted. Returns the column's budget.
  fluid::MomentumBudget spin_up_fluid(double duration) {
    require_positive("duration", duration);
    const auto& g = m_dem.particles();
    const double area = m_config.length_x * m_config.length_y;
    coupling::DragAccumulator beta(m_column.cells(), m_column.cell_size(), area);
    coupling::DragAccumulator beta_v(m_column.cells(), m_column.cell_size(), area);
    for (std::size_t i = 0; i < g.size(); ++i) {
      const double z = g.position.z[i];
      if (!(z <= m_column.height())) continue;  // no fluid force above the free surface
      const Vec3 w(velocity_at_grain(z) - g.velocity.x[i], -g.velocity.y[i], -g.velocity.z[i]);
      const double b = drag::momentum_exchange(m_forces.drag(), w.norm(), 2.0 * g.radius[i],
                                               m_column.solid_fraction_at(z), m_config.fluid);
      beta.add_impulse(z, g.radius[i], b);
      beta_v.add_impulse(z, g.radius[i], b * g.velocity.x[i]);
    }
    std::vector<double> implicit(m_column.cells()), sink(m_column.cells());
    const double volume = area * m_column.cell_size();
    for (std::size_t c = 0; c < m_column.cells(); ++c) {
      implicit[c] = beta.impulse()[c] / volume;
      sink[c] = -beta_v.impulse()[c] / volume;
    }
    return m_column.advance(duration, m_config.fluid_time_step, sink, implicit);
  }

  /// \brief One coupling period: DEM with the fluid frozen, averaging, fluid. With \p samples
  /// > 0, that many evenly spaced DEM steps of the period are recorded (contacts included) and
  /// averaged into samples(), for time averages of the stress; profile() is always the state at
  /// the end of the period, with the contact stress of the last sample.
  ///
  /// A state the watchdog refuses ends the period with WatchdogError (check_health()); so does
  /// a StateError of the DEM (a non-finite position met by the neighbor list, say), which is
  /// turned into the watchdog's diagnostic of the same state when it finds one.
  void advance_period(std::size_t samples = 0) {
    try {
      advance_period_unchecked(samples);
    } catch (const WatchdogError&) {
      throw;
    } catch (const StateError&) {
      m_dem.finish_kick();  // the state as a whole step leaves it, for the diagnosis
      check_health();
      throw;
    }
    check_health();
  }

 private:
  // The column over \p duration, its sink the grains' drag as SimulationConfig::drag_coupling
  // says.
  fluid::MomentumBudget advance_column(double duration) {
    if (m_config.drag_coupling == DragCoupling::exact) {
      return m_column.advance(duration, m_config.fluid_time_step, m_drag.sink(duration));
    }
    // Yade's (fluid::yade_drag_sink): the drag per volume and v_p of one instant, the profile
    // the period ends in, so that τ is the drag coefficient of that state (a period's mean
    // drag over an instant's |u − v_p| would make τ as noisy as the sampled v_p).
    const std::size_t cells = m_column.cells();
    std::vector<double> grain_velocity(cells);
    for (std::size_t c = 0; c < cells; ++c)
      grain_velocity[c] = m_profile.velocity[m_first_fluid_slab + c].x();
    const auto linear = fluid::yade_drag_sink(
        std::span<const double>(m_profile.drag).subspan(m_first_fluid_slab, cells),
        m_column.velocity(), grain_velocity, m_config.fluid.density, m_config.fluid_time_step);
    return m_column.advance(duration, m_config.fluid_time_step, linear.explicit_part,
                            linear.implicit_coefficient);
  }

  // The column as the fluctuations read it (its Reynolds stress at the faces in m_reynolds).
  coupling::FlowState flow_state() {
    m_reynolds.resize(m_column.cells() + 1);
    for (std::size_t f = 0; f < m_reynolds.size(); ++f)
      m_reynolds[f] = m_column.reynolds_stress(f);
    return {.time = m_dem.time(),
            .time_tolerance = 0.5 * m_dem.time_step(),
            .cell_size = m_column.cell_size(),
            .height = m_column.height(),
            .fluid_density = m_config.fluid.density,
            .velocity = m_column.velocity(),
            .solid_fraction = m_column.solid_fraction(),
            .reynolds_stress = m_reynolds};
  }

  // The fluid velocity a grain at height \p z feels (SimulationConfig::cell_velocity).
  [[nodiscard]] double velocity_at_grain(double z) const noexcept {
    return m_config.cell_velocity ? m_column.cell_velocity_at(z) : m_column.velocity_at(z);
  }

  void advance_period_unchecked(std::size_t samples) {
    const double period = m_config.coupling_period;
    const double end = m_dem.time() + period;
    // The fluid forces, applied by the DEM step block by block in its gather-and-kick region
    // (dem::BlockExternalForce); the cells' hindrance is evaluated once for the period.
    // The fluctuations due at the period's start, from the column the last period left.
    if (m_fluctuations.active()) m_fluctuations.update(flow_state(), m_dem.particles());
    typename decltype(m_forces)::template Blocks<fluid::Column<MixingLengthType>> fluid_blocks(
        m_forces, m_dem.domain(), m_column, &m_grain_drag,
        m_fluctuations.active() ? &m_fluctuations.by_id() : nullptr);
    m_grain_impulse.assign(m_dem.particles().size(), 0.0);
    coupling::ForcesAndImpulse add_fluid(fluid_blocks, m_dem, m_grain_impulse, m_grain_drag);
    const auto steps = static_cast<std::size_t>(std::llround(period / m_dem.time_step()));
    const std::size_t every = samples > 0 ? std::max<std::size_t>(1, steps / samples) : 0;
    m_samples.clear();
    double collected = 0.0;
    bool last_recorded = false;  // the period's last step is its last sample
    // Whether a step starting at time t belongs to the period.
    const auto in_period = [&](double t) { return t + 0.5 * m_dem.time_step() < end; };
    for (std::size_t s = 1; in_period(m_dem.time()); ++s) {
      const bool record = every > 0 && s % every == 0 && m_samples.size() < samples;
      last_recorded = record;
      add_fluid.begin_step();
      if (record) {
        m_contacts.clear();
        const double t = m_dem.time();
        m_dem.step(add_fluid, m_contacts);
        m_samples.push_back(
            {t, m_sampler.sample(m_dem.particles(), m_grain_drag, &m_contacts), {}});
        for (std::size_t k = 0; m_classes.size() > 1 && k < m_classes.size(); ++k) {
          m_samples.back().classes.push_back(m_sampler.sample_class(m_dem.particles(), m_grain_drag,
                                                                    &m_contacts, m_classes, k,
                                                                    m_samples.back().profile));
        }
        m_contacts_time = m_dem.time();
      } else if (m_contacts_wanted && !in_period(m_dem.time() + m_dem.time_step())) {
        // The period's last step, its contacts asked for (record_contacts_at_period_end()):
        // recorded as a sample's are, the same bits.
        m_contacts.clear();
        m_dem.step(add_fluid, m_contacts);
        m_contacts_time = m_dem.time();
      } else if (in_period(m_dem.time() + m_dem.time_step())) {
        // Not the period's last step: its closing half kick is given with the next step's
        // opening kick (the same bits); until then only positions and forces are read.
        m_dem.step_deferring_kick(add_fluid);
      } else {
        m_dem.step(add_fluid);
      }
      collected += m_dem.time_step();
      if (s % m_config.drag_spread_interval == 0) spread_drag();
    }
    spread_drag();
    m_contacts_wanted = false;
    m_drag_to_grains += m_drag.total();
    if (last_recorded) {
      // The last sample is the state the period ends in (one sample per period, the paper
      // presets' choice): its profile is the end profile, contact stress included, bit for bit.
      m_profile = m_samples.back().profile;
      update_phi();
    } else {
      sample_and_update_phi(false);
      if (!m_samples.empty()) m_profile.contact_stress = m_samples.back().profile.contact_stress;
    }
    const auto budget = advance_column(collected);
    m_drag_from_fluid += budget.drag_impulse * m_config.length_x * m_config.length_y;
    m_drag.reset();
  }

 public:
  /// \brief The fluid column on the averaging grid, for time averages next to the grains':
  /// three blocks of grid().size() values, per slab the fluid velocity at its centre, then the
  /// viscous and the Reynolds stress (each the mean of the slab's two faces), all 0 outside
  /// the fluid (below the wall, above the free surface).
  [[nodiscard]] std::vector<double> fluid_profile() const {
    return detail::fluid_on_grid(m_column, m_grid, m_first_fluid_slab);
  }

  /// \brief What analysis::analyse needs to know of this run: d, the densities, g, the slope,
  /// the wall at z = 0 and the free surface; the analysis' own choices keep their defaults.
  [[nodiscard]] analysis::RheologySettings rheology_settings() const {
    return detail::rheology_settings(m_config, m_mixture_diameter);
  }

  /// \brief The grain speed limit of the watchdog: 10 √(2 g H), H the height of the averaging
  /// grid, ten times the speed of a fall from its top to its bottom, m/s.
  [[nodiscard]] double speed_limit() const noexcept {
    return 10.0 * std::sqrt(2.0 * m_config.gravity * (m_grid.top() - m_grid.bottom()));
  }

  /// \brief The watchdog (core/watchdog.hpp): throws WatchdogError, with what, where and when,
  /// unless every grain's position, velocity, angular velocity and force are finite, every
  /// grain lies inside the averaging grid in z and within one cell length of the periodic cell
  /// in x and y and moves slower than speed_limit(), and the fluid velocity is finite and below
  /// speed_limit(). Run after every period, deposition and checkpoint load; O(N).
  void check_health() const {
    const double limit = speed_limit();
    Diagnostic d;
    d.time = m_dem.time();
    d.step = m_dem.steps();
    dem::check_grains(m_dem.particles(),
                      {m_grid.bottom(), m_grid.top(), m_config.length_x, m_config.length_y, limit,
                       "10 sqrt(2 g H)", "the averaging grid"},
                      d);
    const auto u = m_column.velocity();
    for (std::size_t c = 0; c < u.size(); ++c) {
      if (std::isfinite(u[c]) && std::abs(u[c]) <= limit) continue;
      d.what = std::isfinite(u[c]) ? "fluid velocity diverging" : "non-finite fluid velocity";
      d.quantity = "fluid velocity";
      d.value = u[c];
      d.limit = std::isfinite(u[c])
                    ? "|u| <= " + detail::format_value(limit) + " m/s (10 sqrt(2 g H))"
                    : "finite";
      if (m_config.drag_coupling == DragCoupling::exact) {
        d.limit +=
            "; the exact drag exchange diverges where a coupling period exceeds "
            "2 rho_f eps / B, B the drag coefficient per volume of a dense cell: a shorter "
            "coupling_period, or drag_coupling yade, keeps it stable";
      }
      d.fluid_cell = static_cast<std::int64_t>(c);
      d.z = (static_cast<double>(c) + 0.5) * m_column.cell_size();
      throw WatchdogError(d);
    }
  }

  /// \brief A recorded instant of the last period.
  struct Sample {
    /// \brief Time at the start of the recorded step, s.
    double time;
    /// \brief Profiles of that step, contact stress included.
    averaging::Profile profile;
    /// \brief The profiles of each size class at that step (ProfileSampler::sample_class()),
    /// for a mixture of several classes; else empty.
    std::vector<averaging::Profile> classes;
  };
  /// \brief The instants recorded by the last advance_period(samples).
  [[nodiscard]] const std::vector<Sample>& samples() const noexcept { return m_samples; }

  /// \brief Record the contacts of the next advance_period()'s last step, so that contacts()
  /// holds those of the state the period ends in (for a snapshot of the force network or of
  /// averaging::grain_contact_stress()). That step's contact pass then runs on one thread, with
  /// the same arithmetic: the run's bits do not change. A period whose last step is a sample
  /// records it anyway.
  void record_contacts_at_period_end() noexcept { m_contacts_wanted = true; }
  /// \brief The contacts of the last step recorded (a sample's, or the one
  /// record_contacts_at_period_end() asked for), their pairs indexing grains() as that step
  /// left them.
  [[nodiscard]] const averaging::ContactRecorder& contacts() const noexcept { return m_contacts; }
  /// \brief The time at the end of the step whose contacts contacts() holds, s; NaN when none
  /// was recorded since the start or the last load_checkpoint(). contacts() describes the
  /// present state when this equals time().
  [[nodiscard]] double contacts_time() const noexcept { return m_contacts_time; }

  /// \brief Advance \p duration (s) in whole periods, calling \p observer(*this) after each.
  template <class Observer>
  void run(double duration, Observer&& observer) {
    const double end = time() + duration;
    while (time() + 0.5 * m_config.coupling_period < end) {
      advance_period();
      observer(*this);
    }
  }

  /// \brief Dimensionless transport rate q* = Σ φ ⟨v_x⟩ dz / √((ρ_p/ρ_f − 1) g cos α d³); the
  /// numerator is the solid volume flux per unit width, Σ_p V_p v_x,p / (l_x l_y).
  [[nodiscard]] double transport_rate() const noexcept {
    const auto& p = m_dem.particles();
    double flux = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      flux += constants::sphere_volume(p.radius[i]) * p.velocity.x[i];
    }
    return flux / (m_config.length_x * m_config.length_y) / transport_scale();
  }

  /// \brief The part of transport_rate() carried by each size class (size_classes()), on the
  /// same scale: they sum to q* (one class: q* itself, to round-off).
  [[nodiscard]] std::vector<double> class_transport_rates() const {
    std::vector<double> q = averaging::class_volume_flux(m_dem.particles(), m_classes);
    for (double& v : q)
      v = v / (m_config.length_x * m_config.length_y) / transport_scale();
    return q;
  }

  /// \brief Centroid height of each size class's mobile grains, z_c = Σ V z / Σ V, m.
  [[nodiscard]] std::vector<double> class_centroids() const {
    return averaging::class_centroids(m_dem.particles(), m_classes);
  }

  /// \brief The size classes the averages tell apart (SimulationConfig::size_classes()).
  [[nodiscard]] const dem::SizeClasses& size_classes() const noexcept { return m_classes; }

  /// \brief The diameter of q*, θ and I: SimulationConfig::diameter for a bed of one size, the
  /// mobile grains' volume-weighted mean (averaging::mixture_diameter()) for a mixture, m.
  [[nodiscard]] double mixture_diameter() const noexcept { return m_mixture_diameter; }

  /// \brief √((ρ_p/ρ_f − 1) g cos α d³) of the mixture's d, m²/s: the unit of q*.
  [[nodiscard]] double transport_scale() const noexcept {
    const double d = m_mixture_diameter;
    return std::sqrt((m_config.particle_density / m_config.fluid.density - 1.0) * m_config.gravity *
                     std::cos(m_config.slope) * d * d * d);
  }

  /// \brief Shields number of the current fluid profile, θ = τ_b/((ρ_p − ρ_f) g cos α d).
  [[nodiscard]] double shields_number() const {
    return fluid::shields_number(m_column.bed_shear_stress(), m_config.particle_density,
                                 m_config.fluid.density, m_config.gravity, m_config.slope,
                                 m_mixture_diameter);
  }

  /// \brief Format version of checkpoints (11: the configuration names the Selectable
  /// policies' choices); files of another version are refused.
  static constexpr std::uint32_t checkpoint_version = 12;

  /// \brief Write the whole state at a period boundary to \p path (atomically, checksummed);
  /// \p extra, if given, is called with the writer to append the caller's own state.
  /// The state is checked first (check_health()): a state the watchdog refuses is never
  /// written, so the file on disk stays the last good one.
  template <class Extra = std::nullptr_t>
  void save_checkpoint(const std::filesystem::path& path, Extra&& extra = nullptr) const {
    check_health();
    io::BinaryWriter w;
    w.put(m_config);
    m_dem.save(w);
    m_column.save(w);
    w.put(m_grain_drag);
    w.put(m_drag_to_grains);
    w.put(m_drag_from_fluid);
    m_fluctuations.save(w);
    if constexpr (!std::is_same_v<std::decay_t<Extra>, std::nullptr_t>) extra(w);
    w.write_file(path, checkpoint_version);
  }

  /// \brief The configuration a checkpoint was written for, read from its head alone (the file
  /// is checked whole: its format, length and checksum). Throws Error for a file that is not a
  /// checkpoint of this version, or is damaged.
  [[nodiscard]] static SimulationConfig checkpoint_config(const std::filesystem::path& path) {
    io::BinaryReader r(path, checkpoint_version);
    SimulationConfig saved;
    r.get(saved);
    return saved;
  }

  /// \brief Restore a state written by save_checkpoint() for the same configuration; \p extra,
  /// if given, reads the caller's own state. Throws Error for a file that is not a checkpoint,
  /// of another version, truncated, corrupt or written for another configuration.
  ///
  /// The state is read into a copy and taken over only when the whole file was accepted and
  /// the copy passes the watchdog, so a refused file leaves this simulation as it was.
  template <class Extra = std::nullptr_t>
  void load_checkpoint(const std::filesystem::path& path, Extra&& extra = nullptr) {
    io::BinaryReader r(path, checkpoint_version);
    SimulationConfig saved;
    r.get(saved);
    if (const std::string field = m_config.first_difference(saved); !field.empty()) {
      throw Error("bedload: checkpoint '" + path.string() +
                  "' was written for another configuration (its " + field + " differs)");
    }
    auto dem = m_dem;
    auto column = m_column;
    std::vector<double> grain_drag;
    double to_grains = 0.0, from_fluid = 0.0;
    auto fluctuations = m_fluctuations;
    dem.load(r);
    dem::require_same_grains(m_dem.particles(), dem.particles(),
                             "checkpoint '" + path.string() + "'");
    column.load(r);
    r.get(grain_drag);
    r.get(to_grains);
    r.get(from_fluid);
    fluctuations.load(r);
    if (grain_drag.size() != dem.particles().size()) {
      throw Error("bedload: checkpoint '" + path.string() + "' is malformed (grain drags for " +
                  std::to_string(grain_drag.size()) + " grains, this run " +
                  std::to_string(dem.particles().size()) + ")");
    }
    if constexpr (!std::is_same_v<std::decay_t<Extra>, std::nullptr_t>) extra(r);
    r.finish();
    std::swap(m_dem, dem);
    std::swap(m_column, column);
    try {
      check_health();
    } catch (...) {
      std::swap(m_dem, dem);
      std::swap(m_column, column);
      throw;
    }
    m_grain_drag = std::move(grain_drag);
    m_drag_to_grains = to_grains;
    m_drag_from_fluid = from_fluid;
    m_fluctuations = std::move(fluctuations);
    m_contacts = averaging::ContactRecorder(m_dem.particles());
    if (m_classes.size() > 1) m_contacts.set_classes(&m_classes);
    m_contacts_time = std::numeric_limits<double>::quiet_NaN();
    m_profile = m_sampler.sample(m_dem.particles(), m_grain_drag);
  }

  /// \brief Change the slope (rad) and the water depth (in d above the mobile layers, as
  /// SimulationConfig::water_depth) between two periods, as a Yade script changes them between
  /// two runs, or as a study forks a settled, flowing bed into several. The grains keep their
  /// state and feel the tilted gravity from the next step; the column is rebuilt up to the new
  /// free surface with the velocity it had at each new cell centre (its surface velocity above
  /// the old surface), the averaging grid follows it, and φ is re-sampled. The contact law is
  /// kept: a stiffness the rigid-grain rule derived from the old slope is written into the
  /// configuration (`normal_stiffness`, and `effective_modulus` for a Hertz law), so that a
  /// checkpoint of the changed run restarts with the same law. config() and checkpoints then
  /// hold the new slope and depth.
  ///
  /// Throws ParameterError (nothing changed) for a slope or depth the configuration refuses,
  /// or a depth so shallow that a grain would lie above the new averaging grid.
  void set_flow(double slope, double water_depth) {
    SimulationConfig c = m_config;
    c.slope = slope;
    c.water_depth = water_depth;
    if (!(c.normal_stiffness > 0.0)) c.normal_stiffness = m_config.rigid_grain_stiffness();
    if (c.contact_model == contact::ContactModel::hertz_mindlin && !(c.effective_modulus > 0.0))
      c.effective_modulus = contact::HertzSpring::from_config(m_config).effective_modulus;
    c.validate();
    fluid::Column<MixingLengthType> column(detail::column_parameters(c),
                                           m_column.mixing_length_model());
    std::vector<double> u(column.cells());
    for (std::size_t k = 0; k < u.size(); ++k)
      u[k] = m_column.velocity_at(column.cell_centre(k));
    column.set_velocity(u);
    averaging::SlabGrid grid = detail::make_grid(c, m_sampler.kernel());
    const auto& g = m_dem.particles();
    for (std::size_t i = 0; i < g.size(); ++i) {
      const double above = g.position.z[i] + m_sampler.kernel().reach(g.radius[i]) - grid.top();
      if (above > 0.0) {
        throw_parameter_error("water_depth", water_depth,
                              ">= " + detail::format_value(water_depth + above / c.diameter) +
                                  " d: a grain at z = " + detail::format_value(g.position.z[i]) +
                                  " m would lie above the averaging grid, which ends ten "
                                  "diameters above the free surface");
      }
    }
    m_dem.set_slope(slope);
    m_config = c;
    m_column = std::move(column);
    m_grid = grid;
    m_sampler =
        averaging::ProfileSampler<KernelType>(m_grid, c.length_x * c.length_y, m_sampler.kernel(),
                                              true, averaging::ContactSharing::grain_volume);
    m_drag =
        coupling::DragAccumulator(m_column.cells(), m_column.cell_size(), c.length_x * c.length_y);
    m_first_fluid_slab = static_cast<std::size_t>(std::llround(-m_grid.bottom() / m_grid.dz()));
    sample_and_update_phi(false);
  }

  /// \brief Particle-steps done by the DEM so far.
  [[nodiscard]] double particle_steps() const noexcept {
    return static_cast<double>(m_dem.steps()) * static_cast<double>(m_dem.particles().size());
  }

 private:
  static const SimulationConfig& validated(const SimulationConfig& c) {
    c.validate();
    return c;
  }

  // Hand the summed impulses to the fluid cells, from the grains' current positions.
  void spread_drag() { m_drag.spread(m_dem.particles(), m_grain_impulse); }

  void sample_and_update_phi(bool with_contacts) {
    m_profile =
        m_sampler.sample(m_dem.particles(), m_grain_drag, with_contacts ? &m_contacts : nullptr);
    update_phi();
  }

  // The column's solid fraction from m_profile.
  void update_phi() {
    std::vector<double> phi(m_column.cells());
    for (std::size_t c = 0; c < phi.size(); ++c)
      phi[c] = m_profile.phi[m_first_fluid_slab + c];
    m_column.set_solid_fraction(phi);
  }

  SimulationConfig m_config;
  dem::System<ContactLawType> m_dem;
  fluid::Column<MixingLengthType> m_column;
  coupling::FluidForces<DragType> m_forces;
  coupling::DragAccumulator m_drag;
  averaging::SlabGrid m_grid;
  averaging::ProfileSampler<KernelType> m_sampler;
  averaging::ContactRecorder m_contacts;
  double m_contacts_time = std::numeric_limits<double>::quiet_NaN();  // see contacts_time()
  bool m_contacts_wanted = false;  // record_contacts_at_period_end() asked for them
  FluctuationsType m_fluctuations;
  dem::SizeClasses m_classes;
  double m_mixture_diameter = 0.0;
  averaging::Profile m_profile;
  std::vector<double> m_grain_drag;
  std::vector<double> m_grain_impulse;
  std::vector<Sample> m_samples;
  std::vector<double> m_reynolds;  // the column's Reynolds stress at the faces (flow_state())
  std::size_t m_first_fluid_slab = 0;
  double m_drag_to_grains = 0.0;
  double m_drag_from_fluid = 0.0;
};

}  // namespace bedload
