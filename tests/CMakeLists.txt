include(GoogleTest)

# Shared helpers (temporary folders, Debian test meshes, perturbations).
add_library(glass_test_util STATIC test_util.cpp)
target_link_libraries(glass_test_util PUBLIC glass_core GTest::gtest)
target_compile_definitions(glass_test_util PUBLIC
  GLASS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GLASS_BINARY="$<TARGET_FILE:glass>")

# The trained-VAE fixture of the augmentation and evaluation tests.
add_library(glass_test_vae STATIC vae_test_util.cpp)
target_link_libraries(glass_test_vae PUBLIC glass_test_util glass_vae)

set(GLASS_TESTS
  test_comm
  test_mesh
  test_mesh_io
  test_dataset
  test_normalization
  test_text_arrays
  test_suggest
  test_limits
  test_npz
  test_owned_folder
  test_geometry
  test_rotation
  test_arap_energy
  test_sparse_cholesky
  test_anderson
  test_local_global
  test_newton
  test_ceres_arap
  test_projection
  test_hessian_check
  test_solver_comparison
  test_decimate
  test_transfer
  test_primitives
  test_tentacle
  test_cli
)
# One executable per test file, linked with the layer it tests.
# ENV: one more VAR=VALUE for the tests' environment.
function(glass_add_tests)
  cmake_parse_arguments(ARG "" "ENV" "TESTS;LIBS" ${ARGN})
  # OpenBLAS single-threaded, as the glass executables set it (common/process.h).
  set(props TIMEOUT 600 ENVIRONMENT OPENBLAS_NUM_THREADS=1)
  if(ARG_ENV)
    # A second variable as its own property: a list in ENVIRONMENT would not survive discovery.
    string(FIND "${ARG_ENV}" "=" eq)
    string(SUBSTRING "${ARG_ENV}" 0 ${eq} name)
    math(EXPR eq "${eq} + 1")
    string(SUBSTRING "${ARG_ENV}" ${eq} -1 value)
    list(APPEND props ENVIRONMENT_MODIFICATION "${name}=set:${value}")
  endif()
  foreach(t ${ARG_TESTS})
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE glass_test_util ${ARG_LIBS} GTest::gtest_main)
    gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
  endforeach()
endfunction()

glass_add_tests(TESTS ${GLASS_TESTS})
if(GLASS_HAVE_MPI)
  target_compile_definitions(test_comm PRIVATE GLASS_TEST_HAVE_MPI=1)
endif()
add_dependencies(test_cli glass)
target_link_libraries(test_cli PRIVATE nlohmann_json::nlohmann_json)

# Tests of the LibTorch layer (and the config, whose options structs live there).
set(GLASS_VAE_TESTS
  test_adam
  test_parallel_linear
  test_arap_hessian_torch
  test_model
  test_config
  test_losses
  test_trainer
  test_shape_vae
  test_cli_vae
)
glass_add_tests(TESTS ${GLASS_VAE_TESTS} LIBS glass_vae)
add_dependencies(test_cli_vae glass)

# Tests of the augmentation layer.
set(GLASS_AUGMENT_TESTS
  test_explore
  test_orientation
  test_symmetry
  test_run
  test_run_folder
  test_readers_fuzz
  test_cli_augment
)
glass_add_tests(TESTS ${GLASS_AUGMENT_TESTS} LIBS glass_augment glass_test_vae)
add_dependencies(test_cli_augment glass)

# Tests of the evaluation layer.
glass_add_tests(TESTS test_metrics test_latent_metrics test_evaluate test_baselines test_mcmc
  test_cli_eval
  LIBS glass_eval glass_test_vae)
add_dependencies(test_cli_eval glass)

# Tests of glass compare.
glass_add_tests(TESTS test_compare test_cli_compare LIBS glass_compare)
glass_add_tests(TESTS test_args LIBS glass_cli)
add_dependencies(test_cli_compare glass)

# mpirun glass augment / compare (issue 18): with the MPI path and its launcher only.
if(GLASS_HAVE_MPI AND MPIEXEC_EXECUTABLE)
  set(mpi_env "")
  if(GLASS_SANITIZE)
    # Open MPI unloads its components at MPI_Finalize, so their allocations still live at exit
    # have no module left to name or suppress; memory errors are still checked.
    set(mpi_env "${GLASS_ASAN_NO_LEAKS}")
  endif()
  glass_add_tests(TESTS test_cli_mpi LIBS glass_core ENV "${mpi_env}")
  target_compile_definitions(test_cli_mpi PRIVATE GLASS_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  add_dependencies(test_cli_mpi glass)
endif()

# The notebooks, executed headless on a tiny run and compare; their figures checked.
# cmake --install, then tests/consumer built against the installed tree with find_package(glass).
add_test(NAME install_and_consume COMMAND sh ${PROJECT_SOURCE_DIR}/tests/test_install.sh
  ${PROJECT_BINARY_DIR})
set_tests_properties(install_and_consume PROPERTIES TIMEOUT 600)
if(GLASS_SANITIZE)  # the installed module is imported by python3 (see the top-level file)
  set_tests_properties(install_and_consume PROPERTIES ENVIRONMENT
    "GLASS_PYTHON_PRELOAD=${GLASS_SANITIZER_PRELOAD};${GLASS_ASAN_NO_LEAKS}")
endif()
add_test(NAME notebooks COMMAND sh ${PROJECT_SOURCE_DIR}/tests/test_notebooks.sh $<TARGET_FILE:glass>)
set_tests_properties(notebooks PROPERTIES TIMEOUT 900)

# scripts/*.py, with Debian's python3 (numpy) as python/ uses.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME scripts COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
  ${PROJECT_SOURCE_DIR}/tests/scripts)
