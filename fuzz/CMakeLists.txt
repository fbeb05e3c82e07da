# libFuzzer targets for the input readers (scenario YAML, reference CSV).
#
# Built only with clang and -DPAMCTL_BUILD_FUZZERS=ON. Normally added from the top-level
# CMakeLists.txt (`if(PAMCTL_BUILD_FUZZERS) add_subdirectory(fuzz) endif()`); it can also be
# configured on its own:  cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
# See fuzz/README.md.
cmake_minimum_required(VERSION 3.20)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  # Stand-alone configure of this folder.
  project(pamctl_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  endif()
  option(PAMCTL_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" ON)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  find_package(Boost 1.70 REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  get_filename_component(PAMCTL_FUZZ_ROOT ${CMAKE_CURRENT_SOURCE_DIR} DIRECTORY)
else()
  option(PAMCTL_BUILD_FUZZERS "Build the libFuzzer targets (clang only)" OFF)
  set(PAMCTL_FUZZ_ROOT ${PROJECT_SOURCE_DIR})
endif()

if(NOT PAMCTL_BUILD_FUZZERS)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "PAMCTL_BUILD_FUZZERS needs clang (libFuzzer); compiler is ${CMAKE_CXX_COMPILER_ID}: fuzzers skipped")
  return()
endif()

# Line tables only (enough for stack traces) and PAMCTL_FUZZ_OPT: compile time dominates the CI
# fuzz job (eafsmc.cpp alone takes ~75 s at -O2 -g with ASan + UBSan, mostly UBSan's checks in
# inlined Eigen code).
# -fno-sanitize-recover: a UBSan report is a finding (abort), not a warning to scroll past.
set(PAMCTL_FUZZ_OPT -O1 CACHE STRING "Optimisation flag of the instrumented fuzz builds")
set(PAMCTL_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer ${PAMCTL_FUZZ_OPT} -gline-tables-only)

# The library sources again, instrumented for coverage and sanitizers (the regular pamctl target
# is not: it may be built by GCC and without sanitizers), in two parts:
#  - what the parsers execute, instrumented: io/, reference/, and the modules whose constructors
#    and validate() functions parse_scenario() calls to check a configuration (fuzzy/, model/,
#    control/: "probe" objects);
#  - sim/ (with loop/) and analysis/, which scenario.cpp's make_* and the simulator types reference but the
#    fuzz targets never run: compiled at -O0 without instrumentation, for the link only.
# study/ and report/ sit above io/ and are not needed.
set(PAMCTL_FUZZ_RUN_DIRS io reference fuzzy model control)
set(PAMCTL_FUZZ_LINK_DIRS sim loop fdi analysis)
set(PAMCTL_FUZZ_LIB_SOURCES)
foreach(d ${PAMCTL_FUZZ_RUN_DIRS})
  file(GLOB_RECURSE s CONFIGURE_DEPENDS ${PAMCTL_FUZZ_ROOT}/src/${d}/*.cpp)
  list(APPEND PAMCTL_FUZZ_LIB_SOURCES ${s})
endforeach()
# src/params.cpp: the parameter declarations every controller section is read through (run).
list(APPEND PAMCTL_FUZZ_LIB_SOURCES ${PAMCTL_FUZZ_ROOT}/src/params.cpp)
# src/text_hints.cpp: the readers' "did you mean" and look-alike notes (run).
list(APPEND PAMCTL_FUZZ_LIB_SOURCES ${PAMCTL_FUZZ_ROOT}/src/text_hints.cpp)
# src/input_file.cpp: every reader's bounded file access (run).
list(APPEND PAMCTL_FUZZ_LIB_SOURCES ${PAMCTL_FUZZ_ROOT}/src/input_file.cpp)
# src/interrupt.cpp: the simulation loop polls the interrupt flag (link only).
set(PAMCTL_FUZZ_LINK_SOURCES ${PAMCTL_FUZZ_ROOT}/src/interrupt.cpp)
foreach(d ${PAMCTL_FUZZ_LINK_DIRS})
  file(GLOB_RECURSE s CONFIGURE_DEPENDS ${PAMCTL_FUZZ_ROOT}/src/${d}/*.cpp)
  list(APPEND PAMCTL_FUZZ_LINK_SOURCES ${s})
endforeach()

add_library(pamctl_fuzz_link OBJECT ${PAMCTL_FUZZ_LINK_SOURCES})
target_include_directories(pamctl_fuzz_link PRIVATE ${PAMCTL_FUZZ_ROOT}/include)
target_link_libraries(pamctl_fuzz_link PRIVATE Eigen3::Eigen Boost::boost yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(pamctl_fuzz_link PRIVATE -O0 -g0)
# Eigen's allocator must agree on both sides (see PAMCTL_SANITIZE in the top-level file).
target_compile_definitions(pamctl_fuzz_link PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)

# One static library of both parts (they call each other, so two archives would need a link group).
add_library(pamctl_fuzz_lib STATIC ${PAMCTL_FUZZ_LIB_SOURCES} $<TARGET_OBJECTS:pamctl_fuzz_link>)
target_include_directories(pamctl_fuzz_lib PUBLIC ${PAMCTL_FUZZ_ROOT}/include)
target_link_libraries(pamctl_fuzz_lib PUBLIC Eigen3::Eigen PRIVATE Boost::boost yaml-cpp nlohmann_json::nlohmann_json)
target_compile_options(pamctl_fuzz_lib PRIVATE ${PAMCTL_FUZZ_FLAGS})
target_compile_definitions(pamctl_fuzz_lib PUBLIC EIGEN_MALLOC_ALREADY_ALIGNED=1)
target_link_options(pamctl_fuzz_lib INTERFACE -fsanitize=address,undefined)
# fuzzylite: the FLL/FIS export and the warm-start reader (src/fuzzy/export.cpp), uninstrumented.
if(NOT TARGET PkgConfig::FUZZYLITE)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
endif()
target_link_libraries(pamctl_fuzz_lib PUBLIC PkgConfig::FUZZYLITE)

foreach(target fuzz_scenario fuzz_csv fuzz_fll)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_compile_options(${target} PRIVATE ${PAMCTL_FUZZ_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE pamctl_fuzz_lib yaml-cpp)
endforeach()

# The wire format of `pamctl rt --hardware udp` / `pamctl plant-server`: protocol.cpp alone,
# instrumented (it depends on Boost.CRC, and on Eigen through types.hpp's SafeAction).
add_executable(fuzz_packet ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_packet.cpp ${PAMCTL_FUZZ_ROOT}/src/hw/protocol.cpp)
target_include_directories(fuzz_packet PRIVATE ${PAMCTL_FUZZ_ROOT}/include)
target_compile_options(fuzz_packet PRIVATE ${PAMCTL_FUZZ_FLAGS})
target_compile_definitions(fuzz_packet PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
target_link_options(fuzz_packet PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_packet PRIVATE Boost::boost Eigen3::Eigen)

# The log + column-map reader of `pamctl identify` (src/identify/log.cpp alone: the fit needs Ceres,
# the reader does not), over the instrumented io/ sources of pamctl_fuzz_lib.
add_executable(fuzz_identify_log ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_identify_log.cpp ${PAMCTL_FUZZ_ROOT}/src/identify/log.cpp)
target_compile_options(fuzz_identify_log PRIVATE ${PAMCTL_FUZZ_FLAGS})
target_link_options(fuzz_identify_log PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_identify_log PRIVATE pamctl_fuzz_lib yaml-cpp)

# The head of a log.csv as `pamctl scope` checks it (src/live/log_reader.cpp alone: the server in
# scope.cpp needs cpp-httplib, the reader does not), over the instrumented io/ sources.
add_executable(fuzz_scope_log ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scope_log.cpp ${PAMCTL_FUZZ_ROOT}/src/live/log_reader.cpp)
target_compile_options(fuzz_scope_log PRIVATE ${PAMCTL_FUZZ_FLAGS})
target_link_options(fuzz_scope_log PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_scope_log PRIVATE pamctl_fuzz_lib)

# Campaign files and their rows (the reader, its size guards, the seeded draws and the runs table of
# src/study/ alone: they read and draw, never simulate).
set(PAMCTL_FUZZ_CAMPAIGN_SOURCES ${PAMCTL_FUZZ_ROOT}/src/study/campaign_file.cpp ${PAMCTL_FUZZ_ROOT}/src/study/campaign_limits.cpp
    ${PAMCTL_FUZZ_ROOT}/src/study/campaign_sampling.cpp ${PAMCTL_FUZZ_ROOT}/src/study/campaign_rows.cpp
    ${PAMCTL_FUZZ_ROOT}/src/study/campaign_faults.cpp ${PAMCTL_FUZZ_ROOT}/src/study/campaign_rows_fdi.cpp
    ${PAMCTL_FUZZ_ROOT}/src/study/campaign_check.cpp ${PAMCTL_FUZZ_ROOT}/src/parallel.cpp)
add_executable(fuzz_campaign ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_campaign.cpp ${PAMCTL_FUZZ_CAMPAIGN_SOURCES})
target_compile_options(fuzz_campaign PRIVATE ${PAMCTL_FUZZ_FLAGS})
target_link_options(fuzz_campaign PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_campaign PRIVATE pamctl_fuzz_lib yaml-cpp)

# Tuning files (src/tune/tuning_file.cpp: `pamctl tune`'s reader; it parses, never optimises or
# simulates). The reader is compiled here, instrumented, over pamctl_fuzz_lib (which holds the
# scenario key override it applies, io/key_override.cpp). The backend table it checks algorithm
# names against (backends.cpp) and the three optimiser files that table points to are compiled for
# the link only (-O0, uninstrumented), against NLopt and pagmo: linking pamctl_tune instead would
# build the whole pamctl library a second time with clang (about 220 build steps).
find_package(NLopt QUIET)
find_package(Pagmo QUIET)
if(TARGET NLopt::nlopt AND TARGET Pagmo::pagmo)
  add_library(pamctl_fuzz_tune_link OBJECT ${PAMCTL_FUZZ_ROOT}/src/tune/backends.cpp
              ${PAMCTL_FUZZ_ROOT}/src/tune/optimizer_nlopt.cpp ${PAMCTL_FUZZ_ROOT}/src/tune/optimizer_pagmo.cpp
              ${PAMCTL_FUZZ_ROOT}/src/tune/optimizer_cmaes.cpp)
  target_include_directories(pamctl_fuzz_tune_link PRIVATE ${PAMCTL_FUZZ_ROOT}/include)
  target_link_libraries(pamctl_fuzz_tune_link PRIVATE Eigen3::Eigen Boost::boost NLopt::nlopt Pagmo::pagmo)
  target_compile_options(pamctl_fuzz_tune_link PRIVATE -O0 -g0)
  target_compile_definitions(pamctl_fuzz_tune_link PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_executable(fuzz_tuning ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_tuning.cpp ${PAMCTL_FUZZ_ROOT}/src/tune/tuning_file.cpp
                 $<TARGET_OBJECTS:pamctl_fuzz_tune_link>)
  target_compile_options(fuzz_tuning PRIVATE ${PAMCTL_FUZZ_FLAGS})
  target_link_options(fuzz_tuning PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_tuning PRIVATE pamctl_fuzz_lib yaml-cpp NLopt::nlopt Pagmo::pagmo)
else()
  message(STATUS "fuzz_tuning needs NLopt and pagmo: skipped")
endif()
