# pipeline/: the Renderer, which validates and plans a draw and runs the stages in order.
# The library shadelab::pipeline holds it and the folders below it (core, geometry, raster,
# fragment); it depends on GLM and the C++ threads (pthreads) only. Its public headers are
# core/include and include/ here; the stages' headers stay in their folders' src/.
set(stages shadelab_core shadelab_geometry shadelab_raster shadelab_fragment)
add_library(shadelab_pipeline src/renderer.cpp)
foreach(stage IN LISTS stages)
  target_sources(shadelab_pipeline PRIVATE $<TARGET_OBJECTS:${stage}>)
endforeach()
add_library(shadelab::pipeline ALIAS shadelab_pipeline)
target_include_directories(shadelab_pipeline
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/core/include>
         $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
         $<INSTALL_INTERFACE:include>
  PRIVATE $<TARGET_PROPERTY:shadelab_fragment,INTERFACE_INCLUDE_DIRECTORIES>)
find_package(Threads REQUIRED)
target_link_libraries(shadelab_pipeline PUBLIC glm::glm Threads::Threads
                      PRIVATE $<BUILD_INTERFACE:shadelab_options>)
target_compile_features(shadelab_pipeline PUBLIC cxx_std_20)
# A program instantiates its shaders' kernels (core/include/shadelab/core/shader.h), so it
# must round as the library does: no contraction of a * b + c into fma.
target_compile_options(shadelab_pipeline INTERFACE -ffp-contract=off)
set_target_properties(shadelab_pipeline PROPERTIES EXPORT_NAME pipeline
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

# The stages' headers, for what is built here and tests them from inside (tests/,
# crosscheck/): never installed.
add_library(shadelab_internals INTERFACE)
target_include_directories(shadelab_internals INTERFACE
  $<BUILD_INTERFACE:$<TARGET_PROPERTY:shadelab_fragment,INTERFACE_INCLUDE_DIRECTORIES>>)
