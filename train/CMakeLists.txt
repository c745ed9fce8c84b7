# train/: losses, optimisers, data loading, the models' training steps, the training loop and
# checkpoints. On nn/ (the networks) and dataset/ (the shards).
file(GLOB_RECURSE TT_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(tt_train STATIC ${TT_TRAIN_SOURCES})
target_include_directories(tt_train PUBLIC ${CMAKE_SOURCE_DIR})
# Adam's square root without errno semantics (vsqrtps), as in nn/.
target_compile_options(tt_train PRIVATE -fno-math-errno -fno-trapping-math)
tt_precompile(tt_train)
target_link_libraries(tt_train PUBLIC tt_nn tt_dataset tt_render tt_core Eigen3::Eigen Threads::Threads
                      PRIVATE tt_plot tt_warnings)
# OpenMPI (Debian libopenmpi-dev) for data-parallel training (train/loop/mpi_collective.cc).
find_package(MPI REQUIRED COMPONENTS C)
target_link_libraries(tt_train PRIVATE MPI::MPI_C)
