# runtime/: the robot side: the frozen model file (.ttm), its export from a generator's named
# tensors, the single-frame inference engine and the hand teleop pipeline. On core/, render/ and
# nn/ only: it never links the trainer, the dataset factory or the evaluation.
file(GLOB_RECURSE TT_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM TT_RUNTIME_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/onnx_export.cc)
add_library(tt_runtime STATIC ${TT_RUNTIME_SOURCES})
target_include_directories(tt_runtime PUBLIC ${CMAKE_SOURCE_DIR})
tt_precompile(tt_runtime)
target_link_libraries(tt_runtime PUBLIC tt_nn tt_render tt_core Eigen3::Eigen PRIVATE tt_warnings)

if(TT_RUNTIME_ONLY)
  return()
endif()
# The ONNX export (onnx_export.cc, its own library tt_runtime_onnx, which the robot's runtime-only
# build leaves out) builds the graph with Debian's generated ONNX message classes
# (libonnx-dev, ONNX 1.12) on protobuf (libprotobuf-dev, no CMake config: pkg-config). Debian
# built them with ONNX_ML in namespace onnx; onnx_pb.h needs the same definitions.
find_path(TT_ONNX_INCLUDE onnx/onnx_pb.h REQUIRED)
find_library(TT_ONNX_PROTO_LIBRARY onnx_proto REQUIRED)
pkg_check_modules(PROTOBUF REQUIRED IMPORTED_TARGET protobuf)
add_library(tt_runtime_onnx STATIC ${CMAKE_CURRENT_SOURCE_DIR}/onnx_export.cc)
target_link_libraries(tt_runtime_onnx PUBLIC tt_runtime PRIVATE tt_warnings)
target_include_directories(tt_runtime_onnx SYSTEM PRIVATE ${TT_ONNX_INCLUDE})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/onnx_export.cc PROPERTIES
  COMPILE_DEFINITIONS "ONNX_ML=1;ONNX_NAMESPACE=onnx")
target_link_libraries(tt_runtime_onnx PRIVATE ${TT_ONNX_PROTO_LIBRARY} PkgConfig::PROTOBUF)
