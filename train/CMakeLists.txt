# train/: tensors, layers with explicit backprop, losses, optimizers, fast kernels (issue 4).
file(GLOB_RECURSE TT_TRAIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(TT_TRAIN_SOURCES)
  add_library(tt_train STATIC ${TT_TRAIN_SOURCES})
  target_include_directories(tt_train PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(tt_train PUBLIC tt_render Eigen3::Eigen Threads::Threads PRIVATE tt_warnings)
endif()
