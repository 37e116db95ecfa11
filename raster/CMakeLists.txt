# The rasterizer's compiled half (setup and binning); it is part of shadelab::core.
target_sources(shadelab_core PRIVATE src/tile_bins.cpp src/triangle_setup.cpp)
