# The retrieval engine (the paper, section D): pruning by the rough hair shape, the
# tangent-constrained strand distance (Eq. 1), top K, and the policy for a video's query (pruning
# bounds widened, the direction vote); the 2D variant for the paper's ablation; and a maker of
# video-like queries for benchmarks and tests.
add_library(hair_retrieval STATIC
  oriented_point_grid.cc oriented_point_grid.h
  query_maker.cc query_maker.h
  retrieve.cc retrieve.h
  retrieve_2d.cc retrieve_2d.h
  strand_distance.cc strand_distance.h
  top_k.h
  video_retrieval.cc video_retrieval.h)
target_link_libraries(hair_retrieval PUBLIC hair_index PRIVATE TBB::tbb nlohmann_json::nlohmann_json)

if(HAIR_BUILD_TESTS)
  add_executable(hair_retrieval_tests oriented_point_grid_test.cc retrieve_test.cc)
  # The tests build small indexes from procedural databases.
  target_link_libraries(hair_retrieval_tests PRIVATE hair_retrieval hair_indexer hair_synth GTest::gtest_main)
  gtest_discover_tests(hair_retrieval_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
set_source_files_properties(retrieve.cc PROPERTIES COMPILE_OPTIONS "-O3")  # The fast stage's inner loop vectorises at -O3.
