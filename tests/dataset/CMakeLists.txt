include(GoogleTest)

add_executable(episode_fixture episode_fixture.cpp)
target_link_libraries(episode_fixture PRIVATE omnidp::dataset omnidp::robot)

add_executable(test_dataset
  test_episode_reader.cpp
  test_episode_writer.cpp
  test_format.cpp
  test_frame_alignment.cpp
  test_recovery.cpp
  test_schema.cpp
  test_zstd_filter.cpp)
target_include_directories(test_dataset PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(test_dataset PRIVATE omnidp::dataset omnidp::sim omnidp::robot ${HDF5_C_LIBRARIES}
  zstd::libzstd_shared GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(test_dataset PRIVATE
  OMNIDP_FIXTURE_BIN="$<TARGET_FILE:episode_fixture>"
  OMNIDP_PLUGIN_DIR="${PROJECT_BINARY_DIR}/hdf5-plugins")
add_dependencies(test_dataset episode_fixture omnidp_h5zstd)
gtest_discover_tests(test_dataset DISCOVERY_TIMEOUT 60)

# Independent peers: Debian's h5py and h5dump read what we wrote through the plugin.
add_test(NAME dataset.h5py_reads_our_episodes
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_with_h5py.py
          $<TARGET_FILE:episode_fixture> ${PROJECT_BINARY_DIR}/hdf5-plugins)
add_test(NAME dataset.h5dump_reads_our_episodes
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_with_h5dump.sh
          $<TARGET_FILE:episode_fixture> ${PROJECT_BINARY_DIR}/hdf5-plugins)
