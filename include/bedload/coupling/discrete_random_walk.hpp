#pragma once
/// \file
/// \brief DiscreteRandomWalk: the turbulent velocity fluctuations of Maurin et al. (2015), a
/// discrete random walk (DRW) whose steps have the local Reynolds stress.

#include <algorithm>
#include <bedload/core/error.hpp>
#include <bedload/core/random.hpp>
#include <bedload/coupling/concepts.hpp>
#include <bedload/dem/particle_store.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>

namespace bedload::coupling {

/// \brief The parameters of DiscreteRandomWalk.
///
/// The fluctuations are Gaussian, with standard deviations proportional to the local friction
/// velocity u* = √(R_xz/ρ_f): σ_u = a_u u* streamwise, σ_w = a_w u* normal to the bed, σ_v =
/// a_v u* across, and the streamwise and normal parts correlated so that ⟨u′w′⟩ = −u*², the
/// Reynolds shear stress the mixing length gives: their correlation is −1/(a_u a_w), so
/// a_u a_w ≥ 1. The defaults, (a_u, a_w, a_v) = (√2, 1, 1), are the published DRW runs' (Maurin
/// et al. 2015, Yade's HydroForceEngine): w′ = u* n₁, u′ = u* (n₂ − n₁) and v′ = u* n₃ for
/// independent standard normals, the fewest assumptions that give the Reynolds stress.
/// Open-channel measurements near a bed give about (2.3, 1.27, 1.63) (Nezu & Nakagawa 1993), a
/// choice of the user's.
struct DiscreteRandomWalkParameters {
  /// \brief Whether the fluctuations are on (off: active() is false and nothing is drawn).
  bool enabled = false;
  /// \brief Eddy lifetime τ, s (≥ 0): every grain holds its fluctuation this long. 0 (the
  /// default) takes, at each draw, the water depth over the mean fluid velocity above the bed,
  /// h_w/U (Maurin et al. 2015).
  double lifetime = 0.0;
  /// \brief a_u = σ_u/u*.
  double streamwise_intensity = 1.4142135623730951;
  /// \brief a_w = σ_w/u*.
  double normal_intensity = 1.0;
  /// \brief a_v = σ_v/u*.
  double spanwise_intensity = 1.0;
  /// \brief The solid fraction that marks the bed surface (bed_elevation()), in (0, 1).
  double bed_fraction = 0.5;
  /// \brief Seed of the draws.
  std::uint64_t seed = 1;

  /// \brief Throw ParameterError, naming SimulationConfig's field, for a bad value.
  void validate() const {
    if (!(lifetime >= 0.0 && std::isfinite(lifetime))) {
      throw_parameter_error("fluctuation_lifetime", lifetime,
                            ">= 0 s, finite (0: water depth / mean velocity above the bed)");
    }
    require_in_range("fluctuation_streamwise", streamwise_intensity, 0.0, 1e3);
    require_in_range("fluctuation_normal", normal_intensity, 0.0, 1e3);
    require_in_range("fluctuation_spanwise", spanwise_intensity, 0.0, 1e3);
    if (!(streamwise_intensity * normal_intensity >= 1.0)) {
      throw_parameter_error(
          "fluctuation_streamwise", streamwise_intensity,
          ">= 1 / fluctuation_normal = " + detail::format_value(1.0 / normal_intensity) +
              " (the Reynolds stress <u'w'> = -u*^2 needs sigma_u sigma_w >= u*^2)");
    }
    require_in_range("fluctuation_bed_fraction", bed_fraction, 0.0, 1.0, Bounds::open);
  }
};

/// \brief Turbulent velocity fluctuations as a discrete random walk: a VelocityFluctuations.
///
/// Every lifetime τ all grains draw anew: a grain whose centre is above the bed surface z_b and
/// below the free surface takes a Gaussian fluctuation (DiscreteRandomWalkParameters says which)
/// with the friction velocity u* = √(max(R_xz, 0)/ρ_f) of the Reynolds stress at its centre
/// (linear between the column's faces); every other grain takes none. It holds it until the next
/// draw, wherever it goes. Draws are made at the start of a coupling period, the first one at
/// the first period and each next one at the first period that starts τ or more after it (to
/// within FlowState::time_tolerance), so the lifetime is kept to within a period.
///
/// Grain j's draw number k comes from KeyedRandom(seed, k, j): the same seed gives the same
/// fluctuations at any thread count and in any storage order.
class DiscreteRandomWalk {
 public:
  /// \brief Off.
  DiscreteRandomWalk() = default;
  /// \brief With parameters \p p (validated).
  explicit DiscreteRandomWalk(const DiscreteRandomWalkParameters& p) : m_p(p) { p.validate(); }

