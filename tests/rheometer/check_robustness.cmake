# A short quick-preset protocol, run four ways:
#  1. uninterrupted: the reference outputs;
#  2. killed (SIGKILL, as a crash) at pseudo-random moments and restarted from its last
#     checkpoint, three times: the outputs must be byte-identical to the reference;
#  3. with a NaN injected: the watchdog stops it with DIR/diagnostic.json and the time series up
#     to the stop (diagnostic_timeseries.csv), no partial outputs,
#     and its last checkpoint intact: a restart from it finishes;
#  4. restarted from bad checkpoint files: each refused by name, non-zero exit, no outputs.
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(protocol --preset quick --spinup 0.3 --max-steady-wait 0 --duration 1 --batches 5
             --checkpoint-every 0.1 --threads 2)

set(reference ${WORK_DIR}/reference)
string(TIMESTAMP t0 "%s")
execute_process(COMMAND ${RHEOMETER} ${protocol} --out ${reference} RESULT_VARIABLE rc
                ERROR_VARIABLE log)
string(TIMESTAMP t1 "%s")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the reference run failed (${rc}):\n${log}")
endif()
math(EXPR wall "${t1} - ${t0}")
if(wall LESS 2)
  set(wall 2)
endif()
message(STATUS "reference run: ${wall} s")

include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

# 2. Kill at pseudo-random moments (fixed seed: the test is reproducible) between 30% and 95%
# of the reference wall time, then restart; a kill before the first checkpoint is retried later.
string(RANDOM LENGTH 6 ALPHABET 0123456789 RANDOM_SEED 20261213 digits)
foreach(k 0 1 2)
  math(EXPR offset "2 * ${k}")
  string(SUBSTRING "${digits}" ${offset} 2 pair)
  math(EXPR permille "300 + ${pair} * 650 / 99")
  set(killed ${WORK_DIR}/killed_${k})
  foreach(attempt 0 1 2 3)
    math(EXPR ms "${wall} * ${permille} + ${attempt} * 500")
    math(EXPR seconds "${ms} / 1000")
    math(EXPR fraction "${ms} % 1000")
    string(LENGTH "${fraction}" len)
    if(len EQUAL 1)
      set(fraction "00${fraction}")
    elseif(len EQUAL 2)
      set(fraction "0${fraction}")
    endif()
    file(REMOVE_RECURSE ${killed})
    execute_process(COMMAND ${RHEOMETER} ${protocol} --out ${killed}
                    TIMEOUT ${seconds}.${fraction} RESULT_VARIABLE rc ERROR_QUIET)
    stopped_after_checkpoint(${killed} stopped)
    if(stopped)
      break()
    endif()
  endforeach()
  if(NOT EXISTS ${killed}/checkpoint.bin)
    message(FATAL_ERROR "kill ${k}: no checkpoint after ${seconds}.${fraction} s")
  endif()
  execute_process(COMMAND ${RHEOMETER} ${protocol} --out ${killed}
                          --restart ${killed}/checkpoint.bin
                  RESULT_VARIABLE rc ERROR_VARIABLE log)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "kill ${k}: the restart failed (${rc}):\n${log}")
  endif()
  same_outputs(${reference} ${killed} "killed after ${seconds}.${fraction} s and restarted")
  message(STATUS "killed after ${seconds}.${fraction} s (${rc}), restarted: outputs identical")
endforeach()

