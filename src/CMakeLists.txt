# glass_core: I/O, geometry and solvers (no LibTorch). Later layers (vae, augment) link to it.
add_library(glass_core
  common/comm.cpp
  common/format.cpp
  common/process.cpp
  common/status.cpp
  common/suggest.cpp
  io/atomic_file.cpp
  io/config.cpp
  io/dataset.cpp
  io/mesh_io.cpp
  io/normalization.cpp
  io/npz.cpp
  io/owned_folder.cpp
  io/text_arrays.cpp
  resolution/decimate.cpp
  resolution/transfer.cpp
  shapes/primitives.cpp
  shapes/tentacle.cpp
  solvers/anderson.cpp
  solvers/arap_energy.cpp
  solvers/block_sparse.cpp
  solvers/ceres_arap.cpp
  solvers/constraints.cpp
  solvers/geometry.cpp
  solvers/hessian_check.cpp
  solvers/local_global.cpp
  solvers/newton.cpp
  solvers/projection.cpp
  solvers/rotation.cpp
  solvers/solver_comparison.cpp
  solvers/sparse_cholesky.cpp
)
target_include_directories(glass_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/glass>)
target_link_libraries(glass_core
  PUBLIC "-Wl,--push-state,--no-as-needed" ${GLASS_OPENBLAS} "-Wl,--pop-state"
         Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE nlohmann_json::nlohmann_json SuiteSparse::CHOLMOD Ceres::ceres OpenMeshCore OpenMeshTools
          Spectra::Spectra)
if(GLASS_SANITIZE)
  # Instrumented objects need the sanitizer runtimes wherever they are linked, an installed
  # package's consumers included (add_link_options covers this tree only).
  target_link_options(glass_core INTERFACE -fsanitize=address,undefined)
endif()
# The SIMD rotation fit promises the scalar one's bits: no contraction into fused multiply-adds
# (AVX-512 has them), whatever the build's flags.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(solvers/rotation.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
endif()
if(GLASS_HAVE_MPI)
  target_sources(glass_core PRIVATE common/comm_mpi.cpp)
  target_compile_definitions(glass_core PRIVATE GLASS_HAVE_MPI=1)
  target_link_libraries(glass_core PRIVATE MPI::MPI_CXX)
endif()


# glass_vae: the LibTorch half: differentiable ARAP Hessian, the VAE, its losses and training.
add_library(glass_vae vae/adam.cpp vae/arap_hessian_torch.cpp vae/model.cpp vae/parallel_linear.cpp vae/losses.cpp vae/trainer.cpp
  vae/shape_vae.cpp)
target_link_libraries(glass_vae PUBLIC glass_core torch)

# glass_augment: the augmentation loop (paper Algorithm 1) and its resumable runs.
add_library(glass_augment augment/explore.cpp augment/orientation.cpp augment/symmetry.cpp augment/run.cpp augment/run_config.cpp
                          augment/run_folder.cpp)
target_link_libraries(glass_augment PUBLIC glass_vae glass_eval)

# glass_eval: the paper's metrics (coverage, smoothness, interpolation, sequences).
add_library(glass_eval eval/metrics.cpp eval/latent_metrics.cpp eval/baselines.cpp eval/mcmc.cpp
  eval/evaluate.cpp)
target_link_libraries(glass_eval PUBLIC glass_vae)

# glass_compare: every method of the paper's tables on one split (glass compare).
add_library(glass_compare compare/compare.cpp)
target_link_libraries(glass_compare PUBLIC glass_augment glass_eval)

# glass_cli: the subcommands (their CommandSpecs, parsed with CLI11); main.cpp dispatches.
add_library(glass_cli cli/commands_augment.cpp cli/commands_eval.cpp cli/commands_compare.cpp
  cli/commands_solvers.cpp cli/commands_resolution.cpp cli/commands_vae.cpp cli/config.cpp
  cli/args.cpp)
target_link_libraries(glass_cli PUBLIC glass_compare PRIVATE CLI11::CLI11
                                       nlohmann_json::nlohmann_json)

add_executable(glass cli/main.cpp)
target_link_libraries(glass PRIVATE glass_cli)

# The CMake package (find_package(glass)): glass::core, glass::vae, glass::augment, glass::eval,
# glass::compare and glass::glass, installed with their headers (include/glass/<module>/*.h).
foreach(lib core vae augment eval compare)
  set_target_properties(glass_${lib} PROPERTIES EXPORT_NAME ${lib})
  add_library(glass::${lib} ALIAS glass_${lib})
endforeach()
install(TARGETS glass_core glass_vae glass_augment glass_eval glass_compare glass
  EXPORT glassTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/glass
  FILES_MATCHING PATTERN "*.h" PATTERN "cli" EXCLUDE)
