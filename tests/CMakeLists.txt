# Helpers every suite shares (tests/common).
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/common)
add_subdirectory(dataset)
add_subdirectory(apps)
add_subdirectory(robot)
add_subdirectory(lidar)
add_subdirectory(teleop)
add_subdirectory(sim)
add_subdirectory(recorder)
