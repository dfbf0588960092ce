# sphdi_find_lammps(): defines the interface target sphdi::lammps (headers, MPI,
# LAMMPS_SMALLBIG) and SPHDI_LAMMPS_VERSION_STRING ("22 Jul 2025"), the string that
# LAMMPS compares with the plugin's version when it loads the plugin.
# sphdi_openmp(target): compiles `target` with OpenMP and links it against the OpenMP
# runtime LAMMPS itself uses, so that a run holds one runtime (one thread pool).

# "2025.7.22[.x.y]" -> "22 Jul 2025"
function(sphdi_version_string numeric out)
  string(REGEX MATCH "^([0-9][0-9][0-9][0-9])\\.([0-9]+)\\.([0-9]+)" _ok "${numeric}")
  if(NOT _ok)
    message(FATAL_ERROR "SPH-DI: cannot read a LAMMPS version from '${numeric}' (expected YYYY.M.D)")
  endif()
  set(_months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
  math(EXPR _m "${CMAKE_MATCH_2} - 1")
  list(GET _months ${_m} _mon)
  math(EXPR _day "${CMAKE_MATCH_3}")
  set(${out} "${_day} ${_mon} ${CMAKE_MATCH_1}" PARENT_SCOPE)
endfunction()

function(_sphdi_from_wheel found)
  set(${found} FALSE PARENT_SCOPE)
  if(NOT Python3_EXECUTABLE)
    find_program(Python3_EXECUTABLE NAMES python3 python)
  endif()
  if(NOT Python3_EXECUTABLE)
    return()
  endif()
  # Locate the wheel without importing it (import would try to load liblammps/libmpi).
  execute_process(
    COMMAND ${Python3_EXECUTABLE} -c
"import importlib.util, importlib.metadata as md, os, sys
spec = importlib.util.find_spec('lammps')
if spec is None or not spec.submodule_search_locations: sys.exit(1)
pkg = list(spec.submodule_search_locations)[0]
mpi = ''
try:
    mpi = [str(f.locate().parent) for f in md.files('mpich') if f.name == 'mpi.h'][0]
except Exception:
    pass
print(pkg); print(md.version('lammps')); print(mpi)"
    RESULT_VARIABLE _rc OUTPUT_VARIABLE _out ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _rc EQUAL 0)
    return()
  endif()
  string(REPLACE "\n" ";" _out "${_out}")
  list(LENGTH _out _n)
  if(_n LESS 2)
    return()
  endif()
  list(GET _out 0 _pkg)
  list(GET _out 1 _ver)
  set(_mpiinc "")
  if(_n GREATER 2)
    list(GET _out 2 _mpiinc)
  endif()
  set(_inc "${_pkg}/include/lammps")
  set(_lib "${_pkg}/liblammps.so.0")
  if(NOT EXISTS "${_inc}/pair.h" OR NOT EXISTS "${_lib}")
    message(FATAL_ERROR "SPH-DI: the Python package 'lammps' at ${_pkg} has no headers "
      "(${_inc}/pair.h) or no library (${_lib}); install lammps==2025.7.22.4.0 from PyPI")
  endif()
  if(NOT _mpiinc OR NOT EXISTS "${_mpiinc}/mpi.h")
    message(FATAL_ERROR "SPH-DI: found the LAMMPS wheel at ${_pkg} but no mpi.h from the "
      "'mpich' wheel it is linked against (pip install mpich)")
  endif()
  add_library(sphdi::lammps INTERFACE IMPORTED GLOBAL)
  # The plugin takes its LAMMPS symbols from the host process (lmp or the Python
  # module), so it is not linked against liblammps.
  target_include_directories(sphdi::lammps INTERFACE "${_inc}" "${_mpiinc}")
  target_compile_definitions(sphdi::lammps INTERFACE LAMMPS_SMALLBIG)
  set(SPHDI_LAMMPS_LIBRARY "${_lib}" CACHE INTERNAL "liblammps used by the C++ tests")
  # the wheel's liblammps carries its own copy of libgomp (auditwheel renames it to
  # libgomp-<hash>.so, in lammps.libs beside the package): the plugin links that one
  file(GLOB _gomp "${_pkg}/../lammps.libs/libgomp-*.so*")
  set(SPHDI_OPENMP_RUNTIME "" CACHE INTERNAL "the OpenMP runtime of LAMMPS")
  if(_gomp)
    list(GET _gomp 0 _gomp)
    get_filename_component(_gomp "${_gomp}" REALPATH)
    set(SPHDI_OPENMP_RUNTIME "${_gomp}" CACHE INTERNAL "the OpenMP runtime of LAMMPS")
  endif()
  set(SPHDI_LAMMPS_VERSION_NUMERIC "${_ver}" PARENT_SCOPE)
  message(STATUS "SPH-DI: LAMMPS ${_ver} from the Python wheel at ${_pkg}")
  set(${found} TRUE PARENT_SCOPE)
endfunction()

macro(sphdi_find_lammps)
  set(_found FALSE)
  if(NOT SPHDI_LAMMPS_SOURCE STREQUAL "install")
    _sphdi_from_wheel(_found)
  endif()
  if(NOT _found AND NOT SPHDI_LAMMPS_SOURCE STREQUAL "wheel")
    find_package(LAMMPS CONFIG QUIET)
    if(LAMMPS_FOUND AND TARGET LAMMPS::lammps)
      find_package(MPI QUIET COMPONENTS CXX)
      add_library(sphdi::lammps INTERFACE IMPORTED GLOBAL)
      target_link_libraries(sphdi::lammps INTERFACE LAMMPS::lammps)
      if(MPI_CXX_FOUND)
        target_link_libraries(sphdi::lammps INTERFACE MPI::MPI_CXX)
      endif()
      get_target_property(_loc LAMMPS::lammps LOCATION)
      set(SPHDI_LAMMPS_LIBRARY "${_loc}" CACHE INTERNAL "liblammps used by the C++ tests")
      set(SPHDI_LAMMPS_VERSION_NUMERIC "${LAMMPS_VERSION}")
      message(STATUS "SPH-DI: LAMMPS ${LAMMPS_VERSION} from ${LAMMPS_DIR}")
      set(_found TRUE)
    endif()
  endif()
  if(NOT _found)
    message(FATAL_ERROR
      "SPH-DI: no LAMMPS found. Looked for (1) the PyPI wheel 'lammps' importable by "
      "Python3_EXECUTABLE='${Python3_EXECUTABLE}' (pip install lammps==2025.7.22.4.0 mpich), "
      "(2) a LAMMPS install through find_package(LAMMPS) (LAMMPSConfig.cmake; set LAMMPS_DIR). "
      "SPHDI_LAMMPS_SOURCE=${SPHDI_LAMMPS_SOURCE}.")
  endif()
  sphdi_version_string("${SPHDI_LAMMPS_VERSION_NUMERIC}" SPHDI_LAMMPS_VERSION_STRING)
  message(STATUS "SPH-DI: plugin version string '${SPHDI_LAMMPS_VERSION_STRING}'")
endmacro()

# With the wheel: -fopenmp for the code generation only, and the wheel's bundled
# libgomp as the runtime (linking with -fopenmp would add the system libgomp, a
# second OpenMP runtime in the same process beside the one liblammps loads). The
# dynamic loader finds that library already loaded under its soname; the RUNPATH
# covers a process that loads the plugin before liblammps. With an installed LAMMPS
# (no bundled runtime): CMake's OpenMP, the system runtime LAMMPS was built with.
function(sphdi_openmp target)
  if(NOT SPHDI_OPENMP)
    message(STATUS "SPH-DI: ${target} without OpenMP (SPHDI_OPENMP=OFF)")
    return()
  endif()
  if(SPHDI_OPENMP_RUNTIME)
    target_compile_options(${target} PRIVATE -fopenmp)
    target_link_libraries(${target} PRIVATE "${SPHDI_OPENMP_RUNTIME}")
    get_filename_component(_dir "${SPHDI_OPENMP_RUNTIME}" DIRECTORY)
    set_target_properties(${target} PROPERTIES BUILD_RPATH "${_dir}" INSTALL_RPATH "${_dir}")
    message(STATUS "SPH-DI: ${target} with OpenMP, runtime ${SPHDI_OPENMP_RUNTIME} (LAMMPS' own)")
  else()
    find_package(OpenMP COMPONENTS CXX)
    if(OpenMP_CXX_FOUND)
      target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
      message(STATUS "SPH-DI: ${target} with OpenMP (${OpenMP_CXX_LIB_NAMES})")
    else()
      message(STATUS "SPH-DI: ${target} without OpenMP (no OpenMP found)")
    endif()
  endif()
endfunction()
