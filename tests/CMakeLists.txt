add_subdirectory(dataset)
add_subdirectory(apps)
add_subdirectory(robot)
add_subdirectory(lidar)
