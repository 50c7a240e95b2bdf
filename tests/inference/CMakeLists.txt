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
