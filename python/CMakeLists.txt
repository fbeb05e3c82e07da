# The Python module `pamctl` (python/README.md): pybind11 from Debian (pybind11-dev), built
# against Debian's /usr/bin/python3 (which has numpy and pytest) unless Python_EXECUTABLE is given.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pamctl: pybind11 not found, the Python module is not built (Debian: pybind11-dev)")
  return()
endif()
message(STATUS "pamctl: Python module for ${Python_EXECUTABLE} (Python ${Python_VERSION}, pybind11 ${pybind11_VERSION})")

# NO_EXTRAS: no LTO or stripping (the library is built without LTO; -Werror stays meaningful).
pybind11_add_module(pamctl_py MODULE NO_EXTRAS pamctl_py.cpp)
# build/python/pamctl.cpython-*.so: `PYTHONPATH=build/python python3 -c 'import pamctl'`.
set_target_properties(pamctl_py PROPERTIES OUTPUT_NAME pamctl LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(pamctl_py PRIVATE pamctl)
target_compile_options(pamctl_py PRIVATE ${PAMCTL_WARNINGS})
pamctl_driver_code(pamctl_py)

# Installed where the interpreter looks: Debian's lib/python3/dist-packages under the prefix
# (/usr/lib/python3/dist-packages for the prefix /usr), otherwise lib/pythonX.Y/site-packages.
if(Python_SITEARCH MATCHES "dist-packages")
  set(_pamctl_py_dir lib/python3/dist-packages)
else()
  set(_pamctl_py_dir lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
endif()
set(PAMCTL_PYTHON_INSTALL_DIR ${_pamctl_py_dir} CACHE STRING
    "Where cmake --install puts the Python module (relative to CMAKE_INSTALL_PREFIX, or absolute)")
install(TARGETS pamctl_py LIBRARY DESTINATION ${PAMCTL_PYTHON_INSTALL_DIR})

if(PAMCTL_BUILD_TESTS)
  set(_pamctl_py_env PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} PAMCTL_CLI=$<TARGET_FILE:pamctl_cli>)
  if(PAMCTL_SANITIZE)
    # An ASan-built extension in an uninstrumented interpreter needs the runtime preloaded;
    # CPython keeps objects alive until exit by design, so no leak report.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE _pamctl_libasan OUTPUT_STRIP_TRAILING_WHITESPACE)
    # libstdc++ too: ASan's __cxa_throw interceptor resolves the real one when it starts, before
    # Python dlopens the module (without it the first C++ exception fails ASan's CHECK).
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so.6
                    OUTPUT_VARIABLE _pamctl_libstdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND _pamctl_py_env "LD_PRELOAD=${_pamctl_libasan} ${_pamctl_libstdcxx}" ASAN_OPTIONS=detect_leaks=0)
  endif()
  add_test(NAME python.pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python.pytest PROPERTIES ENVIRONMENT "${_pamctl_py_env}" TIMEOUT 600)
endif()
