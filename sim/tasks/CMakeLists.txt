# sim/tasks: the simulated tasks' layouts, scenes and success predicates, the arithmetic of their
# evaluation, and the scripted expert that plans XR frames for them (pure).
add_library(omnidp_sim_tasks src/task.cpp src/evaluation.cpp src/expert.cpp)
add_library(omnidp::sim_tasks ALIAS omnidp_sim_tasks)
target_include_directories(omnidp_sim_tasks PUBLIC include)
target_link_libraries(omnidp_sim_tasks PUBLIC omnidp::xr omnidp::teleop PRIVATE omnidp::robot)
