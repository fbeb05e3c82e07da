cmake_minimum_required(VERSION 3.20)
project(pamctl VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Robust adaptive control of pneumatic-artificial-muscle manipulators")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PAMCTL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PAMCTL_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(PAMCTL_WERROR "Treat warnings as errors" OFF)
option(PAMCTL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PAMCTL_BUILD_FUZZERS "Build the libFuzzer targets (clang only, see fuzz/README.md)" OFF)
option(PAMCTL_BUILD_PYTHON "Build the Python module (python/, when pybind11 is found)" ON)

include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.70 REQUIRED)            # Odeint is header-only
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MD4C_HTML REQUIRED IMPORTED_TARGET md4c-html)   # report.html (src/report/html.cpp)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)          # log.mat (src/io/mat.cpp, libmatio-dev)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)  # FLL/FIS export (src/fuzzy/export.cpp)
find_package(Ceres REQUIRED)                 # pamctl identify (src/identify/, libceres-dev)
find_package(NLopt REQUIRED)                 # pamctl tune (src/tune/, libnlopt-cxx-dev)
find_package(Pagmo REQUIRED)                 # pamctl tune: CMA-ES, PSO (src/tune/, libpagmo-dev)

set(PAMCTL_WARNINGS -Wall -Wextra -Wpedantic)
# GCC 12's -Wrestrict misfires inside libstdc++'s std::string operator+ at -O2/-O3
# (GCC bug 105329, fixed in GCC 13); everything else stays an error.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND PAMCTL_WARNINGS -Wno-restrict)
endif()
if(PAMCTL_WERROR)
  list(APPEND PAMCTL_WARNINGS -Werror)
