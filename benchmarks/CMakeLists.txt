# Google Benchmark targets: speed and memory are measured here, never asserted in tests.
# Counters report particle-steps per second as items_per_second (SetItemsProcessed).
find_package(benchmark REQUIRED)
add_library(bedload_benchmark_main STATIC main.cpp)
target_link_libraries(bedload_benchmark_main PUBLIC benchmark::benchmark bedload_project_options)

function(bedload_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bedload_benchmark_main)
endfunction()

bedload_add_benchmark(bench_dem_step bench_dem_step.cpp)
bedload_add_benchmark(bench_fluid bench_fluid.cpp)
bedload_add_benchmark(bench_averaging bench_averaging.cpp)
bedload_add_benchmark(bench_coupled bench_coupled.cpp)
# The flume rows take the rheometer's frey2014-exp6 preset from its options header.
find_package(CLI11 CONFIG REQUIRED)
target_link_libraries(bench_coupled PRIVATE CLI11::CLI11)
target_include_directories(bench_coupled PRIVATE ${PROJECT_SOURCE_DIR}/examples)

# Writes the settled bed for LAMMPS (benchmarks/lammps/run_lammps.sh), to time its granular
# pair style on the same grains.
add_executable(lammps_export_bed lammps/export_bed.cpp)
target_link_libraries(lammps_export_bed PRIVATE bedload_project_options)

# The Python module's overhead: its run() from an embedded interpreter against C++.
if(TARGET bedload_python)
  find_package(Python 3 COMPONENTS Interpreter Development REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  bedload_add_benchmark(bench_python bench_python.cpp)
  target_link_libraries(bench_python PRIVATE pybind11::embed CLI11::CLI11)
  target_include_directories(bench_python PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  target_compile_definitions(bench_python
    PRIVATE BEDLOAD_PYTHON_MODULE_DIR="$<TARGET_FILE_DIR:bedload_python>")
  add_dependencies(bench_python bedload_python)
endif()

# The decomposed run's weak scaling and exchange cost, under mpiexec (docs/performance.md).
if(BEDLOAD_USES_MPI)
  add_executable(bench_mpi bench_mpi.cpp)
  target_link_libraries(bench_mpi PRIVATE benchmark::benchmark bedload_project_options bedload::mpi)
endif()
