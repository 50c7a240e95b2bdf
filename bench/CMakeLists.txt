add_executable(bench_dataset bench_dataset.cpp)
target_include_directories(bench_dataset PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(bench_dataset PRIVATE omnidp::dataset ${HDF5_C_LIBRARIES} benchmark::benchmark)
