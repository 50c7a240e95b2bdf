add_executable(omnidp main.cpp cmd_info.cpp cmd_recover.cpp cmd_demo.cpp)
target_link_libraries(omnidp PRIVATE omnidp::dataset CLI11::CLI11 nlohmann_json::nlohmann_json)
