# bedload_fit reads back what bedload_rheometer wrote whatever its slab size: a dz that is no
# short decimal (here 0.0437 d = 2.622e-4 m) must still read as a uniform grid.
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${RHEOMETER} --preset quick --dz 0.0437 --spinup 0.2 --max-steady-wait 0
                        --duration 0.5 --batches 5 --threads 1 --out ${WORK_DIR}/run
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bedload_rheometer failed (${rc}):\n${log}")
endif()
execute_process(COMMAND ${FIT} ${WORK_DIR}/run --out ${WORK_DIR}/fit
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE log)
if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK_DIR}/fit/fit.csv)
  message(FATAL_ERROR "bedload_fit refused the run's profiles (${rc}):\n${log}")
endif()
message(STATUS "bedload_fit read a run with dz = 0.0437 d")
