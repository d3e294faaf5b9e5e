# Fails if a library header includes one from a higher layer, or from another directory of its
# own layer. Usage: cmake -DROOT=include/bedload -P check_layers.cmake
#
# The layers, lowest first (docs/dem.md, "Layers"):
#   0 core                      utilities, types, errors, SIMD, threads, the fluid's properties
#   1 contact, drag, fluid      the policy axes: each knows core alone
#   2 dem                       grains, neighbor list, contact pass, integrator
#   3 averaging, io             what samples or writes grains
#   4 coupling                  grains and fluid together: fluid forces, drag spreading
#   5 analysis                  rheology and steady state from profiles
#   6 (top)                     Simulation, its configuration and policy checks, the bundles
#   7 mpi                       the decomposition over MPI ranks, built on all of the above
cmake_minimum_required(VERSION 3.25)
if(NOT DEFINED ROOT)
  message(FATAL_ERROR "check_layers.cmake: set ROOT to the include/bedload directory")
endif()
get_filename_component(ROOT "${ROOT}" ABSOLUTE)
set(rank_core 0)
set(rank_contact 1)
set(rank_drag 1)
set(rank_fluid 1)
set(rank_dem 2)
set(rank_averaging 3)
set(rank_io 3)
set(rank_coupling 4)
set(rank_analysis 5)
set(rank_top 6)
set(rank_mpi 7)

file(GLOB_RECURSE headers RELATIVE "${ROOT}" "${ROOT}/*.hpp")
set(failures "")
set(count 0)
foreach(header IN LISTS headers)
  get_filename_component(dir "${header}" DIRECTORY)
  string(REGEX REPLACE "/.*" "" dir "${dir}")  # a detail/ folder belongs to its parent
  if(dir STREQUAL "")
    set(dir top)
  endif()
  if(NOT DEFINED rank_${dir})
    string(APPEND failures "  ${header}: directory '${dir}' has no layer in check_layers.cmake\n")
    continue()
  endif()
  file(STRINGS "${ROOT}/${header}" lines REGEX "^#include <bedload/")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^#include <bedload/([^>]*)>.*" "\\1" included "${line}")
    get_filename_component(idir "${included}" DIRECTORY)
    string(REGEX REPLACE "/.*" "" idir "${idir}")
    if(idir STREQUAL "")
      set(idir top)
    endif()
    math(EXPR count "${count} + 1")
    if(idir STREQUAL dir)
      continue()
    endif()
    if(NOT DEFINED rank_${idir})
      string(APPEND failures "  ${header} includes ${included}: no layer for '${idir}'\n")
    elseif(NOT rank_${idir} LESS rank_${dir})
      string(APPEND failures
             "  ${header} (${dir}, layer ${rank_${dir}}) includes ${included} (${idir}, layer ${rank_${idir}})\n")
    endif()
  endforeach()
endforeach()
if(failures)
  message(FATAL_ERROR "headers that include upwards or sideways:\n${failures}")
endif()
list(LENGTH headers n)
message(STATUS "layers: ${n} headers, ${count} includes, all downwards")
