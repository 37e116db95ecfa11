# shadelab::core: the pipeline (this folder) and the rasterizer (../raster). Depends on
# GLM and the C++ threads (pthreads) only, so a program can link the rasterizer alone.
add_library(shadelab_core
  src/clipping.cpp
  src/fragment_stage.cpp
  src/kernel.cpp
  src/framebuffer.cpp
  src/memory_budget.cpp
  src/primitive_stage.cpp
  src/renderer.cpp
  src/thread_pool.cpp
  src/trace.cpp
  src/types.cpp
  src/vertex_stage.cpp)
add_library(shadelab::core ALIAS shadelab_core)
target_include_directories(shadelab_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/raster/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)
target_link_libraries(shadelab_core PUBLIC glm::glm Threads::Threads
                      PRIVATE $<BUILD_INTERFACE:shadelab_options>)
target_compile_features(shadelab_core PUBLIC cxx_std_20)
# A program instantiates the pipeline's templates with its own shaders, so it must round
# as the library does: no contraction of a * b + c into fma (cmake/ShadelabWarnings.cmake).
target_compile_options(shadelab_core INTERFACE -ffp-contract=off)
set_target_properties(shadelab_core PROPERTIES EXPORT_NAME core OUTPUT_NAME shadelab_core
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
