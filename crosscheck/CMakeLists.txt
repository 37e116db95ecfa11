# shadelab::crosscheck: the Embree ray-cast mode that renders a draw a second, independent
# way, the comparison of the two frames, its heat map, and the scene-level cross-check.
# Embree and OpenImageIO (the heat map's legend text) stay private (their headers are not in
# the public ones), and the core does not depend on this.
find_package(embree 3 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
# OpenImageIO through its pkg-config file, as scene/CMakeLists.txt explains.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
add_library(shadelab_crosscheck src/ray_cast.cpp src/compare.cpp src/heat_map.cpp
            src/scene_crosscheck.cpp src/probe.cpp)
add_library(shadelab::crosscheck ALIAS shadelab_crosscheck)
target_include_directories(shadelab_crosscheck PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(shadelab_crosscheck
  PUBLIC shadelab::pipeline shadelab::scene nlohmann_json::nlohmann_json
  PRIVATE embree PkgConfig::OIIO $<BUILD_INTERFACE:shadelab_options>)
# The GL rules the ray cast shares with the rasterizer's geometry (primitive assembly, the
# fixed-point sample shift) and the floating-point mode: geometry's and core's internals.
target_include_directories(shadelab_crosscheck PRIVATE
  $<BUILD_INTERFACE:$<TARGET_PROPERTY:shadelab_geometry,INTERFACE_INCLUDE_DIRECTORIES>>)
set_target_properties(shadelab_crosscheck PROPERTIES EXPORT_NAME crosscheck VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
