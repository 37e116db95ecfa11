# shadelab::scene: scene files (nlohmann-json), shaders by name, rendering a scene, and
# image files (OpenImageIO). Both libraries stay private: a program linking this gets
# the scene API, not their headers.
find_package(nlohmann_json CONFIG REQUIRED)
# OpenImageIO through its pkg-config file: Debian 12's OpenImageIOConfig.cmake names
# /usr/include/opencv4, which only exists with OpenCV installed, and CMake refuses the
# target without it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

add_library(shadelab_scene src/scene_file.cpp src/shader_registry.cpp src/render.cpp
            src/image_io.cpp src/plugin.cpp)
add_library(shadelab::scene ALIAS shadelab_scene)
target_include_directories(shadelab_scene PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(shadelab_scene
  PUBLIC shadelab::pipeline shadelab::shaders shadelab::mesh
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::OIIO ${CMAKE_DL_LIBS}
          $<BUILD_INTERFACE:shadelab_options>)
set_target_properties(shadelab_scene PROPERTIES EXPORT_NAME scene VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
