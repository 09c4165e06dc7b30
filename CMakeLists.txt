cmake_minimum_required(VERSION 3.18)
project(glass VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GLASS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GLASS_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(GLASS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GLASS_NATIVE "Optimise for the build machine's CPU (-march=native)" OFF)
option(GLASS_BUILD_PYTHON "Build the Python module (pybind11)" ON)
option(GLASS_WITH_MPI "The MPI path (mpirun glass augment/compare) when MPI is found" ON)
# Position-independent code everywhere: the static libraries also go into the Python module.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Every dependency comes from Debian 12's packages (scripts/install-deps.sh).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)  # also brings SuiteSparse::CHOLMOD (SuiteSparse 5.12)
find_package(OpenMesh REQUIRED)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Spectra 1.0 REQUIRED)  # libspectra-dev: the Hessian check's Lanczos (issue 16)
find_package(CLI11 2.1 REQUIRED)    # libcli11-dev: the command line (issue 17)
# LibTorch (Debian's libtorch-dev, CPU) is for src/vae; found here so a missing install fails at
# configure time, not in a later issue's build.
find_package(Torch REQUIRED)
if(Torch_VERSION AND Torch_VERSION VERSION_LESS 1.13)
  message(FATAL_ERROR "LibTorch ${Torch_VERSION} found, glass needs 1.13 (libtorch-dev)")
endif()
find_package(Threads REQUIRED)
# Open MPI (Debian's libopenmpi-dev), optional: without it glass builds and `mpirun glass` says
# that this build has no MPI path (issue 18).
set(GLASS_HAVE_MPI OFF)
if(GLASS_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API only, from C++ (no deprecated C++ bindings)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(GLASS_HAVE_MPI ON)
    message(STATUS "glass: MPI path on (MPI ${MPI_CXX_VERSION})")
  else()
    message(STATUS "glass: MPI not found, the MPI path is off (install libopenmpi-dev)")
  endif()
endif()
# BLAS. Debian's Ceres was built against ATLAS and names libf77blas/libatlas in its link
# interface; ATLAS's sgemm_ then came first in the executables' symbol scope and served
# LibTorch's GEMMs, 2-3x slower than OpenBLAS (README, "VAE training"). OpenBLAS (Debian's
# libopenblas0-pthread) is linked ahead of them, not as-needed, so it defines every BLAS symbol.
find_library(GLASS_OPENBLAS NAMES libopenblas.so.0 openblas
  PATHS /usr/lib/x86_64-linux-gnu/openblas-pthread /usr/lib/x86_64-linux-gnu)
if(NOT GLASS_OPENBLAS)
  message(FATAL_ERROR "OpenBLAS not found: install libopenblas0-pthread")
endif()
if(NOT TARGET SuiteSparse::CHOLMOD)
  message(FATAL_ERROR "CHOLMOD not found: install libsuitesparse-dev")
endif()

add_compile_options(-Wall -Wextra)
if(GLASS_NATIVE)
  add_compile_options(-march=native)
endif()
if(GLASS_SANITIZE)
  # Under ASan, Eigen switches to its own aligned malloc (handmade offsets), while Debian's Ceres
  # was built with plain malloc: Eigen objects allocated inside libceres and freed in glass (e.g.
  # ceres::GradientChecker::ProbeResults) would be freed with the wrong scheme. Keep the
  # library's ABI; x86-64 malloc, ASan's included, returns 16-byte-aligned blocks.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # What an uninstrumented python3 must preload to import an instrumented module: the ASan
  # runtime first, and libstdc++ with it (ASan's __cxa_throw interceptor binds the real one when
  # it starts; without libstdc++ there every C++ exception fails its CHECK, an abort). The tests
  # that import the module set it (python/, tests/test_install.sh).
  foreach(lib libasan.so libstdc++.so)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${lib}
      OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND GLASS_SANITIZER_PRELOAD ${path})
  endforeach()
  list(JOIN GLASS_SANITIZER_PRELOAD ":" GLASS_SANITIZER_PRELOAD)
  # The ASan options of the tests run without leak detection (python3, mpirun: see their notes).
  set(GLASS_ASAN_NO_LEAKS "ASAN_OPTIONS=abort_on_error=1:detect_leaks=0")
endif()

include(GNUInstallDirs)
add_subdirectory(src)
if(GLASS_BUILD_TESTS)
  enable_testing()
endif()
if(GLASS_BUILD_PYTHON)
  add_subdirectory(python)
endif()

include(CMakePackageConfigHelpers)
set(GLASS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/glass)
install(EXPORT glassTargets NAMESPACE glass:: DESTINATION ${GLASS_CMAKE_DIR})
configure_package_config_file(cmake/glassConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/glassConfig.cmake INSTALL_DESTINATION ${GLASS_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/glassConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/glassConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/glassConfigVersion.cmake DESTINATION ${GLASS_CMAKE_DIR})
if(GLASS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(GLASS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
