add_executable(omnidp main.cpp cmd_demo.cpp cmd_doctor.cpp cmd_info.cpp cmd_record.cpp cmd_recover.cpp cmd_sim.cpp
               cmd_teleop.cpp cmd_view.cpp teleop_run.cpp terminal.cpp cmd_validate.cpp cmd_export.cpp cmd_import.cpp cmd_replay.cpp cmd_infer.cpp cmd_run_policy.cpp)
target_link_libraries(omnidp PRIVATE omnidp::dataset omnidp::robot omnidp::sim omnidp::recorder omnidp::teleop omnidp::session omnidp::view omnidp::browse omnidp::xr omnidp::validation omnidp::converters omnidp::replay omnidp::inference omnidp::policy_runner omnidp::lidar CLI11::CLI11 nlohmann_json::nlohmann_json)
