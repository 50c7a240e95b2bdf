# lidar: MID-360 packets, PointCloud2 decoding, frame assembly, crop + uniform downsample.
add_library(omnidp_lidar
  src/frame_assembler.cpp
  src/livox_packet.cpp
  src/livox_udp_source.cpp
  src/pointcloud2.cpp
  src/prepare_frame.cpp)
add_library(omnidp::lidar ALIAS omnidp_lidar)
target_include_directories(omnidp_lidar PUBLIC include)
find_package(Threads REQUIRED)
target_link_libraries(omnidp_lidar PRIVATE Threads::Threads omnidp::core)
