# Benchmarks are programs that print figures (docs/performance.md quotes them).
file(GLOB TT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(src ${TT_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  if(name STREQUAL "infer")
    # The inference bench stands on runtime/ (and its ONNX export, for the ONNX Runtime peer).
    target_link_libraries(bench_${name} PRIVATE tt_runtime_onnx tt_runtime tt_nn tt_render tt_core tt_warnings)
  else()
    target_link_libraries(bench_${name} PRIVATE tt_train tt_dataset tt_nn tt_render tt_core tt_warnings)
  endif()
  # Where bench_train and bench_infer find their peers (bench/*.py, bench/*.mjs), from any working
  # directory.
  target_compile_definitions(bench_${name} PRIVATE TT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(bench_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endforeach()
