# File formats (11 strand formats, meshes, cameras.json, the run's images) and the geometry every
# layer shares (the Vec3, camera centres, pixel rays, look-at poses, camera summaries).
add_library(hair_formats STATIC
  byte_reader.h
  camera_geometry.cc camera_geometry.h
  camera_summary.cc camera_summary.h
  cameras.cc cameras.h
  cem_yuksel_hair.cc
  ct2hair_bin.cc
  example_model.cc example_model.h
  hair_model.cc hair_model.h
  image_files.cc image_files.h
  mesh.cc mesh.h
  numpy_strands.cc
  obj_strands.cc
  oriented_points.cc oriented_points.h
  ply_strands.cc
  strand_formats.cc strand_formats.h
  text_numbers.h
  tressfx.cc
  usc_data.cc
  usda_curves.cc
  vec3.h)
target_include_directories(hair_formats PUBLIC ${HAIR_SOURCE_ROOT})
target_link_libraries(hair_formats PUBLIC hair_base OpenMeshCore opencv_core PRIVATE nlohmann_json::nlohmann_json opencv_imgcodecs)

if(HAIR_BUILD_TESTS)
  add_executable(hair_formats_tests
    byte_reader_test.cc
    camera_summary_test.cc
    cameras_test.cc
    decoder_robustness_test.cc
    hair_model_test.cc
    mesh_test.cc
    oriented_points_test.cc
    real_data_test.cc
    round_trip_test.cc
    test_support.h)
  target_link_libraries(hair_formats_tests PRIVATE hair_formats GTest::gtest_main opencv_imgcodecs)
  target_compile_definitions(hair_formats_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  gtest_discover_tests(hair_formats_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
