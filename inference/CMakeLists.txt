# inference: the reference policy (TAP encoder + diffusion U-Net + DDIM) on Eigen.
add_library(omnidp_inference src/policy.cpp src/evaluate.cpp)
add_library(omnidp::inference ALIAS omnidp_inference)
target_include_directories(omnidp_inference PUBLIC include PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(omnidp_inference PUBLIC Eigen3::Eigen PRIVATE omnidp::dataset omnidp::h5 ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)

# The policy closing the loop on a robot: its own library, so the forward pass stays free of DDS.
find_package(Threads REQUIRED)
add_library(omnidp_policy_runner src/policy_runner.cpp)
add_library(omnidp::policy_runner ALIAS omnidp_policy_runner)
target_link_libraries(omnidp_policy_runner PUBLIC omnidp::inference omnidp::replay PRIVATE Threads::Threads)
