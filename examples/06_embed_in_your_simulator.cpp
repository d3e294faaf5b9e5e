// Tutorial 6: drive the coupled bedload model from your own simulator's loop.
//
// A host code (a morphodynamic model, a reach-scale solver) owns time and asks the bed for what
// it needs: here, every host step of 0.1 s it advances the bedload Simulation by whole coupling
// periods, reads the averaged depth profiles (solid fraction, grain velocity, fluid velocity)
// and derives the quantities a larger model would use: the transport rate, the Shields number,
// the bed surface (where phi falls below half its bed value) and the depth-averaged fluid
// velocity. A host would feed these to its own model; here they are printed, as CSV, one row
// per host step. The Simulation's configuration (slope, water depth) is fixed when it is built.
//
//   embed_in_your_simulator --steps 10
#include <CLI/CLI.hpp>
#include <bedload/simulation.hpp>
#include <cstdio>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"An outside loop that drives the coupled bedload step and reads its profiles"};
  int steps = 10;
  double host_dt = 0.1;
  app.add_option("--steps", steps, "host steps")->capture_default_str();
  app.add_option("--host-dt", host_dt, "host time step, s (a whole number of periods)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    bedload::require_in_range("steps", steps, 1, 100000);
    bedload::SimulationConfig c;
    const double d = c.diameter;
    c.length_x = c.length_y = 6 * d;
    c.layers = 3;
    c.water_depth = 6;
    c.dz = d / 10;
    bedload::require_in_range("host-dt", host_dt, c.coupling_period, 100.0);
    bedload::Simulation<bedload::PaperModel> bed(c);
    bed.deposit();
    std::printf("t,slope,transport_rate,shields,bed_surface_over_d,mean_fluid_velocity\n");
    const auto& grid = bed.grid();
    for (int step = 0; step < steps; ++step) {
      // Advance the bed by the host's step, in whole coupling periods.
      // The transport rate a host integrates over its step is the mean over the step's periods:
      // one instant's rate is a sum over the grains' velocities, which bounce.
      const double t_end = bed.time() + host_dt;
      double rate = 0.0;
      int periods = 0;
      while (bed.time() + 0.5 * c.coupling_period < t_end) {
        bed.advance_period();
        rate += bed.transport_rate();
        ++periods;
      }
      // Read the profiles of the last period.
      const auto& profile = bed.profile();
      double phi_bed = 0.0;
      for (std::size_t k = 0; k < grid.size(); ++k)
        phi_bed = std::max(phi_bed, profile.phi[k]);
      double surface = grid.bottom();
      for (std::size_t k = 0; k < grid.size(); ++k) {
        if (profile.phi[k] >= 0.5 * phi_bed) surface = grid.centre(k);
      }
      const auto u = bed.column().velocity();
      double mean_u = 0.0;
      for (double v : u)
        mean_u += v / static_cast<double>(u.size());
      std::printf("%.3f,%.3f,%.6g,%.6f,%.4f,%.6f\n", bed.time(), c.slope, rate / periods,
                  bed.shields_number(), surface / d, mean_u);
    }
  } catch (const bedload::Error& e) {
    std::cerr << "embed_in_your_simulator: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
