# The reconstruction pipeline (`hairrecon run`), the paper's parts in order, one folder each, run
# stage by stage by the stage runner (stage_runner.h; the whole sequence in pipeline.h):
#   a_head_shape/    part A: frames, faces and landmarks, person masks, COLMAP, head frame, visual hull, depth
#   b_strands_2d/    part B: hair segmentation, orientation maps, 2D strands
#   c_face/          part C: the generic head fitted to the landmarks, its texture from the frames
#   d_hair_strands/  part D: X_h, 3D query strands, retrieval, deformation of the top styles,
#                    the local orientation field and the strands regrown from the scalp
#   report/          report.html: a run's files as one page with a 3D viewer
add_library(hair_recon STATIC
  pipeline.cc pipeline.h
  default_index.cc default_index.h
  stage_runner.cc stage_runner.h
  a_head_shape/colmap_sfm.cc a_head_shape/colmap_sfm.h
  a_head_shape/depth_maps.cc a_head_shape/depth_maps.h
  a_head_shape/face_landmarks.cc a_head_shape/face_landmarks.h
  a_head_shape/face_tracking.cc a_head_shape/face_tracking.h
  a_head_shape/feature_matching.cc a_head_shape/feature_matching.h
  a_head_shape/focal_refit.cc a_head_shape/focal_refit.h
  a_head_shape/head_alignment.cc a_head_shape/head_alignment.h
  a_head_shape/head_shape.cc a_head_shape/head_shape.h
  a_head_shape/person_mask.cc a_head_shape/person_mask.h
  a_head_shape/segmentation_network.cc a_head_shape/segmentation_network.h
  a_head_shape/video_frames.cc a_head_shape/video_frames.h
  a_head_shape/visual_hull.cc a_head_shape/visual_hull.h
  b_strands_2d/hair_segmentation.cc b_strands_2d/hair_segmentation.h
  b_strands_2d/hair_training_crops.cc b_strands_2d/hair_training_crops.h
  b_strands_2d/images_to_strands_2d.cc b_strands_2d/images_to_strands_2d.h
  b_strands_2d/orientation_map.cc b_strands_2d/orientation_map.h
  b_strands_2d/segment_images.cc b_strands_2d/segment_images.h
  b_strands_2d/strands_2d.cc b_strands_2d/strands_2d.h
  c_face/face_model.cc c_face/face_model.h
  c_face/head_fit.cc c_face/head_fit.h
  c_face/head_texture.cc c_face/head_texture.h
  d_hair_strands/deformable_registration.cc d_hair_strands/deformable_registration.h
  d_hair_strands/hair_colour.cc d_hair_strands/hair_colour.h
  d_hair_strands/hair_deformation.cc d_hair_strands/hair_deformation.h
  d_hair_strands/hair_hull.cc d_hair_strands/hair_hull.h
  d_hair_strands/hair_silhouette.cc d_hair_strands/hair_silhouette.h
  d_hair_strands/hair_strands.cc d_hair_strands/hair_strands.h
  d_hair_strands/orientation_field.cc d_hair_strands/orientation_field.h
  d_hair_strands/query_strands.cc d_hair_strands/query_strands.h
  d_hair_strands/regrowth.cc d_hair_strands/regrowth.h
  d_hair_strands/strand_transfer.cc d_hair_strands/strand_transfer.h
  d_hair_strands/surface_queries.cc d_hair_strands/surface_queries.h
  d_hair_strands/view_correction.cc d_hair_strands/view_correction.h
  report/run_report.cc report/run_report.h)
# The report's viewer (report/report_viewer.js) compiled in as a string.
file(READ report/report_viewer.js HAIR_REPORT_VIEWER_JS)
configure_file(report/report_viewer_js.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/recon/report/report_viewer_js.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS report/report_viewer.js)
target_include_directories(hair_recon PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# The preview draws the hull with the scenes' renderer; the head frame fits the procedural head's landmarks.
target_link_libraries(hair_recon PUBLIC hair_retrieval hair_scenes hair_synth opencv_core
  PRIVATE hair_indexer Ceres::ceres nlohmann_json::nlohmann_json CGAL::CGAL embree TBB::tbb OpenVDB::openvdb dlib::dlib Eigen3::Eigen opencv_imgproc opencv_imgcodecs opencv_videoio opencv_dnn opencv_calib3d SQLite::SQLite3)
# The project's trained hair segmentation network (b_strands_2d/hair_network/MODEL_CARD.md).
target_compile_definitions(hair_recon PRIVATE HAIR_DEFAULT_HAIR_NETWORK="${CMAKE_CURRENT_SOURCE_DIR}/b_strands_2d/hair_network/hair_unet.onnx"
  HAIR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_source_files_properties(a_head_shape/depth_maps.cc a_head_shape/visual_hull.cc PROPERTIES COMPILE_OPTIONS "-O3")

if(HAIR_BUILD_TESTS)
  add_executable(hair_recon_tests stage_runner_test.cc a_head_shape/feature_matching_test.cc a_head_shape/head_shape_test.cc a_head_shape/face_tracking_test.cc a_head_shape/focal_refit_test.cc
                 b_strands_2d/strands_2d_test.cc d_hair_strands/query_strands_test.cc
                 c_face/face_model_test.cc d_hair_strands/deformation_test.cc d_hair_strands/regrowth_test.cc d_hair_strands/hair_silhouette_test.cc
                 report/run_report_test.cc)
  target_link_libraries(hair_recon_tests PRIVATE hair_recon hair_indexer hair_measures GTest::gtest_main OpenVDB::openvdb opencv_imgproc opencv_imgcodecs SQLite::SQLite3)
  target_compile_definitions(hair_recon_tests PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")
  gtest_discover_tests(hair_recon_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
