# core/: the ground floor every other folder stands on: errors, the config reader, closest-name
# matching, CRC-32, the thread pool, the seeded RNG, the progress bar. Standard library and
# yaml-cpp only.
file(GLOB TT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(tt_core STATIC ${TT_CORE_SOURCES})
target_include_directories(tt_core PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(tt_core PUBLIC yaml-cpp Threads::Threads PRIVATE tt_warnings)
tt_precompile_std(tt_core)

# tt_plot: the figures (core/plot/), on PLplot (Debian libplplot-dev, PNGs through the cairo
# driver of plplot-driver-cairo). A target of its own so tt_core and whatever links only it
# stay free of PLplot.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
add_library(tt_plot STATIC ${CMAKE_CURRENT_SOURCE_DIR}/plot/plot.cc)
target_link_libraries(tt_plot PUBLIC tt_core PRIVATE PkgConfig::PLPLOT tt_warnings)
tt_precompile_std(tt_plot)
