#pragma once
/// \file
/// \brief Time averages of depth profiles over a window, with batch-means standard errors.

#include <bedload/averaging/profiles.hpp>
#include <bedload/core/error.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace bedload::averaging {

/// \brief The time average of a window and the standard error of each value.
struct AveragedProfiles {
  /// \brief Time averages.
  Profile mean;
  /// \brief Standard errors of the time averages (batch means), same units.
  Profile standard_error;
  /// \brief Number of samples averaged.
  std::size_t samples = 0;
  /// \brief Number of batches with samples.
  std::size_t batches = 0;
};

/// \brief Accumulates instantaneous Profiles over the window [start, start + window).
///
/// Phase averaging as Jackson's: the solid fraction, the drag and the stresses are plain time
/// means, while the grain velocity and the velocity fluctuations are weighted by the solid volume
/// of each sample (Σ_t φ v / Σ_t φ), so an instant with few grains in a slab counts little in its
/// velocity. The window is cut into equal batches by time; the standard error of a value is the
/// standard deviation of its batch means over √(batches), which accounts for the correlation
/// between samples shorter than a batch.
class TimeAverage {
 public:
  /// \brief Average profiles of \p slabs slabs from \p start (s) over \p window (s, > 0), in
  /// \p batches batches (≥ 2).
  TimeAverage(std::size_t slabs, double start, double window, std::size_t batches = 10)
      : m_slabs(slabs), m_start(start), m_window(window), m_batches(batches) {
    require_finite("start", start);
    require_positive("averaging_window", window);
    if (batches < 2) throw_parameter_error("batches", static_cast<double>(batches), ">= 2");
    if (slabs == 0) throw_parameter_error("slab_count", 0, ">= 1");
    m_sum.assign(batches, Sums(slabs));
    m_counts.assign(batches, 0);
  }

  /// \brief Add the sample \p p taken at time \p t ∈ [start, start + window).
  void add(double t, const Profile& p) {
    if (!(t >= m_start && t < m_start + m_window)) {
      throw ParameterError("sample_time", detail::format_value(t),
                           "[" + detail::format_value(m_start) + ", " +
                               detail::format_value(m_start + m_window) + ") s, the window");
    }
    if (p.size() != m_slabs) {
      throw ParameterError("profile.size", std::to_string(p.size()),
                           "= " + std::to_string(m_slabs));
    }
    auto b = static_cast<std::size_t>((t - m_start) / m_window * static_cast<double>(m_batches));
    b = b < m_batches ? b : m_batches - 1;
    m_sum[b].add(p);
    ++m_counts[b];
  }

  /// \brief Write the accumulated sums to a checkpoint.
  template <class Writer>
  void save(Writer& w) const {
    for (const Sums& b : m_sum)
      b.save(w);
    std::vector<std::uint64_t> counts(m_counts.begin(), m_counts.end());
    w.put(counts);
  }
  /// \brief Restore what save() wrote (same slabs and batches).
  template <class Reader>
  void load(Reader& r) {
    for (Sums& b : m_sum)
      b.load(r);
    std::vector<std::uint64_t> counts;
    r.get(counts);
    if (counts.size() != m_batches)
      throw Error("bedload: checkpoint has " + std::to_string(counts.size()) +
                  " batches, this run " + std::to_string(m_batches));
    for (std::size_t b = 0; b < m_batches; ++b)
      m_counts[b] = static_cast<std::size_t>(counts[b]);
  }

  /// \brief Number of samples added.
  [[nodiscard]] std::size_t samples() const noexcept {
    std::size_t n = 0;
    for (auto c : m_counts)
      n += c;
    return n;
  }

