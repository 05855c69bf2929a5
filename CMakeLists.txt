cmake_minimum_required(VERSION 3.25)
# C is needed by FindHDF5's C component (later layers).
project(hair_toolkit VERSION 0.1.0 DESCRIPTION "Video to 3D hair model: formats, indexer, retrieval, reconstruction" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HAIR_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(HAIR_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(HAIR_FORMATS_ONLY "Build only the formats layer and its tests (sanitizer and fuzz builds)" OFF)
option(HAIR_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
set(HAIR_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined")

add_compile_options(-Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports -Wrestrict on `"literal" + std::string` inside libstdc++ at -O2 and above, a
  # known false positive (GCC bug 105651, fixed in GCC 13).
  add_compile_options(-Wno-restrict)
endif()
if(HAIR_SANITIZE)
  add_compile_options(-fsanitize=${HAIR_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${HAIR_SANITIZE})
endif()
if(HAIR_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HAIR_BUILD_FUZZERS needs clang (libFuzzer); configure with CXX=clang++-14")
  endif()
  # Instrument everything for coverage; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(cmake/HairDependencies.cmake)

# The project root is the include root: #include "formats/hair_model.h".
set(HAIR_SOURCE_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

if(HAIR_BUILD_TESTS)
  enable_testing()
endif()

# Layers, each one library, linking downward only (README.md, "Layers"):
#   base -> formats -> synth, index -> indexer, retrieval -> scenes -> recon -> measures -> tools
add_subdirectory(base)
add_subdirectory(formats)
if(NOT HAIR_FORMATS_ONLY)
  add_subdirectory(synth)
  add_subdirectory(index)
  add_subdirectory(indexer)
  add_subdirectory(retrieval)
  add_subdirectory(scenes)
  add_subdirectory(recon)
  add_subdirectory(benchmarks)
  add_subdirectory(tools)
  if(HAIR_BUILD_TESTS)
    add_subdirectory(tests)
  endif()
endif()
if(HAIR_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
