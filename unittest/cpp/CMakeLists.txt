find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

# test_NAME (test_NAME.cpp and the given sources of src/SPH-DI) of a LAMMPS-free unit
function(sphdi_unit_test name)
  list(TRANSFORM ARGN PREPEND ${PROJECT_SOURCE_DIR}/src/SPH-DI/)
  add_executable(test_${name} test_${name}.cpp ${ARGN})
  target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
  target_link_libraries(test_${name} PRIVATE GTest::gtest_main)
  add_test(NAME ${name} COMMAND test_${name})
endfunction()

# kernel and formulation units: header-only physics, no LAMMPS needed
sphdi_unit_test(kernel)

# gravitational softening and Ewald split: header-only, no LAMMPS needed
sphdi_unit_test(softening)

# unit-style conversions: header-only, no LAMMPS needed
sphdi_unit_test(units)

# artificial conduction: header-only, no LAMMPS needed
sphdi_unit_test(conduction)

# the perfect-lattice check: LAMMPS-free
sphdi_unit_test(lattice sphdi_lattice.cpp)

# the smoothing-length solve and the SPH sums of one particle: LAMMPS-free
sphdi_unit_test(density sphdi_density.cpp)

# the neighbor list kept over steps, built by one or several threads: LAMMPS-free
sphdi_unit_test(neighbors sphdi_neighbors.cpp)
sphdi_openmp(test_neighbors)
# with its asserts (a row read only in the epoch it was searched in), whatever the build type
target_compile_options(test_neighbors PRIVATE -UNDEBUG)

# the plugin inside a real LAMMPS instance, through the C library API
add_executable(test_plugin test_plugin.cpp)
target_include_directories(test_plugin PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_plugin PRIVATE sphdi::lammps ${SPHDI_LAMMPS_LIBRARY} GTest::gtest_main Threads::Threads)
target_compile_definitions(test_plugin PRIVATE SPHDI_PLUGIN_FILE="$<TARGET_FILE:sphdiplugin>")
get_filename_component(_lmpdir ${SPHDI_LAMMPS_LIBRARY} DIRECTORY)
# liblammps needs libmpi.so.12 from the mpich wheel (venv lib/): an old-style RPATH
# is searched for indirect dependencies too, a RUNPATH is not
set_target_properties(test_plugin PROPERTIES BUILD_RPATH "${_lmpdir};${_lmpdir}/../../..")
target_link_options(test_plugin PRIVATE -Wl,--disable-new-dtags)
add_dependencies(test_plugin sphdiplugin)
add_test(NAME plugin COMMAND test_plugin)

# the expanding background (Friedmann equation, drift and kick integrals): no LAMMPS
sphdi_unit_test(cosmology sphdi_cosmology.cpp)

# individual time steps: the bins, the integer timeline, the limiter (header-only)
sphdi_unit_test(timebins)

# the artificial viscosity and its time-dependent switches: header-only, no LAMMPS
sphdi_unit_test(viscosity)
