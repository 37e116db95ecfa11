find_package(benchmark CONFIG REQUIRED)

add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE shadelab::pipeline shadelab::shaders shadelab::mesh
                      benchmark::benchmark shadelab_options)

# The per-vertex against per-fragment sweep (tools/bench_sweep.sh runs it and the report).
add_executable(bench_sweep bench_sweep.cpp)
target_link_libraries(bench_sweep PRIVATE shadelab::pipeline shadelab::shaders shadelab::mesh
                      benchmark::benchmark shadelab_options)

# The ray-cast mode against Embree's own stream rate, which it calls directly for that.
find_package(embree 3 CONFIG REQUIRED)
add_executable(bench_crosscheck bench_crosscheck.cpp)
target_link_libraries(bench_crosscheck PRIVATE shadelab::crosscheck shadelab::shaders
                      shadelab::mesh benchmark::benchmark embree shadelab_options)

# load_mesh runs its imports in shadelab-import.
foreach(bench bench_pipeline bench_sweep bench_crosscheck)
  add_dependencies(${bench} shadelab_import)
endforeach()
