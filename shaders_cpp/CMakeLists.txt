# shadelab::shaders: stateless C++ shaders on the core's interface (header-only).
add_library(shadelab_shaders INTERFACE)
add_library(shadelab::shaders ALIAS shadelab_shaders)
target_include_directories(shadelab_shaders INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
set_target_properties(shadelab_shaders PROPERTIES EXPORT_NAME shaders)
target_link_libraries(shadelab_shaders INTERFACE shadelab::pipeline)
# xsimd (header-only, from Debian's libxsimd-dev) gives the quad-at-once shaders their
# SIMD lanes; the core itself does not use it. Only its headers are used: Debian's
# xsimdConfig.cmake links an `xtl` library that libxsimd-dev does not install.
find_path(XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED)
target_include_directories(shadelab_shaders SYSTEM INTERFACE
  $<BUILD_INTERFACE:${XSIMD_INCLUDE_DIR}>)
