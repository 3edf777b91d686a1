# isodex_cli: the subcommands, as a library so tests can call them.
add_library(isodex_cli
  args.cc
  detect_command.cc
  detection_json.cc
  evaluate_command.cc
  generate_command.cc
  index_command.cc
  inspect_command.cc
  model_input.cc
  output.cc
  store_commands.cc
  votes_command.cc
)
target_include_directories(isodex_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_cli
  PUBLIC isodex_core isodex_occt absl::status absl::statusor absl::str_format
         nlohmann_json::nlohmann_json)
target_link_libraries(isodex_cli PUBLIC isodex_indexer isodex_storage)
target_compile_definitions(isodex_cli PRIVATE
  ISODEX_DETECTOR_VERSION="${ISODEX_DETECTOR_VERSION}")

add_executable(isodex main.cc)
target_compile_definitions(isodex PRIVATE
  ISODEX_VERSION="${PROJECT_VERSION}"
  ISODEX_DETECTOR_VERSION="${ISODEX_DETECTOR_VERSION}")
target_link_libraries(isodex PRIVATE isodex_cli)
