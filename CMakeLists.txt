# SPH-DI: density-independent SPH for LAMMPS, built as a loadable plugin.
#
# LAMMPS is found in one of two ways:
#   1. the PyPI wheel `lammps` of the Python interpreter given by Python3_EXECUTABLE
#      (or the first python3 on PATH); its own LAMMPSConfig.cmake computes a wrong
#      prefix inside the wheel, so the imported target is declared here;
#   2. a normal LAMMPS install, through find_package(LAMMPS) (set LAMMPS_DIR or
#      CMAKE_PREFIX_PATH), used when SPHDI_LAMMPS_SOURCE=install or no wheel is found.
cmake_minimum_required(VERSION 3.16)
project(SPH-DI VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

set(SPHDI_LAMMPS_SOURCE "auto" CACHE STRING "Where LAMMPS comes from: auto, wheel or install")
set_property(CACHE SPHDI_LAMMPS_SOURCE PROPERTY STRINGS auto wheel install)
option(SPHDI_OPENMP "Thread the pair and fix loops with OpenMP (threads: package omp N)" ON)
option(SPHDI_ENABLE_TESTING "Build the C++ unit tests (needs GoogleTest)" ON)

include(SPHDILammps)
sphdi_find_lammps()

# the `omp simd` loops (the sums over a particle's neighbors) vectorise with or
# without OpenMP threads. They are written without branches (both sides of a
# choice computed, one selected), which needs square roots that set no errno and
# arithmetic that may be computed where its result is discarded (no traps); neither
# flag changes a computed value (no reassociation, no fused multiply-add)
include(CheckCXXCompilerFlag)
foreach(_flag -fopenmp-simd -fno-math-errno -fno-trapping-math)
  string(MAKE_C_IDENTIFIER "SPHDI_HAVE${_flag}" _var)
  check_cxx_compiler_flag(${_flag} ${_var})
  if(${_var})
    add_compile_options(${_flag})
  endif()
endforeach()

add_library(sphdiplugin MODULE
  src/SPH-DI/sphdi_plugin.cpp
  src/SPH-DI/pair_disph.cpp
  src/SPH-DI/pair_grav_cut.cpp
  src/SPH-DI/pair_grav_long.cpp
  src/SPH-DI/fix_disph_h.cpp
  src/SPH-DI/fix_disph_dt.cpp
  src/SPH-DI/fix_disph_kdk.cpp
  src/SPH-DI/fix_disph_cosmo.cpp
  src/SPH-DI/sphdi_cosmology.cpp
  src/SPH-DI/compute_disph_atom.cpp
  src/SPH-DI/sphdi_density.cpp
  src/SPH-DI/sphdi_neighbors.cpp
  src/SPH-DI/sphdi_lattice.cpp
)
target_include_directories(sphdiplugin PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(sphdiplugin PRIVATE sphdi::lammps)
target_compile_definitions(sphdiplugin PRIVATE SPHDI_LAMMPS_VERSION="${SPHDI_LAMMPS_VERSION_STRING}")
target_compile_options(sphdiplugin PRIVATE -Wall -Wextra)
sphdi_openmp(sphdiplugin)
# LAMMPS looks for files whose names end in "plugin.so" in LAMMPS_PLUGIN_PATH.
set_target_properties(sphdiplugin PROPERTIES PREFIX "" SUFFIX ".so")
if(APPLE)
  target_link_options(sphdiplugin PRIVATE -Wl,-undefined,dynamic_lookup)
endif()

if(SKBUILD)
  # pip install: the plugin and the equation-of-state files live inside the Python
  # package `sphdi` (sphdi._plugin puts its potentials/ on LAMMPS_POTENTIALS).
  install(TARGETS sphdiplugin LIBRARY DESTINATION sphdi)
  install(DIRECTORY potentials/ DESTINATION sphdi/potentials)
else()
  include(GNUInstallDirs)
  install(TARGETS sphdiplugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/lammps/plugins)
  install(DIRECTORY potentials/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sphdi/potentials)
endif()

if(SPHDI_ENABLE_TESTING AND NOT SKBUILD)
  enable_testing()
  add_subdirectory(unittest/cpp)
endif()
