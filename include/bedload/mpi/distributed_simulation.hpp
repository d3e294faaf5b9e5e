#pragma once
/// \file
/// \brief DistributedSimulation<Model>: bedload::Simulation's coupled DEM / 1D-RANS period on a
/// bed cut into slabs over MPI ranks. The grains are decomposed (DistributedSystem); the fluid
/// column, one-dimensional, is solved whole on every rank from the same exact sums, so every
/// rank holds the same column and profiles, with the same bits for any number of ranks.

#include <algorithm>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/core/constants.hpp>
#include <bedload/core/error.hpp>
#include <bedload/core/exact_sum.hpp>
#include <bedload/coupling/fluid_forces.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/fluid/column.hpp>
#include <bedload/fluid/implicit_drag.hpp>
#include <bedload/io/binary.hpp>
#include <bedload/model.hpp>
#include <bedload/mpi/communicator.hpp>
#include <bedload/mpi/distributed_profiles.hpp>
#include <bedload/mpi/distributed_system.hpp>
#include <bedload/policies.hpp>
#include <bedload/simulation_config.hpp>
#include <bedload/simulation_setup.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace bedload::mpi {

/// \brief The coupled system of bedload::Simulation on the ranks of a Communicator.
///
/// One period T, as bedload::Simulation's: the DEM advances T with the fluid frozen, each owned
/// grain feeling drag and buoyancy; each grain's drag impulse is summed (it travels with the
/// grain when it changes rank) and handed to the fluid cells every drag_spread_interval steps;
/// then the grains are averaged (φ for the fluid) and every rank advances the same column T.
/// The sums over grains are exact (ExactSums), so the column, the profiles, θ and q* are the
/// same on every rank and for any number of ranks.
///
/// Compared with bedload::Simulation: no turbulent fluctuations, side walls or floor (a
/// ParameterError names the field), no size-class profiles; the per-grain sums follow the
/// partners' ids, so the bits differ from Simulation's and the statistics agree
/// (docs/mpi.md).
template <class ModelT>
class DistributedSimulation {
  using Checked = bedload::detail::CheckedModel<ModelT>;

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

  /// \brief Build the bed of \p config (every rank draws the whole bed from its seed and keeps
  /// the grains of id ≡ rank mod ranks, so that its memory holds its share alone; the
  /// DistributedSystem then sends them to their slabs) and the
  /// column, on a grid of ranks / \p ranks_y slabs in x by \p ranks_y in y
  /// (DistributedParameters::ranks_y). Collective; throws ParameterError (on every rank) for a
  /// configuration the decomposed run does not take, too many ranks (`ranks`, `ranks_y`) or a
  /// ranks_y that does not divide them.
  DistributedSimulation(Communicator comm, const SimulationConfig& config, int ranks_y = 1)
      : DistributedSimulation(make_share(std::move(comm), validated(config), ranks_y), config) {}

  /// \brief The validated configuration.
  [[nodiscard]] const SimulationConfig& config() const noexcept { return m_config; }
  /// \brief The decomposed grains.
  [[nodiscard]] DistributedSystem<ContactLawType>& grains() noexcept { return m_dem; }
  /// \brief The decomposed grains.
  [[nodiscard]] const DistributedSystem<ContactLawType>& grains() const noexcept { return m_dem; }
  /// \brief The fluid column (the same on every rank).
  [[nodiscard]] const fluid::Column<MixingLengthType>& column() const noexcept { return m_column; }
  /// \brief The fluid column; a change must be made alike on every rank.
  [[nodiscard]] fluid::Column<MixingLengthType>& column() noexcept { return m_column; }
  /// \brief The averaging grid.
  [[nodiscard]] const averaging::SlabGrid& grid() const noexcept { return m_grid; }
  /// \brief Index of the slab that is the bottom fluid cell.
  [[nodiscard]] std::size_t first_fluid_slab() const noexcept { return m_first_fluid_slab; }
  /// \brief Simulated time, s.
  [[nodiscard]] double time() const noexcept { return m_dem.time(); }
  /// \brief The profiles at the end of the last period, contact stress included (every rank).
  [[nodiscard]] const averaging::Profile& profile() const noexcept { return m_profile; }
  /// \brief The profiles of the steps recorded by the last advance_period(samples).
  [[nodiscard]] const std::vector<averaging::Profile>& samples() const noexcept {
    return m_samples;
  }
  /// \brief Total drag impulse the grains received, N s (an exact sum over the grains).
  [[nodiscard]] double drag_impulse_to_grains() const noexcept { return m_drag_to_grains; }
  /// \brief Total drag impulse the fluid lost, N s.
  [[nodiscard]] double drag_impulse_from_fluid() const noexcept { return m_drag_from_fluid; }

