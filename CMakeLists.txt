cmake_minimum_required(VERSION 3.22)
project(rigidsweep VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RIGIDSWEEP_WITH_GMSH "Build the optional outline-meshing module (Gmsh SDK, GPL)" ON)
option(RIGIDSWEEP_BUILD_TESTS "Build the tests" ON)
option(RIGIDSWEEP_BUILD_BENCH "Build the benchmarks" ON)
option(RIGIDSWEEP_WITH_CGAL "Build the CGAL comparison benchmark (GPL, bench/ only)" ON)
option(RIGIDSWEEP_FUZZ "Build the libFuzzer targets (clang; docs/FUZZING.md)" OFF)
# On unless pybind11 or the interpreter's headers are missing (python/CMakeLists.txt then says so).
option(RIGIDSWEEP_WITH_PYTHON "Build the Python module for RIGIDSWEEP_PYTHON (pybind11; docs/PYTHON.md)" ON)
# Debian's python3-numpy / python3-gmsh / python3-meshio live under /usr/bin/python3, not a pyenv one.
set(RIGIDSWEEP_PYTHON /usr/bin/python3 CACHE FILEPATH "Python for the module and the Python tests")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)  # install destinations (bin, lib, include): cmake/install.cmake, apps/

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 CONFIG QUIET)
find_package(Cholmod REQUIRED)
find_package(Threads REQUIRED)

# Warnings for the project's own code. Third-party headers (Eigen, fmt, CLI11, httplib, pybind11,
# GoogleTest, CHOLMOD) come from imported targets or /usr/include, i.e. as system headers, so these
# flags do not reach them. CI (scripts/test with CI set) turns RIGIDSWEEP_WERROR on.
option(RIGIDSWEEP_WERROR "Treat compiler warnings in the project's own code as errors" OFF)
set(RIGIDSWEEP_WARNINGS -Wall -Wextra -Wshadow -Wpedantic)
if(RIGIDSWEEP_WERROR)
  list(APPEND RIGIDSWEEP_WARNINGS -Werror)
endif()
add_compile_options("$<$<COMPILE_LANGUAGE:CXX>:${RIGIDSWEEP_WARNINGS}>")

# Small private helpers every floor shares (src/util/, header only, not installed).
add_library(rigidsweep_util INTERFACE)
target_include_directories(rigidsweep_util INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>)

