add_library(hair_formats STATIC
  byte_reader.h
  cameras.cc cameras.h
  cem_yuksel_hair.cc
  allocator_tuning.cc allocator_tuning.h
  command_table.cc command_table.h
  ct2hair_bin.cc
  errors.cc errors.h
  example_model.cc example_model.h
  file_io.cc file_io.h
  hair_model.cc hair_model.h
  mesh.cc mesh.h
  numpy_strands.cc
  obj_strands.cc
  oriented_points.cc oriented_points.h
  progress.h
  progress_bar.cc progress_bar.h
  checksum.h
  ply_strands.cc
  strand_formats.cc strand_formats.h
  text_numbers.h
  tressfx.cc
  usc_data.cc
  usda_curves.cc)
target_include_directories(hair_formats PUBLIC ${HAIR_SOURCE_ROOT})
target_link_libraries(hair_formats PUBLIC OpenMeshCore PRIVATE nlohmann_json::nlohmann_json)

if(HAIR_BUILD_TESTS)
  add_executable(hair_formats_tests
    byte_reader_test.cc
    cameras_test.cc
    decoder_robustness_test.cc
    hair_model_test.cc
    mesh_test.cc
    oriented_points_test.cc
    real_data_test.cc
    round_trip_test.cc
    test_support.h)
  target_link_libraries(hair_formats_tests PRIVATE hair_formats GTest::gtest_main)
  target_compile_definitions(hair_formats_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  gtest_discover_tests(hair_formats_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