  /// \brief Let the bed settle in still water, as bedload::Simulation::deposit() (numerical
  /// damping, then none, each until the kinetic energy per grain is below the threshold; or,
  /// with a damped_duration, damped for that long), with the kinetic energy summed exactly over
  /// the ranks. Collective.
  dem::DepositionReport deposit(const dem::DepositionParameters& p = {}) {
    require_in_range("damping", p.damping, 0.0, 1.0, Bounds::right_open);
    require_positive("kinetic_energy_threshold", p.kinetic_energy_threshold);
    require_positive("max_time", p.max_time);
    require_positive("check_interval", p.check_interval);
    const auto still = [this](dem::ParticleStore& g, std::size_t owned) {
      typename coupling::FluidForces<DragType>::template Blocks<coupling::UniformFluid> blocks(
          m_forces, m_dem.domain(), m_still, nullptr);
      blocks.prepare(g);
      blocks.apply_block(g, 0, owned);
    };
    m_still = coupling::UniformFluid{.surface = m_column.height()};
    const double n_mobile = static_cast<double>(std::max<std::size_t>(1, m_dem.mobile_count()));
    const double mass =
        m_config.particle_density * constants::sphere_volume(0.5 * m_config.diameter);
    const double threshold =
        p.kinetic_energy_threshold * mass * std::max(m_config.gravity, 1e-300) * m_config.diameter;
    const auto per_check =
        static_cast<std::size_t>(std::max(1.0, std::ceil(p.check_interval / m_dem.time_step())));
    dem::DepositionReport report;
    const double previous = m_dem.local_damping();
    if (p.damped_duration > 0.0) {  // damped for a set time, as dem::deposit()
      require_non_negative("damped_duration", p.damped_duration);
      const double start = m_dem.time();
      m_dem.set_local_damping(p.damping);
      m_dem.run(std::max<std::size_t>(1, static_cast<std::size_t>(
                                             std::llround(p.damped_duration / m_dem.time_step()))),
                still);
      m_dem.check_state();
      m_dem.set_local_damping(previous);
      report.damped_time = m_dem.time() - start;
      report.final_kinetic_energy = m_dem.kinetic_energy() / n_mobile;
      sample_and_update_phi();
      return report;
    }
    const auto settle = [&](double& elapsed) {
      const double start = m_dem.time();
      do {
        m_dem.run(per_check, still);
        m_dem.check_state();
        elapsed = m_dem.time() - start;
        if (elapsed > p.max_time) {
          throw StateError("bedload: the bed did not settle within max_time = " +
                           bedload::detail::format_value(p.max_time) + " s");
        }
      } while (m_dem.kinetic_energy() / n_mobile > threshold);
    };
    m_dem.set_local_damping(p.damping);
    settle(report.damped_time);
    m_dem.set_local_damping(0.0);
    settle(report.undamped_time);
    m_dem.set_local_damping(previous);
    report.final_kinetic_energy = m_dem.kinetic_energy() / n_mobile;
    sample_and_update_phi();
    return report;
  }

