# The fuzz targets (libFuzzer), a project of their own built with Debian's
# clang: the parsers of what isodex reads from files, the store and its
# workers, compiled from their sources with coverage, AddressSanitizer and
# UndefinedBehaviorSanitizer. The main build configures it when clang++
# and libFuzzer work (../CMakeLists.txt); `make fuzz` runs each target.
cmake_minimum_required(VERSION 3.22)
project(isodex_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(ISODEX_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)

set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined)
add_compile_options(-O1 -g -fno-omit-frame-pointer ${SANITIZE})
add_link_options(${SANITIZE})

# The sources under test, with coverage for the fuzzer.
add_library(isodex_fuzzed STATIC
  ${ISODEX_ROOT}/core/model_info.cc
  ${ISODEX_ROOT}/storage/checksum.cc
  ${ISODEX_ROOT}/storage/record_checks.cc
  ${ISODEX_ROOT}/storage/record_codec.cc
  ${ISODEX_ROOT}/storage/vector_index.cc
  ${ISODEX_ROOT}/storage/vector_rows.cc
  ${ISODEX_ROOT}/indexer/model_precheck.cc
  ${ISODEX_ROOT}/indexer/record_wire.cc
)
target_compile_options(isodex_fuzzed PRIVATE -fsanitize=fuzzer-no-link)
target_include_directories(isodex_fuzzed PUBLIC ${ISODEX_ROOT})
target_include_directories(isodex_fuzzed SYSTEM PRIVATE ${FLANN_INCLUDE_DIR})
target_link_libraries(isodex_fuzzed PUBLIC Eigen3::Eigen absl::status absl::statusor
                      absl::strings absl::span ${LZ4_LIBRARY})

foreach(target record_wire_fuzz signature_blob_fuzz index_file_fuzz model_precheck_fuzz)
  add_executable(${target} ${target}.cc)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE isodex_fuzzed)
endforeach()

# Valid inputs of every target, the fuzzers' starting corpus.
add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE isodex_fuzzed)
