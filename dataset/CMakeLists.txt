# dataset/ (on core/, render/): human pose sources, IK retargeting (Ceres), paired HDF5 shards, generation (issue 3).
find_package(Ceres REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
file(GLOB_RECURSE TT_DATASET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(TT_DATASET_SOURCES)
  add_library(tt_dataset STATIC ${TT_DATASET_SOURCES})
  target_include_directories(tt_dataset PUBLIC ${CMAKE_SOURCE_DIR})
  target_include_directories(tt_dataset SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
  target_link_libraries(tt_dataset PUBLIC tt_render tt_core Ceres::ceres ${HDF5_C_LIBRARIES} PRIVATE tt_warnings)
  tt_precompile(tt_dataset)
endif()

# The source revision stored in every shard's attributes (read at configure time).
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE TT_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT TT_GIT_DESCRIBE)
  set(TT_GIT_DESCRIBE unknown)
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/shard_format.cc PROPERTIES
                            COMPILE_DEFINITIONS TT_SOURCE_REVISION="${TT_GIT_DESCRIBE}")
