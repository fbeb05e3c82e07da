find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
if(NOT TARGET PkgConfig::FUZZYLITE)
  pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
endif()
file(GLOB PAMCTL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
# main.cpp: the quick set by default, --full for every benchmark, the headline table at the end.
add_executable(pamctl_bench ${PAMCTL_BENCH_SOURCES} main.cpp)
target_link_libraries(pamctl_bench PRIVATE pamctl benchmark::benchmark PkgConfig::FUZZYLITE)
target_include_directories(pamctl_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(pamctl_bench PRIVATE ${PAMCTL_WARNINGS})
pamctl_driver_code(pamctl_bench)
if(PAMCTL_BUILD_TESTS)
  # The quick set's headline table is printed, every row finite (a smoke run: 1 repetition, a
  # tiny minimum time; no timing is checked).
  add_test(NAME bench.quick_table COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/quick_table_test.sh $<TARGET_FILE:pamctl_bench>)
  set_tests_properties(bench.quick_table PROPERTIES TIMEOUT 120)
endif()
