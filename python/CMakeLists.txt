# The glass Python module (pybind11, Debian pybind11-dev), importable from build/python and
# installed into GLASS_PYTHON_DIR. Debian's python3 is preferred: it has Debian's numpy and scipy.
set(PYBIND11_FINDPYTHON ON)
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(glass_python glass_module.cpp)
set_target_properties(glass_python PROPERTIES OUTPUT_NAME glass
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(glass_python PRIVATE glass_core glass_vae)

set(GLASS_PYTHON_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages
  CACHE STRING "where cmake --install puts the glass module, relative to the prefix")
install(TARGETS glass_python LIBRARY DESTINATION ${GLASS_PYTHON_DIR})

if(GLASS_BUILD_TESTS)
  add_test(NAME python_bindings
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set(python_test_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python;GLASS_BINARY=$<TARGET_FILE:glass>")
  if(GLASS_SANITIZE)
    # The interpreter's own allocations at exit are not glass's leaks.
    string(APPEND python_test_env
      ";LD_PRELOAD=${GLASS_SANITIZER_PRELOAD};${GLASS_ASAN_NO_LEAKS}")
  endif()
  set_tests_properties(python_bindings PROPERTIES TIMEOUT 600 ENVIRONMENT "${python_test_env}")
endif()