  /// \brief The averages and their standard errors (zero where fewer than two batches have
  /// samples).
  [[nodiscard]] AveragedProfiles result() const {
    AveragedProfiles out{Profile(m_slabs), Profile(m_slabs), samples(), 0};
    Sums total(m_slabs);
    std::size_t total_count = 0;
    std::vector<Profile> batch_means;
    for (std::size_t b = 0; b < m_batches; ++b) {
      if (m_counts[b] == 0) continue;
      total.merge(m_sum[b]);
      total_count += m_counts[b];
      batch_means.push_back(m_sum[b].mean(m_counts[b]));
    }
    out.batches = batch_means.size();
    if (total_count == 0) return out;
    out.mean = total.mean(total_count);
    const double nb = static_cast<double>(batch_means.size());
    if (batch_means.size() < 2) return out;
    auto se = [&](auto get) {
      // get(profile) returns a reference to the value; sample standard deviation / √nb.
      double mean = 0.0;
      for (const auto& m : batch_means)
        mean += get(m);
      mean /= nb;
      double var = 0.0;
      for (const auto& m : batch_means)
        var += (get(m) - mean) * (get(m) - mean);
      return std::sqrt(var / (nb - 1.0) / nb);
    };
    for (std::size_t k = 0; k < m_slabs; ++k) {
      out.standard_error.volume[k] = se([k](const Profile& m) { return m.volume[k]; });
      out.standard_error.phi[k] = se([k](const Profile& m) { return m.phi[k]; });
      out.standard_error.drag[k] = se([k](const Profile& m) { return m.drag[k]; });
      out.standard_error.centres[k] = se([k](const Profile& m) { return m.centres[k]; });
      for (int a = 0; a < 3; ++a) {
        out.standard_error.velocity[k][a] =
            se([k, a](const Profile& m) { return m.velocity[k][a]; });
        for (int c = 0; c < 3; ++c) {
          out.standard_error.fluctuation[k](a, c) =
              se([k, a, c](const Profile& m) { return m.fluctuation[k](a, c); });
          out.standard_error.kinetic_stress[k](a, c) =
              se([k, a, c](const Profile& m) { return m.kinetic_stress[k](a, c); });
          out.standard_error.contact_stress[k](a, c) =
              se([k, a, c](const Profile& m) { return m.contact_stress[k](a, c); });
        }
      }
    }
    return out;
  }

 private:
  // Sums over samples: plain sums for the plain means, volume-weighted sums (and the volume
  // sum) for the phase averages.
  struct Sums {
    Profile plain;
    std::vector<Vec3> volume_velocity;
    std::vector<Tensor> volume_fluctuation;
    explicit Sums(std::size_t n)
        : plain(n), volume_velocity(n, Vec3::Zero()), volume_fluctuation(n, Tensor::Zero()) {}
    void add(const Profile& p) {
      for (std::size_t k = 0; k < p.size(); ++k) {
        plain.volume[k] += p.volume[k];
        plain.phi[k] += p.phi[k];
        plain.drag[k] += p.drag[k];
        plain.centres[k] += p.centres[k];
        plain.kinetic_stress[k] += p.kinetic_stress[k];
        plain.contact_stress[k] += p.contact_stress[k];
        volume_velocity[k] += p.volume[k] * p.velocity[k];
        volume_fluctuation[k] += p.volume[k] * p.fluctuation[k];
      }
    }
    void merge(const Sums& o) {
      for (std::size_t k = 0; k < plain.size(); ++k) {
        plain.volume[k] += o.plain.volume[k];
        plain.phi[k] += o.plain.phi[k];
        plain.drag[k] += o.plain.drag[k];
        plain.centres[k] += o.plain.centres[k];
        plain.kinetic_stress[k] += o.plain.kinetic_stress[k];
        plain.contact_stress[k] += o.plain.contact_stress[k];
        volume_velocity[k] += o.volume_velocity[k];
        volume_fluctuation[k] += o.volume_fluctuation[k];
      }
    }
    template <class Writer>
    void save(Writer& w) const {
      w.put(plain.volume);
      w.put(plain.phi);
      w.put(plain.drag);
      w.put(plain.centres);
      w.put_raw(plain.kinetic_stress);
      w.put_raw(plain.contact_stress);
      w.put_raw(volume_velocity);
      w.put_raw(volume_fluctuation);
    }
    template <class Reader>
    void load(Reader& r) {
      const std::size_t n = plain.size();
      r.get(plain.volume);
      r.get(plain.phi);
      r.get(plain.drag);
      r.get(plain.centres);
      r.get_raw(plain.kinetic_stress);
      r.get_raw(plain.contact_stress);
      r.get_raw(volume_velocity);
      r.get_raw(volume_fluctuation);
      if (plain.phi.size() != n || volume_velocity.size() != n ||
          plain.contact_stress.size() != n) {
        throw Error("bedload: checkpoint's averaging grid does not match this run's");
      }
    }
    [[nodiscard]] Profile mean(std::size_t count) const {
      const double c = static_cast<double>(count);
      Profile m(plain.size());
      for (std::size_t k = 0; k < plain.size(); ++k) {
        m.volume[k] = plain.volume[k] / c;
        m.phi[k] = plain.phi[k] / c;
        m.drag[k] = plain.drag[k] / c;
        m.centres[k] = plain.centres[k] / c;
        m.kinetic_stress[k] = plain.kinetic_stress[k] / c;
        m.contact_stress[k] = plain.contact_stress[k] / c;
        if (plain.volume[k] > 0.0) {
          m.velocity[k] = volume_velocity[k] / plain.volume[k];
          m.fluctuation[k] = volume_fluctuation[k] / plain.volume[k];
        }
      }
      return m;
    }
  };

