add_executable(io_benchmark io_benchmark.cc)
target_link_libraries(io_benchmark PRIVATE lvicalib_io benchmark::benchmark)
