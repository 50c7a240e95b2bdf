add_test(NAME validation.rules
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_validate.py $<TARGET_FILE:omnidp>
          ${PROJECT_BINARY_DIR}/hdf5-plugins)
include(GoogleTest)
add_executable(test_validation_preview test_preview.cpp)
target_link_libraries(test_validation_preview PRIVATE omnidp::validation omnidp::sim omnidp::dataset GTest::gtest_main)
gtest_discover_tests(test_validation_preview DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
