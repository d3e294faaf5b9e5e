// The decomposed grain phase: the same bits for any number of ranks and threads, migration with
// a live contact history, the periodic wrap across ranks, restarts across rank counts, and the
// errors. Each case runs on all ranks of MPI_COMM_WORLD and on sub-communicators of its first 1
// and 2 ranks, and compares on rank 0, with CHECK: a failed REQUIRE would leave the case on
// rank 0 alone, and the other ranks would wait for it in the next collective.
#include <mpi.h>

#include <bedload/contact/linear_spring_dashpot.hpp>
#include <bedload/dem/bed_builder.hpp>
#include <bedload/dem/system.hpp>
#include <bedload/mpi/distributed_system.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <support/catch.hpp>
#include <vector>
#if defined(_OPENMP)
#include <omp.h>
#endif

using namespace bedload;
using Law = contact::LinearSpringDashpot;
using Distributed = mpi::DistributedSystem<Law>;

namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

// Run \p body(comm) on the first \p ranks ranks of the world (the others wait).
template <class Body>
void on_ranks(int ranks, Body&& body) {
  MPI_Comm sub = MPI_COMM_NULL;
  const int me = world_rank();
  MPI_Comm_split(MPI_COMM_WORLD, me < ranks ? 0 : MPI_UNDEFINED, me, &sub);
  if (sub != MPI_COMM_NULL) {
    body(sub);
    MPI_Comm_free(&sub);
  }
  MPI_Barrier(MPI_COMM_WORLD);
}

void set_threads(int n) {
#if defined(_OPENMP)
  omp_set_num_threads(n);
#else
  (void)n;
#endif
}

// Whether two gathers hold the same grains with the same bits (state and forces).
bool same_bits(const std::vector<mpi::GrainRecord>& a, const std::vector<mpi::GrainRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].id != b[i].id || std::memcmp(a[i].state, b[i].state, sizeof a[i].state) != 0)
      return false;
  }
  return true;
}

// Which rank owns each grain, by id, on rank 0.
std::vector<int> owners(const Distributed& s) {
  struct Owner {
    std::int64_t id;
    std::int32_t rank;
  };
  std::vector<Owner> mine;
  for (std::size_t i = 0; i < s.owned_count(); ++i)
    mine.push_back({s.grains().id[i], s.communicator().rank()});
  std::vector<Owner> all = s.communicator().gather_v(mine, 0);
  std::vector<int> by_id(all.size(), -1);
  for (const Owner& o : all)
    by_id[static_cast<std::size_t>(o.id)] = o.rank;
  return by_id;
}

constexpr double d = 0.006;

Law bed_law() {
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 5e3;
  lp.friction = 0.4;
  lp.restitution = 0.5;
  return Law(lp);
}

// A cloud of grains thrown downstream onto a rough bed on a slope, 12 d × 4 d: every rank
// count cuts it, grains cross the cuts and the periodic seam, and contacts last many steps.
dem::BedParameters bed_parameters() {
  dem::BedParameters p;
  p.diameter = d;
  p.length_x = 12 * d;
  p.length_y = 4 * d;
  p.layers = 2.0;
  p.seed = 3;
  return p;
}
dem::ParticleStore thrown_bed(bool here) {
  if (!here) return {};
  dem::ParticleStore g = dem::build_bed(bed_parameters());
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!g.fixed[i]) g.velocity.set(i, Vec3(0.4, 0.0, -0.3));
  }
  return g;
}
dem::Domain bed_domain() {
  return dem::Domain(12 * d, 4 * d, 0.3, 9.81);
}
double bed_time_step() {
  const double m = 2500.0 * constants::sphere_volume(0.5 * d);
  return bed_law().contact_time(0.5 * m) / 20.0;
}

}  // namespace

