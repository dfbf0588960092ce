find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

# kernel and formulation units: header-only physics, no LAMMPS needed
add_executable(test_kernel test_kernel.cpp)
target_include_directories(test_kernel PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_kernel PRIVATE GTest::gtest_main)
add_test(NAME kernel COMMAND test_kernel)

# gravitational softening and Ewald split: header-only, no LAMMPS needed
add_executable(test_softening test_softening.cpp)
target_include_directories(test_softening PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_softening PRIVATE GTest::gtest_main)
add_test(NAME softening COMMAND test_softening)

# unit-style conversions: header-only, no LAMMPS needed
add_executable(test_units test_units.cpp)
target_include_directories(test_units PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_units PRIVATE GTest::gtest_main)
add_test(NAME units COMMAND test_units)

# artificial conduction: header-only, no LAMMPS needed
add_executable(test_conduction test_conduction.cpp)
target_include_directories(test_conduction PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_conduction PRIVATE GTest::gtest_main)
add_test(NAME conduction COMMAND test_conduction)

# the perfect-lattice check: LAMMPS-free
add_executable(test_lattice test_lattice.cpp ${PROJECT_SOURCE_DIR}/src/SPH-DI/sphdi_lattice.cpp)
target_include_directories(test_lattice PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_lattice PRIVATE GTest::gtest_main)
add_test(NAME lattice COMMAND test_lattice)

# the smoothing-length solve and the SPH sums of one particle: LAMMPS-free
add_executable(test_density test_density.cpp ${PROJECT_SOURCE_DIR}/src/SPH-DI/sphdi_density.cpp)
target_include_directories(test_density PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_density PRIVATE GTest::gtest_main)
add_test(NAME density COMMAND test_density)

add_executable(test_neighbors test_neighbors.cpp ${PROJECT_SOURCE_DIR}/src/SPH-DI/sphdi_neighbors.cpp)
target_include_directories(test_neighbors PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_neighbors PRIVATE GTest::gtest_main)
sphdi_openmp(test_neighbors)
add_test(NAME neighbors COMMAND test_neighbors)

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
add_executable(test_cosmology test_cosmology.cpp ${PROJECT_SOURCE_DIR}/src/SPH-DI/sphdi_cosmology.cpp)
target_include_directories(test_cosmology PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_cosmology PRIVATE GTest::gtest_main)
add_test(NAME cosmology COMMAND test_cosmology)

# individual time steps: the bins, the integer timeline, the limiter (header-only)
add_executable(test_timebins test_timebins.cpp)
target_include_directories(test_timebins PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_timebins PRIVATE GTest::gtest_main)
add_test(NAME timebins COMMAND test_timebins)

# the artificial viscosity and its time-dependent switches: header-only, no LAMMPS
add_executable(test_viscosity test_viscosity.cpp)
target_include_directories(test_viscosity PRIVATE ${PROJECT_SOURCE_DIR}/src/SPH-DI)
target_link_libraries(test_viscosity PRIVATE GTest::gtest_main)
add_test(NAME viscosity COMMAND test_viscosity)
