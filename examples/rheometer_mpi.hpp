#pragma once
// bedload_rheometer's decomposed run (rheometer_mpi.cpp), built when MPI is found.

namespace bedload_rheometer_mpi {

/// Whether the program was started by an MPI launcher (mpirun, mpiexec, srun).
bool launched_by_mpi() noexcept;

/// The whole program on the command line, on the ranks of MPI_COMM_WORLD: MPI initialised and
/// finalised here. Returns the exit status (the rheometer's ExitStatus), the same on every rank.
int run(int argc, char** argv);

}  // namespace bedload_rheometer_mpi
