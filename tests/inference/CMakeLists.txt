add_executable(policy_check policy_check.cpp)
target_link_libraries(policy_check PRIVATE omnidp::inference)
add_test(NAME inference.matches_pytorch
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_policy.py $<TARGET_FILE:policy_check>
          ${PROJECT_SOURCE_DIR}/inference/python)
set_tests_properties(inference.matches_pytorch PROPERTIES TIMEOUT 300)
add_test(NAME inference.train_infer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_train_infer.sh $<TARGET_FILE:omnidp>
          ${PROJECT_SOURCE_DIR}/inference/python/train.py ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(inference.train_infer PROPERTIES TIMEOUT 300)
set_tests_properties(inference.train_infer PROPERTIES LABELS realtime)  # run-policy: see tests/apps

# PolicyRunner against the simulator, with the tiny policy of the fuzz seed (made by PyTorch).
include(GoogleTest)
set(OMNIDP_TINY_POLICY ${CMAKE_CURRENT_BINARY_DIR}/tiny_policy.h5)
set(OMNIDP_WALKING_POLICY ${CMAKE_CURRENT_BINARY_DIR}/tiny_walking_policy.h5)
add_test(NAME inference.tiny_policy
  COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/fuzz/make_policy_seed.py ${OMNIDP_TINY_POLICY}
          ${OMNIDP_WALKING_POLICY})
set_tests_properties(inference.tiny_policy PROPERTIES FIXTURES_SETUP tiny_policy TIMEOUT 120)
add_executable(test_policy_runner test_policy_runner.cpp)
target_link_libraries(test_policy_runner PRIVATE omnidp::policy_runner omnidp::sim GTest::gtest_main)
target_compile_definitions(test_policy_runner PRIVATE OMNIDP_TINY_POLICY="${OMNIDP_TINY_POLICY}"
                           OMNIDP_WALKING_POLICY="${OMNIDP_WALKING_POLICY}")
gtest_discover_tests(test_policy_runner DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED tiny_policy)
add_executable(test_policy_config test_policy_config.cpp)
target_link_libraries(test_policy_config PRIVATE omnidp::inference omnidp::h5 ${HDF5_C_LIBRARIES}
                      nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(test_policy_config PRIVATE OMNIDP_TINY_POLICY="${OMNIDP_TINY_POLICY}")
gtest_discover_tests(test_policy_config DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 60 FIXTURES_REQUIRED tiny_policy)
# pack.py's .npz (for a GPU machine without zarr) and train.py reading it, --max-minutes.
add_test(NAME inference.pack
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_pack.py $<TARGET_FILE:omnidp>
          ${PROJECT_SOURCE_DIR}/inference/python ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(inference.pack PROPERTIES TIMEOUT 300)
