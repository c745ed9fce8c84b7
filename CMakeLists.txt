cmake_minimum_required(VERSION 3.22)
project(transteleop LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TT_WERROR "Treat warnings as errors on project targets" ON)
option(TT_NATIVE "Tune for the build machine (-march=native)" ON)
option(TT_PCH "Precompile the standard library, Eigen and GoogleTest headers" ON)
# The robot's computer: only core/, render/, nn/, runtime/ and a `transteleop` with the runtime
# subcommands (infer, hand), without the trainer, the dataset factory, the evaluation, MPI, ONNX
# or the tests (docs/runtime.md). `cmake --install` puts it and configs/runtime/ in the prefix.
option(TT_RUNTIME_ONLY "Build only the runtime and its CLI subcommands" OFF)

if(TT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# The sanitizer build keeps -march=native too: the AVX2 and AVX-512 kernel paths are the ones the
# Release build runs, so they are the ones ASan and UBSan must see.
if(TT_NATIVE)
  add_compile_options(-march=native)
endif()

# Project-wide warning flags, applied per target so third-party headers stay quiet (-isystem).
add_library(tt_warnings INTERFACE)
target_compile_options(tt_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)
if(TT_WERROR)
  target_compile_options(tt_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Precompiled headers: parsing the standard library and Eigen (and GoogleTest in the test
# binaries) was about half of every translation unit's compile time. tt_precompile(target [extra
# headers]) gives a target its own precompiled header (one per target, so flags always match).
set(TT_PCH_STD_HEADERS <algorithm> <array> <cmath> <cstdint> <cstdio> <cstring> <filesystem>
    <fstream> <functional> <map> <memory> <random> <sstream> <string> <vector>)
# tt_precompile_std: the standard headers only, for core/ and nn/, which do not use Eigen.
function(tt_precompile_std target)
  if(TT_PCH)
    target_precompile_headers(${target} PRIVATE ${TT_PCH_STD_HEADERS} ${ARGN})
  endif()
endfunction()
function(tt_precompile target)
  tt_precompile_std(${target} <Eigen/Core> <Eigen/Geometry> ${ARGN})
endfunction()
# Debian splits OpenCV; only core/imgproc/imgcodecs are installed (libopencv-dev would pull ~190
# packages and is the only one shipping OpenCVConfig.cmake), so the target is declared here.
find_path(TT_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(tt_opencv INTERFACE)
target_include_directories(tt_opencv SYSTEM INTERFACE ${TT_OPENCV_INCLUDE})
foreach(module core imgproc imgcodecs)
  find_library(TT_OPENCV_${module} opencv_${module} REQUIRED)
  target_link_libraries(tt_opencv INTERFACE ${TT_OPENCV_${module}})
endforeach()
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)

# Where the fetched third-party assets (the WebXR hand meshes) live; setup.sh fills it.
set(TT_ASSET_CACHE "${CMAKE_SOURCE_DIR}/.cache/assets" CACHE PATH "Fetched asset cache")
set(TT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Team shared/ folder with test assets")

add_subdirectory(core)
add_subdirectory(render)
add_subdirectory(nn)
add_subdirectory(runtime)
if(NOT TT_RUNTIME_ONLY)
  add_subdirectory(dataset)
  add_subdirectory(train)
  add_subdirectory(eval)
endif()
add_subdirectory(cli)

install(TARGETS transteleop RUNTIME DESTINATION bin)
install(DIRECTORY configs/runtime DESTINATION share/transteleop/configs)

if(NOT TT_RUNTIME_ONLY)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
