# shadelab::mesh: meshes as vertex attributes and indices. Procedural shapes, the mesh file
# loader (Assimp and nlohmann-json, both private: a program linking this gets the mesh API,
# not their headers; shadelab::pipeline never sees them) and the paths of the project's assets.
find_package(assimp CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
add_library(shadelab_mesh src/mesh.cpp src/procedural.cpp src/load_mesh.cpp src/isolated_import.cpp src/file_checks.cpp
            src/assets.cpp)
add_library(shadelab::mesh ALIAS shadelab_mesh)
target_include_directories(shadelab_mesh PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                           $<INSTALL_INTERFACE:include>)
target_link_libraries(shadelab_mesh PUBLIC shadelab::pipeline
                      PRIVATE assimp::assimp nlohmann_json::nlohmann_json $<BUILD_INTERFACE:shadelab_options>)
set_target_properties(shadelab_mesh PROPERTIES EXPORT_NAME mesh VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# data_dir() finds assets/ and scenes/ in this source tree, or installed (assets.h).
include(GNUInstallDirs)
target_compile_definitions(shadelab_mesh PRIVATE SHADELAB_DATA_DIR_BUILD="${PROJECT_SOURCE_DIR}"
                           SHADELAB_DATA_DIR_INSTALL="${CMAKE_INSTALL_FULL_DATADIR}/shadelab")

# shadelab-import: the program load_mesh imports in (src/isolated_import.h). The library
# finds it by the paths compiled in (this build's, then the installed one) or by
# $SHADELAB_IMPORT_HELPER; every program here that loads meshes depends on it.
include(GNUInstallDirs)
# The helper compiles the import protocol itself: in a shared build the library exports
# its public API only, and the protocol is not part of it.
add_executable(shadelab_import tools/import_helper.cpp src/isolated_import.cpp)
target_include_directories(shadelab_import PRIVATE src)
target_link_libraries(shadelab_import PRIVATE shadelab_mesh $<BUILD_INTERFACE:shadelab_options>)
set_target_properties(shadelab_import PROPERTIES OUTPUT_NAME shadelab-import)
set(SHADELAB_IMPORT_HELPER_INSTALL
    "${CMAKE_INSTALL_FULL_LIBEXECDIR}/shadelab/shadelab-import")
foreach(target shadelab_mesh shadelab_import)
  target_compile_definitions(${target} PRIVATE
    SHADELAB_IMPORT_HELPER_BUILD="$<TARGET_FILE:shadelab_import>"
    SHADELAB_IMPORT_HELPER_INSTALL="${SHADELAB_IMPORT_HELPER_INSTALL}")
endforeach()
