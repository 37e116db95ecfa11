# `cmake --install`: the headers under include/shadelab/, the libraries, the command line,
# a CMake package with one component per library and pkg-config files.
#
#   find_package(shadelab 0.1 CONFIG REQUIRED COMPONENTS pipeline mesh scene)
#   target_link_libraries(app PRIVATE shadelab::scene)
#
# Components (each brings the ones it needs): pipeline (the renderer and every stage; GLM and
# threads only), shaders (the built-in shaders, header-only), mesh (procedural meshes and
# the Assimp loader), scene (scene files, shaders by name, plugins, image files) and
# crosscheck (the Embree ray-cast mode). No component list means all of them.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SHADELAB_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/shadelab)

install(DIRECTORY core/include/ pipeline/include/ shaders_cpp/include/ mesh/include/
                  scene/include/ crosscheck/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
install(FILES ${PROJECT_BINARY_DIR}/include/shadelab/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/shadelab COMPONENT development)

# One export set per component, so that a program asking for the pipeline finds nothing of
# the others' dependencies.
foreach(component pipeline shaders mesh scene crosscheck)
  install(TARGETS shadelab_${component} EXPORT shadelab-${component}-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  install(EXPORT shadelab-${component}-targets NAMESPACE shadelab::
          DESTINATION ${SHADELAB_INSTALL_CMAKEDIR} COMPONENT development)
endforeach()
if(TARGET shadelab)
  install(TARGETS shadelab RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
endif()
# The data data_dir() finds once the source tree is gone (mesh/include/shadelab/mesh/
# assets.h): the meshes, and the gallery's scenes, which refer to them as ../../assets.
install(DIRECTORY assets scenes DESTINATION ${CMAKE_INSTALL_DATADIR}/shadelab COMPONENT runtime)
# load_mesh's import process, where the library looks for it once installed.
install(TARGETS shadelab_import RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/shadelab
        COMPONENT runtime)

configure_package_config_file(cmake/shadelabConfig.cmake.in
  ${PROJECT_BINARY_DIR}/shadelabConfig.cmake INSTALL_DESTINATION ${SHADELAB_INSTALL_CMAKEDIR}
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR)
# Before 1.0 a minor version may change the API and the layout of what the templates
# instantiate: a program asks for 0.1 and gets 0.1.x only.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/shadelabConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/shadelabConfig.cmake
              ${PROJECT_BINARY_DIR}/shadelabConfigVersion.cmake
        DESTINATION ${SHADELAB_INSTALL_CMAKEDIR} COMPONENT development)

# pkg-config: shadelab (the pipeline) and shadelab-scene (scene, mesh, shaders, pipeline).
foreach(package shadelab shadelab-scene)
  configure_file(cmake/${package}.pc.in ${PROJECT_BINARY_DIR}/${package}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/${package}.pc
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT development)
endforeach()
