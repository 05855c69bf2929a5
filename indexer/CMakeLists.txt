add_library(hair_indexer STATIC
  contact_sheet.cc contact_sheet.h
  convert.cc convert.h
  hairindex_commands.cc hairindex_commands.h
  hairstyle_generator.cc hairstyle_generator.h
  index_build.cc index_build.h
  index_shard.cc index_shard.h
  oriented_point_kdtree.cc oriented_point_kdtree.h
  procedural_head.cc procedural_head.h
  rough_mesh.cc rough_mesh.h
  stored_kdtree.cc stored_kdtree.h
  style_record.cc style_record.h
  synth.cc synth.h)
target_link_libraries(hair_indexer
  PUBLIC hair_formats nlohmann_json::nlohmann_json
  PRIVATE CLI11::CLI11 flann::flann_cpp ${HAIR_LZ4_LIBRARY} OpenVDB::openvdb TBB::tbb embree OpenMeshCore OpenMeshTools opencv_core opencv_imgproc opencv_imgcodecs hdf5::hdf5 hdf5::hdf5_cpp)

add_executable(hairindex hairindex_main.cc)
target_link_libraries(hairindex PRIVATE hair_indexer)
install(TARGETS hairindex RUNTIME DESTINATION bin)

if(HAIR_BUILD_TESTS)
  add_executable(hair_indexer_tests procedural_head_test.cc hairstyle_generator_test.cc synth_test.cc rough_mesh_test.cc index_shard_test.cc index_build_test.cc oriented_point_kdtree_test.cc stored_kdtree_test.cc test_head.h)
  target_link_libraries(hair_indexer_tests PRIVATE hair_indexer opencv_imgcodecs GTest::gtest_main)
  target_compile_definitions(hair_indexer_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  target_include_directories(hair_indexer_tests PRIVATE ${HAIR_SOURCE_ROOT})
  gtest_discover_tests(hair_indexer_tests DISCOVERY_TIMEOUT 120 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
