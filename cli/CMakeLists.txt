file(GLOB TT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(transteleop ${TT_CLI_SOURCES})
target_link_libraries(transteleop PRIVATE tt_render tt_warnings)
set_target_properties(transteleop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
