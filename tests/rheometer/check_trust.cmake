# Runs a user can trust and repeat (issue 39): each defect found in bedload_rheometer and
# bedload_fit, checked against the exit status and what was (not) written.
#  1. an --out that cannot be made is refused before any work (exit 3); an output whose final
#     rename fails is kept under its .tmp name, and the message says where (exit 3);
#  2. a restart reads its configuration from the checkpoint: a changed physical or protocol
#     flag is refused by name (exit 2); the thread count may change (the same bits), and before
#     the averaging a longer --duration (the bits of a fresh run of that duration);
#  5. a run that tested no steady state says so, and a fit of too few points is not trusted;
#  6. a non-empty --out is refused without --overwrite; --overwrite clears this program's files
#     and nothing else;
#  7. --help shows defaults, --version the version; summary.json and command.txt hold the
#     version and the command line;
#  8. SIGTERM writes a checkpoint and the outputs so far, marked incomplete (exit 5); --restart
#     continues it to the bits of an uninterrupted run.
cmake_minimum_required(VERSION 3.25)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(base --preset quick --spinup 0.3 --max-steady-wait 0 --threads 2)
set(protocol ${base} --duration 1 --batches 5)

function(json_get out file)
  file(READ ${file} text)
  string(JSON value ERROR_VARIABLE missing GET "${text}" ${ARGN})
  if(missing)
    message(FATAL_ERROR "${file} lacks ${ARGN}:\n${text}")
  endif()
  set(${out} "${value}" PARENT_SCOPE)
endfunction()

include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

# The reference: a short run, checkpointed, on 2 threads.
set(reference ${WORK_DIR}/reference)
string(TIMESTAMP t0 "%s")
execute_process(COMMAND ${RHEOMETER} ${protocol} --checkpoint-every 0.2 --out ${reference}
                RESULT_VARIABLE rc ERROR_VARIABLE log)
string(TIMESTAMP t1 "%s")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the reference run failed (${rc}):\n${log}")
endif()
math(EXPR wall "${t1} - ${t0}")

# 7. The version and the command line in the outputs, defaults in --help.
json_get(version ${reference}/summary.json version)
json_get(command ${reference}/summary.json command_line)
json_get(complete ${reference}/summary.json complete)
file(READ ${reference}/command.txt command_txt)
if(NOT version MATCHES "^[0-9]+\\.[0-9]+\\.[0-9]+$" OR NOT command MATCHES "--duration 1 "
   OR NOT command_txt MATCHES "^bedload_rheometer --preset quick" OR NOT complete STREQUAL "ON")
  message(FATAL_ERROR "summary.json/command.txt: version '${version}', command '${command}', "
                      "complete '${complete}', command.txt '${command_txt}'")
endif()
execute_process(COMMAND ${RHEOMETER} --version RESULT_VARIABLE rc OUTPUT_VARIABLE text)
if(NOT rc EQUAL 0 OR NOT text MATCHES "bedload_rheometer ${version}")
  message(FATAL_ERROR "--version: ${rc} '${text}'")
endif()
execute_process(COMMAND ${RHEOMETER} --help RESULT_VARIABLE rc OUTPUT_VARIABLE text)
if(NOT rc EQUAL 0 OR NOT text MATCHES "--diameter FLOAT=0.006" OR NOT text MATCHES "--seed TEXT=1"
   OR NOT text MATCHES "Exit status: 0 done")
  message(FATAL_ERROR "--help shows no defaults or exit statuses:\n${text}")
endif()
message(STATUS "7: version ${version}, the command line and the defaults are shown")

# 1. An --out that cannot be made: refused before the deposition, exit 3.
execute_process(COMMAND ${RHEOMETER} ${protocol} --out /proc/bedload-cannot-be-made
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 3 OR NOT log MATCHES "/proc/bedload-cannot-be-made" OR log MATCHES "deposited")
  message(FATAL_ERROR "--out /proc/...: expected exit 3 before any work (${rc}):\n${log}")
endif()
execute_process(COMMAND ${FIT} ${reference} --out /proc/bedload-cannot-be-made
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 3 OR NOT log MATCHES "/proc/bedload-cannot-be-made")
  message(FATAL_ERROR "bedload_fit --out /proc/...: expected exit 3 (${rc}):\n${log}")
endif()
# A final rename that fails (a directory stands where timeseries.csv goes, a file written only
# at the end): the finished outputs are kept, the message names them, exit 3.
set(blocked ${WORK_DIR}/blocked)
execute_process(COMMAND ${RHEOMETER} ${protocol} --out ${blocked}
                COMMAND sh -c "while [ ! -f '${blocked}/command.txt' ]; do sleep 0.05; done; mkdir '${blocked}/timeseries.csv'"
                RESULTS_VARIABLE rcs ERROR_VARIABLE log)
list(GET rcs 0 rc)
if(NOT rc EQUAL 3 OR NOT log MATCHES "timeseries.csv.tmp" OR NOT EXISTS ${blocked}/timeseries.csv.tmp)
  message(FATAL_ERROR "a failed rename: expected exit 3 and timeseries.csv.tmp kept (${rc}):\n${log}")
