# The subcommands live in a library so tests can call them; main.cc is only the dispatcher.
# The runtime-only build (TT_RUNTIME_ONLY) keeps the runtime subcommands (infer, hand) only.
if(TT_RUNTIME_ONLY)
  set(TT_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/args.cc ${CMAKE_CURRENT_SOURCE_DIR}/cmd_infer.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/cmd_hand.cc)
  add_library(tt_cli STATIC ${TT_CLI_SOURCES})
  target_link_libraries(tt_cli PUBLIC tt_runtime tt_nn tt_render tt_core PRIVATE tt_warnings)
  target_compile_definitions(tt_cli PUBLIC TT_RUNTIME_ONLY=1)
else()
  file(GLOB TT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  list(REMOVE_ITEM TT_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
  add_library(tt_cli STATIC ${TT_CLI_SOURCES})
  target_link_libraries(tt_cli PUBLIC tt_eval tt_train tt_dataset tt_runtime_onnx tt_runtime tt_nn tt_render tt_core
                        PRIVATE tt_warnings)
endif()
tt_precompile(tt_cli)
add_executable(transteleop main.cc)
target_link_libraries(transteleop PRIVATE tt_cli tt_warnings)
set_target_properties(transteleop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
