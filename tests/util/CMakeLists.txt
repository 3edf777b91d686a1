# Shared test helpers, one target per dependency (as libigl keeps its
# dependency-specific code apart): the plain helpers link only abseil; the
# ones that need OpenCASCADE, the store or zlib have their own targets.

# Files, scratch directories, waiting on a condition, running the `isodex`
# binary of the build, other processes through /proc. status_matchers.h
# (header only) needs gtest, which every test binary links.
add_library(isodex_test_util STATIC
  cli_process.cc
  files.cc
  processes.cc
  wait.cc
)
target_include_directories(isodex_test_util PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(isodex_test_util PUBLIC ISODEX_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(isodex_test_util PUBLIC absl::status absl::statusor absl::strings)

# Malformed copies of real model files (plain C++).
add_library(isodex_model_mutants STATIC model_mutants.cc)
target_include_directories(isodex_model_mutants PUBLIC ${PROJECT_SOURCE_DIR})

# Sampling a shape built in memory; a part record of it (no detection).
add_library(isodex_test_sampling STATIC sampled_shape.cc)
target_link_libraries(isodex_test_sampling PUBLIC isodex_occt isodex_storage)

# The gRPC tests' fixture store and `isodex serve` subprocess.
add_library(isodex_test_grpc STATIC grpc_server.cc)
target_link_libraries(isodex_test_grpc PUBLIC isodex_test_util isodex_storage)

# Ground-truth nets (analytic patches and exact copies) for tests/benchmarks.
add_library(isodex_synthetic STATIC synthetic_net.cc synthetic_scenes.cc)
target_link_libraries(isodex_synthetic PUBLIC isodex_core)

# Clusters planted in noise for the clustering test and benchmark.
add_library(isodex_planted_clusters STATIC planted_clusters.cc)
target_include_directories(isodex_planted_clusters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_planted_clusters PUBLIC isodex_core)

# A small PNG decoder for the browser test.
find_package(ZLIB REQUIRED)
add_library(isodex_png_reader STATIC png_reader.cc)
target_include_directories(isodex_png_reader PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(isodex_png_reader PUBLIC isodex_test_util absl::status absl::statusor
                      ZLIB::ZLIB)

# Header-only: storage_fixtures.h (PartRecords for the storage tests),
# report_fixtures.h (models for the report tests), surface_probe.h
# (points on an OpenCASCADE surface).

# A store of either backend for parameterised tests (SQLite file or a
# schema of the test PostgreSQL cluster).
add_library(isodex_test_store STATIC store_backends.cc legacy_rows.cc)
target_link_libraries(isodex_test_store PUBLIC isodex_test_util isodex_storage
  PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL)
