cmake_minimum_required(VERSION 3.25)
project(shadelab VERSION 0.1.0 DESCRIPTION "A GL-exact software rendering pipeline simulator"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build the libraries as shared objects (static by default)" OFF)
# Hidden unless a public header says otherwise (shadelab/api.h): a shared build exports the
# public API only. Position-independent code throughout, so that a shader plugin (a shared
# object, docs/api.md) can link the static libraries too.
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(SHADELAB_NATIVE "Compile for the building machine's CPU (-march=native)" ON)
set(SHADELAB_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address,undefined' or 'thread'")
option(SHADELAB_BUILD_TESTS "Build the tests" ON)
option(SHADELAB_BUILD_BENCH "Build the benchmarks" ON)
option(SHADELAB_BUILD_TOOLS "Build the command-line tools" ON)
option(SHADELAB_BUILD_FUZZERS "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

include(cmake/ShadelabWarnings.cmake)

find_package(glm CONFIG REQUIRED)

# shadelab/version.h, generated into the build tree and installed with the headers.
configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/include/shadelab/version.h @ONLY)

# The pipeline's folders, each a layer on the ones before it (tools/check_layers.py).
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(raster)
add_subdirectory(fragment)
add_subdirectory(pipeline)
add_subdirectory(shaders_cpp)
add_subdirectory(mesh)
add_subdirectory(scene)
add_subdirectory(crosscheck)
add_subdirectory(gl)
if(SHADELAB_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(SHADELAB_BUILD_TESTS)
  enable_testing()
endif()
# Before tests/: the command-line tests load the example plugin.
option(SHADELAB_BUILD_EXAMPLES "Build examples/ in the tree" ON)
if(SHADELAB_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SHADELAB_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(SHADELAB_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
if(SHADELAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(cmake/ShadelabInstall.cmake)
