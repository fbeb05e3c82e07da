# An external project that uses an installed pamctl (issue 21, part 4): find_package(pamctl),
# link pamctl::pamctl, run a controller in its own loop. scripts/test.sh installs the test build
# into a temporary prefix and builds and runs this against it.
cmake_minimum_required(VERSION 3.20)
project(pamctl_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(pamctl REQUIRED)
add_executable(pamctl_consumer main.cpp)
target_link_libraries(pamctl_consumer PRIVATE pamctl::pamctl)
