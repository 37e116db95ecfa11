# libFuzzer targets (clang; the `fuzz` preset builds them with AddressSanitizer and
# UndefinedBehaviorSanitizer, tools/fuzz.sh runs them): the scene-file parser, the mesh
# loaders, and the rasterizer with its invariants. corpus/TARGET holds each seed corpus
# and every reproducer a run has found.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SHADELAB_BUILD_FUZZERS needs clang (libFuzzer): use the fuzz preset")
endif()
find_package(GTest CONFIG REQUIRED)

function(shadelab_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} shadelab_options)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

shadelab_fuzzer(fuzz_scene_file LIBS shadelab::scene)
shadelab_fuzzer(fuzz_mesh LIBS shadelab::mesh)
shadelab_fuzzer(fuzz_rasterizer LIBS shadelab::core shadelab::shaders GTest::gtest)
target_include_directories(fuzz_rasterizer PRIVATE ${PROJECT_SOURCE_DIR}/tests)