  std::size_t m_slabs;
  double m_start;
  double m_window;
  std::size_t m_batches;
  std::vector<Sums> m_sum;
  std::vector<std::size_t> m_counts;
};

}  // namespace bedload::averaging

namespace bedload::averaging {

/// \brief Plain time means of a vector of values over the window [start, start + window) with
/// batch-means standard errors, for fields outside Profile (the fluid's stresses, say).
class BatchMeans {
 public:
  /// \brief \p size values per sample, window and batches as TimeAverage.
  BatchMeans(std::size_t size, double start, double window, std::size_t batches = 10)
      : m_size(size),
        m_start(start),
        m_window(window),
        m_batches(batches),
        m_sum(batches, std::vector<double>(size, 0.0)),
        m_counts(batches, 0) {
    require_positive("averaging_window", window);
    if (batches < 2) throw_parameter_error("batches", static_cast<double>(batches), ">= 2");
  }

  /// \brief Add the values \p v sampled at time \p t.
  void add(double t, const std::vector<double>& v) {
    if (!(t >= m_start && t < m_start + m_window)) {
      throw ParameterError("sample_time", detail::format_value(t), "inside the averaging window");
    }
    if (v.size() != m_size)
      throw ParameterError("values.size", std::to_string(v.size()), "= " + std::to_string(m_size));
    auto b = static_cast<std::size_t>((t - m_start) / m_window * static_cast<double>(m_batches));
    b = b < m_batches ? b : m_batches - 1;
    for (std::size_t k = 0; k < m_size; ++k)
      m_sum[b][k] += v[k];
    ++m_counts[b];
  }

  /// \brief Write the accumulated sums to a checkpoint.
  template <class Writer>
  void save(Writer& w) const {
    for (const auto& b : m_sum)
      w.put(b);
    std::vector<std::uint64_t> counts(m_counts.begin(), m_counts.end());
    w.put(counts);
  }
  /// \brief Restore what save() wrote.
  template <class Reader>
  void load(Reader& r) {
    for (auto& b : m_sum) {
      r.get(b);
      if (b.size() != m_size)
        throw Error("bedload: checkpoint's averaged fields do not match this run's");
    }
    std::vector<std::uint64_t> counts;
    r.get(counts);
    if (counts.size() != m_batches)
      throw Error("bedload: checkpoint's batches do not match this run's");
    for (std::size_t b = 0; b < m_batches; ++b)
      m_counts[b] = static_cast<std::size_t>(counts[b]);
  }

  /// \brief Time means.
  [[nodiscard]] std::vector<double> mean() const {
    std::vector<double> m(m_size, 0.0);
    std::size_t n = 0;
    for (std::size_t b = 0; b < m_batches; ++b) {
      for (std::size_t k = 0; k < m_size; ++k)
        m[k] += m_sum[b][k];
      n += m_counts[b];
    }
    for (double& x : m)
      x = n ? x / static_cast<double>(n) : 0.0;
    return m;
  }

  /// \brief Standard errors of the means (zero with fewer than two batches).
  [[nodiscard]] std::vector<double> standard_error() const {
    std::vector<std::vector<double>> means;
    for (std::size_t b = 0; b < m_batches; ++b) {
      if (m_counts[b] == 0) continue;
      std::vector<double> m(m_size);
      for (std::size_t k = 0; k < m_size; ++k)
        m[k] = m_sum[b][k] / static_cast<double>(m_counts[b]);
      means.push_back(std::move(m));
    }
    std::vector<double> se(m_size, 0.0);
    const double nb = static_cast<double>(means.size());
    if (means.size() < 2) return se;
    for (std::size_t k = 0; k < m_size; ++k) {
      double mu = 0.0;
      for (const auto& m : means)
        mu += m[k];
      mu /= nb;
      double var = 0.0;
      for (const auto& m : means)
        var += (m[k] - mu) * (m[k] - mu);
      se[k] = std::sqrt(var / (nb - 1.0) / nb);
    }
    return se;
  }

 private:
  std::size_t m_size;
  double m_start;
  double m_window;
  std::size_t m_batches;
  std::vector<std::vector<double>> m_sum;
  std::vector<std::size_t> m_counts;
};

}  // namespace bedload::averaging
