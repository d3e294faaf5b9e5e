// Writes the settled bed of bench_dem_step as a LAMMPS data file, with the contact law, time
// step and skin of the bedload run as LAMMPS variables, so that LAMMPS's granular pair style
// (gran/hooke/history) can be timed on the same grains (benchmarks/lammps/in.settled_bed,
// docs/performance.md, "Against LAMMPS on the same bed").
//
//   lammps_export_bed [tiles_x [tiles_y]]   -> settled_bed.data, settled_bed.params
#include <bedload/dem/system.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "../settled_bed.hpp"

int main(int argc, char** argv) {
  using namespace bedload;
  const auto tiles_x = static_cast<std::size_t>(argc > 1 ? std::atoi(argv[1]) : 1);
  const auto tiles_y = static_cast<std::size_t>(argc > 2 ? std::atoi(argv[2]) : tiles_x);
  if (tiles_x < 1 || tiles_y < 1 || tiles_x > 100 || tiles_y > 100) {
    std::fprintf(stderr, "lammps_export_bed: tiles must be 1 to 100 (got %zu x %zu)\n", tiles_x,
                 tiles_y);
    return 2;
  }
  const double tile = 30 * bedload_bench::diameter;
  const double slope = 0.1;
  const auto law = bedload_bench::paper_law(10.0);
  dem::SystemParameters sp;
  sp.sort_interval = 20;
  // The System resolves the time step and the skin exactly as the benchmark's does.
  const dem::System<bedload_bench::Law> sys(
      bedload_bench::tiled(bedload_bench::settled_bed(30, 10.0), tile, tiles_x, tiles_y),
      dem::Domain(tiles_x * tile, tiles_y * tile, slope), law, sp);
  const dem::ParticleStore& p = sys.particles();
  double zmin = p.position.z[0];
  double zmax = zmin;
  double mobile_mass = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    zmin = std::min(zmin, p.position.z[i] - p.radius[i]);
    zmax = std::max(zmax, p.position.z[i] + p.radius[i]);
    if (!p.fixed[i]) mobile_mass = p.mass[i];
  }
  std::FILE* data = std::fopen("settled_bed.data", "w");
  if (!data) {
    std::perror("settled_bed.data");
    return 1;
  }
  std::fprintf(data, "bedload settled bed, %zu x %zu tiles of 30 d x 30 d, 10 layers\n\n", tiles_x,
               tiles_y);
  std::fprintf(data, "%zu atoms\n2 atom types\n\n", p.size());
  std::fprintf(data, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n%.17g %.17g zlo zhi\n\nAtoms # sphere\n\n",
               sys.domain().length_x(), sys.domain().length_y(), zmin - 0.01, zmax + 0.05);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double density = p.mass[i] / constants::sphere_volume(p.radius[i]);
    std::fprintf(data, "%zu %d %.17g %.17g %.17g %.17g %.17g\n", i + 1, p.fixed[i] ? 2 : 1,
                 2.0 * p.radius[i], density, p.position.x[i], p.position.y[i], p.position.z[i]);
  }
  std::fclose(data);
  // gran/hooke/history damps with m_eff γ_n: the γ_n of bedload's c_n = 2 ζ_n √(m_eff k_n)
  // for two mobile grains (m_eff = m/2). The cost of the pair style does not depend on it.
  const double kn = law.parameters().normal_stiffness;
  const double meff = 0.5 * mobile_mass;
  const double gamma_n = 2.0 * law.normal_damping_ratio() * std::sqrt(kn / meff);
  std::FILE* params = std::fopen("settled_bed.params", "w");
  if (!params) {
    std::perror("settled_bed.params");
    return 1;
  }
  std::fprintf(params, "# written by lammps_export_bed: the bedload run's parameters\n");
  std::fprintf(params, "variable kn equal %.17g\n", kn);
  std::fprintf(params, "variable kt equal %.17g\n", law.tangential_stiffness());
  std::fprintf(params, "variable gamman equal %.17g\n", gamma_n);
  std::fprintf(params, "variable mu equal %.17g\n", law.parameters().friction);
  std::fprintf(params, "variable dt equal %.17g\n", sys.time_step());
  std::fprintf(params, "variable skin equal %.17g\n", sys.neighbor_list().skin());
  std::fprintf(params, "variable gx equal %.17g\n", std::sin(slope));
  std::fprintf(params, "variable gz equal %.17g\n", -std::cos(slope));
  std::fprintf(params, "variable grains equal %zu\n", p.size());
  std::fclose(params);
  std::printf(
      "wrote settled_bed.data and settled_bed.params: %zu grains, dt = %.6g s, skin = %.6g m\n",
      p.size(), sys.time_step(), sys.neighbor_list().skin());
}
