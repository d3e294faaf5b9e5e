// A user's program: it only includes the umbrella header and links bedload::bedload. The
// lines between the markers are the README's example, kept compiling by this test.
#include <bedload/bedload.hpp>
#include <cstdio>

int main() {
  try {
    bedload::require_positive("diameter", -1.0);
    return 1;
  } catch (const bedload::Error& e) {
    std::printf("bedload %s: %s\n", bedload::version_string, e.what());
  }
  // README example begins
  bedload::contact::LinearSpringDashpot law({.normal_stiffness = 5e4, .restitution = 0.5});
  bedload::dem::BedParameters bed{.length_x = 0.06, .length_y = 0.06, .layers = 2};
  bedload::dem::System system(bedload::dem::build_bed(bed), bedload::dem::Domain(0.06, 0.06, 0.1),
                              law);
  bedload::dem::deposit(system);
  // README example ends
  std::printf("deposited %zu grains in %.3f s of simulated time\n", system.particles().size(),
              system.time());
  return system.particles().kinetic_energy() < 1e-6 ? 0 : 1;
}