TEST_CASE("a decomposed bed gives the same bits on 1, 2 and 3 ranks and any thread count") {
  const std::size_t steps = 3000;
  std::vector<mpi::GrainRecord> reference, other;
  std::vector<int> first_owner, last_owner;
  std::size_t builds = 0, contacts = 0;
  on_ranks(1, [&](MPI_Comm c) {  // one rank, two threads
    set_threads(2);
    Distributed s(mpi::Communicator(c), thrown_bed(true), bed_domain(), bed_law(),
                  {.time_step = bed_time_step()});
    s.run(steps);
    reference = s.gather();
    set_threads(1);
  });
  for (int ranks : {2, 3}) {
    if (ranks > world_size()) continue;
    on_ranks(ranks, [&](MPI_Comm c) {
      Distributed s(mpi::Communicator(c), thrown_bed(world_rank() == 0), bed_domain(), bed_law(),
                    {.time_step = bed_time_step(), .rebalance_interval = 5});
      first_owner = owners(s);
      s.run(steps);
      last_owner = owners(s);
      other = s.gather();
      builds = s.build_count();
      contacts = s.contact_count();
    });
    if (world_rank() != 0) continue;
    INFO(ranks << " ranks, " << builds << " list builds, " << contacts << " contacts");
    CHECK(reference.size() > 150);
    CHECK(contacts > 20);
    CHECK(builds > 20);
    std::size_t moved = 0;
    for (std::size_t i = 0; i < first_owner.size(); ++i)
      moved += first_owner[i] != last_owner[i] ? 1 : 0;
    CHECK(moved > 20);  // grains migrated across the cuts and the seam
    CHECK(same_bits(reference, other));
  }
}

TEST_CASE("a bed cut in x and y gives the same bits as one rank, and restarts on any grid", "[y]") {
  // A square bed thrown diagonally: grains cross the cuts of both axes, their seams, and the
  // corners where four slabs meet (whose grains come through the forwarded x ghosts).
  dem::BedParameters bp = bed_parameters();
  bp.length_x = 8 * d;
  bp.length_y = 8 * d;
  const dem::Domain box(8 * d, 8 * d, 0.3, 9.81);
  const auto thrown = [&](bool here) {
    if (!here) return dem::ParticleStore{};
    dem::ParticleStore g = dem::build_bed(bp);
    for (std::size_t i = 0; i < g.size(); ++i) {
      if (!g.fixed[i]) g.velocity.set(i, Vec3(0.3, 0.3, -0.3));
    }
    return g;
  };
  const std::size_t steps = 3000;
  const mpi::DistributedParameters x_only{.time_step = bed_time_step()};
  std::vector<mpi::GrainRecord> reference;
  on_ranks(1, [&](MPI_Comm c) {
    Distributed s(mpi::Communicator(c), thrown(true), box, bed_law(), x_only);
    s.run(steps);
    reference = s.gather();
  });
  const std::filesystem::path dir =
      std::getenv("BEDLOAD_TEST_DIR") ? std::getenv("BEDLOAD_TEST_DIR") : "mpi_test_output";
  if (world_rank() == 0) std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "grid.bin";
  for (int ranks = 2; ranks <= world_size(); ++ranks) {
    for (int py = 2; py <= ranks; ++py) {
      if (ranks % py != 0) continue;
      std::vector<mpi::GrainRecord> got;
      std::vector<int> first_owner, last_owner;
      std::size_t ghosts = 0;
      on_ranks(ranks, [&](MPI_Comm c) {
        mpi::DistributedParameters grid = x_only;
        grid.ranks_y = py;
        grid.rebalance_interval = 5;
        Distributed s(mpi::Communicator(c), thrown(world_rank() == 0), box, bed_law(), grid);
        first_owner = owners(s);
        s.run(steps / 2);
        s.save_checkpoint(file);
        s.run(steps / 2);
        last_owner = owners(s);
        ghosts = static_cast<std::size_t>(
            s.communicator().sum(static_cast<std::int64_t>(s.ghost_count())));
        got = s.gather();
      });
      // The grid's checkpoint, restarted on one rank (slabs in x alone).
      std::vector<mpi::GrainRecord> restarted;
      on_ranks(1, [&](MPI_Comm c) {
        Distributed s(mpi::Communicator(c), file, box, bed_law(), x_only);
        s.run(steps / 2);
        restarted = s.gather();
      });
      if (world_rank() != 0) continue;
      INFO(ranks / py << " x " << py << " ranks, " << ghosts << " ghosts");
      std::size_t moved = 0;
      for (std::size_t i = 0; i < first_owner.size(); ++i)
        moved += first_owner[i] % py != last_owner[i] % py ? 1 : 0;
      CHECK(moved > 20);  // grains changed slab in y
      CHECK(same_bits(reference, got));
      CHECK(same_bits(reference, restarted));
    }
  }
  // A ranks_y that does not divide the ranks, and more slabs in y than the bed's width holds.
  mpi::Communicator world(MPI_COMM_WORLD);
  mpi::DistributedParameters bad = x_only;
  bad.ranks_y = world.size() + 1;
  REQUIRE_THROWS_WITH(
      Distributed(world, thrown(world.rank() == 0), box, bed_law(), bad),
      bedload_test::contains("parameter 'ranks_y' = " + std::to_string(world.size() + 1)) &&
          bedload_test::contains("a divisor of the"));
  if (world.size() >= 3) {
    bad.ranks_y = world.size();
    bp.length_y = 2.6 * d;  // ghost range 1.3 d: two slabs in y
    const dem::Domain narrow(8 * d, 2.6 * d, 0.3, 9.81);
    REQUIRE_THROWS_WITH(Distributed(world, thrown(world.rank() == 0), narrow, bed_law(), bad),
                        bedload_test::contains("parameter 'ranks_y'") &&
                            bedload_test::contains("1 ... 2") &&
                            bedload_test::contains("length_y"));
  }
}

