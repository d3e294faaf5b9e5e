#pragma once
// What the Python module holds of a run: one interface over the fixed set of compiled
// Simulation types that the programs use (the paper's, Hertz-Mindlin's, the lubrication film's,
// the Stokes-number restitution's, and SelectableModel for a drag, mixing length or kernel
// chosen at run time), so that bedload.Simulation is one Python class. Each type's handle is
// made in the translation unit where bedload_rheometer compiles its run (rheometer_models.cpp,
// rheometer_immersed.cpp, rheometer_selectable.cpp), so that each Simulation is compiled once
// for both.

#include <bedload/analysis/rheology.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/slab_grid.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/particle_store.hpp>
#include <bedload/simulation_config.hpp>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace bedload_python {

/// One coupled run, whichever Simulation<Model> it is.
class SimulationHandle {
 public:
  virtual ~SimulationHandle() = default;
  /// The compiled model: "paper", "hertz", "film", "stokes" or "selectable".
  [[nodiscard]] virtual const char* model() const noexcept = 0;
  [[nodiscard]] virtual const bedload::SimulationConfig& config() const noexcept = 0;
  virtual bedload::dem::DepositionReport deposit() = 0;
  virtual void advance_period(std::size_t samples) = 0;
  virtual void save_checkpoint(const std::filesystem::path& path) const = 0;
  virtual void load_checkpoint(const std::filesystem::path& path) = 0;
  virtual void set_flow(double slope, double water_depth) = 0;
  [[nodiscard]] virtual double time() const noexcept = 0;
  [[nodiscard]] virtual double time_step() const noexcept = 0;
  [[nodiscard]] virtual double transport_rate() const noexcept = 0;
  [[nodiscard]] virtual double shields_number() const = 0;
  [[nodiscard]] virtual double particle_steps() const noexcept = 0;
  [[nodiscard]] virtual bedload::dem::ParticleStore& grains() noexcept = 0;
  [[nodiscard]] virtual const std::vector<double>& grain_drag() const noexcept = 0;
  [[nodiscard]] virtual const bedload::averaging::Profile& profile() const noexcept = 0;
  [[nodiscard]] virtual const bedload::averaging::SlabGrid& grid() const noexcept = 0;
  [[nodiscard]] virtual std::size_t sample_count() const noexcept = 0;
  [[nodiscard]] virtual double sample_time(std::size_t k) const = 0;
  [[nodiscard]] virtual const bedload::averaging::Profile& sample_profile(std::size_t k) const = 0;
  /// Per fluid cell: centre height, velocity, solid fraction, eddy viscosity and Reynolds
  /// stress (the means of the cell's faces), as bedload_rheometer's fluid_column.csv.
  [[nodiscard]] virtual std::vector<std::vector<double>> fluid_column() = 0;
  /// Simulation::fluid_profile(): three blocks of grid().size() values.
  [[nodiscard]] virtual std::vector<double> fluid_profile() const = 0;
  /// Simulation::rheology_settings(): what the rheology analysis needs of the run.
  [[nodiscard]] virtual bedload::analysis::RheologySettings rheology_settings() const = 0;
};

/// The handle of a new run of \p c, of the type its contact law, lubrication and policy
/// choices need (the rule of bedload_rheometer).
std::unique_ptr<SimulationHandle> make_simulation(const bedload::SimulationConfig& c);

/// The handle of the run saved in the checkpoint \p path, of the type its configuration needs.
std::unique_ptr<SimulationHandle> load_simulation(const std::filesystem::path& path);

std::unique_ptr<SimulationHandle> make_paper(const bedload::SimulationConfig& c);
std::unique_ptr<SimulationHandle> make_hertz(const bedload::SimulationConfig& c);
std::unique_ptr<SimulationHandle> make_film(const bedload::SimulationConfig& c);
std::unique_ptr<SimulationHandle> make_stokes(const bedload::SimulationConfig& c);
std::unique_ptr<SimulationHandle> make_selectable(const bedload::SimulationConfig& c);

/// SimulationHandle for Simulation type \p Sim.
template <class Sim>
class SimulationOf final : public SimulationHandle {
 public:
  SimulationOf(const char* name, const bedload::SimulationConfig& c) : m_name(name), m_sim(c) {}
  const char* model() const noexcept override { return m_name; }
  const bedload::SimulationConfig& config() const noexcept override { return m_sim.config(); }
  bedload::dem::DepositionReport deposit() override { return m_sim.deposit(); }
  void advance_period(std::size_t samples) override { m_sim.advance_period(samples); }
  void save_checkpoint(const std::filesystem::path& path) const override {
    m_sim.save_checkpoint(path);
  }
  void load_checkpoint(const std::filesystem::path& path) override { m_sim.load_checkpoint(path); }
  void set_flow(double slope, double water_depth) override { m_sim.set_flow(slope, water_depth); }
  double time() const noexcept override { return m_sim.time(); }
  double time_step() const noexcept override { return m_sim.grains().time_step(); }
  double transport_rate() const noexcept override { return m_sim.transport_rate(); }
  double shields_number() const override { return m_sim.shields_number(); }
  double particle_steps() const noexcept override { return m_sim.particle_steps(); }
  bedload::dem::ParticleStore& grains() noexcept override { return m_sim.grains().particles(); }
  const std::vector<double>& grain_drag() const noexcept override { return m_sim.grain_drag(); }
  const bedload::averaging::Profile& profile() const noexcept override { return m_sim.profile(); }
  const bedload::averaging::SlabGrid& grid() const noexcept override { return m_sim.grid(); }
  std::size_t sample_count() const noexcept override { return m_sim.samples().size(); }
  double sample_time(std::size_t k) const override { return m_sim.samples().at(k).time; }
  const bedload::averaging::Profile& sample_profile(std::size_t k) const override {
    return m_sim.samples().at(k).profile;
  }
  std::vector<std::vector<double>> fluid_column() override {
    auto& column = m_sim.column();
    const auto nut = column.eddy_viscosity();
    std::vector<std::vector<double>> out(5, std::vector<double>(column.cells()));
    for (std::size_t k = 0; k < column.cells(); ++k) {
      out[0][k] = column.cell_centre(k);
      out[1][k] = column.velocity()[k];
      out[2][k] = column.solid_fraction()[k];
      out[3][k] = 0.5 * (nut[k] + nut[k + 1]);
      out[4][k] = 0.5 * (column.reynolds_stress(k) + column.reynolds_stress(k + 1));
    }
    return out;
  }
  std::vector<double> fluid_profile() const override { return m_sim.fluid_profile(); }
  bedload::analysis::RheologySettings rheology_settings() const override {
    return m_sim.rheology_settings();
  }

 private:
  const char* m_name;
  Sim m_sim;
};

}  // namespace bedload_python
