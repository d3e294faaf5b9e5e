# The Catch2 test suite. Debian 12 ships Catch2 2.13; Catch2 v3 is used where a user has it.
# tests/support/catch.hpp hides the difference from the test sources.
find_package(Catch2 3 QUIET)
add_library(bedload_test_support INTERFACE)
target_include_directories(bedload_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bedload_test_support INTERFACE bedload_project_options)
if(Catch2_FOUND)
  target_compile_definitions(bedload_test_support INTERFACE BEDLOAD_CATCH2_V3=1)
  target_link_libraries(bedload_test_support INTERFACE Catch2::Catch2WithMain)
else()
  find_package(Catch2 2 REQUIRED)
  add_library(bedload_catch_main STATIC support/catch_main.cpp)
  target_link_libraries(bedload_catch_main PUBLIC Catch2::Catch2)
  target_compile_features(bedload_catch_main PUBLIC cxx_std_20)
  target_link_libraries(bedload_test_support INTERFACE bedload_catch_main)
endif()
include(Catch)

# bedload_check_run(NAME COMMAND program args... [CLEAN dir] [FILE path] [EXIT code|nonzero]
#                   [MATCH regex] [BOUNDS checks] [COLUMNS checks] [LAST checks]
#                   [INCREASING columns]):
# a CTest test that runs the program and checks its exit status and what it printed
# (support/check_run.cmake says how). Every bad-input test names its exit status: a message
# followed by exit 0 must fail.
function(bedload_check_run name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "CLEAN;FILE;EXIT;MATCH;ERRORS;BOUNDS;COLUMNS;LAST;INCREASING"
                        "COMMAND")
  set(definitions)
  foreach(key CLEAN FILE EXIT MATCH ERRORS BOUNDS COLUMNS LAST INCREASING)
    if(DEFINED arg_${key})
      list(APPEND definitions "-D${key}=${arg_${key}}")
    endif()
  endforeach()
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} ${definitions}
           -P ${PROJECT_SOURCE_DIR}/tests/support/check_run.cmake -- ${arg_COMMAND})
endfunction()

# The tsan preset sets BEDLOAD_THREADED_TESTS_ONLY: then only the executables marked THREADED
# are built, only their test cases tagged [threads] (those that run on several threads) are
# registered, and nothing else is; the test threaded_tests_registered fails if one of those
# executables registers no test case (a tag lost, a spec that matches nothing) or is not built.
option(BEDLOAD_THREADED_TESTS_ONLY "Register only the test cases tagged [threads]" OFF)
set(bedload_threaded_targets)

# bedload_add_test(NAME [THREADED] source...): one executable; each TEST_CASE becomes its own
# CTest test. THREADED: it holds test cases tagged [threads].
function(bedload_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "THREADED" "" "")
  if(BEDLOAD_THREADED_TESTS_ONLY AND NOT arg_THREADED)
    return()
  endif()
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE bedload_test_support)
  if(BEDLOAD_THREADED_TESTS_ONLY)
    catch_discover_tests(${name} TEST_SPEC "[threads]" TEST_PREFIX "${name}: "
                         PROPERTIES TIMEOUT 1800)
    set(bedload_threaded_targets ${bedload_threaded_targets} ${name} PARENT_SCOPE)
  else()
    catch_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES TIMEOUT 600)
  endif()
endfunction()

bedload_add_test(test_core THREADED core/test_error.cpp core/test_version.cpp core/test_parallel_blocks.cpp
  core/test_simd.cpp core/test_exact_sum.cpp)
target_compile_definitions(test_core PRIVATE BEDLOAD_EXPECTED_VERSION="${PROJECT_VERSION}")
bedload_add_test(test_dem THREADED dem/test_neighbor_list.cpp dem/test_system.cpp dem/test_bed.cpp
  dem/test_parallel.cpp dem/test_walls.cpp dem/test_lubrication_system.cpp)
bedload_add_test(test_fluid THREADED fluid/test_column.cpp fluid/test_coupling.cpp
  fluid/test_side_walls.cpp coupling/test_velocity_fluctuations.cpp)
bedload_add_test(test_simulation THREADED simulation/test_simulation.cpp simulation/test_mixture_run.cpp
  simulation/test_flow_change.cpp simulation/test_selectable.cpp
  simulation/test_immersed_run.cpp simulation/test_contact_snapshots.cpp)
if(BEDLOAD_THREADED_TESTS_ONLY)
  string(REPLACE ";" "#" threaded "${bedload_threaded_targets}")
  add_test(NAME threaded_tests_registered
    COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND} -DBINARY_DIR=${PROJECT_BINARY_DIR}
            -DTARGETS=${threaded}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/support/check_registered.cmake)
  return()