  /// \brief From a SimulationConfig's `fluctuations`, `fluctuation_*` fields and `seed`.
  template <class Config>
  [[nodiscard]] static DiscreteRandomWalk from_config(const Config& c) {
    DiscreteRandomWalkParameters p;
    p.enabled = c.fluctuations == Fluctuations::discrete_random_walk;
    p.lifetime = c.fluctuation_lifetime;
    p.streamwise_intensity = c.fluctuation_streamwise;
    p.normal_intensity = c.fluctuation_normal;
    p.spanwise_intensity = c.fluctuation_spanwise;
    p.bed_fraction = c.fluctuation_bed_fraction;
    p.seed = c.seed;
    return DiscreteRandomWalk(p);
  }

  /// \brief The parameters.
  [[nodiscard]] const DiscreteRandomWalkParameters& parameters() const noexcept { return m_p; }
  /// \brief Throw ParameterError for bad parameters.
  void validate() const { m_p.validate(); }
  /// \brief Whether the fluctuations are on.
  [[nodiscard]] bool active() const noexcept { return m_p.enabled; }
  /// \brief The fluctuations by grain id, m/s.
  [[nodiscard]] const dem::Vec3Array& by_id() const noexcept { return m_u; }
  /// \brief Draws made so far.
  [[nodiscard]] std::uint64_t draws() const noexcept { return m_draws; }
  /// \brief The bed surface z_b of the last draw, m.
  [[nodiscard]] double bed() const noexcept { return m_bed; }
  /// \brief The lifetime of the last draw, s (infinite before the first, or when the fluid
  /// above the bed does not flow).
  [[nodiscard]] double lifetime() const noexcept { return m_lifetime; }

  /// \brief The bed surface of a column of cells of size \p dz with solid fractions \p phi:
  /// going down from the top cell, the first cell whose φ reaches \p threshold; z_b is the
  /// height where φ, linear between that cell's centre and the centre above, equals the
  /// threshold (that cell's centre if it is the top cell). 0, the column's bottom, if no cell
  /// reaches it. (The published runs take the first such cell from the top that is also denser
  /// than the cell above it, the first peak of the φ profile.)
  [[nodiscard]] static double bed_elevation(std::span<const double> phi, double dz,
                                            double threshold) noexcept {
    for (std::size_t k = phi.size(); k-- > 0;) {
      if (!(phi[k] >= threshold)) continue;
      const double centre = (static_cast<double>(k) + 0.5) * dz;
      if (k + 1 == phi.size()) return centre;
      const double above = phi[k + 1];  // < threshold <= phi[k]
      return centre + dz * (phi[k] - threshold) / (phi[k] - above);
    }
    return 0.0;
  }

  /// \brief Draw anew if a lifetime has passed since the last draw (or none was made).
  void update(const FlowState& s, const dem::ParticleStore& g) {
    if (!m_p.enabled) return;
    resize(g);
    if (m_draws > 0 && s.time + s.time_tolerance < m_next) return;
    draw(s, g);
  }

  /// \brief Append the state to \p w (checkpoints).
  template <class Writer>
  void save(Writer& w) const {
    w.put(m_u.x);
    w.put(m_u.y);
    w.put(m_u.z);
    w.put(m_next);
    w.put(m_lifetime);
    w.put(m_bed);
    w.put(m_draws);
  }
  /// \brief Read what save() wrote.
  template <class Reader>
  void load(Reader& r) {
    r.get(m_u.x);
    r.get(m_u.y);
    r.get(m_u.z);
    r.get(m_next);
    r.get(m_lifetime);
    r.get(m_bed);
    r.get(m_draws);
    if (m_u.y.size() != m_u.x.size() || m_u.z.size() != m_u.x.size()) {
      throw Error("bedload: checkpoint is malformed (velocity fluctuations of unequal lengths)");
    }
  }

