// Rank 1 of 2 throws a ParameterError while rank 0 waits for it in a collective: run_guarded must
// stop both ranks with a message naming the rank, instead of leaving rank 0 waiting forever.
#include <mpi.h>

#include <bedload/mpi/communicator.hpp>

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  bedload::mpi::run_guarded(MPI_COMM_WORLD, [] {
    bedload::mpi::Communicator comm(MPI_COMM_WORLD);
    if (comm.rank() == 1) bedload::throw_parameter_error("probe", 1.0, "a rank that fails");
    comm.barrier();  // rank 0 waits here for a rank that never comes
    return 0;
  });
  MPI_Finalize();
  return 0;
}
