# libFuzzer targets (clang; the `fuzz` preset builds them with AddressSanitizer and
# UndefinedBehaviorSanitizer, tools/fuzz.sh runs them): the scene-file parser, the mesh
# loaders, and the rasterizer with its invariants. corpus/TARGET holds each seed corpus
# and every reproducer a run has found. The preset compiles at -O1 -g1, as the asan preset
# does: the three targets built in 174 s against 236 s at -O2 -g1, and the CI replay took
# about as long (126 against 121 s, from a scratch corpus of 900 inputs).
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
shadelab_fuzzer(fuzz_rasterizer LIBS shadelab::pipeline shadelab::shaders shadelab_internals GTest::gtest)
target_include_directories(fuzz_rasterizer PRIVATE ${PROJECT_SOURCE_DIR}/tests)
