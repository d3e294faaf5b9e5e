# plot_results.py on the quick run and a bedload_fit report: the four figures must be written
# and be PNG files. Exit status 77 (no matplotlib) is passed on, and CTest reports a skip.
cmake_minimum_required(VERSION 3.25)
set(out ${WORK_DIR}/figures)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${FIT} ${QUICK_DIR} --out ${WORK_DIR}/fit RESULT_VARIABLE rc ERROR_QUIET
                OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bedload_fit failed (${rc})")
endif()
# Plot into a copy, so that the fixture's directory is left as the rheometer wrote it.
file(COPY ${QUICK_DIR}/ DESTINATION ${WORK_DIR}/run)
execute_process(COMMAND ${PYTHON} ${SCRIPT} ${WORK_DIR}/run --fit ${WORK_DIR}/fit --out ${out}
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(rc EQUAL 77)
  message("SKIPPED: ${stderr}")
  return()
endif()
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "plot_results.py failed (${rc}):\n${stderr}")
endif()
foreach(png run/fig1_momentum_balance.png run/fig2_profiles.png run/transport_rate.png
        figures/fig3_rheology.png)
  if(NOT EXISTS ${WORK_DIR}/${png})
    message(FATAL_ERROR "plot_results.py did not write ${png}:\n${stdout}${stderr}")
  endif()
  file(READ ${WORK_DIR}/${png} magic LIMIT 8 HEX)
  file(SIZE ${WORK_DIR}/${png} bytes)
  if(NOT magic STREQUAL "89504e470d0a1a0a" OR bytes LESS 10000)
    message(FATAL_ERROR "${png} is not a plausible PNG (${bytes} bytes, magic ${magic})")
  endif()
endforeach()
# A directory that is not a run is refused by name.
execute_process(COMMAND ${PYTHON} ${SCRIPT} ${WORK_DIR}/fit RESULT_VARIABLE rc ERROR_VARIABLE stderr)
if(rc EQUAL 0 OR NOT stderr MATCHES "not a bedload_rheometer output directory")
  message(FATAL_ERROR "plot_results.py accepted a directory without a run:\n${stderr}")
endif()
message(STATUS "plot_results.py wrote the four figures")
