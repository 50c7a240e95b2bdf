# recorder: subscriptions -> one bounded queue -> one writer thread -> episode files.
find_package(Threads REQUIRED)
add_library(omnidp_recorder src/recorder.cpp src/wire_input.cpp)
add_library(omnidp::recorder ALIAS omnidp_recorder)
target_include_directories(omnidp_recorder PUBLIC include)
target_link_libraries(omnidp_recorder PRIVATE nlohmann_json::nlohmann_json PUBLIC omnidp::dataset omnidp::robot omnidp::lidar
                      PRIVATE Threads::Threads)
