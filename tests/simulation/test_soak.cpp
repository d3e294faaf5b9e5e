// Soak: 10⁶ DEM steps of the quick preset (the rheometer's default case), in four averaging
// windows after a spin-up. Over the whole run no grain may be lost (the watchdog checks every
// period), the transport rate must stay statistically steady and the mixture momentum balance
// (paper Eq. 12) must close in every window: a slow drift (a leak of grains or momentum, a
// growing instability) shows up as a trend between the windows.
#include <bedload/analysis/rheology.hpp>
#include <bedload/averaging/time_average.hpp>
#include <bedload/simulation.hpp>
#include <cmath>
#include <vector>

#include "support/catch.hpp"

using namespace bedload;

TEST_CASE("soak: 1e6 DEM steps of the quick preset stay steady, lose no grain, keep Eq. 12") {
  SimulationConfig c;  // the rheometer's quick preset
  const double d = c.diameter;
  c.length_x = c.length_y = 10 * d;
  c.layers = 4;
  c.water_depth = 6;
  c.dz = d / 20;
  Simulation<PaperModel> sim(c);
  const std::size_t grains = sim.grains().particles().size();
  const std::size_t mobile = sim.grains().particles().mobile_count();
  sim.deposit();
  const double spinup_end = sim.time() + 3.0;  // the quick preset steadies within 3-5 s
  while (sim.time() + 0.5 * c.coupling_period < spinup_end)
    sim.advance_period();

  const double window = 6.25;  // s: 4 windows + deposition + spin-up ≈ 28.7 s = 1.0e6 steps
  const auto& grid = sim.grid();
  const std::size_t n = grid.size();
  std::vector<double> q_mean, residual;
  for (int w = 0; w < 4; ++w) {
    const double start = sim.time();
    // Periods are whole DEM steps, slightly longer than coupling_period: the last one may end
    // past start + window, so the accumulators take one period more.
    averaging::TimeAverage grains_avg(n, start, window + c.coupling_period, 10);
    averaging::BatchMeans fluid_avg(3 * n, start, window + c.coupling_period, 10);
    double q = 0.0;
    std::size_t periods = 0;
    while (sim.time() + 0.5 * c.coupling_period < start + window) {
      const double t = sim.time();
      sim.advance_period(10);
      for (const auto& s : sim.samples())
        grains_avg.add(s.time, s.profile);
      fluid_avg.add(t, sim.fluid_profile());
      q += sim.transport_rate();
      ++periods;
    }
    q_mean.push_back(q / static_cast<double>(periods));
    const auto m = grains_avg.result().mean;
    const auto fm = fluid_avg.mean();
    analysis::MeanProfiles p;
    for (std::size_t k = 0; k < n; ++k) {
      p.z.push_back(grid.centre(k));
      p.phi.push_back(m.phi[k]);
      p.velocity.push_back(m.velocity[k].x());
      p.particle_shear_stress.push_back(m.shear_stress(k));
      p.particle_pressure.push_back(m.pressure(k));
      p.fluid_viscous_stress.push_back(fm[n + k]);
      p.reynolds_stress.push_back(fm[2 * n + k]);
    }
    residual.push_back(analysis::analyse(p, sim.rheology_settings()).max_relative_residual);
    INFO("window " << w << ": q* = " << q_mean.back() << ", Eq. 12 residual " << residual.back()
                   << " of tau_b");
    // The momentum balance closes in every window (5%, as for the quick run's own average).
    REQUIRE(residual.back() < 0.05);
  }
  INFO("DEM steps: " << sim.grains().steps());
  REQUIRE(sim.grains().steps() >= 1000000);
  // No grain lost: the store still holds every grain, all mobile ones inside the grid (the
  // watchdog checked position, velocity and force after each of the ~2900 periods).
  REQUIRE(sim.grains().particles().size() == grains);
  REQUIRE(sim.grains().particles().mobile_count() == mobile);
  REQUIRE_NOTHROW(sim.check_health());
  // Steady transport: the four window means agree. Within one window the batch-means error of
  // q* is about 1.1% (1.4% over 4 s in docs/simulation.md); 10% is many of those and still
  // catches a drift of the bed.
  double all = 0.0;
  for (double q : q_mean)
    all += q / 4.0;
  REQUIRE(all > 0.5);
  for (double q : q_mean) {
    INFO("window mean q* = " << q << " against the run's " << all);
    REQUIRE(std::abs(q - all) < 0.10 * all);
  }
  // And the exchange of momentum between the phases is still exact after 10⁶ steps.
  REQUIRE(sim.drag_impulse_from_fluid() == Approx(sim.drag_impulse_to_grains()).epsilon(1e-10));
}
