# Google Benchmark programs; results and commands are recorded in benchmarks/RESULTS.md.
add_executable(formats_benchmark formats_benchmark.cc)
target_link_libraries(formats_benchmark PRIVATE hair_formats benchmark::benchmark)
