// The communicator's exchanges and the cut of the bed into slabs.
#include <bedload/mpi/communicator.hpp>
#include <bedload/mpi/decomposition.hpp>
#include <cstdint>
#include <numeric>
#include <support/catch.hpp>
#include <vector>

using namespace bedload;

TEST_CASE("the communicator gathers in rank order and exchanges with every rank") {
  mpi::Communicator comm(MPI_COMM_WORLD);
  const int p = comm.size();
  const int me = comm.rank();
  const std::vector<int> ranks = comm.all_gather(me);
  for (int r = 0; r < p; ++r)
    REQUIRE(ranks[static_cast<std::size_t>(r)] == r);
  // Rank r sends r + 1 values to each rank; rank q receives, from r, values 100 r + q.
  std::vector<std::vector<std::int64_t>> out(static_cast<std::size_t>(p));
  for (int q = 0; q < p; ++q)
    out[static_cast<std::size_t>(q)].assign(static_cast<std::size_t>(me) + 1, 100 * me + q);
  const auto in = comm.all_to_all(out);
  for (int r = 0; r < p; ++r) {
    REQUIRE(in[static_cast<std::size_t>(r)].size() == static_cast<std::size_t>(r) + 1);
    for (std::int64_t v : in[static_cast<std::size_t>(r)])
      REQUIRE(v == 100 * r + me);
  }
  // A ring: each rank sends its rank to the next and gets the previous one's.
  const std::vector<int> got =
      comm.send_receive(std::vector<int>{me}, (me + 1) % p, (me - 1 + p) % p, 7);
  REQUIRE(got.size() == 1);
  REQUIRE(got[0] == (me - 1 + p) % p);
  REQUIRE(comm.sum(me) == static_cast<std::int64_t>(p) * (p - 1) / 2);
  REQUIRE(comm.any(me == p - 1));
  REQUIRE_FALSE(comm.any(false));
  REQUIRE(comm.max(static_cast<double>(me)) == p - 1);
  REQUIRE(comm.min(static_cast<double>(me)) == 0.0);
  std::vector<double> mine(static_cast<std::size_t>(me), 1.0 * me);
  const std::vector<double> all = comm.gather_v(mine, 0);
  if (me == 0) REQUIRE(all.size() == static_cast<std::size_t>(p) * (p - 1) / 2);
}

TEST_CASE("the cut is even, balances a measured cost and keeps every slab wide enough") {
  mpi::Decomposition even(12.0, 3, 1.0);
  REQUIRE(even.cuts() == std::vector<double>{0.0, 4.0, 8.0, 12.0});
  REQUIRE(even.owner(-0.5) == 2);  // wrapped to 11.5
  REQUIRE(even.owner(4.0) == 1);
  REQUIRE(even.owner(12.0) == 0);
  // Cost 3 per column in [0, 3), 1 elsewhere (12 columns of 1): total 18, 6 per rank.
  std::vector<double> cost(12, 1.0);
  cost[0] = cost[1] = cost[2] = 3.0;
  mpi::Decomposition balanced(12.0, 3, 1.0);
  balanced.balance(cost);
  REQUIRE(balanced.cuts()[1] == Approx(2.0));
  REQUIRE(balanced.cuts()[2] == Approx(6.0));
  // All the cost in one column: the slabs are squeezed to the narrowest allowed.
  std::vector<double> spike(12, 0.0);
  spike[0] = 1.0;
  mpi::Decomposition squeezed(12.0, 3, 1.5);
  squeezed.balance(spike);
  for (int r = 0; r < 3; ++r)
    REQUIRE(squeezed.end(r) - squeezed.begin(r) >= 1.5 - 1e-12);
  REQUIRE(mpi::Decomposition::max_ranks(12.0, 1.5) == 8);
  REQUIRE_THROWS_WITH(
      mpi::Decomposition(12.0, 9, 1.5),
      bedload_test::contains("parameter 'ranks' = 9") && bedload_test::contains("1 ... 8"));
}