TEST_CASE("a grain migrates across a cut with its contact's history, bit for bit as dem::System") {
  // Two grains collide along z while sliding past each other in y, with no gravity, and drift at
  // 1 m/s in x: a soft spring makes the contact last 40 steps (26 ms), during which the pair
  // moves 26 mm. It starts 8 mm before the first of equal cuts (on one rank, before the periodic
  // seam) and is 8 mm past it after 25 steps. The friction loads the tangential spring, so the
  // history that migrates is live. dem::System sees the same single pair through no image: the
  // same formula, the same sums, so the same bits.
  contact::LinearSpringDashpotParameters lp;
  lp.normal_stiffness = 2.0;
  lp.friction = 0.4;
  lp.restitution = 0.7;
  const Law law(lp);
  const double m = 2500.0 * constants::sphere_volume(0.5 * d);
  const double dt = law.contact_time(0.5 * m) / 40.0;
  const dem::Domain box(12 * d, 4 * d, 0.0, 0.0);
  const auto pair = [&](bool here, int ranks) {
    dem::ParticleStore g;
    if (!here) return g;
    const double x = box.length_x() / ranks - 0.008;
    g.add(Vec3(x, 0.012, 0.01), 0.5 * d, 2500.0, false, Vec3(1.0, 0.005, 0.05));
    g.add(Vec3(x, 0.012, 0.01 + d * 1.0001), 0.5 * d, 2500.0, false, Vec3(1.0, -0.005, -0.05));
    return g;
  };
  dem::SystemParameters sp;
  sp.time_step = dt;
  const std::size_t steps = 60;  // 40 steps of contact and 20 after
  for (int ranks = 1; ranks <= std::min(3, world_size()); ++ranks) {
    std::vector<mpi::GrainRecord> got;
    std::vector<int> start_owner, end_owner;
    double live_spring = 0.0;
    on_ranks(ranks, [&](MPI_Comm c) {
      Distributed s(mpi::Communicator(c), pair(world_rank() == 0, ranks), box, law,
                    {.time_step = dt, .balance_grains = false});
      start_owner = owners(s);
      s.run(25);  // mid-contact, past the cut
      const auto histories = s.gather_histories();
      if (world_rank() == 0 && !histories.empty())
        live_spring = histories[0].history().spring.norm();
      end_owner = owners(s);
      s.run(steps - 25);
      got = s.gather();
    });
    if (world_rank() != 0) continue;
    dem::System<Law> serial(pair(true, ranks), box, law, sp);
    for (std::size_t k = 0; k < steps; ++k)
      serial.step();
    INFO(ranks << " ranks");
    CHECK(live_spring > 1e-6);  // m: the tangential spring is loaded mid-contact
    if (ranks > 1) {  // both grains moved to the next rank mid-contact, with their contact
      CHECK(start_owner[0] == 0);
      CHECK(end_owner[0] == 1);
      CHECK(end_owner[1] == 1);
    }
    const dem::ParticleStore& p = serial.particles();
    for (std::size_t i = 0; i < 2; ++i) {
      const auto id = static_cast<std::size_t>(p.id[i]);
      for (int k = 0; k < 3; ++k) {
        CHECK(got[id].state[k] == p.position[i][k]);
        CHECK(got[id].state[3 + k] == p.velocity[i][k]);
        CHECK(got[id].state[6 + k] == p.angular_velocity[i][k]);
      }
    }
    // The collision is over: the grains part along z at e times their approach speed.
    const double approach = got[1].state[5] - got[0].state[5];
    CHECK(approach == Approx(0.7 * 0.1).epsilon(0.03));
  }
}

