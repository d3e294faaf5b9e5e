# Helpers shared by the rheometer's test scripts.

# Fails unless the runs in directories \p a and \p b wrote byte-identical profiles.csv,
# timeseries.csv and fit.csv, and any further files named after \p what (which says which runs,
# in the message).
function(same_outputs a b what)
  foreach(name profiles.csv timeseries.csv fit.csv ${ARGN})
    file(SHA256 ${a}/${name} ha)
    file(SHA256 ${b}/${name} hb)
    if(NOT ha STREQUAL hb)
      message(FATAL_ERROR "${what}: ${name} differs from the uninterrupted run's")
    endif()
  endforeach()
endfunction()

# Sets \p out to a timeout of \p percent % of \p wall seconds plus \p extra_ms, written as
# seconds with three decimals (execute_process's TIMEOUT and timeout(1) take it).
function(fraction_of_wall out wall percent extra_ms)
  math(EXPR ms "${wall} * ${percent} * 10 + ${extra_ms}")
  math(EXPR seconds "${ms} / 1000")
  math(EXPR fraction "${ms} % 1000 + 1000")
  string(SUBSTRING "${fraction}" 1 3 fraction)
  set(${out} "${seconds}.${fraction}" PARENT_SCOPE)
endfunction()

# Sets \p out to whether the run in \p dir was stopped after its first checkpoint: a checkpoint,
# and a summary.json that does not say the run finished (a run writes one that reads "running"
# from its start and at each checkpoint).
function(stopped_after_checkpoint dir out)
  set(stopped FALSE)
  if(EXISTS ${dir}/checkpoint.bin)
    set(stopped TRUE)
    if(EXISTS ${dir}/summary.json)
      file(READ ${dir}/summary.json text)
      string(JSON complete ERROR_VARIABLE error GET "${text}" complete)
      if(complete)
        set(stopped FALSE)
      endif()
    endif()
  endif()
  set(${out} ${stopped} PARENT_SCOPE)
endfunction()
