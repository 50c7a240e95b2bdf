# xr: XR input — the frame type, the message format, traces (save / replay) and the WebXR
# server. A source: it knows nothing of the robot or the IK.
add_library(omnidp_xr src/xr_types.cpp src/xr_message.cpp src/xr_trace.cpp)
add_library(omnidp::xr ALIAS omnidp_xr)
target_include_directories(omnidp_xr PUBLIC include)
target_link_libraries(omnidp_xr PUBLIC Eigen3::Eigen PRIVATE omnidp::core nlohmann_json::nlohmann_json)

# The bundled trace compiled in (xr/traces/ stays the source): `--xr-trace pick-and-place`.
set(pick_and_place ${CMAKE_CURRENT_SOURCE_DIR}/traces/pick_and_place.xrtrace)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${pick_and_place})
file(READ ${pick_and_place} OMNIDP_PICK_AND_PLACE_TRACE)
configure_file(traces/embed.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/bundled_traces.cpp @ONLY)
target_sources(omnidp_xr PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/bundled_traces.cpp)

# The WebXR page compiled in (xr/web/index.html stays the source), with the scene code both
# omnidp pages draw (xr/web/scene.js) put in at its marker.
set(webxr_page ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html)
set(OMNIDP_SCENE_JS_FILE ${CMAKE_CURRENT_SOURCE_DIR}/web/scene.js CACHE INTERNAL "")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${webxr_page} ${OMNIDP_SCENE_JS_FILE})
file(READ ${webxr_page} OMNIDP_WEBXR_PAGE)
file(READ ${OMNIDP_SCENE_JS_FILE} scene_js)
string(REPLACE "// omnidp:scene.js (xr/web/scene.js, put here at build time)" "${scene_js}" OMNIDP_WEBXR_PAGE "${OMNIDP_WEBXR_PAGE}")
configure_file(web/embed.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/webxr_page.cpp @ONLY)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
target_sources(omnidp_xr PRIVATE src/http_request.cpp src/websocket.cpp src/webxr_server.cpp ${CMAKE_CURRENT_BINARY_DIR}/webxr_page.cpp)
# robot: only its list of network interfaces (the addresses the page is served on).
target_link_libraries(omnidp_xr PRIVATE omnidp::robot OpenSSL::SSL OpenSSL::Crypto Threads::Threads)

# Regenerates the bundled trace from its script (a maintainer's tool, not installed).
add_executable(make_bundled_trace traces/make_bundled_trace.cpp)
target_link_libraries(make_bundled_trace PRIVATE omnidp::xr)
