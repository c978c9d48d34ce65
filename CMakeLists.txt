# pericrack: a LAMMPS plugin for dynamic fracture with pre-existing cracks (PERI package).
cmake_minimum_required(VERSION 3.16)
project(pericrack LANGUAGES CXX)

# C++17: newer hosts' lmptype.h demands it; 29Sep2021 builds with it as well
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# AddressSanitizer + UndefinedBehaviorSanitizer for the plugin and the unit tests (tools/sanitize.sh
# builds with it into build-asan/). Every finding is fatal (no recovery). The plugin then needs the
# ASan runtime loaded first into the unsanitized host: LD_PRELOAD of libasan.so (the script does it).
option(PERICRACK_SANITIZE "build with -fsanitize=address,undefined (see tools/sanitize.sh)" OFF)
if(PERICRACK_SANITIZE)
  set(_pericrack_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${_pericrack_san})
  add_link_options(${_pericrack_san})
endif()

# ---- host LAMMPS -------------------------------------------------------------------------------
# The plugin is compiled against the host's full source tree. Either name it (and its build) or let
# tools/bootstrap-lammps.sh build/reuse the cached host. See README.md, "Using your own LAMMPS".
set(PERICRACK_LAMMPS_SRC "$ENV{PERICRACK_LAMMPS_SRC}" CACHE PATH "LAMMPS source tree (holds src/)")
set(PERICRACK_LAMMPS_ENV "" CACHE FILEPATH "env.sh written by tools/bootstrap-lammps.sh")
set(PERICRACK_LAMMPS_BUILD "$ENV{PERICRACK_LAMMPS_BUILD}" CACHE PATH "the host's build folder (holds its CMakeCache.txt)")
if(NOT PERICRACK_LAMMPS_ENV AND NOT PERICRACK_LAMMPS_SRC)
  message(STATUS "pericrack: bootstrapping the host LAMMPS (tools/bootstrap-lammps.sh)")
  execute_process(COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/bootstrap-lammps.sh
                  OUTPUT_VARIABLE _boot_out RESULT_VARIABLE _boot_rc OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT _boot_rc EQUAL 0)
    message(FATAL_ERROR "pericrack: tools/bootstrap-lammps.sh failed (see its messages above)")
  endif()
  string(REGEX REPLACE ".*\n" "" _boot_out "${_boot_out}")
  set(PERICRACK_LAMMPS_ENV "${_boot_out}" CACHE FILEPATH "env.sh written by tools/bootstrap-lammps.sh" FORCE)
endif()
if(PERICRACK_LAMMPS_ENV)
  file(STRINGS "${PERICRACK_LAMMPS_ENV}" _env REGEX "^export PERICRACK_HOST_SRC=")
  string(REGEX REPLACE "^export PERICRACK_HOST_SRC=\"(.*)\"$" "\\1" _src "${_env}")
  set(PERICRACK_LAMMPS_SRC "${_src}" CACHE PATH "LAMMPS source tree (holds src/)" FORCE)
  file(STRINGS "${PERICRACK_LAMMPS_ENV}" _env REGEX "^export PERICRACK_HOST_BUILD=")
  if(_env)
    string(REGEX REPLACE "^export PERICRACK_HOST_BUILD=\"(.*)\"$" "\\1" _bld "${_env}")
    set(PERICRACK_LAMMPS_BUILD "${_bld}" CACHE PATH "the host's build folder (holds its CMakeCache.txt)" FORCE)
  endif()
endif()
set(LMP_SRC "${PERICRACK_LAMMPS_SRC}/src")
foreach(_f lammpsplugin.h version.h PERI/fix_peri_neigh.h PERI/pair_peri_pmb.h)
  if(NOT EXISTS "${LMP_SRC}/${_f}")
    message(FATAL_ERROR "pericrack: ${LMP_SRC}/${_f} not found; PERICRACK_LAMMPS_SRC must be a LAMMPS "
                        "source tree with the PERI and PLUGIN packages")
  endif()
