# shadelab::core: the pipeline (this folder) and the rasterizer (../raster). Depends on
# GLM and the C++ threads (pthreads) only, so a program can link the rasterizer alone.
add_library(shadelab_core
  src/clipping.cpp
  src/fragment_stage.cpp
  src/framebuffer.cpp
  src/primitive_stage.cpp
  src/renderer.cpp
  src/thread_pool.cpp
  src/trace.cpp
  src/types.cpp
  src/vertex_stage.cpp)
add_library(shadelab::core ALIAS shadelab_core)
target_include_directories(shadelab_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/raster/include>)
find_package(Threads REQUIRED)
target_link_libraries(shadelab_core PUBLIC glm::glm Threads::Threads PRIVATE shadelab_options)
target_compile_features(shadelab_core PUBLIC cxx_std_20)
