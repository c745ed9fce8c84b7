# nn/: tensors, the execution context, kernels, layers with explicit backprop, and the networks
# (Transteleop's, its blocks, the STN, the TeachNet branch, the PatchGAN discriminator). On core/
# only: what an inference engine needs, without the trainer, the dataset or their libraries.
file(GLOB_RECURSE TT_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(tt_nn STATIC ${TT_NN_SOURCES})
target_include_directories(tt_nn PUBLIC ${CMAKE_SOURCE_DIR})
# Two flags that change no result but let the element-wise loops vectorise: square roots without
# errno semantics (vsqrtps instead of a scalar vsqrtss with a branch to sqrtf; nothing here reads
# errno), and selects on a comparison (the fused (leaky) ReLU of BatchNorm: under
# -ftrapping-math an ordered comparison may raise FE_INVALID, so GCC will not if-convert it;
# nothing here tests or traps FP exceptions).
target_compile_options(tt_nn PRIVATE -fno-math-errno -fno-trapping-math)
tt_precompile_std(tt_nn)
# oneDNN (Debian libdnnl-dev) for the blocked fp32 sgemm, the conv primitives and the bf16
# matmul; it is built against libgomp, whose omp_set_num_threads keeps each call on the calling
# thread.
find_library(TT_DNNL_LIBRARY dnnl REQUIRED)
find_library(TT_GOMP_LIBRARY gomp PATHS /usr/lib/gcc/x86_64-linux-gnu/12 REQUIRED)
target_link_libraries(tt_nn PUBLIC tt_core Threads::Threads
                      PRIVATE ${TT_DNNL_LIBRARY} ${TT_GOMP_LIBRARY} tt_warnings)
