find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per source folder; tests/<folder>/*_test.cc.
file(GLOB TT_RENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*_test.cc)
add_executable(render_tests ${TT_RENDER_TESTS})
target_link_libraries(render_tests PRIVATE tt_cli tt_render tt_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(render_tests PRIVATE
  TT_SHARED_DIR="${TT_SHARED_DIR}" TT_ASSET_CACHE="${TT_ASSET_CACHE}"
  TT_CLI_BINARY="${CMAKE_BINARY_DIR}/bin/transteleop" TT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(render_tests transteleop)
tt_precompile(render_tests <gtest/gtest.h>)
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

file(GLOB_RECURSE TT_TRAIN_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/train/*_test.cc)
if(TT_TRAIN_TESTS)
  add_executable(train_tests ${TT_TRAIN_TESTS})
  target_link_libraries(train_tests PRIVATE tt_train tt_warnings GTest::gtest GTest::gtest_main)
  target_compile_definitions(train_tests PRIVATE TT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    TT_CLI_BINARY="${CMAKE_BINARY_DIR}/bin/transteleop")
  add_dependencies(train_tests transteleop)
  tt_precompile(train_tests <gtest/gtest.h>)
  gtest_discover_tests(train_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()

file(GLOB_RECURSE TT_DATASET_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dataset/*_test.cc)
if(TT_DATASET_TESTS)
  add_executable(dataset_tests ${TT_DATASET_TESTS})
  target_link_libraries(dataset_tests PRIVATE tt_cli tt_dataset tt_warnings GTest::gtest GTest::gtest_main)
  target_compile_definitions(dataset_tests PRIVATE
    TT_SHARED_DIR="${TT_SHARED_DIR}" TT_ASSET_CACHE="${TT_ASSET_CACHE}"
    TT_CLI_BINARY="${CMAKE_BINARY_DIR}/bin/transteleop" TT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_dependencies(dataset_tests transteleop)
  tt_precompile(dataset_tests <gtest/gtest.h>)
  gtest_discover_tests(dataset_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()
