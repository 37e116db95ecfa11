find_package(GTest CONFIG REQUIRED)
include(GoogleTest)

# One executable per area, so ctest runs them in parallel and a failure names its area.
# shadelab_test(NAME [LABELS label] [COST seconds] [LIBS targets...]): tests/NAME.cpp as one
# executable, its tests labelled NAME unless a label is given. The label "threading" marks
# the tests the ThreadSanitizer stage runs. COST is about the longest of its tests' seconds
# under AddressSanitizer (bench_report's, which runs only in Release, its seconds there),
# set by hand from this VM's times: ctest starts the costliest tests first, but on a clean
# clone it has no record of their times and would start them in the order they are
# declared, so the cross-check's (151 s) began last and ran on one core while the other
# idled.

function(shadelab_test name)
  cmake_parse_arguments(ARG "" "COST" "LABELS;LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE shadelab::pipeline shadelab::shaders shadelab::mesh
                        shadelab_internals ${ARG_LIBS} GTest::gtest_main shadelab_options)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(${name} shadelab_import)  # load_mesh runs its imports in it
  # One label per test (a list does not survive gtest_discover_tests' PROPERTIES).
  set(label ${name})
  if(ARG_LABELS)
    set(label ${ARG_LABELS})
  endif()
  set(cost 0)
  if(ARG_COST)
    set(cost ${ARG_COST})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label} COST ${cost})
endfunction()

shadelab_test(test_fill_rule)
shadelab_test(test_interpolation)
shadelab_test(test_provoking_vertex)
shadelab_test(test_draw_calls)
shadelab_test(test_clipping)
shadelab_test(test_fragment_ops)
shadelab_test(test_determinism LABELS threading COST 35)
shadelab_test(test_threading LABELS threading)
shadelab_test(test_bad_input)
shadelab_test(test_statistics)
shadelab_test(test_trace)
shadelab_test(test_shaders)
shadelab_test(test_mesh COST 10)
shadelab_test(test_scene_file LIBS shadelab::scene)
shadelab_test(test_multisample LIBS shadelab::scene shadelab::crosscheck)
shadelab_test(test_sample_shading LIBS shadelab::scene)
# The import's child process is tested through its internal header, which only a static
# build links (a shared library exports the public API alone).
if(NOT BUILD_SHARED_LIBS)
  shadelab_test(test_resources LIBS shadelab::scene)
  target_include_directories(test_resources PRIVATE ${PROJECT_SOURCE_DIR}/mesh/src)
endif()
shadelab_test(test_raycast LIBS shadelab::crosscheck)
shadelab_test(test_crosscheck COST 150 LIBS shadelab::crosscheck)
target_compile_definitions(test_crosscheck PRIVATE
  SHADELAB_GALLERY_SCENES="${PROJECT_SOURCE_DIR}/scenes/gallery")
# The benchmark report (tools/bench_report.py) on a small checked-in sweep. It needs
# Debian's matplotlib, which only Debian's own interpreter imports (a python3 earlier on
# PATH, from pyenv or a virtual environment, lacks it). Pure Python: once, not per sanitizer.
if(NOT SHADELAB_SANITIZE)
  find_program(SHADELAB_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
  add_test(NAME bench_report
           COMMAND ${SHADELAB_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_bench_report.py)
  set_tests_properties(bench_report PROPERTIES LABELS bench_report TIMEOUT 300 COST 35)
  # The folders are layers: no include of a folder above, no cycle (tools/check_layers.py).
  add_test(NAME layers COMMAND ${SHADELAB_DEBIAN_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/check_layers.py)
  set_tests_properties(layers PROPERTIES LABELS layers)
endif()

# Image files are read back with OpenImageIO.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
shadelab_test(test_output_variables LIBS shadelab::scene PkgConfig::OIIO)
shadelab_test(test_gallery LIBS shadelab::scene PkgConfig::OIIO)  # the contact sheet read back
target_compile_definitions(test_gallery PRIVATE
  SHADELAB_GALLERY_SCENES="${PROJECT_SOURCE_DIR}/scenes/gallery")
if(TARGET shadelab)
  # The command line, run as a program.
  shadelab_test(test_cli COST 10 LIBS shadelab::scene shadelab::crosscheck PkgConfig::OIIO)
  target_compile_definitions(test_cli PRIVATE SHADELAB_COMMAND="$<TARGET_FILE:shadelab>"
    SHADELAB_GALLERY_SCENES="${PROJECT_SOURCE_DIR}/scenes/gallery")
  add_dependencies(test_cli shadelab)
  # Shader plugins: the example's, and three that must be refused (plugins/).
  foreach(broken NO_ENTRY_POINT WRONG_ABI NAME_CLASH WRONG_UNIFORMS)
    string(TOLOWER ${broken} name)
    add_library(test_plugin_${name} MODULE plugins/broken_plugins.cpp)
    target_link_libraries(test_plugin_${name} PRIVATE shadelab::scene shadelab::shaders)
    target_compile_definitions(test_plugin_${name} PRIVATE ${broken})
    add_dependencies(test_cli test_plugin_${name})
    target_compile_definitions(test_cli PRIVATE
      SHADELAB_PLUGIN_${broken}="$<TARGET_FILE:test_plugin_${name}>")
  endforeach()
  if(TARGET example_toon_plugin)
    add_dependencies(test_cli example_toon_plugin)
    target_compile_definitions(test_cli PRIVATE
      SHADELAB_EXAMPLE_PLUGIN="$<TARGET_FILE:example_toon_plugin>")
  endif()
  # Every loader and command over the broken inputs of data/bad_input.
  find_package(nlohmann_json CONFIG REQUIRED)
  shadelab_test(test_bad_input_catalogue COST 60 LIBS shadelab::scene nlohmann_json::nlohmann_json)
  target_compile_definitions(test_bad_input_catalogue PRIVATE
    SHADELAB_COMMAND="$<TARGET_FILE:shadelab>"
    SHADELAB_BAD_INPUT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/bad_input")
  add_dependencies(test_bad_input_catalogue shadelab)
endif()
# The comparison with Mesa's llvmpipe (label llvmpipe).
add_subdirectory(conformance)
