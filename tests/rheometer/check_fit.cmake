# bedload_fit on the quick run, twice over: each copy alone must give the rheometer's own fit,
# and the combined fit of two identical runs the same constants with a smaller error.
# Then bad inputs: each must end with a message naming the problem, a non-zero exit and no
# output directory.
cmake_minimum_required(VERSION 3.25)
set(out ${WORK_DIR}/fit)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${FIT} ${QUICK_DIR} ${QUICK_DIR} --out ${out}
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bedload_fit failed (${rc}):\n${stderr}")
endif()
file(READ ${out}/fit.json report)
file(READ ${QUICK_DIR}/summary.json summary)
string(JSON own GET "${summary}" rheology fits mu_of_I parameters mu1 value)
string(JSON own_se GET "${summary}" rheology fits mu_of_I parameters mu1 standard_error)
string(JSON refit GET "${report}" runs rheometer_quick fits mu_of_I parameters mu1 value)
string(JSON both GET "${report}" combined mu_of_I parameters mu1 value)
string(JSON both_se GET "${report}" combined mu_of_I parameters mu1 standard_error)
message(STATUS "mu1: rheometer ${own} +- ${own_se}, refit ${refit}, combined ${both} +- ${both_se}")
# profiles.csv keeps 8 significant digits: the refit agrees to 4.
foreach(value ${refit} ${both})
  string(SUBSTRING "${value}" 0 6 a)
  string(SUBSTRING "${own}" 0 6 b)
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "refitted mu1 ${value} differs from the rheometer's ${own}")
  endif()
endforeach()
# Twice the points: a smaller error (CMake compares these decimals as numbers when both are
# plain decimals; the errors are of order 1e-2, written without exponents).
if(NOT both_se LESS own_se)
  message(FATAL_ERROR "the combined fit's error ${both_se} is not below one run's ${own_se}")
endif()

file(WRITE ${WORK_DIR}/not_a_run/readme.txt "nothing here\n")
file(MAKE_DIRECTORY ${WORK_DIR}/bad_number ${WORK_DIR}/no_column)
file(COPY ${QUICK_DIR}/summary.json DESTINATION ${WORK_DIR}/bad_number)
file(COPY ${QUICK_DIR}/summary.json DESTINATION ${WORK_DIR}/no_column)
file(READ ${QUICK_DIR}/profiles.csv csv)
string(REGEX REPLACE "\n([^,\n]*),([^,\n]*)," "\n\\1,abc," bad "${csv}")
file(WRITE ${WORK_DIR}/bad_number/profiles.csv "${bad}")
string(REPLACE ",p_p," ",pressure," renamed "${csv}")
file(WRITE ${WORK_DIR}/no_column/profiles.csv "${renamed}")
file(WRITE ${WORK_DIR}/a_file "x\n")
set(cases
  "${WORK_DIR}/missing|run directory"
  "${WORK_DIR}/not_a_run|summary.json"
  "${WORK_DIR}/bad_number|column 'z_over_d'"
  "${WORK_DIR}/no_column|p_p"
  "${QUICK_DIR}#--min-inertial-number=0|min-inertial-number"
  "${QUICK_DIR}#--shear-rate-window=-1|shear-rate-window"
  "${QUICK_DIR}#--out-of-nowhere|out-of-nowhere")
set(index 0)
foreach(case IN LISTS cases)  # "argument#argument|what the message must name"
  string(REPLACE "|" ";" fields "${case}")
  list(GET fields 0 parts)
  list(GET fields 1 name)
  string(REPLACE "#" ";" parts "${parts}")
  set(bad_out ${WORK_DIR}/out_${index})
  execute_process(COMMAND ${FIT} ${parts} --out ${bad_out} RESULT_VARIABLE rc
                  OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
  if(rc EQUAL 0)
    message(FATAL_ERROR "bedload_fit accepted '${parts}'")
  endif()
  if(NOT "${stderr}${stdout}" MATCHES "${name}")
    message(FATAL_ERROR "'${parts}': the message does not name '${name}':\n${stderr}")
  endif()
  if(EXISTS ${bad_out})
    message(FATAL_ERROR "'${parts}' was refused but left ${bad_out}")
  endif()
  math(EXPR index "${index} + 1")
endforeach()
execute_process(COMMAND ${FIT} ${QUICK_DIR} --out ${WORK_DIR}/a_file RESULT_VARIABLE rc
                ERROR_VARIABLE stderr)
if(rc EQUAL 0 OR NOT stderr MATCHES "'out'")
  message(FATAL_ERROR "an --out that is a file was not refused by name:\n${stderr}")
endif()
message(STATUS "bedload_fit: refit matches, ${index} bad inputs refused")
