add_library(hair_recon STATIC
  camera_path.cc camera_path.h
  camera_summary.cc camera_summary.h
  colmap_sfm.cc colmap_sfm.h
  depth_maps.cc depth_maps.h
  face_landmarks.cc face_landmarks.h
  feature_matching.cc feature_matching.h
  frontend.cc frontend.h
  frontend_accuracy.cc frontend_accuracy.h
  hair_accuracy.cc hair_accuracy.h
  hair_segmentation.cc hair_segmentation.h
  hair_stage.cc hair_stage.h
  head_alignment.cc head_alignment.h
  image_files.cc image_files.h
  json_file.cc json_file.h
  orientation_map.cc orientation_map.h
  person_mask.cc person_mask.h
  query_strands.cc query_strands.h
  segmentation_network.cc segmentation_network.h
  strands_2d.cc strands_2d.h
  video_frames.cc video_frames.h
  visual_hull.cc visual_hull.h
  hairrecon_commands.cc hairrecon_commands.h
  render.cc render.h
  render_scene.cc render_scene.h
  scene_set.cc scene_set.h)
target_link_libraries(hair_recon PUBLIC hair_retrieval opencv_core PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json embree TBB::tbb OpenVDB::openvdb dlib::dlib Eigen3::Eigen opencv_imgproc opencv_imgcodecs opencv_videoio opencv_dnn SQLite::SQLite3)
set_source_files_properties(render.cc depth_maps.cc visual_hull.cc PROPERTIES COMPILE_OPTIONS "-O3")

add_executable(hairrecon hairrecon_main.cc)
target_link_libraries(hairrecon PRIVATE hair_recon)
install(TARGETS hairrecon RUNTIME DESTINATION bin)

if(HAIR_BUILD_TESTS)
  add_executable(hair_recon_tests camera_summary_test.cc feature_matching_test.cc frontend_test.cc hair_stage_test.cc render_test.cc)
  target_link_libraries(hair_recon_tests PRIVATE hair_recon GTest::gtest_main opencv_imgproc opencv_imgcodecs SQLite::SQLite3)
  target_compile_definitions(hair_recon_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  gtest_discover_tests(hair_recon_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