TEST_CASE("a collision across the periodic seam is the same on every rank count") {
  // Two grains approach each other across x = 0 at 0.5 m/s each; on two or more ranks they
  // start on the last and the first rank. They rebound with the law's restitution (0.5, exact
  // for the continuous collision; the step of t_c/50 changes it by under 2%), and the momentum
  // is conserved to round-off.
  const Law law = bed_law();
  const double m = 2500.0 * constants::sphere_volume(0.5 * d);
  const double dt = law.contact_time(0.5 * m) / 50.0;
  const dem::Domain box(12 * d, 4 * d, 0.0, 0.0);
  const double lx = box.length_x();
  const auto pair = [&](bool here) {
    dem::ParticleStore g;
    if (!here) return g;
    g.add(Vec3(lx - 0.0031, 0.01, 0.01), 0.5 * d, 2500.0, false, Vec3(0.5, 0.0, 0.0));
    g.add(Vec3(0.0031, 0.01, 0.01), 0.5 * d, 2500.0, false, Vec3(-0.5, 0.0, 0.0));
    return g;
  };
  const std::size_t steps = 400;
  std::vector<mpi::GrainRecord> one, got;
  for (int ranks = 1; ranks <= std::min(3, world_size()); ++ranks) {
    std::vector<int> start_owner;
    on_ranks(ranks, [&](MPI_Comm c) {
      Distributed s(mpi::Communicator(c), pair(world_rank() == 0), box, law, {.time_step = dt});
      start_owner = owners(s);
      s.run(steps);
      got = s.gather();
    });
    if (world_rank() != 0) continue;
    INFO(ranks << " ranks");
    if (ranks == 1) one = got;
    if (ranks > 1) {
      CHECK(start_owner[0] == ranks - 1);
      CHECK(start_owner[1] == 0);
    }
    CHECK(same_bits(one, got));
    const double va = got[0].state[3], vb = got[1].state[3];
    CHECK(vb - va == Approx(0.5 * 1.0).epsilon(0.02));
    CHECK(std::abs(va + vb) < 1e-14);
  }
}

