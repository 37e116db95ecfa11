find_package(benchmark CONFIG REQUIRED)

add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE shadelab::core shadelab::shaders shadelab::mesh
                      benchmark::benchmark shadelab_options)
