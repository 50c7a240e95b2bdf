add_test(NAME apps.cli
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:omnidp>
          $<TARGET_FILE:episode_fixture>)
add_test(NAME apps.doctor
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_doctor.sh $<TARGET_FILE:omnidp>
          $<TARGET_FILE:cyclone_peer> ${PROJECT_SOURCE_DIR}/robot/config/cyclonedds-loopback.xml)
add_test(NAME apps.record COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_record.sh $<TARGET_FILE:omnidp>)
add_test(NAME apps.teleop
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_teleop.sh $<TARGET_FILE:omnidp> ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(apps.teleop PROPERTIES TIMEOUT 300)
add_test(NAME apps.webxr
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_webxr.sh $<TARGET_FILE:omnidp>
          ${PROJECT_SOURCE_DIR}/tests/xr/webxr_client.py ${PROJECT_BINARY_DIR}/hdf5-plugins
          ${PROJECT_SOURCE_DIR}/tests/xr/webxr_server_check.py)
set_tests_properties(apps.webxr PROPERTIES TIMEOUT 120)
add_test(NAME apps.webxr_page
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_webxr_page.sh $<TARGET_FILE:omnidp> ${PROJECT_SOURCE_DIR}/tests/web)
# Chromium renders with SwiftShader on the CPU: alone, so the simulator beside it keeps its rate.
set_tests_properties(apps.webxr_page PROPERTIES TIMEOUT 200 PROCESSORS 2)
add_test(NAME apps.webxr_view
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_webxr_view.sh $<TARGET_FILE:omnidp> ${PROJECT_SOURCE_DIR}/tests/web)
set_tests_properties(apps.webxr_view PROPERTIES TIMEOUT 240 PROCESSORS 2)
add_test(NAME apps.viewer
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_viewer.sh $<TARGET_FILE:omnidp> ${PROJECT_SOURCE_DIR}/tests/web ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(apps.viewer PROPERTIES TIMEOUT 200 PROCESSORS 2)
add_test(NAME apps.pty_soak
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pty_soak.sh $<TARGET_FILE:omnidp> ${PROJECT_BINARY_DIR}/hdf5-plugins)
# A simulator at full rate and two recorders: alone, so the watchdog judges omnidp, not the neighbours.
set_tests_properties(apps.pty_soak PROPERTIES TIMEOUT 400 PROCESSORS 2)
add_test(NAME apps.webxr_security
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_webxr_security.sh $<TARGET_FILE:omnidp>
          ${PROJECT_SOURCE_DIR}/tests/xr/webxr_probe.py ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(apps.webxr_security PROPERTIES TIMEOUT 180)
add_test(NAME apps.record_faults
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_record_faults.sh $<TARGET_FILE:omnidp> ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(apps.record_faults PROPERTIES TIMEOUT 120)
add_test(NAME apps.record_clock
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_record_clock.sh $<TARGET_FILE:omnidp> ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(apps.record_clock PROPERTIES TIMEOUT 120)
add_test(NAME apps.generate_eval
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_generate_eval.sh $<TARGET_FILE:omnidp> ${PROJECT_BINARY_DIR}/hdf5-plugins)
set_tests_properties(apps.generate_eval PROPERTIES TIMEOUT 600)
# End-to-end runs of the real-time loop: a sanitizer build (2-5x slower) runs them one at a time
# after the rest (scripts/sanitize.sh), so their rates are not also starved by a neighbour.
set_tests_properties(apps.doctor apps.record apps.record_faults apps.record_clock apps.teleop apps.webxr apps.webxr_page apps.webxr_view
                     apps.webxr_security apps.pty_soak apps.generate_eval PROPERTIES LABELS realtime)
