cmake_minimum_required(VERSION 3.25)

project(bedload
  VERSION 0.1.0
  DESCRIPTION "Header-only C++20 DEM / 1D-RANS bedload transport and granular rheology library"
  HOMEPAGE_URL "https://example.invalid/bedload"
  LANGUAGES CXX)

# Tests, benchmarks and examples are ours to build only when bedload is the top-level project;
# a parent project that pulls us in with add_subdirectory() gets the library target alone.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(BEDLOAD_IS_TOP_LEVEL ON)
else()
  set(BEDLOAD_IS_TOP_LEVEL OFF)
endif()

option(BEDLOAD_OPENMP "Use OpenMP threading when an OpenMP runtime is found" ON)
option(BEDLOAD_BUILD_TESTS "Build the Catch2 test suite" ${BEDLOAD_IS_TOP_LEVEL})
option(BEDLOAD_BUILD_BENCHMARKS "Build the Google Benchmark targets" ${BEDLOAD_IS_TOP_LEVEL})
option(BEDLOAD_BUILD_EXAMPLES "Build the example programs" ${BEDLOAD_IS_TOP_LEVEL})
option(BEDLOAD_NATIVE "Compile the project's own executables with -march=native (binaries then only run on this CPU kind)" OFF)
option(BEDLOAD_INSTALL "Generate the install rules and the CMake package files" ON)
option(BEDLOAD_MPI "Build the MPI domain decomposition (target bedload::mpi) when MPI is found" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

set(BEDLOAD_USES_OPENMP OFF)
if(BEDLOAD_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    set(BEDLOAD_USES_OPENMP ON)
  else()
    message(STATUS "bedload: no OpenMP runtime found, building single-threaded")
  endif()
endif()

add_library(bedload INTERFACE)
add_library(bedload::bedload ALIAS bedload)
target_compile_features(bedload INTERFACE cxx_std_20)
target_include_directories(bedload INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bedload INTERFACE Eigen3::Eigen)
if(BEDLOAD_USES_OPENMP)
  target_link_libraries(bedload INTERFACE OpenMP::OpenMP_CXX)
endif()

# The domain decomposition over MPI ranks (include/bedload/mpi): bedload::mpi adds MPI to the
# library; the user's program initialises MPI and hands the library its communicator.
set(BEDLOAD_USES_MPI OFF)
if(BEDLOAD_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(BEDLOAD_USES_MPI ON)
    add_library(bedload_mpi INTERFACE)
    add_library(bedload::mpi ALIAS bedload_mpi)
    set_target_properties(bedload_mpi PROPERTIES EXPORT_NAME mpi)
    target_link_libraries(bedload_mpi INTERFACE bedload MPI::MPI_CXX)
  else()
    message(STATUS "bedload: no MPI found (Debian: libopenmpi-dev openmpi-bin), bedload::mpi not built")
  endif()
endif()

# API reference: `cmake --build <build dir> --target api_reference` (Debian: doxygen) writes
# <build dir>/api/html from the public headers' comments; any warning (an undocumented public
# member, say) fails the build, and the test suite builds it when Doxygen is installed.
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND AND BEDLOAD_IS_TOP_LEVEL)
  set(DOXYGEN_PROJECT_NAME bedload)
  set(DOXYGEN_PROJECT_NUMBER ${PROJECT_VERSION})
  set(DOXYGEN_PROJECT_BRIEF "DEM / 1D-RANS bedload transport and granular rheology")
  set(DOXYGEN_RECURSIVE YES)
  set(DOXYGEN_FILE_PATTERNS *.hpp)
  set(DOXYGEN_STRIP_FROM_PATH ${PROJECT_SOURCE_DIR}/include)
  set(DOXYGEN_EXCLUDE_SYMBOLS detail::* "bedload::detail" "bedload::*::detail")
  # Implementation headers (member definitions, scratch types): their API is documented where
  # it is declared.
  set(DOXYGEN_EXCLUDE_PATTERNS */detail/*)
  set(DOXYGEN_WARN_IF_UNDOCUMENTED YES)
  set(DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
  set(DOXYGEN_HAVE_DOT NO)
  set(DOXYGEN_GENERATE_LATEX NO)
  set(DOXYGEN_QUIET YES)
  set(DOXYGEN_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/api)
  doxygen_add_docs(api_reference ${PROJECT_SOURCE_DIR}/include/bedload
    COMMENT "API reference of the public headers (Doxygen)")
endif()

if(BEDLOAD_INSTALL)
  install(DIRECTORY include/bedload DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS bedload EXPORT bedloadTargets)
  if(BEDLOAD_USES_MPI)
    install(TARGETS bedload_mpi EXPORT bedloadTargets)
  endif()
  set(BEDLOAD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/bedload)
  install(EXPORT bedloadTargets NAMESPACE bedload:: DESTINATION ${BEDLOAD_CMAKE_DIR})
  configure_package_config_file(cmake/bedloadConfig.cmake.in
    ${PROJECT_BINARY_DIR}/bedloadConfig.cmake
    INSTALL_DESTINATION ${BEDLOAD_CMAKE_DIR})
  # Header-only: the package fits any architecture, so the version file must not check sizeof(void*).
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/bedloadConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/bedloadConfig.cmake ${PROJECT_BINARY_DIR}/bedloadConfigVersion.cmake
    DESTINATION ${BEDLOAD_CMAKE_DIR})
  install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/bedload)
endif()

# Settings shared by the project's own executables only; never installed or exported.
add_library(bedload_project_options INTERFACE)
target_link_libraries(bedload_project_options INTERFACE bedload::bedload)
if(BEDLOAD_NATIVE)
  target_compile_options(bedload_project_options INTERFACE -march=native)
endif()
# No fused multiply-adds behind the code's back: with them the compiler may round the same
# expression differently in a vectorised loop and in a scalar one, and the batched contact
# laws are tested to give the bits of the pair-by-pair ones.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(bedload_project_options INTERFACE -ffp-contract=off)
endif()

if(BEDLOAD_BUILD_TESTS)
  enable_testing()  # before examples/, which registers its programs as tests too
  add_subdirectory(tests)
endif()
if(BEDLOAD_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(BEDLOAD_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