endif()
json_get(kept_q ${blocked}/summary.json transport_rate)
json_get(reference_q ${reference}/summary.json transport_rate)
if(NOT kept_q STREQUAL reference_q)
  message(FATAL_ERROR "the kept summary holds q* ${kept_q}, the run gave ${reference_q}")
endif()
foreach(name profiles.csv fit.csv)
  file(SHA256 ${reference}/${name} ha)
  file(SHA256 ${blocked}/${name} hb)
  if(NOT ha STREQUAL hb)
    message(FATAL_ERROR "the run whose time series could not be renamed: ${name} differs")
  endif()
endforeach()
file(SHA256 ${reference}/timeseries.csv ha)
file(SHA256 ${blocked}/timeseries.csv.tmp hb)
if(NOT ha STREQUAL hb)
  message(FATAL_ERROR "the kept timeseries.csv.tmp differs from the uninterrupted run's")
endif()
message(STATUS "1: unwritable --out refused before work; a failed rename keeps the outputs")

# 2. Restarts: the checkpoint's configuration.
set(ckpt ${reference}/checkpoint.bin)
set(index 0)
foreach(case "--duration=2|--duration" "--spinup=0.5|--spinup" "--batches=10|--batches"
             "--slope=0.12|--slope" "--layers=5|--layers" "--preset=paper-theta-0.5|--preset"
             "--samples-per-period=2|--samples-per-period" "--floor=wall|--floor")
  string(REPLACE "|" ";" fields "${case}")
  list(GET fields 0 flag)
  list(GET fields 1 name)
  set(out ${WORK_DIR}/restart_refused_${index})
  execute_process(COMMAND ${RHEOMETER} ${flag} --out ${out} --restart ${ckpt}
                  RESULT_VARIABLE rc ERROR_VARIABLE log)
  if(NOT rc EQUAL 2 OR NOT log MATCHES "'${name}'.*the checkpoint's" OR EXISTS ${out})
    message(FATAL_ERROR "restart with ${flag}: expected a refusal naming ${name} (${rc}):\n${log}")
  endif()
  math(EXPR index "${index} + 1")
endforeach()
# The thread count may change: a run gives the same bits on any. Kill a run on 2 threads,
# restart it on 1.
set(killed ${WORK_DIR}/killed)
set(landed FALSE)
foreach(percent 50 30 70 15 85)
  fraction_of_wall(limit ${wall} ${percent} 300)
  file(REMOVE_RECURSE ${killed})
  execute_process(COMMAND ${RHEOMETER} ${protocol} --checkpoint-every 0.2 --out ${killed}
                  TIMEOUT ${limit} RESULT_VARIABLE rc ERROR_QUIET)
  stopped_after_checkpoint(${killed} stopped)
  if(stopped)
    set(landed TRUE)
    break()
  endif()
endforeach()
if(NOT landed)
  message(FATAL_ERROR "no kill landed between the first checkpoint and the end")
endif()
# Only what changes is given: the rest is the checkpoint's.
execute_process(COMMAND ${RHEOMETER} --threads 1 --out ${killed} --restart ${killed}/checkpoint.bin
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "a restart on 1 thread failed (${rc}):\n${log}")
endif()
same_outputs(${reference} ${killed} "killed on 2 threads, restarted on 1")
json_get(threads ${killed}/summary.json parameters threads)
if(NOT threads EQUAL 1)
  message(FATAL_ERROR "the restarted run's summary records ${threads} threads, it ran on 1")
endif()
message(STATUS "2: 8 changed flags refused by name; a restart on 1 thread gives the bits of 2")

# 8. SIGTERM: a checkpoint and the outputs so far, marked incomplete, exit 5; a restart
# continues to the bits of the uninterrupted run. The signal lands during the spin-up or the
# averaging (retried until it lands before the end).
set(signalled ${WORK_DIR}/signalled)
set(landed FALSE)
foreach(percent 60 40 75 25 90)
  fraction_of_wall(limit ${wall} ${percent} 300)
  file(REMOVE_RECURSE ${signalled})
  execute_process(COMMAND timeout --preserve-status -s TERM ${limit}
                          ${RHEOMETER} ${protocol} --out ${signalled}
                  RESULT_VARIABLE rc ERROR_VARIABLE log)
  if(rc EQUAL 5)
    set(landed TRUE)
    break()
  endif()
endforeach()
if(NOT landed)
  message(FATAL_ERROR "SIGTERM: expected exit 5 (last ${rc}):\n${log}")
endif()
json_get(complete ${signalled}/summary.json complete)
if(NOT complete STREQUAL "OFF" OR NOT EXISTS ${signalled}/checkpoint.bin
   OR NOT log MATCHES "--restart")
  message(FATAL_ERROR "SIGTERM: no checkpoint or no incomplete summary:\n${log}")