TEST_CASE("a checkpoint written on N ranks restarts on 1 and 2 with the same bits") {
  const std::filesystem::path dir =
      std::getenv("BEDLOAD_TEST_DIR") ? std::getenv("BEDLOAD_TEST_DIR") : "mpi_test_output";
  if (world_rank() == 0) std::filesystem::create_directories(dir);
  MPI_Barrier(MPI_COMM_WORLD);
  const std::filesystem::path file = dir / "distributed.bin";
  std::vector<mpi::GrainRecord> straight, restarted;
  const mpi::DistributedParameters parameters{.time_step = bed_time_step()};
  on_ranks(world_size(), [&](MPI_Comm c) {
    Distributed s(mpi::Communicator(c), thrown_bed(world_rank() == 0), bed_domain(), bed_law(),
                  parameters);
    s.run(1500);
    s.save_checkpoint(file);
    s.run(1500);
    straight = s.gather();
  });
  for (int ranks : {1, 2}) {
    if (ranks > world_size()) continue;
    on_ranks(ranks, [&](MPI_Comm c) {
      Distributed s(mpi::Communicator(c), file, bed_domain(), bed_law(), parameters);
      CHECK(s.steps() == 1500);
      s.run(1500);
      restarted = s.gather();
    });
    if (world_rank() == 0) {
      INFO("written on " << world_size() << " ranks, restarted on " << ranks);
      CHECK(same_bits(straight, restarted));
    }
  }
  // A checkpoint of another box, and one of a single-process run, are refused on every rank.
  REQUIRE_THROWS_WITH(Distributed(mpi::Communicator(MPI_COMM_WORLD), file,
                                  dem::Domain(13 * d, 4 * d, 0.3, 9.81), bed_law(), parameters),
                      bedload_test::contains("another length_x"));
  const std::filesystem::path serial = dir / "serial.bin";
  if (world_rank() == 0) {
    io::BinaryWriter w;
    w.put(1.0);
    w.write_file(serial, 12);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  REQUIRE_THROWS_WITH(
      Distributed(mpi::Communicator(MPI_COMM_WORLD), serial, bed_domain(), bed_law(), parameters),
      bedload_test::contains("single-process checkpoint cannot restart a decomposed run"));
}

TEST_CASE("more ranks than the bed has slabs, side walls and repeated ids are refused") {
  const Law law = bed_law();
  const double dt = bed_time_step();
  // Ghost range 2 r + 3 skin = 1.3 d: a box of 2.6 d holds two slabs.
  const dem::Domain narrow(2.6 * d, 4 * d, 0.0, 9.81);
  const auto two = [](bool here) {
    dem::ParticleStore g;
    if (!here) return g;
    g.add(Vec3(0.5 * d, 0.01, 0.01), 0.5 * d, 2500.0);
    g.add(Vec3(1.7 * d, 0.01, 0.01), 0.5 * d, 2500.0);
    return g;
  };
  mpi::Communicator world(MPI_COMM_WORLD);
  if (world.size() > 2) {
    REQUIRE_THROWS_WITH(
        Distributed(world, two(world.rank() == 0), narrow, law, {.time_step = dt}),
        bedload_test::contains("parameter 'ranks' = " + std::to_string(world.size())) &&
            bedload_test::contains("1 ... 2"));
  } else {
    Distributed ok(world, two(world.rank() == 0), narrow, law, {.time_step = dt});
    CHECK(ok.total_count() == 2);
  }
  REQUIRE_THROWS_WITH(Distributed(world, two(world.rank() == 0),
                                  dem::Domain(12 * d, 4 * d, 0.0, 9.81, dem::Spanwise::walls), law,
                                  {.time_step = dt}),
                      bedload_test::contains("parameter 'side_walls'"));
  // Every rank hands in the same two grains: ids 0 and 1 repeat when there are two ranks or more.
  if (world.size() > 1) {
    REQUIRE_THROWS_WITH(Distributed(world, two(true), bed_domain(), law, {.time_step = dt}),
                        bedload_test::contains("parameter 'id'"));
  }
  REQUIRE_THROWS_WITH(
      Distributed(world, two(world.rank() == 0), bed_domain(), law, {.time_step = 100 * dt}),
      bedload_test::contains("parameter 'time_step'"));
}
