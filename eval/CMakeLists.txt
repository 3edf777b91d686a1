# Evaluation, kept apart from the product: no product library (core,
# core/occt, storage, indexer, query) links these.
#
# isodex_eval_models: generators of models with known geometry and their
# ground truth (shape builders, truth scenes, mechanical parts, the
# similarity family set) and the truth files' I/O. OpenCASCADE types are
# allowed here: these build B-reps.
add_library(isodex_eval_models
  models/shapes.cc
  models/truth_scenes.cc
  models/mechanical_parts.cc
  models/part_families.cc
  models/copies_truth.cc
  models/model_writer.cc
  models/model_copies.cc
)
target_include_directories(isodex_eval_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_eval_models
  PUBLIC isodex_occt nlohmann_json::nlohmann_json absl::status absl::statusor
         TKPrim TKBO TKFillet
  # model_copies: the sha256 of the copies (indexer/sha256.h).
  PRIVATE isodex_indexer absl::str_format)

# isodex_eval: the scorers and the `generate` / `evaluate*` subcommands.
add_library(isodex_eval
  mechanical_score.cc
  brep_files.cc
  generate_command.cc
  evaluate_command.cc
  evaluate_mechanical_command.cc
  evaluate_similar_command.cc
  evaluate_real_command.cc
  answer_cache.cc
  part_elements.cc
  real_evaluation.cc
  real_inputs.cc
  real_scores.cc
  real_stages.cc
)
target_include_directories(isodex_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_eval PUBLIC isodex_eval_models isodex_eval_label_model isodex_cli)
target_compile_definitions(isodex_eval PRIVATE
  ISODEX_DETECTOR_VERSION="${ISODEX_DETECTOR_VERSION}")

# isodex_eval_labels: ground-truth labels of a model's global symmetry
# from its surface samples, without the detector (issue 14), and their
# JSON truth files. Pure: isodex_core and nlohmann-json only.
add_library(isodex_eval_labels
  sampled_surface.cc
  symmetry_candidates.cc
  symmetry_labels.cc
  symmetry_labels_json.cc
)
target_include_directories(isodex_eval_labels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_eval_labels
  PUBLIC isodex_core absl::status absl::statusor
  PRIVATE nlohmann_json::nlohmann_json)

# isodex_eval_label_model: reading and sampling a model for the labels.
add_library(isodex_eval_label_model label_model.cc)
target_include_directories(isodex_eval_label_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_eval_label_model PUBLIC isodex_eval_labels isodex_occt)
