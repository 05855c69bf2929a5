# The retrieval engine (the paper, section D): the index opened with bounded memory, pruning by
# the rough hair shape, the tangent-constrained strand distance (Eq. 1), top K; the 2D variant for
# the paper's ablation; and a maker of video-like queries for benchmarks and tests.
add_library(hair_retrieval STATIC
  hair_index.cc hair_index.h
  oriented_point_grid.cc oriented_point_grid.h
  query_maker.cc query_maker.h
  retrieve.cc retrieve.h
  retrieve_2d.cc retrieve_2d.h
  strand_distance.cc strand_distance.h
  top_k.h)
target_link_libraries(hair_retrieval PUBLIC hair_indexer PRIVATE TBB::tbb nlohmann_json::nlohmann_json)

if(HAIR_BUILD_TESTS)
  add_executable(hair_retrieval_tests oriented_point_grid_test.cc retrieve_test.cc)
  target_link_libraries(hair_retrieval_tests PRIVATE hair_retrieval GTest::gtest_main)
  gtest_discover_tests(hair_retrieval_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
set_source_files_properties(retrieve.cc PROPERTIES COMPILE_OPTIONS "-O3")  # The fast stage's inner loop vectorises at -O3.
