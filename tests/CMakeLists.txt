find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::FUZZYLITE)
  pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
endif()
find_package(orocos_kdl REQUIRED)
include(GoogleTest)
# Every tests/<room>/test_*.cpp (one folder per room of the library: model, fuzzy, control,
# loop, sim, hw, live, io, report, study, identify, tune, and cli for the tool) goes into one
# binary; CTest sees each TEST as its own case. tests/support/ holds their shared helpers.
file(GLOB PAMCTL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
add_executable(pamctl_tests ${PAMCTL_TEST_SOURCES})
target_link_libraries(pamctl_tests PRIVATE pamctl pamctl_identify pamctl_tune pamctl_commands GTest::gtest GTest::gtest_main Boost::boost yaml-cpp nlohmann_json::nlohmann_json
  PkgConfig::FUZZYLITE PkgConfig::MATIO PkgConfig::HTTPLIB ${orocos_kdl_LIBRARIES})
target_include_directories(pamctl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${orocos_kdl_INCLUDE_DIRS})
target_compile_options(pamctl_tests PRIVATE ${PAMCTL_WARNINGS})
pamctl_driver_code(pamctl_tests)
target_compile_definitions(pamctl_tests PRIVATE
  PAMCTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PAMCTL_CLI="$<TARGET_FILE:pamctl_cli>")
add_dependencies(pamctl_tests pamctl_cli)
if(TARGET pamctl_mpi)  # the MPI campaign test (test_campaign.cpp) runs it under mpirun
  target_compile_definitions(pamctl_tests PRIVATE PAMCTL_MPI_CLI="$<TARGET_FILE:pamctl_mpi>"
    PAMCTL_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(pamctl_tests pamctl_mpi)
endif()
if(PAMCTL_BUILD_BENCHMARKS)  # the README's quick tour runs the benchmark binary (test_readme.cpp)
  target_compile_definitions(pamctl_tests PRIVATE PAMCTL_BENCH="$<TARGET_FILE:pamctl_bench>")
  add_dependencies(pamctl_tests pamctl_bench)
endif()
gtest_discover_tests(pamctl_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Octave's own reader on log.mat (tests/octave/): only where Debian's octave is installed
# (scripts/install-deps.sh installs it).
find_program(PAMCTL_OCTAVE octave)
if(PAMCTL_OCTAVE)
  add_test(NAME octave.log_mat COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/octave/run.sh $<TARGET_FILE:pamctl_cli>
                                       ${CMAKE_CURRENT_BINARY_DIR}/octave-log-mat)
  set_tests_properties(octave.log_mat PROPERTIES TIMEOUT 300)
  # The FIS files in the fuzzy-logic-toolkit (readfis + evalfis): only where its package loads.
  execute_process(COMMAND ${PAMCTL_OCTAVE} --no-gui --no-window-system --quiet --eval "pkg load fuzzy-logic-toolkit"
                  RESULT_VARIABLE PAMCTL_OCTAVE_FUZZY OUTPUT_QUIET ERROR_QUIET TIMEOUT 60)
  if(PAMCTL_OCTAVE_FUZZY EQUAL 0)
    add_executable(pamctl_fis_points octave/fis_points.cpp)
    target_link_libraries(pamctl_fis_points PRIVATE pamctl PkgConfig::FUZZYLITE)
    target_compile_options(pamctl_fis_points PRIVATE ${PAMCTL_WARNINGS})
    pamctl_driver_code(pamctl_fis_points)
    add_dependencies(pamctl_tests pamctl_fis_points)  # built with the tests
    add_test(NAME octave.fis COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/octave/fis.sh $<TARGET_FILE:pamctl_fis_points>
                                     ${CMAKE_CURRENT_BINARY_DIR}/octave-fis)
    # COST: CTest starts the costliest tests first under -j. Without it (a fresh clone has no
    # CTestCostData.txt) this one, registered last, started last and ran ~100 s alone under ASan
    # (Octave's evalfis on the 2401-rule systems) while the other core idled.
    set_tests_properties(octave.fis PROPERTIES TIMEOUT 300 COST 100)
  else()
    message(STATUS "octave's fuzzy-logic-toolkit not found (Debian: octave-fuzzy-logic-toolkit): "
                   "the Octave check of the FIS files (tests/octave/check_fis.m) is not registered")
  endif()
else()
  message(STATUS "octave not found: the Octave checks of log.mat and the FIS files (tests/octave/) are not registered")
endif()

# Plug-in laws (include/pamctl/control/plugin.hpp, docs/own-law-cpp.md), built as the tests'
# artefacts: the example's terminal SMC (examples/cpp-plugin/, from its source), a plug-in whose
# laws fail on purpose, one with a mismatched ABI descriptor, one that clashes with a built-in
# name and a shared library that is no plug-in. Like a user's, they link pamctl::plugin only: the
# test binary and pamctl export the library's symbols (ENABLE_EXPORTS).
set_target_properties(pamctl_tests PROPERTIES ENABLE_EXPORTS ON)
set(PAMCTL_TEST_PLUGINS tsmc ${PROJECT_SOURCE_DIR}/examples/cpp-plugin/tsmc.cpp
  failing_laws ${CMAKE_CURRENT_SOURCE_DIR}/plugins/failing_laws.cpp
  wrong_abi ${CMAKE_CURRENT_SOURCE_DIR}/plugins/wrong_abi.cpp
  clash ${CMAKE_CURRENT_SOURCE_DIR}/plugins/clash.cpp
  not_a_plugin ${CMAKE_CURRENT_SOURCE_DIR}/plugins/not_a_plugin.cpp)
set(PAMCTL_TEST_PLUGIN_DEFS)
while(PAMCTL_TEST_PLUGINS)
  list(POP_FRONT PAMCTL_TEST_PLUGINS name src)
  add_library(pamctl_plugin_${name} MODULE ${src})
  target_link_libraries(pamctl_plugin_${name} PRIVATE pamctl_plugin)
  target_compile_options(pamctl_plugin_${name} PRIVATE ${PAMCTL_WARNINGS})
  set_target_properties(pamctl_plugin_${name} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugins)
  add_dependencies(pamctl_tests pamctl_plugin_${name})
  string(TOUPPER ${name} upper)
  list(APPEND PAMCTL_TEST_PLUGIN_DEFS "PAMCTL_PLUGIN_${upper}=\"$<TARGET_FILE:pamctl_plugin_${name}>\"")
endwhile()
# Only the files that load them get the paths (a definition on the whole target recompiles every test).
set_source_files_properties(control/test_plugin.cpp cli/test_cli_plugin.cpp PROPERTIES COMPILE_DEFINITIONS
  "${PAMCTL_TEST_PLUGIN_DEFS}")
# The plug-in route's per-sample cost against the same law compiled in (not a test: a timing).
add_executable(pamctl_plugin_bench EXCLUDE_FROM_ALL plugins/route_bench.cpp)
target_link_libraries(pamctl_plugin_bench PRIVATE pamctl)
target_compile_options(pamctl_plugin_bench PRIVATE ${PAMCTL_WARNINGS})
set_target_properties(pamctl_plugin_bench PROPERTIES ENABLE_EXPORTS ON)
target_compile_definitions(pamctl_plugin_bench PRIVATE ${PAMCTL_TEST_PLUGIN_DEFS})
add_dependencies(pamctl_plugin_bench pamctl_plugin_tsmc)
