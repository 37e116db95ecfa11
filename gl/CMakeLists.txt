# shadelab_llvmpipe_context: the header that makes an OpenGL 4.5 core context on Mesa's
# llvmpipe (llvmpipe_context.h), for the programs that compare shadelab with llvmpipe
# (tests/conformance) or time llvmpipe (tools/llvmpipe_bench). Not part of the library and
# not installed. Without EGL's and GL's development files neither program is built.
find_package(PkgConfig REQUIRED)
pkg_check_modules(EGL QUIET IMPORTED_TARGET egl)
pkg_check_modules(GL QUIET IMPORTED_TARGET gl)
if(EGL_FOUND AND GL_FOUND)
  add_library(shadelab_llvmpipe_context INTERFACE)
  target_include_directories(shadelab_llvmpipe_context INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(shadelab_llvmpipe_context INTERFACE PkgConfig::EGL PkgConfig::GL)
else()
  message(STATUS "pkg-config finds no EGL or GL development files (Debian's libegl-dev and "
                 "libgl-dev, which tools/setup.sh installs): the llvmpipe conformance suite "
                 "(tests/conformance) and tools/llvmpipe_bench are not built")
endif()