# 3. The watchdog.
set(bad ${WORK_DIR}/nan)
execute_process(COMMAND ${RHEOMETER} ${protocol} --inject-nan-at 0.75 --out ${bad}
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(rc EQUAL 0 OR NOT log MATCHES "watchdog: non-finite grain state")
  message(FATAL_ERROR "the watchdog did not stop the run (${rc}):\n${log}")
endif()
if(NOT EXISTS ${bad}/diagnostic.json OR NOT EXISTS ${bad}/checkpoint.bin)
  message(FATAL_ERROR "the stopped run left no diagnostic.json or no checkpoint")
endif()
foreach(name profiles.csv timeseries.csv fit.csv)
  if(EXISTS ${bad}/${name})
    message(FATAL_ERROR "the stopped run wrote a partial ${name}")
  endif()
endforeach()
# Its summary.json says it did not finish, and why.
file(READ ${bad}/summary.json summary)
string(JSON complete GET "${summary}" complete)
string(JSON status GET "${summary}" status)
if(complete OR NOT status STREQUAL "stopped by the watchdog")
  message(FATAL_ERROR "the stopped run's summary.json: complete ${complete}, status '${status}'")
endif()
# The time series up to the stop, for the diagnosis: every period before it, none after.
file(STRINGS ${bad}/diagnostic_timeseries.csv series)
list(POP_FRONT series header)
list(POP_BACK series last)
list(LENGTH series rows)
if(NOT header MATCHES "^t,transport_rate,shields" OR rows LESS 50 OR NOT last MATCHES "^0\\.7[0-9]*,")
  message(FATAL_ERROR "diagnostic_timeseries.csv: header '${header}', ${rows} rows, last '${last}'"
                      " (expected the periods up to the NaN at 0.75 s)")
endif()
file(READ ${bad}/diagnostic.json diagnostic)
foreach(key what quantity grain_id position time step seed last_good_checkpoint)
  string(JSON value ERROR_VARIABLE missing GET "${diagnostic}" ${key})
  if(missing)
    message(FATAL_ERROR "diagnostic.json lacks '${key}':\n${diagnostic}")
  endif()
endforeach()
string(JSON when GET "${diagnostic}" flow_time)
execute_process(COMMAND ${RHEOMETER} ${protocol} --out ${bad} --restart ${bad}/checkpoint.bin
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0 OR NOT EXISTS ${bad}/summary.json)
  message(FATAL_ERROR "the restart from the last good checkpoint failed (${rc}):\n${log}")
endif()
same_outputs(${reference} ${bad} "restarted after the watchdog stop")
message(STATUS "watchdog stopped the run at flow time ${when} s; the restart from its checkpoint matches")

# 4. Bad checkpoint files.
set(files ${WORK_DIR}/files)
file(MAKE_DIRECTORY ${files}/a_directory)
file(WRITE ${files}/garbage.bin "this is not a checkpoint, only some text\n")
file(WRITE ${files}/empty.bin "")
find_program(HEAD head)
set(cases
  "${files}/garbage.bin||not a bedload checkpoint"
  "${files}/empty.bin||not a bedload checkpoint"
  "${files}/a_directory||restart"
  "${reference}/checkpoint.bin|--seed=2|'--seed' = 2 .*1, the checkpoint's"
  "${reference}/checkpoint.bin|--slope=0.11|'--slope' = 0.11 .*0.1, the checkpoint's")
if(HEAD)
  execute_process(COMMAND ${HEAD} -c 100000 ${reference}/checkpoint.bin
                  OUTPUT_FILE ${files}/truncated.bin)
  execute_process(COMMAND ${HEAD} -c 20 ${reference}/checkpoint.bin
                  OUTPUT_FILE ${files}/header_only.bin)
  list(APPEND cases "${files}/truncated.bin||truncated" "${files}/header_only.bin||truncated")
endif()
set(index 0)
foreach(case IN LISTS cases)
  string(REPLACE "|" ";" fields "${case}")
  list(GET fields 0 file)
  list(GET fields 1 extra)
  list(GET fields 2 expected)
  set(out ${WORK_DIR}/bad_${index})
  execute_process(COMMAND ${RHEOMETER} ${protocol} ${extra} --out ${out} --restart ${file}
                  RESULT_VARIABLE rc ERROR_VARIABLE log)
  if(rc EQUAL 0 OR NOT log MATCHES "${expected}")
    message(FATAL_ERROR "restart from ${file} ${extra}: expected a refusal naming '${expected}' (${rc}):\n${log}")
  endif()
  if(EXISTS ${out})
    message(FATAL_ERROR "restart from ${file} ${extra} was refused but left ${out}")
  endif()
  math(EXPR index "${index} + 1")
endforeach()
message(STATUS "${index} bad checkpoint files refused cleanly")
