add_executable(omnidp main.cpp cmd_demo.cpp cmd_doctor.cpp cmd_info.cpp cmd_record.cpp cmd_recover.cpp cmd_sim.cpp
               cmd_teleop.cpp cmd_view.cpp teleop_run.cpp terminal.cpp cmd_validate.cpp cmd_export.cpp cmd_import.cpp cmd_replay.cpp cmd_infer.cpp cmd_run_policy.cpp cmd_eval.cpp cmd_generate.cpp sim_snapshot_log.cpp)
target_link_libraries(omnidp PRIVATE omnidp::dataset omnidp::robot omnidp::sim omnidp::sim_tasks omnidp::recorder omnidp::teleop omnidp::session omnidp::view omnidp::browse omnidp::xr omnidp::validation omnidp::converters omnidp::replay omnidp::inference omnidp::policy_runner omnidp::lidar CLI11::CLI11 nlohmann_json::nlohmann_json)
# Every command includes CLI11 (header-only) and most nlohmann/json: each file compiled the same
# inline functions again (in cmd_info.cpp, 80 % of the optimiser's time went to theirs). Built as
# two unity files, the program takes a quarter of the CPU time (clang with ASan: 227 s for its 20
# files, 52 s as two). Helpers at file scope are then visible to the files after them: give each
# a name no other file here uses (two of the same signature fail the build; two overloads would
# compile, so keep names distinct).
set_target_properties(omnidp PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 10)
