# isodex_cli: the subcommands, as a library so tests can call them.
add_library(isodex_cli
  args.cc
  command_status.cc
  chromium.cc
  detect_command.cc
  detection_json.cc
  embedded_js.cc
  gltf_export.cc
  index_command.cc
  inspect_command.cc
  isolated_model.cc
  loadtest_command.cc
  model_input.cc
  output.cc
  part_json.cc
  query_command.cc
  serve_command.cc
  picture_input.cc
  report_command.cc
  report_html.cc
  report_overview.cc
  report_scene.cc
  scene_elements.cc
  similar_scene.cc
  similar_command.cc
  store_commands.cc
  votes_command.cc
)
target_include_directories(isodex_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_cli
  PUBLIC isodex_core isodex_occt absl::status absl::statusor absl::str_format
         nlohmann_json::nlohmann_json)
target_link_libraries(isodex_cli PUBLIC isodex_indexer isodex_storage isodex_search)
# The gRPC service and its client (query/); no gRPC type reaches tools/.
target_link_libraries(isodex_cli PUBLIC isodex_service)
target_compile_definitions(isodex_cli PRIVATE
  ISODEX_DETECTOR_VERSION="${ISODEX_DETECTOR_VERSION}")

# The report's JavaScript, assembled into the binary at build time
# (tools/embedded_js.cc): three.js and OrbitControls from Debian's
# libjs-three, and the viewer tools/report_app.js with its label placement
# tools/report_labels.js.
find_file(ISODEX_THREE_JS three.min.js PATHS /usr/share/javascript/three
          NO_DEFAULT_PATH REQUIRED)
find_file(ISODEX_ORBIT_CONTROLS_JS OrbitControls.js
          PATHS /usr/share/javascript/three/examples/js/controls NO_DEFAULT_PATH REQUIRED)
set(ISODEX_REPORT_APP_JS ${CMAKE_CURRENT_SOURCE_DIR}/report_app.js)
set(ISODEX_REPORT_LABELS_JS ${CMAKE_CURRENT_SOURCE_DIR}/report_labels.js)
set_source_files_properties(embedded_js.cc PROPERTIES
  COMPILE_DEFINITIONS "ISODEX_THREE_JS=\"${ISODEX_THREE_JS}\";ISODEX_ORBIT_CONTROLS_JS=\"${ISODEX_ORBIT_CONTROLS_JS}\";ISODEX_REPORT_APP_JS=\"${ISODEX_REPORT_APP_JS}\";ISODEX_REPORT_LABELS_JS=\"${ISODEX_REPORT_LABELS_JS}\""
  OBJECT_DEPENDS "${ISODEX_THREE_JS};${ISODEX_ORBIT_CONTROLS_JS};${ISODEX_REPORT_APP_JS};${ISODEX_REPORT_LABELS_JS}")

add_executable(isodex main.cc)
target_compile_definitions(isodex PRIVATE
  ISODEX_VERSION="${PROJECT_VERSION}"
  ISODEX_DETECTOR_VERSION="${ISODEX_DETECTOR_VERSION}")
target_link_libraries(isodex PRIVATE isodex_cli isodex_eval)
