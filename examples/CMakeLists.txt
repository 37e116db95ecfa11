# The examples, built in the tree (the root CMakeLists.txt adds this folder) or as a
# project of their own against an installed shadelab:
#
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/where/shadelab/is/installed
#   cmake --build build-examples && ctest --test-dir build-examples
#
# Each example runs as a test, and its image is checked pixel by pixel (check_image).
cmake_minimum_required(VERSION 3.25)
if(NOT TARGET shadelab::pipeline)
  project(shadelab_examples LANGUAGES CXX)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  find_package(shadelab 0.1 CONFIG REQUIRED COMPONENTS pipeline shaders mesh scene)
  enable_testing()
endif()
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

# 1. One triangle: the pipeline's API (vertex buffer, shader, framebuffer, draw), and the
#    scene library's image writer.
add_executable(example_triangle triangle.cpp)
target_link_libraries(example_triangle PRIVATE shadelab::pipeline shadelab::shaders shadelab::scene)

# 2. The bunny with a shader written in the example (hemisphere lighting).
add_executable(example_bunny bunny.cpp)
if(TARGET shadelab_import)  # in the project's tree: load_mesh imports in its helper
  add_dependencies(example_bunny shadelab_import)
endif()
target_link_libraries(example_bunny PRIVATE shadelab::scene shadelab::mesh shadelab::shaders)

# 3. A shader plugin: `shadelab render --plugin libexample_toon_plugin.so scene.json`.
#    It draws at the library's speed when compiled for the CPU the library was built for:
#    -march=native, as SHADELAB_NATIVE (the default) builds it. That takes an optimized
#    build: GCC 12 cannot compile xsimd's AVX-512 code at -O0.
add_library(example_toon_plugin MODULE plugin/toon_plugin.cpp)
target_link_libraries(example_toon_plugin PRIVATE shadelab::scene shadelab::shaders)
if(NOT DEFINED SHADELAB_NATIVE OR SHADELAB_NATIVE)
  target_compile_options(example_toon_plugin PRIVATE -march=native)
endif()

# Reads a pixel of an image file and compares it with what the example should have drawn.
add_executable(example_check_image check_image.cpp)
target_link_libraries(example_check_image PRIVATE PkgConfig::OIIO)

set(out ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME example_triangle COMMAND example_triangle ${out}/triangle.png)
set_tests_properties(example_triangle PROPERTIES FIXTURES_SETUP triangle_image)
# The centroid (image pixel 128, 159) is a third of each vertex colour: 0.333 -> 85; a
# corner is the clear colour, 0.1 -> 26.
add_test(NAME example_triangle_centroid
         COMMAND example_check_image ${out}/triangle.png 128 159 85 85 85)
add_test(NAME example_triangle_background
         COMMAND example_check_image ${out}/triangle.png 0 0 26 26 26)
set_tests_properties(example_triangle_centroid example_triangle_background PROPERTIES
                     FIXTURES_REQUIRED triangle_image)

add_test(NAME example_bunny COMMAND example_bunny ${out}/bunny.png)
set_tests_properties(example_bunny PROPERTIES FIXTURES_SETUP bunny_image)
# The corner is the background; the centre is the bunny, lit by the sky (not background).
add_test(NAME example_bunny_background COMMAND example_check_image ${out}/bunny.png 0 0 0 0 0)
add_test(NAME example_bunny_lit COMMAND example_check_image ${out}/bunny.png 200 180 --not 0 0 0)
set_tests_properties(example_bunny_background example_bunny_lit PROPERTIES
                     FIXTURES_REQUIRED bunny_image)
