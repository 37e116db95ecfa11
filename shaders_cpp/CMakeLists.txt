# shadelab::shaders: stateless C++ shaders on the core's interface (header-only).
add_library(shadelab_shaders INTERFACE)
add_library(shadelab::shaders ALIAS shadelab_shaders)
target_include_directories(shadelab_shaders INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(shadelab_shaders INTERFACE shadelab::core)