endif()
if(PAMCTL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # Line tables only (-g1, after the build type's -g): a sanitizer report's stack trace needs file
  # and line, not the variables' locations; the full -g cost a quarter of each file's compile time
  # (fsmc.cpp 20.6 -> 14.6 s, study/run.cpp 27.9 -> 22.1 s of CPU at -O2 with ASan + UBSan).
  add_compile_options(-g1)
  # Eigen switches to its hand-made aligned allocator under ASan (__SANITIZE_ADDRESS__), while the
  # prebuilt liborocos-kdl uses plain malloc: memory allocated on one side and freed on the other
  # then crashes. ASan's malloc is 16-byte aligned like glibc's, so keep Eigen on malloc.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()
# In the sanitized build, the code that only drives the library (the tests, the CLI's commands,
# the benchmarks, the Python module) is compiled at PAMCTL_SANITIZE_DRIVER_OPT: the library, whose
# code the sanitizers are there for and where the test suite's run time goes, keeps the build
# type's -O2. The test files were half of the sanitized build's CPU time (1255 of 2398 s);
# test_serial_arm.cpp took 58.5 s at -O2, 23.6 s at -Og. x86-64 without FMA contraction in ISO
# C++ mode: the optimisation level changes no floating-point result.
set(PAMCTL_SANITIZE_DRIVER_OPT -Og CACHE STRING "Optimisation flag of the driver code in the sanitized build")
function(pamctl_driver_code target)
  if(PAMCTL_SANITIZE)
    target_compile_options(${target} PRIVATE ${PAMCTL_SANITIZE_DRIVER_OPT})
  endif()
endfunction()

# ---- library ---------------------------------------------------------------
file(GLOB_RECURSE PAMCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The comedi backend's comedilib link (src/hw/comedi/, docs/rig-comedi.md): built when pkg-config
# finds comedilib (libcomedi-dev); without it `pamctl rt --hardware comedi` says it is not built.
option(PAMCTL_WITH_COMEDI "Build the comedi hardware backend when comedilib is found" ON)
if(PAMCTL_WITH_COMEDI)
  pkg_check_modules(COMEDI IMPORTED_TARGET comedilib)
endif()
if(NOT COMEDI_FOUND)
  list(FILTER PAMCTL_SOURCES EXCLUDE REGEX "/src/hw/comedi/")
endif()
# Identification (src/identify/, docs/identification.md) is its own library: only it needs Ceres.
list(FILTER PAMCTL_SOURCES EXCLUDE REGEX "/src/identify/")
# Tuning (src/tune/, docs/tuning.md) likewise: only it needs NLopt and pagmo.
list(FILTER PAMCTL_SOURCES EXCLUDE REGEX "/src/tune/")
add_library(pamctl ${PAMCTL_SOURCES})
add_library(pamctl::pamctl ALIAS pamctl)
target_include_directories(pamctl PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl PUBLIC Eigen3::Eigen PRIVATE Boost::boost yaml-cpp nlohmann_json::nlohmann_json
  PkgConfig::MD4C_HTML PkgConfig::MATIO PkgConfig::FUZZYLITE)
target_compile_options(pamctl PRIVATE ${PAMCTL_WARNINGS})
if(COMEDI_FOUND)
  target_compile_definitions(pamctl PRIVATE PAMCTL_HAVE_COMEDI=1)
  target_link_libraries(pamctl PRIVATE PkgConfig::COMEDI)
endif()
# No contraction of a·b + c into FMA (GCC's default for C++ is -ffp-contract=fast): the results
# then do not depend on -march or on which SIMD kernel runs (AVX-512F has FMA instructions), and
# the fixed-size kernels stay bitwise equal to the general paths (tests/control/test_eafsmc.cpp).
target_compile_options(pamctl PRIVATE -ffp-contract=off)
# glibc's vector math library (libmvec, in libc6-dev): the fuzzy memberships' batched exp.
include(CheckLibraryExists)
check_library_exists(mvec _ZGVdN4v_exp "" PAMCTL_HAVE_MVEC)
if(PAMCTL_HAVE_MVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(pamctl PRIVATE PAMCTL_HAVE_MVEC=1)
  target_link_libraries(pamctl PUBLIC mvec)
endif()
set_target_properties(pamctl PROPERTIES POSITION_INDEPENDENT_CODE ON)
# -fPIC makes every function of default visibility interposable, so GCC would not inline one into
# another of the same file (PamArmPlant::internals into its callers' loops, the public model
# functions into the loop's parts); nothing interposes them (docs/performance.md "Rig model").
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(pamctl PRIVATE -fno-semantic-interposition)
endif()
set_source_files_properties(src/version.cpp PROPERTIES COMPILE_DEFINITIONS "PAMCTL_VERSION=\"${PROJECT_VERSION}\"")
# Plug-in laws (include/pamctl/control/plugin.hpp, docs/own-law-cpp.md): the loader dlopen()s them
# and compares their ABI descriptor, whose pamctl version is the headers' kPluginPamctlVersion.
file(STRINGS include/pamctl/control/plugin_abi.hpp _pamctl_plugin_version REGEX "kPluginPamctlVersion = ")
if(NOT _pamctl_plugin_version MATCHES "\"${PROJECT_VERSION}\"")
  message(FATAL_ERROR "include/pamctl/control/plugin_abi.hpp: kPluginPamctlVersion is not ${PROJECT_VERSION}")
endif()
target_link_libraries(pamctl PRIVATE ${CMAKE_DL_LIBS})
# What a plug-in links (pamctl::plugin once installed): the headers, Eigen and the flags its ABI
# descriptor must share with this build, but no library: its references to pamctl's symbols are
# resolved from the executable that loads it (pamctl, pamctl-mpi and the test binary export
# theirs, ENABLE_EXPORTS), so the process holds one copy of the library and one controller table.
add_library(pamctl_plugin INTERFACE)
add_library(pamctl::plugin ALIAS pamctl_plugin)
set_target_properties(pamctl_plugin PROPERTIES EXPORT_NAME plugin)
target_include_directories(pamctl_plugin INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pamctl_plugin INTERFACE Eigen3::Eigen)
target_compile_features(pamctl_plugin INTERFACE cxx_std_20)
if(PAMCTL_SANITIZE)  # the descriptor compares AddressSanitizer and Eigen's allocator
  target_compile_options(pamctl_plugin INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_compile_definitions(pamctl_plugin INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  target_link_options(pamctl_plugin INTERFACE -fsanitize=address,undefined)
endif()

# The live scope (src/live/, issue 22): cpp-httplib (Debian libcpp-httplib-dev ships a compiled
# library whose pkg-config file carries the feature macros its ABI depends on) and the page in
# web/, embedded at build time (cmake/embed_web.cmake) so an edit of a page file re-embeds it.
find_package(Threads REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
set(PAMCTL_WEB_FILES scope.html scope.js scope.css node_modules/uplot/dist/uPlot.iife.min.js
  node_modules/uplot/dist/uPlot.min.css)
list(TRANSFORM PAMCTL_WEB_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/web/)
foreach(f IN LISTS PAMCTL_WEB_FILES)
  if(NOT EXISTS ${f})
    message(FATAL_ERROR "${f} is missing: the live scope's page needs it; for uPlot run "
      "scripts/install-deps.sh (npm ci --prefix web)")
  endif()
endforeach()
set(PAMCTL_WEB_ASSETS ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.cpp)
list(JOIN PAMCTL_WEB_FILES "|" _pamctl_web_files)
add_custom_command(OUTPUT ${PAMCTL_WEB_ASSETS}
  COMMAND ${CMAKE_COMMAND} -DOUT=${PAMCTL_WEB_ASSETS} "-DFILES=${_pamctl_web_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_web.cmake
  DEPENDS ${PAMCTL_WEB_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_web.cmake
  COMMENT "Embedding the live scope's page (web/)" VERBATIM)
target_sources(pamctl PRIVATE ${PAMCTL_WEB_ASSETS})
set_source_files_properties(${PAMCTL_WEB_ASSETS} PROPERTIES INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(pamctl PRIVATE PkgConfig::HTTPLIB Threads::Threads)

file(GLOB PAMCTL_IDENTIFY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/identify/*.cpp)
add_library(pamctl_identify ${PAMCTL_IDENTIFY_SOURCES})
add_library(pamctl::identify ALIAS pamctl_identify)
target_link_libraries(pamctl_identify PUBLIC pamctl PRIVATE Ceres::ceres yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(pamctl_identify PRIVATE ${PAMCTL_WARNINGS})
set_target_properties(pamctl_identify PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB PAMCTL_TUNE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/tune/*.cpp)
add_library(pamctl_tune ${PAMCTL_TUNE_SOURCES})
add_library(pamctl::tune ALIAS pamctl_tune)
target_link_libraries(pamctl_tune PUBLIC pamctl PRIVATE NLopt::nlopt Pagmo::pagmo yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(pamctl_tune PRIVATE ${PAMCTL_WARNINGS})
set_target_properties(pamctl_tune PROPERTIES POSITION_INDEPENDENT_CODE ON)

# ---- command-line tool -----------------------------------------------------
# The verbs (apps/pamctl/commands/, one file each; command.hpp: how to add one) and --version's
# facts, compiled once for pamctl, pamctl-mpi and the test binary (tests/cli/test_cli_command_table.cpp).
file(GLOB PAMCTL_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/pamctl/commands/*.cpp)
add_library(pamctl_commands STATIC ${PAMCTL_COMMAND_SOURCES} apps/pamctl/build_info.cpp)
target_include_directories(pamctl_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps/pamctl)
target_link_libraries(pamctl_commands PUBLIC pamctl pamctl_identify pamctl_tune CLI11::CLI11
  PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(pamctl_commands PRIVATE ${PAMCTL_WARNINGS})
pamctl_driver_code(pamctl_commands)
set_source_files_properties(apps/pamctl/build_info.cpp PROPERTIES COMPILE_DEFINITIONS
  "PAMCTL_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"" SKIP_UNITY_BUILD_INCLUSION ON)
# Every verb includes CLI11 (header-only) and the library's headers: compiled one by one, they
# would cost ~10 s of CPU each (16 of them: ~150 s, the old single main.cpp ~20 s). Compiled in
# batches of 8 (CMake's unity build: each batch one translation unit), they cost ~10 s a batch.
set_target_properties(pamctl_commands PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
# main(): the SIGINT/SIGTERM handler and the exit-code mapping, compiled once for both executables;
# each executable brings its start_tool (apps/pamctl/start.hpp).
add_library(pamctl_main OBJECT apps/pamctl/main.cpp)
target_link_libraries(pamctl_main PRIVATE pamctl_commands)
target_compile_options(pamctl_main PRIVATE ${PAMCTL_WARNINGS})
pamctl_driver_code(pamctl_main)

add_executable(pamctl_cli apps/pamctl/start_plain.cpp)
set_target_properties(pamctl_cli PROPERTIES OUTPUT_NAME pamctl ENABLE_EXPORTS ON)  # plug-ins resolve pamctl from it
target_link_libraries(pamctl_cli PRIVATE pamctl_main pamctl_commands)
target_compile_options(pamctl_cli PRIVATE ${PAMCTL_WARNINGS})
pamctl_driver_code(pamctl_cli)

# The MPI campaign runner (docs/campaigns.md): the same tool as pamctl, whose start_tool
# (apps/pamctl/start_mpi.cpp) opens MPI's session and hands the campaign's runs out over MPI
# (apps/pamctl/campaign_mpi.cpp), and a tuning's batches too (apps/pamctl/tune_mpi.cpp); only
# these three files are compiled for it alone. Only this executable links MPI; the library and
# `pamctl` stay MPI-free. Built when CMake finds MPI (Debian libopenmpi-dev).
option(PAMCTL_WITH_MPI "Build pamctl-mpi (campaigns and tunings over MPI) when MPI is found" ON)
if(PAMCTL_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND)
  add_executable(pamctl_mpi apps/pamctl/start_mpi.cpp apps/pamctl/campaign_mpi.cpp apps/pamctl/tune_mpi.cpp)
  set_target_properties(pamctl_mpi PROPERTIES OUTPUT_NAME pamctl-mpi ENABLE_EXPORTS ON)
  target_link_libraries(pamctl_mpi PRIVATE pamctl_main pamctl_commands MPI::MPI_CXX)
  target_compile_options(pamctl_mpi PRIVATE ${PAMCTL_WARNINGS})
  pamctl_driver_code(pamctl_mpi)
endif()

# ---- tests -------------------------------------------------------------------
if(PAMCTL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PAMCTL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PAMCTL_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(PAMCTL_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# ---- install / export --------------------------------------------------------
install(TARGETS pamctl pamctl_identify pamctl_tune pamctl_plugin EXPORT pamctlTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS pamctl_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET pamctl_mpi)
  install(TARGETS pamctl_mpi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY include/pamctl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT pamctlTargets NAMESPACE pamctl:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pamctl)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/pamctlConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pamctlConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pamctl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pamctlConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pamctlConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pamctlConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pamctl)
