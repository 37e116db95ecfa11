# test_conformance_llvmpipe: scenes drawn by Mesa's llvmpipe (EGL, surfaceless, through
# gl/llvmpipe_context.h) and by shadelab, compared pixel by pixel, each known difference
# listed in expectations.txt (read at run time: editing it needs no rebuild). Label
# "llvmpipe", one ctest test per scene. Built where EGL's and GL's development files are; at
# run time every test is skipped, with the reason, where no llvmpipe context can be made.
if(NOT TARGET shadelab_llvmpipe_context)
  return()  # gl/CMakeLists.txt has said why
endif()
add_executable(test_conformance_llvmpipe
  coverage.cpp provoking_vertex.cpp interpolation.cpp facing.cpp clipping.cpp viewport_exit.cpp
  multisample.cpp multisample_gl.cpp sample_shading.cpp conformance.cpp comparison.cpp expectations.cpp gl_render.cpp references.cpp
  scene.cpp)
target_link_libraries(test_conformance_llvmpipe PRIVATE shadelab::pipeline shadelab_llvmpipe_context
                      GTest::gtest_main shadelab_options)
target_include_directories(test_conformance_llvmpipe PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(test_conformance_llvmpipe PRIVATE
  SHADELAB_CONFORMANCE_EXPECTATIONS="${CMAKE_CURRENT_SOURCE_DIR}/expectations.txt")
gtest_discover_tests(test_conformance_llvmpipe DISCOVERY_TIMEOUT 60 PROPERTIES LABELS llvmpipe)
