include(GoogleTest)
add_executable(test_browse test_dataset_browser.cpp)
target_link_libraries(test_browse PRIVATE omnidp::browse omnidp::view omnidp::sim omnidp::h5 GTest::gtest_main)
gtest_discover_tests(test_browse DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
