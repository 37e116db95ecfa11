# Command-line programs.
# shadelab: the command line (render, crosscheck, probe, gallery, shaders).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
add_executable(shadelab shadelab.cpp gallery.cpp)
add_dependencies(shadelab shadelab_import)  # load_mesh runs its imports in it
target_link_libraries(shadelab PRIVATE shadelab::scene shadelab::crosscheck CLI11::CLI11 nlohmann_json::nlohmann_json
                      shadelab_options)

# llvmpipe_bench: times llvmpipe on bench/bench_pipeline.cpp's frames (dragon, sphere,
# overdraw), the reference figures shadelab's frame benchmarks are compared with. A benchmark,
# so built with them, where EGL and GL are there (gl/CMakeLists.txt).
if(SHADELAB_BUILD_BENCH AND TARGET shadelab_llvmpipe_context)
  add_executable(llvmpipe_bench llvmpipe_bench.cpp)
  target_link_libraries(llvmpipe_bench PRIVATE shadelab::mesh shadelab::shaders
                        shadelab_llvmpipe_context shadelab_options)
endif()
