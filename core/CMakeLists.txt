# core/: what every stage shares and the API types (include/shadelab/core): types, state,
# vertex input, the shader kernel and C++ shaders, framebuffer, statistics, traces, the
# memory budget; and, internal (src/), the thread pool and the floating-point mode. An
# object library: shadelab::pipeline (../pipeline) holds its code. Its headers are the
# bottom layer: they include nothing of the other folders.
add_library(shadelab_core OBJECT
  src/framebuffer.cpp
  src/kernel.cpp
  src/memory_budget.cpp
  src/state.cpp
  src/thread_pool.cpp
  src/trace.cpp
  src/types.cpp)
target_include_directories(shadelab_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
  PRIVATE src)
find_package(Threads REQUIRED)
target_link_libraries(shadelab_core PUBLIC glm::glm Threads::Threads PRIVATE shadelab_options)
target_compile_features(shadelab_core PUBLIC cxx_std_20)
