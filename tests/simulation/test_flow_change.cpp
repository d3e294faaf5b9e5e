// Simulation::set_flow: a run's slope and water depth changed between two periods, as a study
// forks a flowing bed into several (bedload_sweep's "fork") or a Python script steers a run.
#include <algorithm>
#include <bedload/simulation.hpp>
#include <cmath>
#include <filesystem>
#include <vector>

#include "support/catch.hpp"
#include "support/grain_state.hpp"
#include "support/small_config.hpp"
#include "support/temp_path.hpp"

using namespace bedload;

namespace {

SimulationConfig flow_config(double slope, double water_depth) {
  SimulationConfig c = bedload_test::small_config();
  c.slope = slope;
  c.water_depth = water_depth;
  return c;
}

std::vector<double> velocity(const fluid::Column<fluid::LiSawamoto>& column) {
  return {column.velocity().begin(), column.velocity().end()};
}

}  // namespace

TEST_CASE("a changed slope and water depth give the fresh run's grid, column and gravity") {
  Simulation<PaperModel> a(flow_config(0.1, 5));
  Simulation<PaperModel> b(flow_config(0.15, 8));
  const double contact_time = a.grains().contact_time();
  a.set_flow(0.15, 8);
  b.set_flow(0.15, 8);  // the same flow: only φ re-sampled, as a's
  CHECK(a.config().slope == 0.15);
  CHECK(a.config().water_depth == 8);
  CHECK(a.column().cells() == b.column().cells());
  CHECK(a.column().height() == b.column().height());
  CHECK(a.column().cell_size() == b.column().cell_size());
  CHECK(a.grid().bottom() == b.grid().bottom());
  CHECK(a.grid().dz() == b.grid().dz());
  CHECK(a.grid().size() == b.grid().size());
  CHECK(a.first_fluid_slab() == b.first_fluid_slab());
  CHECK(a.grains().domain().gravity() == b.grains().domain().gravity());
  CHECK(
      std::vector<double>(a.column().solid_fraction().begin(), a.column().solid_fraction().end()) ==
      std::vector<double>(b.column().solid_fraction().begin(), b.column().solid_fraction().end()));
  // The contact law is the one the run was built with: the rigid-grain rule's stiffness at the
  // old slope, now written into the configuration (b's rule gives another at 0.15).
  CHECK(a.grains().contact_time() == contact_time);
  CHECK(a.config().normal_stiffness == flow_config(0.1, 5).rigid_grain_stiffness());
  CHECK(a.config().normal_stiffness != b.config().rigid_grain_stiffness());
}

TEST_CASE("a deeper water keeps the column's velocity and goes on as a fresh run's column") {
  Simulation<PaperModel> a(flow_config(0.1, 5));
  a.spin_up_fluid(2.0);
  const auto before = a.column();
  a.set_flow(0.1, 7);
  const auto& column = a.column();
  REQUIRE(column.height() > before.height());
  for (std::size_t k = 0; k < column.cells(); ++k) {
    const double z = column.cell_centre(k);
    INFO("cell " << k << " at z = " << z);
    REQUIRE(column.velocity()[k] == before.velocity_at(z));
    if (z > before.height()) REQUIRE(column.velocity()[k] == before.surface_velocity());
  }
  // From there it is the column a fresh run at the new depth builds (its cells, mixing length
  // and φ): from the same velocity the two advance to the same bits.
  Simulation<PaperModel> b(flow_config(0.1, 7));
  b.set_flow(0.1, 7);  // φ sampled, as set_flow samples a's
  b.column().set_velocity(a.column().velocity());
  a.column().advance(0.5, a.config().fluid_time_step);
  b.column().advance(0.5, b.config().fluid_time_step);
  CHECK(velocity(a.column()) == velocity(b.column()));
  CHECK(std::vector<double>(a.column().mixing_length().begin(), a.column().mixing_length().end()) ==
        std::vector<double>(b.column().mixing_length().begin(), b.column().mixing_length().end()));
  CHECK(a.shields_number() == b.shields_number());
}

TEST_CASE("a run whose flow was changed restarts from its checkpoint bit for bit") {
  const auto dir = bedload_test::temp_path("bedload_test_flow_change");
  std::filesystem::create_directories(dir);
  const auto file = dir / "state.bin";
  Simulation<PaperModel> a(flow_config(0.1, 5));
  a.deposit();
  for (int k = 0; k < 5; ++k)
    a.advance_period();
  a.set_flow(0.12, 6.5);
  for (int k = 0; k < 2; ++k)
    a.advance_period();
  a.save_checkpoint(file);
  for (int k = 0; k < 6; ++k)
    a.advance_period();

  // The checkpoint holds the changed configuration, which builds the same run.
  const SimulationConfig saved = Simulation<PaperModel>::checkpoint_config(file);
  CHECK(saved.slope == 0.12);
  CHECK(saved.water_depth == 6.5);
  Simulation<PaperModel> b(saved);
  b.load_checkpoint(file);
  for (int k = 0; k < 6; ++k)
    b.advance_period();
  REQUIRE(a.time() == b.time());
  REQUIRE(bedload_test::state_by_id(a.grains().particles()) ==
          bedload_test::state_by_id(b.grains().particles()));
  REQUIRE(velocity(a.column()) == velocity(b.column()));
  REQUIRE(a.drag_impulse_to_grains() == b.drag_impulse_to_grains());
  std::filesystem::remove_all(dir);
}

TEST_CASE("a slope or water depth the configuration refuses changes nothing") {
  Simulation<PaperModel> a(flow_config(0.1, 5));
  const std::size_t cells = a.column().cells();
  REQUIRE_THROWS_WITH(a.set_flow(0.1, 0.5), Catch::Contains("'water_depth' = 0.5"));
  REQUIRE_THROWS_WITH(a.set_flow(-0.1, 5), Catch::Contains("'slope' = -0.1"));
  // A grain high above the bed, which a shallow water's grid would not reach.
  auto& g = a.grains().particles();
  std::size_t i = 0;
  while (g.fixed[i])
    ++i;
  const double z = g.position.z[i];
  g.position.z[i] = a.column().height() + 9 * a.config().diameter;
  REQUIRE_THROWS_WITH(a.set_flow(0.1, 1.0), Catch::Contains("above the averaging grid"));
  g.position.z[i] = z;
  CHECK(a.config().water_depth == 5);
  CHECK(a.config().slope == 0.1);
  CHECK(a.config().normal_stiffness == 0.0);
  CHECK(a.column().cells() == cells);
  CHECK(a.grains().domain().slope() == 0.1);
}
