# A pamctl plug-in built in its own project against the installed pamctl (docs/own-law-cpp.md):
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<pamctl's install prefix> && cmake --build build
# gives build/libpamctl_tsmc.so, which `pamctl ... --plugin build/libpamctl_tsmc.so` loads.
cmake_minimum_required(VERSION 3.20)
project(pamctl_tsmc LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(pamctl REQUIRED)
# MODULE: a library to dlopen, not to link. pamctl::plugin is the headers, Eigen and the flags the
# ABI check compares; no pamctl library: its symbols come from the pamctl executable that loads it.
add_library(pamctl_tsmc MODULE tsmc.cpp)
target_link_libraries(pamctl_tsmc PRIVATE pamctl::plugin)
# Only the two entry points of PAMCTL_PLUGIN leave the library.
set_target_properties(pamctl_tsmc PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
