# render/ (on core/): robot and human hand models, OSMesa depth renderer, sensor noise, hand crop.
file(GLOB TT_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(tt_render STATIC ${TT_RENDER_SOURCES})
target_include_directories(tt_render PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tt_render
  PUBLIC tt_core Eigen3::Eigen tt_opencv yaml-cpp Threads::Threads
  PRIVATE tt_warnings PkgConfig::OSMESA PkgConfig::ASSIMP PkgConfig::URDFDOM)
target_compile_definitions(tt_render PRIVATE TT_ASSET_CACHE="${TT_ASSET_CACHE}")
tt_precompile(tt_render)
