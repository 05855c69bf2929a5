# Scenes with known truth, to test and measure the reconstruction on: an Embree renderer of hair
# on a head (and the ray caster the pipeline draws its preview with), camera paths, rendered
# scenes with their truth (cameras, masks, depth, 2D orientation) and the fixed scene sets.
add_library(hair_scenes STATIC
  camera_path.cc camera_path.h
  render.cc render.h
  render_scene.cc render_scene.h
  scene_set.cc scene_set.h
  wear.cc wear.h)
target_link_libraries(hair_scenes PUBLIC hair_synth hair_formats opencv_core PRIVATE nlohmann_json::nlohmann_json embree TBB::tbb opencv_imgproc opencv_imgcodecs opencv_videoio)
set_source_files_properties(render.cc PROPERTIES COMPILE_OPTIONS "-O3")

if(HAIR_BUILD_TESTS)
  add_executable(hair_scenes_tests render_test.cc wear_test.cc)
  target_link_libraries(hair_scenes_tests PRIVATE hair_scenes GTest::gtest_main opencv_imgproc opencv_imgcodecs)
  gtest_discover_tests(hair_scenes_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
