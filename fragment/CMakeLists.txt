# fragment/: the fragment stage, one batch of quads at a time: interpolate, early depth,
# shade (the kernel's fragment entry), late tests, write. Internal (src/), on raster/.
add_library(shadelab_fragment OBJECT src/fragment_stage.cpp)
target_include_directories(shadelab_fragment INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
                           PRIVATE src)
target_link_libraries(shadelab_fragment PUBLIC shadelab_raster PRIVATE shadelab_options)