  /// \brief One coupling period, as bedload::Simulation::advance_period(); with \p samples > 0,
  /// that many evenly spaced steps are sampled into samples(). Collective.
  void advance_period(std::size_t samples = 0) {
    const double period = m_config.coupling_period;
    const double end = m_dem.time() + period;
    typename coupling::FluidForces<DragType>::template Blocks<fluid::Column<MixingLengthType>>
        blocks(m_forces, m_dem.domain(), m_column, &m_grain_drag, nullptr);
    const auto fluid = [&blocks](dem::ParticleStore& g, std::size_t owned) {
      blocks.prepare(g);
      blocks.apply_block(g, 0, owned);
    };
    std::vector<double>& impulse = m_dem.carried(0);
    std::fill(impulse.begin(), impulse.end(), 0.0);
    const auto steps = static_cast<std::size_t>(std::llround(period / m_dem.time_step()));
    const std::size_t every = samples > 0 ? std::max<std::size_t>(1, steps / samples) : 0;
    m_samples.clear();
    std::vector<double> cells(m_column.cells(), 0.0);
    const auto spread = [&] {
      const std::vector<double> add =
          cell_impulses(m_dem, m_dem.carried(0), cells.size(), m_column.cell_size());
      for (std::size_t c = 0; c < cells.size(); ++c)
        cells[c] += add[c];
      std::vector<double>& j = m_dem.carried(0);
      std::fill(j.begin(), j.end(), 0.0);
    };
    double collected = 0.0;
    const auto in_period = [&](double t) { return t + 0.5 * m_dem.time_step() < end; };
    for (std::size_t s = 1; in_period(m_dem.time()); ++s) {
      m_dem.step(fluid);
      std::vector<double>& j = m_dem.carried(0);  // the grains' order may have changed
      const double dt = m_dem.time_step();
      for (std::size_t i = 0; i < m_dem.owned_count(); ++i)
        j[i] += m_grain_drag[i] * dt;
      if (every > 0 && s % every == 0 && m_samples.size() < samples)
        m_samples.push_back(m_sampler.sample(m_dem, owned_drag(), true));
      collected += dt;
      if (s % m_config.drag_spread_interval == 0) spread();
    }
    spread();
    double total = 0.0;
    for (double c : cells)
      total += c;
    m_drag_to_grains += total;
    sample_and_update_phi();
    fluid::MomentumBudget budget;
    const double area = m_config.length_x * m_config.length_y;
    if (m_config.drag_coupling == DragCoupling::exact) {
      std::vector<double> sink(cells.size());
      for (std::size_t c = 0; c < cells.size(); ++c)
        sink[c] = cells[c] / (collected * area * m_column.cell_size());
      budget = m_column.advance(collected, m_config.fluid_time_step, sink);
    } else {
      std::vector<double> grain_velocity(cells.size());
      for (std::size_t c = 0; c < cells.size(); ++c)
        grain_velocity[c] = m_profile.velocity[m_first_fluid_slab + c].x();
      const auto linear = fluid::yade_drag_sink(
          std::span<const double>(m_profile.drag).subspan(m_first_fluid_slab, cells.size()),
          m_column.velocity(), grain_velocity, m_config.fluid.density, m_config.fluid_time_step);
      budget = m_column.advance(collected, m_config.fluid_time_step, linear.explicit_part,
                                linear.implicit_coefficient);
    }
    m_drag_from_fluid += budget.drag_impulse * area;
    for (double u : m_column.velocity()) {
      if (!std::isfinite(u)) throw StateError("bedload: the fluid velocity is not finite");
    }
  }

  /// \brief Advance \p duration (s) in whole periods, calling \p observer(*this) after each.
  template <class Observer>
  void run(double duration, Observer&& observer) {
    const double end = time() + duration;
    while (time() + 0.5 * m_config.coupling_period < end) {
      advance_period();
      observer(*this);
    }
  }

  /// \brief q* = Σ V_p v_x,p / (l_x l_y) / √((ρ_p/ρ_f − 1) g cos α d³), summed exactly over the
  /// ranks (the same on every rank). Collective.
  [[nodiscard]] double transport_rate() const {
    const dem::ParticleStore& p = m_dem.grains();
    ExactSums flux(1);
    for (std::size_t i = 0; i < m_dem.owned_count(); ++i)
      flux.add(0, constants::sphere_volume(p.radius[i]) * p.velocity.x[i]);
    m_dem.reduce(flux);
    return flux.value(0) / (m_config.length_x * m_config.length_y) / transport_scale();
  }

  /// \brief √((ρ_p/ρ_f − 1) g cos α d³), m²/s: the unit of q*.
  [[nodiscard]] double transport_scale() const noexcept {
    const double d = m_config.diameter;
    return std::sqrt((m_config.particle_density / m_config.fluid.density - 1.0) * m_config.gravity *
                     std::cos(m_config.slope) * d * d * d);
  }

  /// \brief Shields number of the fluid profile, θ = τ_b/((ρ_p − ρ_f) g cos α d).
  [[nodiscard]] double shields_number() const {
    return fluid::shields_number(m_column.bed_shear_stress(), m_config.particle_density,
                                 m_config.fluid.density, m_config.gravity, m_config.slope,
                                 m_config.diameter);
  }

  /// \brief The fluid column on the averaging grid, as bedload::Simulation::fluid_profile().
  [[nodiscard]] std::vector<double> fluid_profile() const {
    return bedload::detail::fluid_on_grid(m_column, m_grid, m_first_fluid_slab);
  }

  /// \brief What analysis::analyse needs to know of this run.
  [[nodiscard]] analysis::RheologySettings rheology_settings() const {
    return bedload::detail::rheology_settings(m_config, m_config.diameter);
  }

  /// \brief Format version of checkpoints of a decomposed coupled run (bedload::Simulation's and
  /// DistributedSystem's have their own; each refuses the others').
  static constexpr std::uint32_t checkpoint_version = 1002;

