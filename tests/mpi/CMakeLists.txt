# Each test executable initialises MPI in its own main() and runs its Catch2 cases on every rank
# (collectively); a case compares the run on all ranks with runs on sub-communicators of 1 and 2
# ranks, so one mpiexec call checks several rank counts at once.
add_executable(test_mpi mpi_main.cpp test_communicator.cpp test_distributed_system.cpp
  test_distributed_simulation.cpp)
target_include_directories(test_mpi PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(test_mpi PRIVATE bedload_project_options bedload::mpi Catch2::Catch2)
if(Catch2_VERSION VERSION_GREATER_EQUAL 3)
  target_compile_definitions(test_mpi PRIVATE BEDLOAD_CATCH2_V3=1)
endif()

# A rank that throws stops every rank (exit status 1, the rank named), not a hang.
add_executable(mpi_failure_probe failure_probe.cpp)
target_link_libraries(mpi_failure_probe PRIVATE bedload_project_options bedload::mpi)

# mpiexec on loopback and shared memory only; root may run it (CI does).
set(bedload_mpiexec ${MPIEXEC_EXECUTABLE} --oversubscribe --bind-to none --mca btl self,vader
    --mca oob_tcp_if_include lo --mca btl_tcp_if_include lo)
set(bedload_mpi_environment OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    OMPI_MCA_rmaps_base_oversubscribe=1 OMP_NUM_THREADS=1)
foreach(ranks 1 2 3)
  add_test(NAME mpi_np${ranks}
    COMMAND ${bedload_mpiexec} ${MPIEXEC_NUMPROC_FLAG} ${ranks} $<TARGET_FILE:test_mpi>)
  set_tests_properties(mpi_np${ranks} PROPERTIES TIMEOUT 900
    ENVIRONMENT "${bedload_mpi_environment};BEDLOAD_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}/np${ranks}")
endforeach()
# A grid of 2 x 2 ranks (cuts in x and y with corners): the case of the grid alone.
add_test(NAME mpi_np4_grid
  COMMAND ${bedload_mpiexec} ${MPIEXEC_NUMPROC_FLAG} 4 $<TARGET_FILE:test_mpi> "[y]")
set_tests_properties(mpi_np4_grid PROPERTIES TIMEOUT 900
  ENVIRONMENT "${bedload_mpi_environment};BEDLOAD_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}/np4")
add_test(NAME mpi_rank_failure_stops_all
  COMMAND ${CMAKE_COMMAND} -DEXIT=nonzero "-DMATCH=rank 1 of 2: bedload: parameter 'probe'"
          -P ${PROJECT_SOURCE_DIR}/tests/support/check_run.cmake --
          ${bedload_mpiexec} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:mpi_failure_probe>)
set_tests_properties(mpi_rank_failure_stops_all PROPERTIES TIMEOUT 60
  ENVIRONMENT "${bedload_mpi_environment}")

# The program: mpiexec -n 1, 2, 3 bedload_rheometer write the same profiles, timeseries and fits;
# a flag the decomposed run does not take exits 2 naming it.
if(BEDLOAD_BUILD_EXAMPLES)  # the target is defined later, in examples/
  string(REPLACE ";" " " bedload_mpiexec_line "${bedload_mpiexec}")
  add_test(NAME mpi_rheometer_same_outputs_on_1_2_3_ranks
    COMMAND ${CMAKE_COMMAND} "-DMPIEXEC=${bedload_mpiexec_line}"
            -DPROGRAM=$<TARGET_FILE:bedload_rheometer> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/rheometer
            "-DARGS=--preset quick --spinup 0.1 --duration 0.2 --max-steady-wait 0"
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_rheometer_ranks.cmake)
  set_tests_properties(mpi_rheometer_same_outputs_on_1_2_3_ranks PROPERTIES TIMEOUT 900
    ENVIRONMENT "${bedload_mpi_environment}")
  add_test(NAME mpi_rheometer_refuses_vtk
    COMMAND ${CMAKE_COMMAND} -DEXIT=2 "-DMATCH=--vtk-every.*decomposed run"
            -DCLEAN=${CMAKE_CURRENT_BINARY_DIR}/refused
            -P ${PROJECT_SOURCE_DIR}/tests/support/check_run.cmake --
            ${bedload_mpiexec} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:bedload_rheometer>
            --preset quick --vtk-every 0.1 --out ${CMAKE_CURRENT_BINARY_DIR}/refused)
  set_tests_properties(mpi_rheometer_refuses_vtk PROPERTIES TIMEOUT 120
    ENVIRONMENT "${bedload_mpi_environment}")
  # Stopped by SIGINT on 2 ranks, restarted on 3 from the checkpoint: the outputs of the run
  # uninterrupted on 1 rank.
  add_test(NAME mpi_rheometer_restart_on_other_ranks
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_rheometer_restart.sh
            ${CMAKE_CURRENT_BINARY_DIR}/restart $<TARGET_FILE:bedload_rheometer> ${bedload_mpiexec})
  set_tests_properties(mpi_rheometer_restart_on_other_ranks PROPERTIES TIMEOUT 900
    ENVIRONMENT "${bedload_mpi_environment}")
  # A file that is no decomposed run's checkpoint: exit 2, named, nothing written.
  add_test(NAME mpi_rheometer_refuses_bad_checkpoint
    COMMAND ${CMAKE_COMMAND} -DEXIT=2 "-DMATCH=CMakeLists.txt' is not a bedload checkpoint"
            -DCLEAN=${CMAKE_CURRENT_BINARY_DIR}/bad_restart
            -P ${PROJECT_SOURCE_DIR}/tests/support/check_run.cmake --
            ${bedload_mpiexec} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:bedload_rheometer>
            --restart ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt
            --out ${CMAKE_CURRENT_BINARY_DIR}/bad_restart)
  set_tests_properties(mpi_rheometer_refuses_bad_checkpoint PROPERTIES TIMEOUT 120
    ENVIRONMENT "${bedload_mpi_environment}")
endif()

# More ranks than cores: oversubscribed ranks yield while they wait, and beside another test
# each exchange waits for the scheduler. These run alone (seconds each then).
set_tests_properties(mpi_np3 mpi_np4_grid PROPERTIES RUN_SERIAL TRUE)
if(BEDLOAD_BUILD_EXAMPLES)
  set_tests_properties(mpi_rheometer_same_outputs_on_1_2_3_ranks
    mpi_rheometer_restart_on_other_ranks PROPERTIES RUN_SERIAL TRUE)
endif()
