# core: what every component shares and nothing depends on — the clocks (omnidp/clock.hpp), the
# fixed-rate pacer of the real-time loops (omnidp/pacer.hpp) and the G1's joint layout and
# locomotion command (omnidp/g1_layout.hpp).
add_library(omnidp_core STATIC src/clock.cpp src/pacer.cpp)
add_library(omnidp::core ALIAS omnidp_core)
target_include_directories(omnidp_core PUBLIC include)