endif()

# Every public header must compile on its own (and twice in one unit, for the include guard).
file(GLOB_RECURSE bedload_public_headers CONFIGURE_DEPENDS
  RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/bedload/*.hpp)
if(NOT BEDLOAD_USES_MPI)  # the headers of bedload::mpi need mpi.h
  list(FILTER bedload_public_headers EXCLUDE REGEX "^bedload/mpi/")
endif()
set(header_check_sources)
foreach(header IN LISTS bedload_public_headers)
  string(MAKE_C_IDENTIFIER ${header} stem)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/header_check/${stem}.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND header_check_sources ${source})
endforeach()
add_library(bedload_header_check OBJECT ${header_check_sources})
target_link_libraries(bedload_header_check PRIVATE bedload_project_options)
if(BEDLOAD_USES_MPI)
  target_link_libraries(bedload_header_check PRIVATE bedload::mpi)
endif()
set_target_properties(bedload_header_check PROPERTIES EXCLUDE_FROM_ALL ON)
add_test(NAME headers_compile_alone
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target bedload_header_check)

# The API reference builds without a single Doxygen warning (when Doxygen is installed).
if(TARGET api_reference)
  add_test(NAME api_reference_no_warnings
    COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target api_reference)
endif()

# Formatting is part of the suite so that CI enforces it; the style is .clang-format (clang-format 14).
find_program(BEDLOAD_CLANG_FORMAT NAMES clang-format-14 clang-format)
file(GLOB_RECURSE bedload_formatted_sources CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/include/*.hpp ${PROJECT_SOURCE_DIR}/tests/*.cpp ${PROJECT_SOURCE_DIR}/tests/*.hpp
  ${PROJECT_SOURCE_DIR}/benchmarks/*.cpp ${PROJECT_SOURCE_DIR}/benchmarks/*.hpp
  ${PROJECT_SOURCE_DIR}/examples/*.cpp ${PROJECT_SOURCE_DIR}/examples/*.hpp)
if(BEDLOAD_CLANG_FORMAT)
  add_test(NAME format_check COMMAND ${BEDLOAD_CLANG_FORMAT} --dry-run --Werror ${bedload_formatted_sources})
else()
  add_test(NAME format_check COMMAND ${CMAKE_COMMAND} -E echo "clang-format not found: format check skipped")
  set_tests_properties(format_check PROPERTIES SKIP_REGULAR_EXPRESSION "skipped")
endif()

# Two tiny consumer projects prove that the package works both ways a user picks it up.
set(consumer_work ${CMAKE_CURRENT_BINARY_DIR}/consumers)
foreach(mode IN ITEMS find_package add_subdirectory)
  add_test(NAME consumer_${mode}
    COMMAND ${CMAKE_COMMAND}
      -DMODE=${mode}
      -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DBINARY_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumers/${mode}
      -DWORK_DIR=${consumer_work}/${mode}
      -DGENERATOR=${CMAKE_GENERATOR}
      -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumers/run_consumer.cmake)
  set_tests_properties(consumer_${mode} PROPERTIES TIMEOUT 600)
endforeach()
if(BEDLOAD_CLANG_FORMAT)
  add_custom_target(format COMMAND ${BEDLOAD_CLANG_FORMAT} -i ${bedload_formatted_sources}
    COMMENT "Formatting the sources with ${BEDLOAD_CLANG_FORMAT}")
endif()

bedload_add_test(test_contact contact/test_linear_spring_dashpot.cpp contact/test_hertz.cpp
  contact/test_lubrication.cpp)
bedload_add_test(test_drag drag/test_drag.cpp)
bedload_add_test(test_averaging averaging/test_averaging.cpp averaging/test_mixture.cpp)
bedload_add_test(test_analysis analysis/test_rheology.cpp analysis/test_shields_target.cpp)
bedload_add_test(test_io io/test_vtk.cpp)
# 10⁶ DEM steps of the quick preset, about two minutes: its own executable, so that CTest runs it
# beside the others. The sanitizer preset, which does not run it, does not build it either.
option(BEDLOAD_SOAK_TEST "Build and register the soak test" ON)
if(BEDLOAD_SOAK_TEST)
  bedload_add_test(test_soak simulation/test_soak.cpp)
endif()

# The library's layers point one way (tests/support/check_layers.cmake lists them): a header
# that includes one of a higher layer, or of another axis of its own, fails the first test; the
# second shows the check refusing a tree that does.
add_test(NAME layering_check
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/include/bedload
          -P ${PROJECT_SOURCE_DIR}/tests/support/check_layers.cmake)
bedload_check_run(layering_check_refuses_upward_include
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}/tests/support/layering_violation
          -P ${PROJECT_SOURCE_DIR}/tests/support/check_layers.cmake
  EXIT nonzero MATCH "fluid/upward.hpp \\(fluid, layer 1\\) includes dem/grains.hpp \\(dem, layer 2\\)")

# A bundle that is not a Model, or a policy that lacks a requirement, must fail to compile with
# exactly one error: the message of that requirement.
set(bedload_compile_fail
  "drag_missing_member|Model::drag must satisfy bedload::DragClosure: it needs a noexcept drag_coefficient"
  "misspelled_slot|a Simulation's model must be a bedload::Model"
  "contact_law_missing_member|Model::contact_law needs contact_time"
  "mixing_length_missing_member|Model::mixing_length must satisfy bedload::MixingLength: it needs a noexcept lengths"
  "kernel_missing_member|Model::kernel must satisfy bedload::AveragingKernel: it needs a noexcept segment"
  "policy_without_from_config|Model::drag needs a static from_config")
foreach(entry IN LISTS bedload_compile_fail)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 message)
  add_executable(compile_fail_${name} EXCLUDE_FROM_ALL simulation/compile_fail/${name}.cpp)
  target_link_libraries(compile_fail_${name} PRIVATE bedload_project_options)
  bedload_check_run(compile_fail_${name}
    COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target compile_fail_${name}
    EXIT nonzero MATCH "${message}" ERRORS 1)
endforeach()

# libFuzzer targets (clang only; `cmake --workflow --preset fuzz`): damaged and crafted
# checkpoints fed to Simulation::load_checkpoint under AddressSanitizer and UBSan, for a bounded
# time (BEDLOAD_FUZZ_SECONDS) from a small seed corpus written here.
option(BEDLOAD_BUILD_FUZZERS "Build and run the libFuzzer targets (needs clang)" OFF)
set(BEDLOAD_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzz target runs in CTest")
if(BEDLOAD_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BEDLOAD_BUILD_FUZZERS needs clang (libFuzzer); this is ${CMAKE_CXX_COMPILER_ID}")
  endif()
  find_package(CLI11 CONFIG REQUIRED)
  foreach(target fuzz_checkpoint fuzz_cli)
    add_executable(${target} fuzz/${target}.cpp)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${target} PRIVATE bedload::bedload CLI11::CLI11)
    target_compile_options(${target} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
      -fno-sanitize-recover=undefined -Wno-pass-failed)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus/checkpoint)
  file(MAKE_DIRECTORY ${corpus})
  string(ASCII 4 1 2 3 modes)  # one seed per mode (byte % 4): raw, wrapped, edited, cut
  foreach(mode 0 1 2 3)
    string(SUBSTRING "${modes}" ${mode} 1 byte)
    file(WRITE ${corpus}/seed_${mode} "${byte}BEDLOADC")
  endforeach()
  add_test(NAME fuzz_checkpoint
    COMMAND fuzz_checkpoint -max_total_time=${BEDLOAD_FUZZ_SECONDS} -rss_limit_mb=2048
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_ ${corpus})
  set_tests_properties(fuzz_checkpoint PROPERTIES TIMEOUT 1200)
  # Command lines: seeds are real ones, one argument per line.
  set(cli_corpus ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus/cli)
  file(MAKE_DIRECTORY ${cli_corpus})
  set(index 0)
  foreach(line "--preset\nquick" "--preset\npaper-theta-0.5\n--duration\n10"
          "--dz\n0.05\n--layers\n3" "--seed\n7\n--threads\n2"
          "--restart\nx.bin\n--out\ndir" "--help")
    file(WRITE ${cli_corpus}/seed_${index} "${line}")
    math(EXPR index "${index} + 1")
  endforeach()
  add_test(NAME fuzz_cli
    COMMAND fuzz_cli -max_total_time=${BEDLOAD_FUZZ_SECONDS} -rss_limit_mb=2048
            -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/fuzz_cli_ ${cli_corpus})
  set_tests_properties(fuzz_cli PROPERTIES TIMEOUT 1200)
endif()

# The domain decomposition, under mpiexec on this machine alone: shared memory and loopback
# (btl self,vader; the out-of-band channel on lo), so that no traffic leaves the machine.
if(BEDLOAD_USES_MPI AND NOT BEDLOAD_THREADED_TESTS_ONLY)
  add_subdirectory(mpi)
endif()
