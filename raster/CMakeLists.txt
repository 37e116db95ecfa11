# raster/: the primitive stage (assembly, clipping, setup and binning of each chunk of
# primitives), triangle setup in fixed point, binning into tiles, and the tile walk that
# hands batches of 2x2 quads on. Internal (src/), on geometry/.
add_library(shadelab_raster OBJECT src/primitive_stage.cpp src/tile_bins.cpp src/triangle_setup.cpp)
target_include_directories(shadelab_raster INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
                           PRIVATE src)
target_link_libraries(shadelab_raster PUBLIC shadelab_geometry PRIVATE shadelab_options)
