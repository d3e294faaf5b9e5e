# bedload_fit on the quick runs:
#  1. the same run given twice: each copy alone gives the rheometer's own fit, and the second,
#     named a duplicate, adds nothing to the combined fit (the same constants and errors: data
#     repeated is not new data);
#  2. two independent runs (seeds 1 and 2): the combined fit narrows the errors of each.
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
get_filename_component(quick_name ${QUICK_DIR} NAME)
string(JSON own GET "${summary}" rheology fits mu_of_I parameters mu1 value)
string(JSON own_se GET "${summary}" rheology fits mu_of_I parameters mu1 standard_error)
string(JSON refit GET "${report}" runs ${quick_name} fits mu_of_I parameters mu1 value)
string(JSON refit_se GET "${report}" runs ${quick_name} fits mu_of_I parameters mu1 standard_error)
string(JSON copy GET "${report}" runs ${quick_name}-2 fits mu_of_I parameters mu1 value)
string(JSON both GET "${report}" combined mu_of_I parameters mu1 value)
string(JSON both_se GET "${report}" combined mu_of_I parameters mu1 standard_error)
string(JSON duplicate ERROR_VARIABLE no_duplicate GET "${report}" runs ${quick_name}-2 duplicate_of)
message(STATUS "mu1: rheometer ${own} +- ${own_se}, refit ${refit} +- ${refit_se}, "
               "combined with itself ${both} +- ${both_se}")
# profiles.csv keeps 8 significant digits: the refit agrees to 4.
foreach(value ${refit} ${copy})
  string(SUBSTRING "${value}" 0 6 a)
  string(SUBSTRING "${own}" 0 6 b)
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "refitted mu1 ${value} differs from the rheometer's ${own}")
  endif()
endforeach()
if(no_duplicate OR NOT duplicate STREQUAL quick_name)
  message(FATAL_ERROR "the second copy of ${quick_name} is not named a duplicate of the first:\n${report}")
endif()
if(NOT stderr MATCHES "its points enter the combined fit once")
  message(FATAL_ERROR "bedload_fit did not warn of the duplicated run:\n${stderr}")
endif()
if(NOT both STREQUAL refit OR NOT both_se STREQUAL refit_se)
  message(FATAL_ERROR "a run given twice changed the combined fit: ${both} +- ${both_se} "
                      "against ${refit} +- ${refit_se} for the run alone")
endif()

# Two independent runs: the combined error is below each run's (CMake compares these
# decimals as numbers).
set(pair ${WORK_DIR}/pair)
execute_process(COMMAND ${FIT} ${QUICK_DIR} ${QUICK_DIR_2} --out ${pair}
                RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bedload_fit of two runs failed (${rc}):\n${stderr}")
endif()
file(READ ${pair}/fit.json report)
get_filename_component(second_name ${QUICK_DIR_2} NAME)
foreach(law_parameter "mu_of_I;mu1" "mu_of_I;mu2" "phi_of_I;phi_max" "phi_of_I;a")
  list(GET law_parameter 0 law)
  list(GET law_parameter 1 parameter)
  string(JSON combined_se GET "${report}" combined ${law} parameters ${parameter} standard_error)
  foreach(run ${quick_name} ${second_name})
    string(JSON run_se GET "${report}" runs ${run} fits ${law} parameters ${parameter}
           standard_error)
    if(NOT combined_se LESS run_se)
      message(FATAL_ERROR "${parameter}: the combined error ${combined_se} of two independent "
                          "runs is not below ${run}'s ${run_se}")
    endif()
  endforeach()
  message(STATUS "${parameter}: two independent runs combined: standard error ${combined_se}")
endforeach()
string(JSON duplicate ERROR_VARIABLE no_duplicate GET "${report}" runs ${second_name} duplicate_of)
if(NOT no_duplicate)
  message(FATAL_ERROR "an independent run was named a duplicate of ${duplicate}")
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
