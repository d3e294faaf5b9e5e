// The decomposed coupled run: the same profiles and column on every rank and for 1, 2 and 3
// ranks, exact momentum exchange, and the physics of bedload::Simulation.
#include <mpi.h>

#include <bedload/bedload.hpp>
#include <bedload/mpi/distributed_simulation.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <support/catch.hpp>
#include <support/small_config.hpp>
#include <vector>

using namespace bedload;
using Decomposed = mpi::DistributedSimulation<PaperModel>;

namespace {

int rank_in_world() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_ranks() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}
template <class Body>
void on_first(int ranks, Body&& body) {
  MPI_Comm sub = MPI_COMM_NULL;
  const int me = rank_in_world();
  MPI_Comm_split(MPI_COMM_WORLD, me < ranks ? 0 : MPI_UNDEFINED, me, &sub);
  if (sub != MPI_COMM_NULL) {
    body(sub);
    MPI_Comm_free(&sub);
  }
  MPI_Barrier(MPI_COMM_WORLD);
}

// Every field of a profile, flattened.
std::vector<double> flat(const averaging::Profile& p) {
  std::vector<double> v;
  for (std::size_t k = 0; k < p.size(); ++k) {
    v.push_back(p.phi[k]);
    v.push_back(p.drag[k]);
    v.push_back(p.centres[k]);
    for (int a = 0; a < 3; ++a)
      v.push_back(p.velocity[k][a]);
    for (int a = 0; a < 9; ++a) {
      v.push_back(p.fluctuation[k](a % 3, a / 3));
      v.push_back(p.kinetic_stress[k](a % 3, a / 3));
      v.push_back(p.contact_stress[k](a % 3, a / 3));
    }
  }
  return v;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// The small bed of the simulation tests, flowing: deposited for a short while, then coupled.
SimulationConfig flowing_config() {
  SimulationConfig c = bedload_test::small_config();
  c.slope = 0.1;
  return c;
}
dem::DepositionParameters short_deposit() {
  dem::DepositionParameters p;
  p.kinetic_energy_threshold = 1e-2;
  return p;
}

struct Run {
  std::vector<double> profile, column, samples;
  double theta = 0.0, q = 0.0, to_grains = 0.0, from_fluid = 0.0;
  double pressure = 0.0, weight = 0.0;  // of the settled bed, 1.5 d above z = 0
};

// What a run ends with: its last profiles, column, samples, θ, q* and drag sums (collective).
void record_outcome(const Decomposed& s, Run& r) {
  r.profile = flat(s.profile());
  r.column.assign(s.column().velocity().begin(), s.column().velocity().end());
  for (const auto& p : s.samples()) {
    const auto f = flat(p);
    r.samples.insert(r.samples.end(), f.begin(), f.end());
  }
  r.theta = s.shields_number();
  r.q = s.transport_rate();
  r.to_grains = s.drag_impulse_to_grains();
  r.from_fluid = s.drag_impulse_from_fluid();
}

Run decomposed_run(MPI_Comm comm) {
  Decomposed s(mpi::Communicator(comm), flowing_config());
  s.deposit(short_deposit());
  // At rest, the granular pressure at a height is the buoyant weight of the grains above it
  // (the contact stress is shared by the grains' own kernel, so the balance is exact to the
  // grains' remaining motion).
  const averaging::Profile& settled = s.profile();
  const SimulationConfig& c = s.config();
  const std::size_t at = s.grid().index(1.5 * c.diameter);
  Run r;
  r.pressure = settled.pressure(at);  // the mean of the slab: at its centre, to O(dz²)
  for (std::size_t k = at + 1; k < settled.size(); ++k)
    r.weight += settled.phi[k] * (c.particle_density - c.fluid.density) * c.gravity *
                std::cos(c.slope) * s.grid().dz();
  r.weight += 0.5 * settled.phi[at] * (c.particle_density - c.fluid.density) * c.gravity *
              std::cos(c.slope) * s.grid().dz();
  for (int k = 0; k < 4; ++k)
    s.advance_period(k == 3 ? 2 : 0);
  record_outcome(s, r);
  return r;
}

}  // namespace

