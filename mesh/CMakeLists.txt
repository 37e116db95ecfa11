# shadelab::mesh: meshes as vertex attributes and indices (procedural for now).
add_library(shadelab_mesh src/procedural.cpp)
add_library(shadelab::mesh ALIAS shadelab_mesh)
target_include_directories(shadelab_mesh PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(shadelab_mesh PUBLIC shadelab::core PRIVATE shadelab_options)
