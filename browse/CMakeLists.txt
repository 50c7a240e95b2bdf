# browse: what `omnidp view`'s pages ask for (episode list, one episode's series and events,
# validation findings, LiDAR frames), answered from the episode files.
add_library(omnidp_browse src/dataset_browser.cpp)
add_library(omnidp::browse ALIAS omnidp_browse)
target_include_directories(omnidp_browse PUBLIC include)
target_link_libraries(omnidp_browse PUBLIC omnidp::dataset omnidp::validation omnidp::xr nlohmann_json::nlohmann_json
                      PRIVATE omnidp::view omnidp::robot)

# The viewer page compiled in (browse/web/viewer.html stays the source), with the scene code the
# WebXR page draws too (xr/web/scene.js) put in at its marker.
set(viewer_page ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.html)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${viewer_page} ${OMNIDP_SCENE_JS_FILE})
file(READ ${viewer_page} OMNIDP_VIEWER_PAGE)
file(READ ${OMNIDP_SCENE_JS_FILE} scene_js)
string(REPLACE "// omnidp:scene.js (xr/web/scene.js, put here at build time)" "${scene_js}" OMNIDP_VIEWER_PAGE "${OMNIDP_VIEWER_PAGE}")
configure_file(web/embed.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp @ONLY)
target_sources(omnidp_browse PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cpp)