TEST_CASE("a decomposed coupled bed has the same profiles on every rank and on 1, 2 and 3") {
  Run one;
  on_first(1, [&](MPI_Comm c) { one = decomposed_run(c); });
  for (int ranks : {2, 3}) {
    if (ranks > world_ranks()) continue;
    Run many;
    on_first(ranks, [&](MPI_Comm c) {
      many = decomposed_run(c);
      // Every rank of the run holds the same column and profiles: rank 0's, broadcast.
      mpi::Communicator comm(c);
      std::vector<double> root = many.profile, root_column = many.column;
      comm.broadcast(root);
      comm.broadcast(root_column);
      CHECK(same_bits(root, many.profile));
      CHECK(same_bits(root_column, many.column));
    });
    if (rank_in_world() != 0) continue;
    INFO(ranks << " ranks");
    CHECK(same_bits(one.profile, many.profile));
    CHECK(same_bits(one.column, many.column));
    CHECK(same_bits(one.samples, many.samples));
    CHECK(one.theta == many.theta);
    CHECK(one.q == many.q);
  }
  if (rank_in_world() == 0) {
    // The flow carries grains, and the drag the grains received is what the fluid lost: the
    // impulses are summed exactly, so to the column solve's round-off (1e-12 of the total).
    CHECK(one.q > 0.0);
    CHECK(one.theta > 0.0);
    CHECK(std::abs(one.to_grains - one.from_fluid) <= 1e-12 * std::abs(one.to_grains));
    CHECK(one.samples.size() == 2 * one.profile.size());
    INFO("settled bed: P = " << one.pressure << " Pa, buoyant weight above " << one.weight);
    CHECK(one.weight > 10.0);
    CHECK(std::abs(one.pressure - one.weight) < 0.03 * one.weight);
  }
}

TEST_CASE("one decomposed period follows bedload::Simulation's physics") {
  // From the same cloud, one coupling period: the two differ only in how they round their sums
  // (partners' id order and exact sums here, the spatial sort and double sums there), so the
  // grains and the column agree to far better than the physics resolves. 1e-6 of each field's
  // scale leaves room for the round-off's growth over the period's 50 steps of collisions.
  SimulationConfig c = flowing_config();
  Simulation<PaperModel> serial(c);
  serial.advance_period(1);
  const averaging::Profile& expected = serial.profile();
  const std::vector<double> u(serial.column().velocity().begin(), serial.column().velocity().end());
  on_first(world_ranks(), [&](MPI_Comm comm) {
    Decomposed s(mpi::Communicator(comm), c);
    s.advance_period(1);
    const averaging::Profile& got = s.profile();
    double phi_error = 0.0, velocity_error = 0.0, column_error = 0.0;
    double velocity_scale = 0.0, column_scale = 0.0;
    for (std::size_t k = 0; k < got.size(); ++k) {
      phi_error = std::max(phi_error, std::abs(got.phi[k] - expected.phi[k]));
      velocity_error =
          std::max(velocity_error, (got.velocity[k] - expected.velocity[k]).cwiseAbs().maxCoeff());
      velocity_scale = std::max(velocity_scale, expected.velocity[k].cwiseAbs().maxCoeff());
    }
    for (std::size_t k = 0; k < u.size(); ++k) {
      column_error = std::max(column_error, std::abs(s.column().velocity()[k] - u[k]));
      column_scale = std::max(column_scale, std::abs(u[k]));
    }
    const double q = s.transport_rate();  // collective
    if (rank_in_world() == 0) {
      CHECK(phi_error < 1e-6);
      CHECK(velocity_error < 1e-6 * velocity_scale);
      CHECK(column_error < 1e-6 * column_scale);
      CHECK(std::abs(q - serial.transport_rate()) <
            1e-6 * std::abs(serial.transport_rate()) + 1e-12);
    }
  });
}

TEST_CASE("a decomposed run refuses what it does not model, naming the field") {
  mpi::Communicator world(MPI_COMM_WORLD);
  SimulationConfig c = flowing_config();
  c.side_walls = SideWalls::walls;
  REQUIRE_THROWS_WITH(Decomposed(world, c), bedload_test::contains("parameter 'side_walls'"));
  c = flowing_config();
  c.fluctuations = coupling::Fluctuations::discrete_random_walk;
  REQUIRE_THROWS_WITH(Decomposed(world, c), bedload_test::contains("parameter 'fluctuations'"));
}

TEST_CASE("a timed deposition damps for the time asked and gives the damping back") {
  Decomposed s(mpi::Communicator(MPI_COMM_WORLD), flowing_config());
  dem::DepositionParameters p;
  p.damped_duration = 0.02;
  const auto report = s.deposit(p);
  // A whole number of steps, the nearest to 0.02 s.
  CHECK(std::abs(report.damped_time - 0.02) <= 0.5 * s.grains().time_step());
  CHECK(report.undamped_time == 0.0);
  CHECK(s.grains().local_damping() == 0.0);
  CHECK(report.final_kinetic_energy > 0.0);  // the cloud is still falling
}