# ---- core library (MIT): one static library per floor, so the layering (docs/ARCHITECTURE.md)
# is enforced by the link graph: mesh <- io, quality <- deform <- sweep.
function(rigidsweep_floor name)
  cmake_parse_arguments(F "" "" "DEPS" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/*.cpp)
  if(NOT srcs)
    set(srcs ${CMAKE_CURRENT_SOURCE_DIR}/cmake/empty.cpp)
  endif()
  add_library(rigidsweep_${name} STATIC ${srcs})
  target_include_directories(rigidsweep_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(rigidsweep_${name} PUBLIC Eigen3::Eigen ${F_DEPS}
    PRIVATE fmt::fmt $<BUILD_INTERFACE:rigidsweep_util>)
  set_target_properties(rigidsweep_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
rigidsweep_floor(mesh)
rigidsweep_floor(io DEPS rigidsweep_mesh)
# zlib (Debian: zlib1g-dev) inflates and deflates compressed VTU data arrays (src/io/vtu_data.cpp).
find_package(ZLIB REQUIRED)
target_link_libraries(rigidsweep_io PRIVATE ZLIB::ZLIB)
include(${CMAKE_CURRENT_SOURCE_DIR}/src/io/exodus.cmake)  # optional .exo output, io only
rigidsweep_floor(quality DEPS rigidsweep_mesh)
rigidsweep_floor(deform DEPS rigidsweep_quality rigidsweep_mesh)
target_link_libraries(rigidsweep_deform PRIVATE Cholmod::Cholmod Threads::Threads ${CMAKE_DL_LIBS})
# The local steps split their element loops over threads (src/deform/parallel.hpp); without
# OpenMP the pragmas are ignored and the loops run serially, with the same results.
find_package(OpenMP COMPONENTS CXX)
if(OpenMP_CXX_FOUND)
  target_link_libraries(rigidsweep_deform PUBLIC OpenMP::OpenMP_CXX)
endif()
# Complex products without the C99 NaN/Inf recovery calls (__muldc3): the inputs are finite.
# GCC only (clang 14 has no such flag; there the products stay exact, just slower).
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-fcx-limited-range RIGIDSWEEP_HAVE_CX_LIMITED_RANGE)
if(RIGIDSWEEP_HAVE_CX_LIMITED_RANGE)
  target_compile_options(rigidsweep_deform PRIVATE -fcx-limited-range)
endif()
rigidsweep_floor(sweep DEPS rigidsweep_deform rigidsweep_quality rigidsweep_mesh)
add_library(rigidsweep INTERFACE)
add_library(rigidsweep::rigidsweep ALIAS rigidsweep)
target_link_libraries(rigidsweep INTERFACE rigidsweep_sweep rigidsweep_deform rigidsweep_io
  rigidsweep_quality rigidsweep_mesh)

# ---- config (JSON <-> option structs); nlohmann-json lives here only ---------------------------
file(GLOB_RECURSE RIGIDSWEEP_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/config/*.cpp)
add_library(rigidsweep_config ${RIGIDSWEEP_CONFIG_SOURCES})
target_link_libraries(rigidsweep_config PUBLIC rigidsweep
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> fmt::fmt $<BUILD_INTERFACE:rigidsweep_util>)
set_target_properties(rigidsweep_config PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---- optional outline meshing through the Gmsh SDK (GPL) ---------------------------------------
if(RIGIDSWEEP_WITH_GMSH)
  find_path(GMSH_INCLUDE_DIR gmsh.h)
  find_library(GMSH_LIBRARY gmsh)
  if(GMSH_INCLUDE_DIR AND GMSH_LIBRARY)
    file(GLOB RIGIDSWEEP_GMSH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/gmsh/*.cpp)
    if(RIGIDSWEEP_GMSH_SOURCES)
      add_library(rigidsweep_gmsh ${RIGIDSWEEP_GMSH_SOURCES})
      target_include_directories(rigidsweep_gmsh PRIVATE ${GMSH_INCLUDE_DIR})
      target_link_libraries(rigidsweep_gmsh PUBLIC rigidsweep PRIVATE ${GMSH_LIBRARY} fmt::fmt
        $<BUILD_INTERFACE:rigidsweep_util>)
      target_compile_definitions(rigidsweep_gmsh PUBLIC RIGIDSWEEP_HAVE_GMSH=1)
      set_target_properties(rigidsweep_gmsh PROPERTIES POSITION_INDEPENDENT_CODE ON)
    endif()
  else()
    message(STATUS "Gmsh SDK not found: outline meshing (source.loops) disabled")
    set(RIGIDSWEEP_WITH_GMSH OFF)
  endif()
endif()

# ---- MPI (docs/MPI.md): rigidsweep-mpi, the CAD sweep across ranks; on when MPI for C++ is found
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND)
  option(RIGIDSWEEP_WITH_MPI "Build rigidsweep-mpi (OpenMPI; needs the Gmsh module)" ON)
else()
  option(RIGIDSWEEP_WITH_MPI "Build rigidsweep-mpi (OpenMPI; needs the Gmsh module)" OFF)
  if(RIGIDSWEEP_WITH_MPI)
    message(STATUS "MPI for C++ not found (libopenmpi-dev): rigidsweep-mpi is not built")
    set(RIGIDSWEEP_WITH_MPI OFF)
  endif()
endif()

# ---- command-line tool ------------------------------------------------------------------------
add_subdirectory(apps)
# ---- Python module (before tests/, whose python/ folder checks for its target) ---------------
if(RIGIDSWEEP_WITH_PYTHON)
  add_subdirectory(python)
endif()
# ---- `cmake --install`, find_package(rigidsweep), rigidsweep.pc (before tests/install uses them) --
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/install.cmake)

if(RIGIDSWEEP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RIGIDSWEEP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
# libFuzzer targets with RIGIDSWEEP_FUZZ; with the tests alone, their replay of the committed
# corpus and fuzz/regressions/ (docs/FUZZING.md).
if(RIGIDSWEEP_FUZZ OR RIGIDSWEEP_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()

# ---- the .deb (`cpack -G DEB`, docs/ARCHITECTURE.md) -------------------------------------------
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/packaging.cmake)
