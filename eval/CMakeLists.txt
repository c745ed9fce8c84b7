# eval/: the paper's metrics of a run's predictions (train/loop/predict.h), their bootstrap
# intervals and the metrics CSV. On train/ (the predictions' types) and render/ (the robot's
# forward kinematics for the keypoint metric).
file(GLOB_RECURSE TT_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(tt_eval STATIC ${TT_EVAL_SOURCES})
target_include_directories(tt_eval PUBLIC ${CMAKE_SOURCE_DIR})
tt_precompile(tt_eval)
target_link_libraries(tt_eval PUBLIC tt_train tt_dataset tt_plot tt_render tt_core Eigen3::Eigen PRIVATE tt_warnings)
