add_test(NAME converters.export
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_export.py $<TARGET_FILE:omnidp>
          ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(converters.export PROPERTIES TIMEOUT 300)

# The typed state/action selection of the exporters.
include(GoogleTest)
add_executable(test_converters test_selection.cpp test_cloud_image.cpp)
target_link_libraries(test_converters PRIVATE omnidp::converters omnidp::core GTest::gtest_main)
gtest_discover_tests(test_converters DISCOVERY_TIMEOUT 60)
