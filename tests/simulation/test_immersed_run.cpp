// Coupled runs with the laws for immersed collisions (the lubrication film, the Stokes-number
// restitution): the same bits at any thread count and across a checkpoint, and a
// configuration refused by a law that is not the one it names.
#include <bedload/simulation.hpp>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/temp_path.hpp"

using namespace bedload;

namespace {

// 4 d x 4 d, two layers, sorted at every list build.
SimulationConfig immersed_config(contact::LubricationModel lubrication) {
  SimulationConfig c;
  const double d = c.diameter;
  c.length_x = c.length_y = 4 * d;
  c.layers = 2;
  c.water_depth = 5;
  c.dz = d / 10;
  c.sort_interval = 1;
  c.lubrication = lubrication;
  return c;
}

template <class Model>
void check_restart_and_threads(contact::LubricationModel lubrication, const std::string& name) {
  const auto dir = bedload_test::temp_path("bedload_test_" + name);
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  std::vector<std::vector<double>> states;
  for (int threads : {1, 2}) {
    bedload_test::ThreadCount use(threads);
    Simulation<Model> a(immersed_config(lubrication));
    a.deposit();
    for (int k = 0; k < 3; ++k)
      a.advance_period();
    if (threads == 1) a.save_checkpoint(file);
    for (int k = 0; k < 4; ++k)
      a.advance_period(1);
    states.push_back(bedload_test::state_by_id(a.grains().particles()));
  }
  REQUIRE(states[1] == states[0]);
  Simulation<Model> b(immersed_config(lubrication));
  b.load_checkpoint(file);
  for (int k = 0; k < 4; ++k)
    b.advance_period(1);
  REQUIRE(bedload_test::state_by_id(b.grains().particles()) == states[0]);
  // A run without the law refuses the checkpoint: its configuration names another.
  Simulation<PaperModel> dry(immersed_config(contact::LubricationModel::none));
  REQUIRE_THROWS_WITH(dry.load_checkpoint(file), bedload_test::contains("lubrication"));
  std::filesystem::remove_all(dir);
}

}  // namespace

TEST_CASE("a lubricated coupled run gives the same bits at any thread count and on restart",
          "[threads]") {
  check_restart_and_threads<LubricatedModel>(contact::LubricationModel::film, "film");
}

TEST_CASE("a Stokes-number restitution run gives the same bits at any thread count and on restart",
          "[threads]") {
  check_restart_and_threads<StokesRestitutionModel>(contact::LubricationModel::stokes_restitution,
                                                    "stokes");
}

TEST_CASE("a configuration naming a lubrication is refused by a law without it, and back") {
  REQUIRE_THROWS_WITH(Simulation<PaperModel>(immersed_config(contact::LubricationModel::film)),
                      bedload_test::contains("'lubrication'"));
  REQUIRE_THROWS_WITH(Simulation<LubricatedModel>(immersed_config(contact::LubricationModel::none)),
                      bedload_test::contains("'lubrication'"));
  REQUIRE_THROWS_WITH(
      Simulation<StokesRestitutionModel>(immersed_config(contact::LubricationModel::film)),
      bedload_test::contains("'lubrication'"));
}

TEST_CASE("without lubrication a coupled run writes the bits it wrote before the film existed") {
  // The hash of every grain's position and velocity and of the fluid's velocity after a deposit
  // and five periods, as the library wrote them before the lubrication part and the
  // Stokes-number restitution were added (commit 8533b98, these flags). The laws without them
  // must compile to the same operations; a deliberate change of the paper model's physics
  // updates this number.
  SimulationConfig c = immersed_config(contact::LubricationModel::none);
  c.sort_interval = SimulationConfig{}.sort_interval;
  Simulation<PaperModel> sim(c);
  sim.deposit();
  for (int k = 0; k < 5; ++k)
    sim.advance_period(1);
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the bits
  auto mix = [&](double v) {
    h ^= std::bit_cast<std::uint64_t>(v);
    h *= 1099511628211ull;
  };
  const auto& p = sim.grains().particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    mix(p.position.x[i]);
    mix(p.position.y[i]);
    mix(p.position.z[i]);
    mix(p.velocity.x[i]);
    mix(p.velocity.y[i]);
    mix(p.velocity.z[i]);
  }
  for (const double u : sim.column().velocity())
    mix(u);
  REQUIRE(p.size() == 53);
  REQUIRE(h == 14500341743429704398ull);
}
