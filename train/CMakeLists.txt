# train/: tensors, layers with explicit backprop, losses, optimizers, fast kernels (issue 4).
file(GLOB_RECURSE TT_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(TT_TRAIN_SOURCES)
  add_library(tt_train STATIC ${TT_TRAIN_SOURCES})
  target_include_directories(tt_train PUBLIC ${CMAKE_SOURCE_DIR})
  # Two flags that change no result but let the element-wise loops vectorise: Adam's square root
  # without errno semantics (vsqrtps instead of a scalar vsqrtss with a branch to sqrtf; nothing
  # here reads errno), and selects on a comparison (the fused (leaky) ReLU of BatchNorm, whose
  # forward and backward row loops stayed scalar: under -ftrapping-math an ordered comparison may
  # raise FE_INVALID, so GCC will not if-convert it; nothing here tests or traps FP exceptions).
  target_compile_options(tt_train PRIVATE -fno-math-errno -fno-trapping-math)
  tt_precompile(tt_train)
  # oneDNN (Debian libdnnl-dev) for the blocked fp32 sgemm and the bf16 matmul; it is built
# against libgomp, whose omp_set_num_threads keeps each call on the calling thread.
find_library(TT_DNNL_LIBRARY dnnl REQUIRED)
find_library(TT_GOMP_LIBRARY gomp PATHS /usr/lib/gcc/x86_64-linux-gnu/12 REQUIRED)
target_link_libraries(tt_train PUBLIC tt_render tt_dataset Eigen3::Eigen Threads::Threads
                      PRIVATE ${TT_DNNL_LIBRARY} ${TT_GOMP_LIBRARY} tt_warnings)
endif()
# OpenMPI (Debian libopenmpi-dev) for data-parallel training (train/loop/mpi_collective.cc).
find_package(MPI REQUIRED COMPONENTS C)
target_link_libraries(tt_train PRIVATE MPI::MPI_C)
