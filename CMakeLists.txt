cmake_minimum_required(VERSION 3.22)
project(isodex VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Release keeps assertions: programmer errors must still stop the program.
set(CMAKE_CXX_FLAGS_RELEASE "-O2")

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(OpenCASCADE REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Spectra REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
# FLANN's C++ API is header-only; its serialisation needs lz4.
find_path(FLANN_INCLUDE_DIR flann/flann.hpp REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(PostgreSQL REQUIRED)  # libpq (Debian libpq-dev)

# Version of the detection pipeline; stored results of another version are
# stale and get recomputed.
set(ISODEX_DETECTOR_VERSION "isodex-detect-0.8")

add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(indexer)
add_subdirectory(query)
add_subdirectory(proto)
add_subdirectory(tools)
add_subdirectory(eval)

# The fuzz targets (fuzz/, libFuzzer): a project of their own, built with
# clang when clang++ and its libFuzzer work, else left out (the inputs that
# once crashed them are still replayed by tests/fuzz_inputs_test).
set(ISODEX_FUZZ_TARGETS record_wire_fuzz signature_blob_fuzz index_file_fuzz model_precheck_fuzz)
find_program(ISODEX_CLANGXX NAMES clang++ clang++-14)
set(ISODEX_FUZZ OFF)
if(ISODEX_CLANGXX)
  set(probe ${CMAKE_BINARY_DIR}/fuzz-probe)
  file(WRITE ${probe}.cc
       "extern \"C\" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }\n")
  execute_process(COMMAND ${ISODEX_CLANGXX} -fsanitize=fuzzer,address,undefined ${probe}.cc
                          -o ${probe} RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(probe_rc EQUAL 0)
    set(ISODEX_FUZZ ON)
  endif()
endif()
message(STATUS "isodex fuzz targets (clang + libFuzzer): ${ISODEX_FUZZ}")
if(ISODEX_FUZZ)
  include(ExternalProject)
  ExternalProject_Add(isodex_fuzz
    SOURCE_DIR ${PROJECT_SOURCE_DIR}/fuzz
    BINARY_DIR ${PROJECT_BINARY_DIR}/fuzz
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${ISODEX_CLANGXX} -DCMAKE_BUILD_TYPE=Release
    BUILD_ALWAYS ON
    INSTALL_COMMAND "")
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
