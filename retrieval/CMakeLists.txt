# The retrieval engine: the tangent-constrained strand distance (the paper's Eq. 1) over the
# index. Today: its exact inner step, nearest compatible oriented point.
add_library(hair_retrieval STATIC oriented_point_grid.cc oriented_point_grid.h)
target_link_libraries(hair_retrieval PUBLIC hair_indexer)

if(HAIR_BUILD_TESTS)
  add_executable(hair_retrieval_tests oriented_point_grid_test.cc)
  target_link_libraries(hair_retrieval_tests PRIVATE hair_retrieval GTest::gtest_main)
  gtest_discover_tests(hair_retrieval_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
