find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per source folder (tests/<folder>/**/*_test.cc), each linking its folder's
# library and what that stands on, so a test binary shows what its folder needs: core_tests and
# nn_tests link no render/, dataset/ or train/ code.
function(tt_test_binary name folder)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  # core/plot/ links PLplot (tt_plot) and has its own binary, so core_tests stays on tt_core.
  if(folder STREQUAL "core")
    list(FILTER sources EXCLUDE REGEX "/core/plot/")
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} tt_warnings GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TT_SHARED_DIR="${TT_SHARED_DIR}" TT_ASSET_CACHE="${TT_ASSET_CACHE}"
    TT_CLI_BINARY="${CMAKE_BINARY_DIR}/bin/transteleop" TT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(name MATCHES "^(core|plot|nn)_tests$")
    tt_precompile_std(${name} <gtest/gtest.h>)
  else()
    tt_precompile(${name} <gtest/gtest.h>)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endfunction()

tt_test_binary(core_tests core tt_core)
tt_test_binary(plot_tests core/plot tt_plot tt_opencv)  # OpenCV reads the PNGs back
tt_test_binary(nn_tests nn tt_nn)
# Whether the kernels were built for this CPU (-march=native): the one test that checks it.
set_source_files_properties(nn/kernels/native_build_test.cc
  PROPERTIES COMPILE_DEFINITIONS TT_NATIVE_BUILD=$<BOOL:${TT_NATIVE}>)
tt_test_binary(render_tests render tt_render tt_cli)
add_dependencies(render_tests transteleop)
tt_test_binary(dataset_tests dataset tt_dataset tt_cli)
add_dependencies(dataset_tests transteleop)
tt_test_binary(train_tests train tt_train)
add_dependencies(train_tests transteleop)
tt_test_binary(eval_tests eval tt_eval)
tt_test_binary(cli_tests cli tt_cli)
add_dependencies(cli_tests transteleop)
tt_test_binary(runtime_tests runtime tt_runtime_onnx tt_runtime)
add_dependencies(runtime_tests transteleop)


# The folder layering (scripts/check_layers.py): fails when a folder includes one above it or a
# sideways peer; the self-test proves the check reports planted breaks.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME LayeringCheck COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/scripts/check_layers.py ${CMAKE_SOURCE_DIR})
add_test(NAME LayeringCheckSelfTest COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/scripts/check_layers.py --self-test)

# The browser check (label "browser"): headless Chromium opens a self-contained page made from real
# core/plot figures and every image must load; on a page with two broken images the check must
# report exactly those two. Needs scripts/setup_browser.sh (playwright-core) and Debian chromium.
find_program(TT_NODE node)
add_executable(browser_report_page browser/make_report_page.cc)
target_link_libraries(browser_report_page PRIVATE tt_plot tt_warnings)
set(TT_BROWSER_DIR ${CMAKE_CURRENT_BINARY_DIR}/browser_pages)
add_test(NAME BrowserPages COMMAND browser_report_page ${TT_BROWSER_DIR})
add_test(NAME BrowserCheckReportLoads
         COMMAND ${TT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_html.mjs
                 ${TT_BROWSER_DIR}/report.html --min-images=3)
add_test(NAME BrowserCheckFailsOnBrokenImages
         COMMAND ${TT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/check_html.mjs
                 ${TT_BROWSER_DIR}/broken.html --min-images=5 --expect-broken=2)
set_tests_properties(BrowserPages PROPERTIES FIXTURES_SETUP browser_pages LABELS browser)
set_tests_properties(BrowserCheckReportLoads BrowserCheckFailsOnBrokenImages PROPERTIES
                     FIXTURES_REQUIRED browser_pages LABELS browser TIMEOUT 180)
# The evaluate command's own report in the browser: the real CLI generates, trains a tiny model,
# evaluates, and every figure of REPORT/report.html must load.
add_test(NAME BrowserEvaluateReport
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/browser/evaluate_report_e2e.sh
                 ${CMAKE_BINARY_DIR}/bin/transteleop ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/browser_evaluate)
set_tests_properties(BrowserEvaluateReport PROPERTIES LABELS browser TIMEOUT 600)

# The robot's runtime-only build (docs/runtime.md): configured, built and installed from this
# source tree, it must run a model the full build exported (label "install"; a Release-only check).
add_test(NAME RuntimeOnlyInstall
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/runtime_only_e2e.sh
                 ${CMAKE_BINARY_DIR}/bin/transteleop ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/runtime_only)
set_tests_properties(RuntimeOnlyInstall PROPERTIES LABELS install TIMEOUT 1500)