TEST_CASE("a coupled checkpoint written on N ranks restarts on 1 and 2 with the same bits") {
  const std::filesystem::path dir =
      std::getenv("BEDLOAD_TEST_DIR") ? std::getenv("BEDLOAD_TEST_DIR") : "mpi_test_output";
  if (rank_in_world() == 0) std::filesystem::create_directories(dir);
  MPI_Barrier(MPI_COMM_WORLD);
  const std::filesystem::path file = dir / "coupled.bin";
  // The rest of a run after its checkpoint: two periods, the second sampled.
  const auto go_on = [](Decomposed& s) {
    s.advance_period();
    s.advance_period(2);
    Run r;
    record_outcome(s, r);
    return r;
  };
  Run straight;
  std::vector<double> saved_profile;
  double saved_time = 0.0;
  on_first(world_ranks(), [&](MPI_Comm comm) {
    Decomposed s(mpi::Communicator(comm), flowing_config());
    s.deposit(short_deposit());
    s.advance_period();
    s.advance_period();
    // The caller's own state rides along, written by rank 0 alone.
    s.save_checkpoint(file, [](io::BinaryWriter& w) { w.put(42.5); });
    saved_profile = flat(s.profile());
    saved_time = s.time();
    straight = go_on(s);
  });
  CHECK(mpi::DistributedSimulation<PaperModel>::checkpoint_config(mpi::Communicator(MPI_COMM_WORLD),
                                                                  file)
            .slope == flowing_config().slope);
  for (int ranks : {1, 2}) {
    if (ranks > world_ranks()) continue;
    Run restarted;
    on_first(ranks, [&](MPI_Comm comm) {
      Decomposed s(mpi::Communicator(comm), flowing_config());
      double extra = 0.0;
      s.load_checkpoint(file, [&](io::BinaryReader& r) { r.get(extra); });
      CHECK(extra == 42.5);  // on every rank
      CHECK(s.time() == saved_time);
      CHECK(same_bits(flat(s.profile()), saved_profile));
      restarted = go_on(s);
    });
    if (rank_in_world() != 0) continue;
    INFO("written on " << world_ranks() << " ranks, restarted on " << ranks);
    CHECK(same_bits(straight.profile, restarted.profile));
    CHECK(same_bits(straight.column, restarted.column));
    CHECK(same_bits(straight.samples, restarted.samples));
    CHECK(straight.theta == restarted.theta);
    CHECK(straight.q == restarted.q);
    CHECK(straight.to_grains == restarted.to_grains);
    CHECK(straight.from_fluid == restarted.from_fluid);
  }
  // Refused on every rank, the simulation left as it was: another configuration, a checkpoint
  // of the grains alone, one of a single-process run.
  mpi::Communicator world(MPI_COMM_WORLD);
  SimulationConfig other = flowing_config();
  other.slope = 0.12;
  Decomposed fresh(world, other);
  REQUIRE_THROWS_WITH(fresh.load_checkpoint(file),
                      bedload_test::contains("another configuration (its slope differs)"));
  CHECK(fresh.time() == 0.0);
  Decomposed same(world, flowing_config());
  const std::filesystem::path grains = dir / "grains_only.bin";
  same.grains().save_checkpoint(grains);
  REQUIRE_THROWS_WITH(same.load_checkpoint(grains), bedload_test::contains("holds grains alone"));
  const std::filesystem::path serial = dir / "serial_coupled.bin";
  if (world.rank() == 0) {
    io::BinaryWriter w;
    w.put(1.0);
    w.write_file(serial, Simulation<PaperModel>::checkpoint_version);
  }
  world.barrier();
  REQUIRE_THROWS_WITH(same.load_checkpoint(serial),
                      bedload_test::contains("a single-process run's checkpoint cannot restart"));
  // A file cut short is refused when rank 0 opens it, before any rank changes.
  const std::filesystem::path cut = dir / "cut.bin";
  if (world.rank() == 0) {
    std::filesystem::copy_file(file, cut, std::filesystem::copy_options::overwrite_existing);
    std::filesystem::resize_file(cut, std::filesystem::file_size(file) - 100);
  }
  world.barrier();
  REQUIRE_THROWS_WITH(same.load_checkpoint(cut), bedload_test::contains("truncated"));
  CHECK(same.time() == 0.0);
}