  /// \brief Write the whole state at a period boundary to \p path: the configuration, the
  /// column, the drag sums, the last profile and \p extra's state (called with the writer on
  /// rank 0 alone: a caller's state that is the same on every rank), then the grains gathered by
  /// id with their contacts' histories (DistributedSystem::save()). Rank 0 writes, atomically and
  /// checksummed. The file restarts on any number of ranks. Collective; a failure to write
  /// throws Error on every rank, and the file on disk stays the last one written.
  template <class Extra = std::nullptr_t>
  void save_checkpoint(const std::filesystem::path& path, Extra&& extra = nullptr) const {
    io::BinaryWriter shared;
    on_root(m_dem.communicator(), [&] {
      shared.put(m_config);
      m_column.save(shared);
      shared.put(m_drag_to_grains);
      shared.put(m_drag_from_fluid);
      m_profile.save(shared);
      if constexpr (!std::is_same_v<std::decay_t<Extra>, std::nullptr_t>) extra(shared);
    });
    io::BinaryWriter w;
    w.put(shared.bytes());
    m_dem.save(w);
    on_root(m_dem.communicator(), [&] { w.write_file(path, checkpoint_version); });
  }

  /// \brief The configuration a checkpoint of save_checkpoint() was written for (rank 0 reads
  /// the file, checked whole, and hands it to every rank). Collective; throws Error on every
  /// rank for a file that is not such a checkpoint (a single-process one, say), or is damaged.
  [[nodiscard]] static SimulationConfig checkpoint_config(const Communicator& comm,
                                                          const std::filesystem::path& path) {
    std::vector<SimulationConfig> config(1);
    on_root(comm, [&] {
      io::BinaryReader r = open_checkpoint(path);
      std::vector<unsigned char> shared;
      r.get(shared);
      io::BinaryReader head(path.string(), std::move(shared));
      head.get(config[0]);
    });
    comm.broadcast(config);
    return config[0];
  }

  /// \brief Restore a state save_checkpoint() wrote for the same configuration, on this run's
  /// ranks (any number: the grains go to their slabs); \p extra, if given, reads the caller's
  /// state on every rank. The run then goes on with the bits the saved run would have had.
  /// Collective; throws (on every rank) Error for a file that is not such a checkpoint, is
  /// damaged or was written for another configuration, and ParameterError naming `ranks` for
  /// more ranks than the bed has slabs; this simulation is then as it was.
  template <class Extra = std::nullptr_t>
  void load_checkpoint(const std::filesystem::path& path, Extra&& extra = nullptr) {
    const Communicator& comm = m_dem.communicator();
    std::optional<io::BinaryReader> file;
    std::vector<unsigned char> shared;
    on_root(comm, [&] {
      file.emplace(open_checkpoint(path));
      file->get(shared);
    });
    // The shared part, read alike on every rank: the same checks throw on every rank.
    comm.broadcast(shared);
    io::BinaryReader r(path.string(), std::move(shared));
    SimulationConfig saved;
    r.get(saved);
    if (const std::string field = m_config.first_difference(saved); !field.empty()) {
      throw Error("bedload: checkpoint '" + path.string() +
                  "' was written for another configuration (its " + field + " differs)");
    }
    fluid::Column<MixingLengthType> column = m_column;
    double to_grains = 0.0, from_fluid = 0.0;
    column.load(r);
    r.get(to_grains);
    r.get(from_fluid);
    averaging::Profile profile;
    profile.load(r, m_grid.size());
    if constexpr (!std::is_same_v<std::decay_t<Extra>, std::nullptr_t>) extra(r);
    r.finish();
    // The grains: rank 0 reads them on and sends each to its slab.
    DistributedSystem<ContactLawType> dem(comm, file ? &*file : nullptr, m_dem.domain(),
                                          m_dem.law(), m_dem.parameters());
    on_root(comm, [&] { file->finish(); });
    m_dem = std::move(dem);
    m_column = std::move(column);
    m_drag_to_grains = to_grains;
    m_drag_from_fluid = from_fluid;
    m_profile = std::move(profile);
    m_samples.clear();
    m_grain_drag.clear();
  }

  /// \brief Particle-steps done so far, over all ranks.
  [[nodiscard]] double particle_steps() const noexcept {
    return static_cast<double>(m_dem.steps()) * static_cast<double>(m_dem.total_count());
  }

 private:
  static const SimulationConfig& validated(const SimulationConfig& c) {
    c.validate();
    if (c.fluctuations != coupling::Fluctuations::none)
      throw_parameter_error("fluctuations", static_cast<double>(c.fluctuations),
                            "none (0): a decomposed run has no turbulent fluctuations yet");
    if (c.side_walls != SideWalls::none)
      throw_parameter_error("side_walls", static_cast<double>(c.side_walls),
                            "none (0): a decomposed run is periodic in y");
    if (c.floor != BedFloor::none)
      throw_parameter_error("floor", static_cast<double>(c.floor),
                            "none (0): a decomposed run has no plane floor");
    return c;
  }

