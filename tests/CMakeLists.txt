include(GoogleTest)

# isodex_test(NAME SOURCES... LIBS ...): one GoogleTest binary, its tests
# discovered into ctest.
function(isodex_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# isodex_benchmark(NAME SOURCES... LIBS ...): built by `make test`, run only
# by `make bench`.
function(isodex_benchmark name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# The shared helpers (tests/util/CMakeLists.txt says which target is what).
add_subdirectory(util)

# --- core (pure) ---
isodex_test(clustering_test SOURCES clustering_test.cc LIBS isodex_planted_clusters)
isodex_test(pairing_test SOURCES pairing_test.cc LIBS isodex_synthetic)
isodex_test(isometry_test SOURCES isometry_test.cc LIBS isodex_core)
isodex_test(point_grid_test SOURCES point_grid_test.cc LIBS isodex_core)
isodex_test(validation_test SOURCES validation_test.cc LIBS isodex_synthetic)
isodex_test(growth_test SOURCES growth_test.cc LIBS isodex_synthetic)
isodex_test(groups_test SOURCES groups_test.cc LIBS isodex_core)
isodex_test(part_symmetry_test SOURCES part_symmetry_test.cc LIBS isodex_core)

# --- core/occt ---
isodex_test(signature_test SOURCES signature_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(sampler_test SOURCES sampler_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(model_read_test SOURCES model_read_test.cc LIBS isodex_eval_models isodex_test_util)
add_dependencies(model_read_test isodex)
isodex_test(unit_scale_test SOURCES unit_scale_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(orientation_test SOURCES orientation_test.cc
  LIBS isodex_search isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(face_votes_test SOURCES face_votes_test.cc
  LIBS isodex_search isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(symmetry_completion_test SOURCES symmetry_completion_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(part_alignment_test SOURCES part_alignment_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(votes_truth_test SOURCES votes_truth_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(mechanical_parts_test SOURCES mechanical_parts_test.cc LIBS isodex_eval_models)
isodex_test(mechanical_detect_test SOURCES mechanical_detect_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(boundary_test SOURCES boundary_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(face_hypotheses_test SOURCES face_hypotheses_test.cc
  LIBS isodex_eval_models isodex_test_sampling isodex_test_util)
isodex_test(model_copies_test SOURCES model_copies_test.cc LIBS isodex_eval_models)

# --- storage ---
# The throwaway PostgreSQL cluster of the PostgreSQL tests (fixture
# pg_cluster): started before the first test that needs it, stopped after
# the last, also when tests fail.
add_test(NAME pg_cluster_start
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/pg-test-cluster start ${PROJECT_BINARY_DIR}/pgtest)
set_tests_properties(pg_cluster_start PROPERTIES FIXTURES_SETUP pg_cluster)
add_test(NAME pg_cluster_stop
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/pg-test-cluster stop ${PROJECT_BINARY_DIR}/pgtest)
set_tests_properties(pg_cluster_stop PROPERTIES FIXTURES_CLEANUP pg_cluster)

add_executable(storage_test storage_test.cc)
target_link_libraries(storage_test PRIVATE isodex_storage isodex_test_util isodex_test_store
  SQLite::SQLite3 PostgreSQL::PostgreSQL GTest::gtest GTest::gtest_main)
target_compile_definitions(storage_test PRIVATE
  ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(storage_test DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED pg_cluster)
isodex_test(vector_index_test SOURCES vector_index_test.cc LIBS isodex_storage isodex_test_util)
isodex_test(record_codec_test SOURCES record_codec_test.cc LIBS isodex_storage)
isodex_test(file_write_test SOURCES file_write_test.cc LIBS isodex_storage isodex_test_util)

# --- tools ---
isodex_test(indexer_test SOURCES indexer_test.cc
  LIBS isodex_indexer isodex_eval_models isodex_test_util)
isodex_test(index_cli_test SOURCES index_cli_test.cc
  LIBS isodex_indexer isodex_eval_models isodex_test_util)
add_dependencies(index_cli_test isodex)
isodex_test(evaluate_mechanical_test SOURCES evaluate_mechanical_test.cc
  LIBS isodex_eval isodex_test_util)
isodex_test(command_status_test SOURCES command_status_test.cc LIBS isodex_cli)
target_compile_definitions(index_cli_test PRIVATE
  ISODEX_DETECTOR_VERSION="${ISODEX_DETECTOR_VERSION}")
# Several indexers on one PostgreSQL store (needs the test cluster).
add_executable(distributed_index_test distributed_index_test.cc)
target_link_libraries(distributed_index_test PRIVATE isodex_eval_models isodex_test_store
  isodex_test_util GTest::gtest GTest::gtest_main)
target_compile_definitions(distributed_index_test PRIVATE
  ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(distributed_index_test isodex)
gtest_discover_tests(distributed_index_test DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED pg_cluster)

# --- query ---
isodex_test(similar_test SOURCES similar_test.cc
  LIBS isodex_search isodex_eval_models isodex_test_sampling isodex_test_util)
add_dependencies(similar_test isodex)

# --- tools: report, export, render ---
isodex_test(report_test SOURCES report_test.cc LIBS isodex_cli isodex_eval_models isodex_test_util)
add_dependencies(report_test isodex)
isodex_test(report_overview_test SOURCES report_overview_test.cc LIBS isodex_cli)
isodex_test(report_browser_test SOURCES report_browser_test.cc
  LIBS isodex_cli isodex_eval_models isodex_png_reader isodex_test_util)
add_dependencies(report_browser_test isodex)

# --- benchmarks ---
isodex_benchmark(bench_clustering SOURCES clustering_benchmark.cc LIBS isodex_planted_clusters)
isodex_benchmark(bench_storage SOURCES storage_benchmark.cc LIBS isodex_storage isodex_test_util)
isodex_benchmark(bench_detect SOURCES bench_detect.cc LIBS isodex_eval_models isodex_test_sampling)
isodex_benchmark(bench_sampling SOURCES sampling_benchmark.cc
  LIBS isodex_eval_models isodex_test_sampling)
isodex_benchmark(bench_pairing SOURCES pairing_benchmark.cc LIBS isodex_synthetic)
isodex_benchmark(bench_isometry SOURCES isometry_benchmark.cc LIBS isodex_core)
isodex_benchmark(bench_validation SOURCES validation_benchmark.cc LIBS isodex_synthetic)
isodex_benchmark(bench_similar SOURCES similar_benchmark.cc
  LIBS isodex_search isodex_eval_models isodex_test_sampling isodex_test_util)

# --- gRPC service (query/) ---
# The store the gRPC tests serve, built once per ctest run (fixture).
# The detector launcher alone: no gRPC thread may run when it forks.
isodex_test(detector_process_test SOURCES detector_process_test.cc
  LIBS isodex_service isodex_test_util)
isodex_test(upload_dir_test SOURCES upload_dir_test.cc LIBS isodex_service isodex_test_util)
add_test(NAME grpc_store_setup
  COMMAND ${PROJECT_SOURCE_DIR}/tests/grpc_store.sh $<TARGET_FILE:isodex>
          ${PROJECT_BINARY_DIR}/grpc-fixture)
set_tests_properties(grpc_store_setup PROPERTIES FIXTURES_SETUP grpc_store)
add_executable(grpc_service_test grpc_service_test.cc)
target_link_libraries(grpc_service_test PRIVATE isodex_service isodex_test_grpc
  nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(grpc_service_test PRIVATE
  ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(grpc_service_test isodex)
gtest_discover_tests(grpc_service_test DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED grpc_store)
# The server under attack (issue 15); shares the fixture store.
add_executable(grpc_hardening_test grpc_hardening_test.cc)
target_link_libraries(grpc_hardening_test PRIVATE isodex_service isodex_proto isodex_test_grpc
  GTest::gtest GTest::gtest_main)
target_compile_definitions(grpc_hardening_test PRIVATE
  ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(grpc_hardening_test isodex)
gtest_discover_tests(grpc_hardening_test DISCOVERY_TIMEOUT 60
  PROPERTIES FIXTURES_REQUIRED grpc_store)
# A client in another language: Debian's python3-grpcio (the system
# interpreter, which has it), stubs generated at test time.
find_program(ISODEX_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME grpc_python_client
  COMMAND ${ISODEX_SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/python/grpc_client_test.py
          --isodex $<TARGET_FILE:isodex> --fixture ${PROJECT_BINARY_DIR}/grpc-fixture
          --proto-dir ${ISODEX_PROTO_DIR} --grpc-proto-dir ${ISODEX_GRPC_PROTO_DIR}
          --out ${PROJECT_BINARY_DIR}/grpc-python)
set_tests_properties(grpc_python_client PROPERTIES FIXTURES_REQUIRED grpc_store)
# The same client against `isodex serve` on a PostgreSQL store.
add_test(NAME grpc_python_client_postgres
  COMMAND ${ISODEX_SYSTEM_PYTHON3} ${PROJECT_SOURCE_DIR}/tests/python/grpc_client_test.py
          --isodex $<TARGET_FILE:isodex> --fixture ${PROJECT_BINARY_DIR}/grpc-fixture
          --proto-dir ${ISODEX_PROTO_DIR} --grpc-proto-dir ${ISODEX_GRPC_PROTO_DIR}
          --out ${PROJECT_BINARY_DIR}/grpc-python-postgres
          --pg-uri-file ${PROJECT_BINARY_DIR}/pgtest/uri)
set_tests_properties(grpc_python_client_postgres PROPERTIES
  FIXTURES_REQUIRED "grpc_store;pg_cluster")

# --- eval: symmetry labels (issue 14) ---
isodex_test(symmetry_labels_test SOURCES symmetry_labels_test.cc
  LIBS isodex_eval_label_model isodex_eval_models)
isodex_test(evaluate_real_test SOURCES evaluate_real_test.cc LIBS isodex_eval isodex_test_util)
isodex_test(evaluate_real_cli_test SOURCES evaluate_real_cli_test.cc
  LIBS isodex_test_util nlohmann_json::nlohmann_json)
add_dependencies(evaluate_real_cli_test isodex)
# The real-parts regression slice: the longest test (a few minutes on two
# cores, using both: it runs alone under ctest -j2).
add_executable(evaluate_real_slice_test evaluate_real_slice_test.cc)
target_link_libraries(evaluate_real_slice_test PRIVATE isodex_test_util
  nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(evaluate_real_slice_test PRIVATE
  ISODEX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(evaluate_real_slice_test isodex)
gtest_discover_tests(evaluate_real_slice_test DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 1800 PROCESSORS 2 LABELS real-slice)
# Labels of model files by hand (not in ctest).
add_executable(label_symmetry_tool label_tool.cc)
target_link_libraries(label_symmetry_tool PRIVATE isodex_eval_label_model)

# --- fuzzing (issue 15): the inputs that once crashed a fuzz target, in
# this build; and, when clang and libFuzzer work (../CMakeLists.txt), a
# 10-second run of each fuzz target ---
isodex_test(fuzz_inputs_test SOURCES fuzz_inputs_test.cc
  LIBS isodex_indexer isodex_storage isodex_test_util)
if(ISODEX_FUZZ)
  # The starting corpus, written once before the runs.
  add_test(NAME fuzz_seeds
           COMMAND ${PROJECT_BINARY_DIR}/fuzz/fuzz_seeds ${PROJECT_BINARY_DIR}/fuzz/seeds)
  set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)
  foreach(target ${ISODEX_FUZZ_TARGETS})
    add_test(NAME fuzz_smoke_${target}
             COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz-run ${PROJECT_BINARY_DIR}/fuzz ${target} 10)
    set_tests_properties(fuzz_smoke_${target} PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED fuzz_seeds)
  endforeach()
endif()

# --- malformed models (issue 15 item 12) ---
isodex_test(model_precheck_test SOURCES model_precheck_test.cc
  LIBS isodex_indexer isodex_eval_models isodex_test_util)
isodex_test(model_commands_test SOURCES model_commands_test.cc
  LIBS isodex_storage isodex_eval_models isodex_model_mutants isodex_test_util)
add_dependencies(model_commands_test isodex)
# Mutants of real model files for scripts/fuzz-models (not in ctest).
add_executable(model_mutants_tool model_mutants_tool.cc)
target_link_libraries(model_mutants_tool PRIVATE isodex_model_mutants)
