# Procedural data, since no large hairstyle database is public: the procedural head with its
# scalp, landmarks and shape factors; the hairstyle generator; `hairindex synth`'s database.
add_library(hair_synth STATIC
  hairstyle_generator.cc hairstyle_generator.h
  procedural_head.cc procedural_head.h
  synth.cc synth.h)
target_link_libraries(hair_synth PUBLIC hair_formats PRIVATE nlohmann_json::nlohmann_json TBB::tbb OpenVDB::openvdb)

if(HAIR_BUILD_TESTS)
  add_executable(hair_synth_tests procedural_head_test.cc hairstyle_generator_test.cc synth_test.cc test_head.h)
  # The contact sheet that `hairindex synth` draws is the indexer's.
  target_link_libraries(hair_synth_tests PRIVATE hair_synth hair_indexer opencv_imgcodecs GTest::gtest_main)
  target_compile_definitions(hair_synth_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  gtest_discover_tests(hair_synth_tests DISCOVERY_TIMEOUT 120 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
