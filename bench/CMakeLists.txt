add_executable(bench_dataset bench_dataset.cpp)
target_link_libraries(bench_dataset PRIVATE omnidp::dataset benchmark::benchmark)
