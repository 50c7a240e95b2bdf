# sim/tasks: the simulated tasks' layouts, scenes and success predicates (pure).
add_library(omnidp_sim_tasks src/task.cpp src/evaluation.cpp)
add_library(omnidp::sim_tasks ALIAS omnidp_sim_tasks)
target_include_directories(omnidp_sim_tasks PUBLIC include)
