# The index on disk, both ways, with only HDF5 and FLANN: a style's record, the HDF5 shards that
# hold them, index.json, the k-d trees over strand points with tangents, and HairIndex, the index
# opened with bounded memory. Retrieval links this, not the indexer's build dependencies.
add_library(hair_index STATIC
  hair_index.cc hair_index.h
  index_shard.cc index_shard.h
  index_summary.cc index_summary.h
  oriented_point_kdtree.cc oriented_point_kdtree.h
  stored_kdtree.cc stored_kdtree.h
  style_record.cc style_record.h)
target_link_libraries(hair_index
  PUBLIC hair_formats nlohmann_json::nlohmann_json
  PRIVATE flann::flann_cpp ${HAIR_LZ4_LIBRARY} TBB::tbb hdf5::hdf5 hdf5::hdf5_cpp)

if(HAIR_BUILD_TESTS)
  add_executable(hair_index_tests index_shard_test.cc oriented_point_kdtree_test.cc stored_kdtree_test.cc)
  # The tests make their records with the indexer from procedural styles.
  target_link_libraries(hair_index_tests PRIVATE hair_index hair_indexer hair_synth GTest::gtest_main)
  gtest_discover_tests(hair_index_tests DISCOVERY_TIMEOUT 120 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
