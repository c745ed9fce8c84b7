# runtime/: the robot side: the frozen model file (.ttm), its export from a generator's named
# tensors, the single-frame inference engine and the hand teleop pipeline. On core/, render/ and
# nn/ only: it never links the trainer, the dataset factory or the evaluation.
file(GLOB_RECURSE TT_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(tt_runtime STATIC ${TT_RUNTIME_SOURCES})
target_include_directories(tt_runtime PUBLIC ${CMAKE_SOURCE_DIR})
tt_precompile(tt_runtime)
target_link_libraries(tt_runtime PUBLIC tt_nn tt_render tt_core Eigen3::Eigen PRIVATE tt_warnings)
