# The bedload Python module (pybind11), built when pybind11 and Python 3's headers are found
# (BEDLOAD_PYTHON), and its pytest suite (tests/python/), run by CTest.
# The Simulation types come compiled from bedload_rheometer_core (examples/CMakeLists.txt), which
# makes their handles beside the rheometer's runs.
pybind11_add_module(bedload_python MODULE module.cpp)
set_target_properties(bedload_python PROPERTIES OUTPUT_NAME bedload)
target_link_libraries(bedload_python PRIVATE bedload_rheometer_core bedload_project_options
  CLI11::CLI11 nlohmann_json::nlohmann_json)
# pybind11 hides the module's symbols; the library's warnings stay errors in the dev preset, but
# pybind11's own headers are system headers.
target_compile_options(bedload_python PRIVATE -fvisibility=hidden)
# bedload.sweep runs this bedload_sweep unless told another ($BEDLOAD_SWEEP, program=).
target_compile_definitions(bedload_python
  PRIVATE BEDLOAD_SWEEP_PROGRAM="$<TARGET_FILE:bedload_sweep>")

# Installed into the prefix's site-packages: the interpreter's own directory for packages of
# the local administrator, relative to its root (lib/python3.11/dist-packages on Debian, which
# a prefix of /usr/local puts on the interpreter's path).
if(BEDLOAD_INSTALL)
  execute_process(COMMAND ${Python_EXECUTABLE} -c
    "import os, sysconfig; p = sysconfig.get_path('platlib'); b = sysconfig.get_config_var('base'); print(next(os.path.relpath(p, r) for r in (os.path.join(b, 'local'), b, os.path.dirname(p)) if p.startswith(r + os.sep)))"
    OUTPUT_VARIABLE bedload_python_site OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(BEDLOAD_PYTHON_INSTALL_DIR "${bedload_python_site}" CACHE STRING
      "Where the bedload Python module is installed, relative to the prefix")
  install(TARGETS bedload_python LIBRARY DESTINATION ${BEDLOAD_PYTHON_INSTALL_DIR})
endif()

if(BEDLOAD_BUILD_TESTS)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest, numpy"
    RESULT_VARIABLE bedload_pytest_missing OUTPUT_QUIET ERROR_QUIET)
  if(bedload_pytest_missing)
    message(STATUS "bedload: pytest or numpy not found, the Python tests are not registered")
  else()
    add_test(NAME python_module
      COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
              ${PROJECT_SOURCE_DIR}/tests/python)
    set_tests_properties(python_module PROPERTIES TIMEOUT 900
      ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:bedload_python>;BEDLOAD_RHEOMETER=$<TARGET_FILE:bedload_rheometer>;BEDLOAD_TEST_DIR=${CMAKE_CURRENT_BINARY_DIR}/python_tests;OMP_NUM_THREADS=2")
    # The notebook-style example, on a shorter flow: it runs, fits and draws its figures.
    add_test(NAME python_example_quick_profiles
      COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/quick_profiles.py
              ${CMAKE_CURRENT_BINARY_DIR}/quick_profiles --spinup 0.5 --duration 1)
    set_tests_properties(python_example_quick_profiles PROPERTIES TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:bedload_python>;MPLBACKEND=Agg"
      PASS_REGULAR_EXPRESSION "mu\\(I\\): mu1 = [0-9.]+ .*figures in")
  endif()
endif()
