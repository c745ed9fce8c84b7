# Benchmarks are programs that print figures (docs/performance.md quotes them).
file(GLOB TT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(src ${TT_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE tt_train tt_dataset tt_nn tt_render tt_core tt_warnings)
  # Where bench_train finds its PyTorch peer (bench/torch_peer.py), from any working directory.
  target_compile_definitions(bench_${name} PRIVATE TT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
