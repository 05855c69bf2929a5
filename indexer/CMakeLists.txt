# `hairindex build`'s side: each style's rough mesh M_i (OpenVDB, Embree, OpenMesh) and record,
# the resumable, sliceable build of the shards, format conversion and the contact sheet.
add_library(hair_indexer STATIC
  contact_sheet.cc contact_sheet.h
  convert.cc convert.h
  index_build.cc index_build.h
  rough_mesh.cc rough_mesh.h
  style_record_builder.cc style_record_builder.h)
target_link_libraries(hair_indexer
  PUBLIC hair_index hair_formats nlohmann_json::nlohmann_json
  PRIVATE OpenVDB::openvdb TBB::tbb embree OpenMeshCore OpenMeshTools opencv_core opencv_imgproc opencv_imgcodecs)

if(HAIR_BUILD_TESTS)
  add_executable(hair_indexer_tests rough_mesh_test.cc index_build_test.cc)
  target_link_libraries(hair_indexer_tests PRIVATE hair_indexer hair_synth GTest::gtest_main)
  target_compile_definitions(hair_indexer_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  gtest_discover_tests(hair_indexer_tests DISCOVERY_TIMEOUT 120 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
