# geometry/: the vertex stage (the kernel's vertex entry over the referenced vertices, clip
# codes, window positions), primitive assembly with the provoking vertex, clipping, and the
# viewport transform with its snapping to fixed point. Internal (src/), on core/.
add_library(shadelab_geometry OBJECT src/clipping.cpp src/vertex_stage.cpp)
target_include_directories(shadelab_geometry INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
                           PRIVATE src)
target_link_libraries(shadelab_geometry PUBLIC shadelab_core PRIVATE shadelab_options)
