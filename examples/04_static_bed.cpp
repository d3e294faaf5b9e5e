// Tutorial 4: the stresses inside a bed at rest.
//
// Builds a bed (a rough fixed bottom and mobile layers), lets it settle dry, tilts it to a slope
// below its friction angle, lets it rest again and averages over a short window. Prints CSV
// `z,phi,p_p,tau_p_xz` (m, -, Pa, Pa), one row per slab: in equilibrium the granular pressure
// is the weight of the grains above, p_p(z) = ∫_z ρ_p φ g cos α dz', and τ_xz the same with
// sin α. The check goes to stderr: inside the bed (above the fixed grains' centres, which lie
// within d/2 of z = 0, by d, and 1.5 d below the surface), the largest difference of p_p and τ_xz
// from the weight of the mobile grains whose centres lie above each plane (g cos α and g sin α per
// unit area, averaged over the slab and the window like the stress), relative to that weight.
//
//   static_bed --layers 5 --length 10 --width 10 --slope 0.2 --kernel slab > stress.csv
#include <CLI/CLI.hpp>
#include <algorithm>
#include <bedload/averaging/contact_recorder.hpp>
#include <bedload/averaging/gaussian_kernel.hpp>
#include <bedload/averaging/profiles.hpp>
#include <bedload/averaging/slab_kernel.hpp>
#include <bedload/averaging/time_average.hpp>
#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>

namespace {

struct Inputs {
  bedload::dem::BedParameters bed;
  double length = 10.0;  // in d
  double width = 10.0;   // in d
  double slope = 0.2;
  double dz = 0.1;       // in d
  double window = 0.05;  // s
  std::string kernel = "slab";
};

template <class Kernel>
void average_and_print(bedload::dem::System<bedload::contact::LinearSpringDashpot>& sys,
                       const Inputs& in, const Kernel& kernel) {
  using namespace bedload;
  const double d = in.bed.diameter;
  double top = 0.0;
  for (std::size_t i = 0; i < sys.particles().size(); ++i) {
    top = std::max(top, sys.particles().position.z[i] + sys.particles().radius[i]);
  }
  const double margin = kernel.reach(0.5 * d) + d;
  const auto grid = averaging::SlabGrid::covering(-margin, top + margin, in.dz * d);
  const averaging::ProfileSampler<Kernel> sampler(grid, sys.domain().area(), kernel);
  averaging::TimeAverage average(grid.size(), sys.time(), in.window, 5);
  averaging::ContactRecorder contacts(sys.particles());
  const double end = sys.time() + in.window;
  const std::size_t every = 20;  // sample every 20 steps
  while (sys.time() + sys.time_step() < end) {
    contacts.clear();
    const double t = sys.time();
    sys.step(dem::NoExternalForce{}, contacts);
    if (sys.steps() % every == 0 && t < end) {
      average.add(t, sampler.sample(sys.particles(), {}, &contacts));
    }
  }
  const auto result = average.result();
  std::printf("z,phi,p_p,tau_p_xz\n");
  for (std::size_t k = 0; k < grid.size(); ++k) {
    std::printf("%.8g,%.8g,%.8g,%.8g\n", grid.centre(k), result.mean.phi[k],
                result.mean.pressure(k), result.mean.shear_stress(k));
  }
  // The weight above each slab from the grains themselves (the bed rests: their last positions
  // stand for the window's): the mobile grains whose centres lie above a plane press on it.
  const auto& g = sys.particles();
  const double alpha = in.slope;
  double worst = 0.0;
  std::size_t compared = 0;
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const double z = grid.centre(k);
    if (z < d || z > top - 1.5 * d) continue;
    ++compared;
    double weight = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (g.fixed[i]) continue;
      const double below = (g.position.z[i] - grid.lower(k)) / grid.dz();
      weight += g.mass[i] * sys.domain().gravity_magnitude() * std::clamp(below, 0.0, 1.0) /
                sys.domain().area();
    }
    worst = std::max(worst, std::abs(result.mean.pressure(k) / (weight * std::cos(alpha)) - 1));
    if (alpha > 0.0) {
      worst =
          std::max(worst, std::abs(result.mean.shear_stress(k) / (weight * std::sin(alpha)) - 1));
    }
  }
  if (compared == 0) {
    std::fprintf(stderr, "static_bed: the bed is too thin for a slab inside it\n");
  } else {
    std::fprintf(stderr,
                 "static_bed: against the weight above, over %zu slabs, max_relative_difference = "
                 "%.3e\n",
                 compared, worst);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Settle a dry bed on a slope and print its solid fraction and stress profiles"};
  Inputs in;
  in.bed.layers = 5;
  app.add_option("--layers", in.bed.layers, "mobile layers")->capture_default_str();
  app.add_option("--length", in.length, "periodic length l_x, in grain diameters")
      ->capture_default_str();
  app.add_option("--width", in.width, "periodic width l_y, in grain diameters")
      ->capture_default_str();
  app.add_option("--diameter", in.bed.diameter, "grain diameter, m")->capture_default_str();
  app.add_option("--density", in.bed.density, "grain density, kg/m^3")->capture_default_str();
  app.add_option("--slope", in.slope, "slope, rad, below the friction angle atan(0.4)")
      ->capture_default_str();
  app.add_option("--kernel", in.kernel, "averaging kernel")
      ->check(CLI::IsMember({"slab", "gaussian"}))
      ->capture_default_str();
  app.add_option("--dz", in.dz, "slab thickness, in grain diameters")->capture_default_str();
  app.add_option("--window", in.window, "averaging window, s")->capture_default_str();
  app.add_option("--seed", in.bed.seed, "random seed of the bed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    using namespace bedload;
    require_positive("length", in.length);
    require_positive("width", in.width);
    require_positive("dz", in.dz);
    require_positive("window", in.window);
    const double friction = 0.4;
    require_in_range("slope", in.slope, 0.0, std::atan(friction), Bounds::right_open);
    in.bed.length_x = in.length * in.bed.diameter;
    in.bed.length_y = in.width * in.bed.diameter;
    contact::LinearSpringDashpotParameters lp;
    lp.friction = friction;
    lp.normal_stiffness = dem::default_normal_stiffness(in.bed);
    dem::System<contact::LinearSpringDashpot> sys(dem::build_bed(in.bed),
                                                  dem::Domain(in.bed.length_x, in.bed.length_y),
                                                  contact::LinearSpringDashpot(lp));
    dem::deposit(sys);
    sys.set_slope(in.slope);
    const double tilted = sys.time();
    while (sys.time() < tilted + 1.0)
      sys.step();  // surface grains find new pockets, then rest
    std::fprintf(stderr,
                 "static_bed: %zu grains (seed %llu) settled at t = %.3f s; averaging %.3f s\n",
                 sys.particles().size(), static_cast<unsigned long long>(in.bed.seed), sys.time(),
                 in.window);
    if (in.kernel == "slab") average_and_print(sys, in, averaging::Slab{});
    if (in.kernel == "gaussian") average_and_print(sys, in, averaging::Gaussian{});
  } catch (const bedload::Error& e) {
    std::cerr << "static_bed: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