endif()
execute_process(COMMAND ${RHEOMETER} --threads 2 --out ${signalled}
                        --restart ${signalled}/checkpoint.bin
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the restart after SIGTERM failed (${rc}):\n${log}")
endif()
same_outputs(${reference} ${signalled} "stopped by SIGTERM and restarted")
message(STATUS "8: SIGTERM -> exit 5, incomplete outputs, checkpoint; the restart matches")

# 2 (continued). Before the averaging, a longer duration: the bits of a fresh run of it.
set(early ${WORK_DIR}/early)
set(landed FALSE)
foreach(percent 20 12 30 8)
  fraction_of_wall(limit ${wall} ${percent} 200)
  file(REMOVE_RECURSE ${early})
  execute_process(COMMAND timeout --preserve-status -s TERM ${limit}
                          ${RHEOMETER} --preset quick --spinup 1 --max-steady-wait 0 --threads 2
                          --duration 1 --batches 5 --out ${early}
                  RESULT_VARIABLE rc ERROR_QUIET)
  if(rc EQUAL 5)
    json_get(samples ${early}/summary.json samples)
    if(samples EQUAL 0)
      set(landed TRUE)
      break()
    endif()
  endif()
endforeach()
if(NOT landed)
  message(FATAL_ERROR "no SIGTERM landed in the spin-up")
endif()
execute_process(COMMAND ${RHEOMETER} --duration 1.5 --batches 6 --out ${early}
                        --restart ${early}/checkpoint.bin
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "a longer --duration before the averaging was refused (${rc}):\n${log}")
endif()
set(fresh ${WORK_DIR}/fresh_longer)
execute_process(COMMAND ${RHEOMETER} --preset quick --spinup 1 --max-steady-wait 0 --threads 2
                        --duration 1.5 --batches 6 --out ${fresh}
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the fresh longer run failed (${rc}):\n${log}")
endif()
same_outputs(${fresh} ${early} "extended before the averaging")
json_get(duration ${early}/summary.json parameters duration)
if(NOT duration EQUAL 1.5)
  message(FATAL_ERROR "the extended run's summary records duration ${duration}")
endif()
message(STATUS "2: a longer --duration before the averaging gives the bits of a fresh run")

# 5. No steady state tested; a fit of few points not trusted.
set(short ${WORK_DIR}/short)
execute_process(COMMAND ${RHEOMETER} --preset quick --duration 0.2 --spinup 0 --max-steady-wait 0
                        --batches 2 --out ${short} RESULT_VARIABLE rc ERROR_VARIABLE log)
json_get(tested ${short}/summary.json steady_state_tested)
json_get(reached ${short}/summary.json steady_state_reached)
json_get(trusted ${short}/summary.json rheology fits trusted)
json_get(warning ${short}/summary.json rheology fits warnings 0)
if(NOT rc EQUAL 0 OR NOT tested STREQUAL "OFF" OR NOT reached STREQUAL "OFF"
   OR NOT trusted STREQUAL "OFF" OR NOT log MATCHES "fits not to be trusted")
  message(FATAL_ERROR "a 0.2 s run without a steady-state test: tested ${tested}, reached "
                      "${reached}, fits trusted ${trusted} (${rc}):\n${log}")
endif()
json_get(trusted ${reference}/summary.json rheology fits trusted)
message(STATUS "5: untested steady state reported; fits of the 0.2 s run flagged: ${warning}")

# 6. A non-empty --out: refused without --overwrite (nothing changed); --overwrite clears this
# program's files, keeps the others, and no file of the earlier run remains.
set(reused ${WORK_DIR}/reused)
execute_process(COMMAND ${RHEOMETER} ${protocol} --vtk-every 0.5 --checkpoint-every 0.5
                        --out ${reused} RESULT_VARIABLE rc ERROR_QUIET)
file(WRITE ${reused}/notes.txt "the user's own notes\n")
file(SHA256 ${reused}/summary.json before)
execute_process(COMMAND ${RHEOMETER} ${protocol} --seed 2 --out ${reused}
                RESULT_VARIABLE rc ERROR_VARIABLE log)
file(SHA256 ${reused}/summary.json after)
if(NOT rc EQUAL 2 OR NOT log MATCHES "--overwrite" OR NOT before STREQUAL after)
  message(FATAL_ERROR "a non-empty --out was not refused cleanly (${rc}):\n${log}")
endif()
execute_process(COMMAND ${RHEOMETER} ${protocol} --seed 2 --out ${reused} --overwrite
                RESULT_VARIABLE rc ERROR_VARIABLE log)
json_get(seed ${reused}/summary.json seed)
if(NOT rc EQUAL 0 OR NOT seed EQUAL 2 OR EXISTS ${reused}/vtk OR EXISTS ${reused}/checkpoint.bin
   OR NOT EXISTS ${reused}/notes.txt)
  message(FATAL_ERROR "--overwrite: seed ${seed}, vtk or checkpoint left, or notes.txt removed "
                      "(${rc}):\n${log}")
endif()
message(STATUS "6: a used --out refused; --overwrite leaves one run's files and the user's")