endforeach()

# ---- the host's version (its src/version.h), which selects the host branch of src-plugin/host/peri_bonds.*
file(STRINGS "${LMP_SRC}/version.h" _ver REGEX "LAMMPS_VERSION")
string(REGEX MATCH "\"([0-9]+) ([A-Za-z]+) ([0-9]+)" _m "${_ver}")
set(_months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
list(FIND _months "${CMAKE_MATCH_2}" _mon)
if(NOT _m OR _mon LESS 0)
  message(FATAL_ERROR "pericrack: cannot read the LAMMPS version from ${LMP_SRC}/version.h (${_ver})")
endif()
math(EXPR PERICRACK_LAMMPS_DATE "${CMAKE_MATCH_3} * 10000 + (${_mon} + 1) * 100 + ${CMAKE_MATCH_1}")
message(STATUS "pericrack: host LAMMPS ${CMAKE_MATCH_1} ${CMAKE_MATCH_2} ${CMAKE_MATCH_3} (${PERICRACK_LAMMPS_DATE})")
if(NOT PERICRACK_LAMMPS_DATE EQUAL 20210929 AND NOT PERICRACK_LAMMPS_DATE EQUAL 20250204
   AND NOT PERICRACK_LAMMPS_DATE EQUAL 20260704)
  message(WARNING "pericrack: tested with LAMMPS 29Sep2021, 4Feb2025 and 4Jul2026; ${PERICRACK_LAMMPS_DATE} "
                  "takes the branch of the nearest older of them (src-plugin/host/peri_bonds.h)")
endif()

# ---- the host build's ABI-relevant options (they change class layouts), from its CMakeCache.txt
set(_cc "${PERICRACK_LAMMPS_BUILD}/CMakeCache.txt")
if(NOT PERICRACK_LAMMPS_BUILD OR NOT EXISTS "${_cc}")
  message(FATAL_ERROR "pericrack: the host LAMMPS build's CMakeCache.txt was not found (PERICRACK_LAMMPS_BUILD="
                      "'${PERICRACK_LAMMPS_BUILD}'): its ABI-relevant options (LAMMPS_SIZES, LAMMPS_EXCEPTIONS, "
                      "BUILD_MPI, PKG_OPENMP, LAMMPS_MEMALIGN) cannot be read. Name the host's build folder "
                      "with -DPERICRACK_LAMMPS_BUILD=... or use tools/build.sh")
endif()
function(pericrack_host_option name out)
  file(STRINGS "${_cc}" _line REGEX "^${name}:[A-Z]+=")
  string(REGEX REPLACE "^${name}:[A-Z]+=" "" _val "${_line}")
  set(${out} "${_val}" PARENT_SCOPE)
endfunction()
pericrack_host_option(LAMMPS_SIZES _sizes)
pericrack_host_option(LAMMPS_EXCEPTIONS _exc)
pericrack_host_option(BUILD_MPI _mpi)
pericrack_host_option(PKG_OPENMP _omp)
pericrack_host_option(BUILD_OMP _bomp)
pericrack_host_option(LAMMPS_MEMALIGN _align)
if(NOT _sizes)
  message(FATAL_ERROR "pericrack: ${_cc} has no LAMMPS_SIZES: not the CMakeCache.txt of a LAMMPS build")
endif()
if(NOT _mpi)
  message(FATAL_ERROR "pericrack: the host (${_cc}) is built without MPI (BUILD_MPI); pericrack needs BUILD_MPI=on")
endif()
string(TOUPPER "LAMMPS_${_sizes}" _sizes_def)
set(PERICRACK_HOST_DEFINES ${_sizes_def} PERICRACK_LAMMPS_DATE=${PERICRACK_LAMMPS_DATE}
    OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
# LAMMPS_EXCEPTIONS changes class Error in 29Sep2021 (newer hosts always throw and ignore it)
if(_exc AND PERICRACK_LAMMPS_DATE LESS 20220324)
  list(APPEND PERICRACK_HOST_DEFINES LAMMPS_EXCEPTIONS)
endif()
if(_omp)
  list(APPEND PERICRACK_HOST_DEFINES LMP_OPENMP)
endif()
if(_bomp)
  list(APPEND PERICRACK_HOST_DEFINES LAMMPS_OMP_COMPAT=4)
endif()
if(_align)
  list(APPEND PERICRACK_HOST_DEFINES LAMMPS_MEMALIGN=${_align})
endif()
message(STATUS "pericrack: host defines ${PERICRACK_HOST_DEFINES}")

find_package(MPI REQUIRED COMPONENTS CXX)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# ---- the pure layers (no LAMMPS headers): the PMB model (pmb/), geometry, the fast pair's kernels --------------------------------------------
add_library(pericrack_core STATIC
  src-plugin/geometry/crack_rect.cpp
  src-plugin/geometry/crack_grid.cpp
  src-plugin/geometry/crack_population.cpp
  src-plugin/geometry/crack_file.cpp
  src-plugin/geometry/cylinder.cpp
  src-plugin/geometry/crack_cluster.cpp
  src-plugin/geometry/crack_path.cpp
  src-plugin/geometry/seed_line.cpp
  src-plugin/pmb/pmb.cpp
  src-plugin/fastpair/cache_kernel.cpp
  src-plugin/fastpair/lps_kernel.cpp
  src-plugin/fastpair/grid_kernel.cpp
  src-plugin/fastpair/grid_layout.cpp
  src-plugin/guard/state_scan.cpp)
target_include_directories(pericrack_core PUBLIC src-plugin)
# the fast pair's double kernels must round like the scalar stock code (no FMA contraction; the
# mixed kernel asks for its FMAs explicitly); sqrt of a squared length never sets errno, so let it
# vectorise
set_source_files_properties(src-plugin/fastpair/cache_kernel.cpp src-plugin/fastpair/grid_kernel.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-fopenmp-simd")
# the LPS kernels divide by the weighted volumes in both branches of a select: without trapping
# math the compiler may evaluate them unconditionally and vectorise (the values are the same)
set_source_files_properties(src-plugin/fastpair/lps_kernel.cpp
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-fno-trapping-math;-fopenmp-simd")
# the run guard's scan: an OR and a maximum, exact in any order, so it may vectorise
set_source_files_properties(src-plugin/guard/state_scan.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fopenmp-simd")
set_target_properties(pericrack_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(pericrack_core PRIVATE -Wall -Wextra)

# ---- the plugin ------------------------------------------------------------------------------
add_library(pericrackplugin MODULE
  src-plugin/pericrack_plugin.cpp
  src-plugin/host/peri_bonds.cpp
  src-plugin/host/style_units.cpp
  src-plugin/host/style_args.cpp
  src-plugin/host/fixes.cpp
  src-plugin/fix_peri_precut.cpp
  src-plugin/fix_peri_impactor.cpp
  src-plugin/fix_peri_timestep.cpp
  src-plugin/fix_peri_energy.cpp
  src-plugin/compute_crack_tip.cpp
  src-plugin/pair_peri_pmb_fast.cpp
  src-plugin/pair_peri_lps_fast.cpp
  src-plugin/fastpair/bond_path.cpp
  src-plugin/fastpair/lps_path.cpp
  src-plugin/fastpair/cache_path.cpp
  src-plugin/fastpair/contact_scan.cpp
  src-plugin/fastpair/grid_path.cpp)
target_include_directories(pericrackplugin PRIVATE src-plugin ${LMP_SRC} ${LMP_SRC}/PERI ${LMP_SRC}/OPENMP)
# ABI-relevant defines of the host build (tools/bootstrap-lammps.sh): they change class layouts.
target_compile_definitions(pericrackplugin PRIVATE ${PERICRACK_HOST_DEFINES})
target_link_libraries(pericrackplugin PRIVATE pericrack_core MPI::MPI_CXX OpenMP::OpenMP_CXX)
set_target_properties(pericrackplugin PROPERTIES PREFIX "" SUFFIX ".so")
target_compile_options(pericrackplugin PRIVATE -Wall)
# pericrackplugin.so.source: the sha256 of the sources of this link (cmake/source_id.cmake), which
# the Python driver records with each result as the plugin's identity across rebuilds
add_custom_command(TARGET pericrackplugin POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=$<TARGET_FILE:pericrackplugin>.source
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/source_id.cmake
  VERBATIM)
# the scalar tallies of the fast pair round like the stock code too
set_source_files_properties(src-plugin/pair_peri_pmb_fast.cpp src-plugin/pair_peri_lps_fast.cpp
  src-plugin/fastpair/lps_path.cpp src-plugin/fastpair/bond_path.cpp
  src-plugin/fastpair/cache_path.cpp src-plugin/fastpair/contact_scan.cpp src-plugin/fastpair/grid_path.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")

# ---- benchmark of the lattice-grid kernels alone (bench/, not a test)
add_executable(bench_grid_kernel bench/bench_grid_kernel.cpp)
target_link_libraries(bench_grid_kernel PRIVATE pericrack_core)

# ---- unit tests of the pure code --------------------------------------------------------------
enable_testing()
find_package(GTest REQUIRED)
add_executable(unit_tests
  tests/unit/test_crack_rect.cpp
  tests/unit/test_crack_grid.cpp
  tests/unit/test_crack_population.cpp
  tests/unit/test_crack_file.cpp
  tests/unit/test_cylinder.cpp
  tests/unit/test_crack_cluster.cpp
  tests/unit/test_crack_path.cpp
  tests/unit/test_seed_line.cpp
  tests/unit/test_pmb_model.cpp
  tests/unit/test_lps_model.cpp
  tests/unit/test_lps_kernel.cpp
  tests/unit/test_fastpair.cpp
  tests/unit/test_state_scan.cpp)
target_link_libraries(unit_tests PRIVATE pericrack_core GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(unit_tests)

# ---- install: cmake --install build --prefix P ------------------------------------------------
# P/lib/pericrack/pericrackplugin.so and its .source (the identity the Python package records).
# The 4Feb2025 and 4Jul2026 hosts load every *plugin.so of the folders in LAMMPS_PLUGIN_PATH at
# start-up (LAMMPS_PLUGIN_PATH=P/lib/pericrack); 29Sep2021 needs `plugin load` of the file.
# P/share/pericrack: the decks the package runs (its PERICRACK_ROOT) and env.sh, which sets
# LAMMPS_PLUGIN_PATH, PERICRACK_PLUGIN and PERICRACK_ROOT for that prefix.
# linked as installed: the file is copied, not rewritten (its run path comes from MPI's link flags)
set_target_properties(pericrackplugin PROPERTIES BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS pericrackplugin LIBRARY DESTINATION lib/pericrack)
install(FILES $<TARGET_FILE:pericrackplugin>.source DESTINATION lib/pericrack)
install(DIRECTORY examples/kalthoff-winkler DESTINATION share/pericrack/examples)
install(DIRECTORY potentials DESTINATION share/pericrack)
install(CODE [[
  file(WRITE "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/share/pericrack/env.sh"
"# source me: pericrack installed under ${CMAKE_INSTALL_PREFIX}
export LAMMPS_PLUGIN_PATH=\"${CMAKE_INSTALL_PREFIX}/lib/pericrack\${LAMMPS_PLUGIN_PATH:+:\$LAMMPS_PLUGIN_PATH}\"
export PERICRACK_PLUGIN=\"${CMAKE_INSTALL_PREFIX}/lib/pericrack/pericrackplugin.so\"
export PERICRACK_ROOT=\"${CMAKE_INSTALL_PREFIX}/share/pericrack\"
")
  message(STATUS "Installing: ${CMAKE_INSTALL_PREFIX}/share/pericrack/env.sh")
]])