  // This rank's share of the bed and the DEM's parameters.
  struct Share {
    Communicator comm;
    dem::ParticleStore grains;
    DistributedParameters parameters;
  };
  static Share make_share(Communicator comm, const SimulationConfig& config, int ranks_y) {
    const auto ranks = static_cast<std::int64_t>(comm.size());
    const std::int64_t me = comm.rank();
    Share s{std::move(comm), {}, {}};
    s.grains = bedload::detail::make_bed(
        config, [&](std::int64_t id, const Vec3&, bool) { return id % ranks == me; });
    // The time step bedload::Simulation takes: the configuration's, or the lightest pair's
    // contact time over steps_per_contact (the two lightest mobile grains of all ranks).
    const ContactLawType law = ContactLawType::from_config(config);
    const double pair = lightest_pair_mass(s.comm, s.grains, s.grains.size());
    const double contact_time = law.contact_time(pair);
    s.parameters.time_step =
        config.time_step > 0.0 ? config.time_step : contact_time / config.steps_per_contact;
    s.parameters.skin = config.resolved_skin();
    s.parameters.ranks_y = ranks_y;
    bedload::detail::check_time_step(config, contact_time, s.parameters.time_step);
    return s;
  }

  DistributedSimulation(Share share, const SimulationConfig& config)
      : m_config(config),
        m_dem(std::move(share.comm), std::move(share.grains),
              dem::Domain(config.length_x, config.length_y, config.slope, config.gravity),
              ContactLawType::from_config(config), share.parameters),
        m_column(bedload::detail::column_parameters(config), MixingLengthType::from_config(config)),
        m_forces(DragType::from_config(config),
                 {.fluid = config.fluid, .cell_velocity = config.cell_velocity != 0}),
        m_grid(bedload::detail::make_grid(config, KernelType::from_config(config))),
        m_sampler(m_grid, config.length_x * config.length_y, KernelType::from_config(config),
                  true) {
    // As bedload::Simulation: the column sees no grains (φ = 0) until deposit() or the end of
    // the first period samples them.
    m_first_fluid_slab = static_cast<std::size_t>(std::llround(-m_grid.bottom() / m_grid.dz()));
  }

  // Open \p path as a checkpoint of this class, naming the other kinds of checkpoint.
  static io::BinaryReader open_checkpoint(const std::filesystem::path& path) {
    const std::optional<std::uint32_t> format = io::checkpoint_format(path);
    if (format && *format != checkpoint_version) {
      const std::uint32_t version = *format;
      throw Error("bedload: checkpoint '" + path.string() + "' has format version " +
                  std::to_string(version) + ", not a decomposed coupled run's (" +
                  std::to_string(checkpoint_version) + ")" +
                  (version == DistributedSystem<ContactLawType>::checkpoint_version
                       ? ": it holds grains alone (DistributedSystem::save_checkpoint)"
                       : ": a single-process run's checkpoint cannot restart a decomposed run"));
    }
    return io::BinaryReader(path, checkpoint_version);
  }

  // The owned grains' drags of the last step (the fluid forces write one per local entry).
  [[nodiscard]] std::span<const double> owned_drag() const noexcept {
    if (m_grain_drag.size() < m_dem.owned_count()) return {};
    return std::span<const double>(m_grain_drag).first(m_dem.owned_count());
  }

  void sample_and_update_phi() {
    m_profile = m_sampler.sample(m_dem, owned_drag(), true);
    std::vector<double> phi(m_column.cells());
    for (std::size_t c = 0; c < phi.size(); ++c)
      phi[c] = m_profile.phi[m_first_fluid_slab + c];
    m_column.set_solid_fraction(phi);
  }

  SimulationConfig m_config;
  DistributedSystem<ContactLawType> m_dem;
  fluid::Column<MixingLengthType> m_column;
  coupling::FluidForces<DragType> m_forces;
  coupling::UniformFluid m_still{};
  averaging::SlabGrid m_grid;
  DistributedSampler<KernelType> m_sampler;
  averaging::Profile m_profile;
  std::vector<averaging::Profile> m_samples;
  std::vector<double> m_grain_drag;
  std::size_t m_first_fluid_slab = 0;
  double m_drag_to_grains = 0.0;
  double m_drag_from_fluid = 0.0;
};

}  // namespace bedload::mpi