 private:
  // Room for every grain id (ids are the insertion order, below the grain count).
  void resize(const dem::ParticleStore& g) {
    std::size_t n = 0;
    for (const std::int64_t id : g.id)
      n = std::max(n, static_cast<std::size_t>(id) + 1);
    if (m_u.x.size() == n) return;
    m_u.x.resize(n, 0.0);
    m_u.y.resize(n, 0.0);
    m_u.z.resize(n, 0.0);
  }

  void draw(const FlowState& s, const dem::ParticleStore& g) {
    const double dz = s.cell_size;
    const double bed = bed_elevation(s.solid_fraction, dz, m_p.bed_fraction);
    // The mean fluid velocity above the bed: the cells whose centre is above z_b.
    double sum = 0.0;
    std::size_t cells = 0;
    for (std::size_t c = 0; c < s.velocity.size(); ++c) {
      if ((static_cast<double>(c) + 0.5) * dz > bed) sum += s.velocity[c], ++cells;
    }
    const double mean = cells > 0 ? sum / static_cast<double>(cells) : 0.0;
    double lifetime = m_p.lifetime;
    if (lifetime == 0.0) {
      lifetime = mean > 0.0 ? (s.height - bed) / mean : std::numeric_limits<double>::infinity();
    }
    const double a_u = m_p.streamwise_intensity;
    const double a_w = m_p.normal_intensity;
    const double a_v = m_p.spanwise_intensity;
    const double correlation = -1.0 / (a_u * a_w);
    const double independent = std::sqrt(1.0 - correlation * correlation);
    const bool flows = std::isfinite(lifetime);
    for (std::size_t i = 0; i < g.size(); ++i) {
      const auto j = static_cast<std::size_t>(g.id[i]);
      const double z = g.position.z[i];
      double ux = 0.0, uy = 0.0, uz = 0.0;
      const double u_star = flows && z > bed && z <= s.height
                                ? std::sqrt(std::max(stress_at(s, z), 0.0) / s.fluid_density)
                                : 0.0;
      if (u_star > 0.0) {
        KeyedRandom random(m_p.seed, m_draws, j);
        double n1, n2, n3, n4;
        random.normal_pair(n1, n2);
        random.normal_pair(n3, n4);
        uz = a_w * u_star * n1;
        ux = a_u * u_star * (correlation * n1 + independent * n2);
        uy = a_v * u_star * n3;
      }
      m_u.x[j] = ux;
      m_u.y[j] = uy;
      m_u.z[j] = uz;
    }
    ++m_draws;
    m_bed = bed;
    m_lifetime = lifetime;
    // Without flow above the bed (no lifetime) the next period draws again.
    m_next = flows ? s.time + lifetime : s.time;
  }

  // R_xz at height z, linear between the faces f dz (the column has n + 1 >= 2 faces), Pa.
  static double stress_at(const FlowState& s, double z) noexcept {
    const std::span<const double> r = s.reynolds_stress;
    if (r.size() < 2) return r.empty() ? 0.0 : r[0];
    const auto last = static_cast<double>(r.size() - 1);
    const double position = std::clamp(z / s.cell_size, 0.0, last);
    const std::size_t f = std::min(static_cast<std::size_t>(position), r.size() - 2);
    const double t = position - static_cast<double>(f);
    return (1.0 - t) * r[f] + t * r[f + 1];
  }

  DiscreteRandomWalkParameters m_p{};
  dem::Vec3Array m_u;
  double m_next = 0.0;
  double m_lifetime = std::numeric_limits<double>::infinity();
  double m_bed = 0.0;
  std::uint64_t m_draws = 0;
};

}  // namespace bedload::coupling
