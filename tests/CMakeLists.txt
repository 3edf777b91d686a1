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

# --- core (pure) ---
# Ground-truth nets (analytic patches and exact copies) for tests/benchmarks.
add_library(isodex_synthetic STATIC synthetic_net.cc)
target_link_libraries(isodex_synthetic PUBLIC isodex_core)
isodex_test(pairing_test SOURCES pairing_test.cc LIBS isodex_synthetic)
isodex_test(isometry_test SOURCES isometry_test.cc LIBS isodex_core)

# --- core/occt ---
isodex_test(signature_test SOURCES signature_test.cc LIBS isodex_occt)
isodex_test(sampler_test SOURCES sampler_test.cc LIBS isodex_occt)
isodex_test(model_read_test SOURCES model_read_test.cc LIBS isodex_occt)
add_dependencies(model_read_test isodex)

# --- tools ---

# --- benchmarks ---
isodex_benchmark(bench_sampling SOURCES sampling_benchmark.cc LIBS isodex_occt)
isodex_benchmark(bench_pairing SOURCES pairing_benchmark.cc LIBS isodex_synthetic)
isodex_benchmark(bench_isometry SOURCES isometry_benchmark.cc LIBS isodex_core)
