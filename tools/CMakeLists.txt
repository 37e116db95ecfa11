# Command-line programs. Image output uses OpenImageIO through its pkg-config file:
# Debian 12's OpenImageIOConfig.cmake names /usr/include/opencv4, which only exists with
# OpenCV installed, and CMake refuses the target without it (../shared/design/LIBRARIES.md).
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
set(SHADELAB_OIIO PkgConfig::OIIO)

add_library(shadelab_image_output STATIC image_output.cpp)
target_include_directories(shadelab_image_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(shadelab_image_output PUBLIC shadelab::core PRIVATE ${SHADELAB_OIIO} shadelab_options)

add_executable(shadelab-demo demo.cpp)
target_link_libraries(shadelab-demo PRIVATE shadelab::core shadelab::shaders shadelab::mesh
                      shadelab_image_output shadelab_options)

# llvmpipe_check: renders the same scenes with Mesa's llvmpipe (EGL, surfaceless) and with
# shadelab and compares them pixel by pixel. A developer's tool, off by default: it needs
# Mesa's EGL and GL development files (libegl-dev, libgl-dev) and an llvmpipe driver.
option(SHADELAB_BUILD_LLVMPIPE_CHECK "Build tools/llvmpipe_check (needs EGL and GL)" OFF)
if(SHADELAB_BUILD_LLVMPIPE_CHECK)
  pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
  pkg_check_modules(GL REQUIRED IMPORTED_TARGET gl)
  add_executable(llvmpipe_check llvmpipe_check.cpp)
  target_link_libraries(llvmpipe_check PRIVATE shadelab::core PkgConfig::EGL PkgConfig::GL shadelab_options)
endif()
