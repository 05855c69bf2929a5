# The accuracy measures: a run scored against a rendered scene's truth (cameras, hull, masks,
# depth, hair IoU as in the paper's Table 1, strand precision and recall). The measuring programs
# below and the end-to-end test use them.
add_library(hair_measures STATIC
  measures/frontend_accuracy.cc measures/frontend_accuracy.h
  measures/hair_accuracy.cc measures/hair_accuracy.h
  measures/head_accuracy.cc measures/head_accuracy.h
  measures/landmark_accuracy.cc measures/landmark_accuracy.h
  measures/scene_frames.cc measures/scene_frames.h)
target_link_libraries(hair_measures PUBLIC hair_recon PRIVATE nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs)
if(HAIR_BUILD_TESTS)
  add_executable(hair_measures_tests measures/measures_test.cc)
  target_link_libraries(hair_measures_tests PRIVATE hair_measures GTest::gtest_main)
  gtest_discover_tests(hair_measures_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()

if(NOT HAIR_BUILD_BENCHMARKS)
  return()
endif()

# Google Benchmark programs; results and commands are recorded in benchmarks/RESULTS.md.
add_executable(formats_benchmark formats_benchmark.cc)
target_link_libraries(formats_benchmark PRIVATE hair_formats benchmark::benchmark)

# Measurements of the procedural head and database: `synth_measure` prints them (RESULTS.md).
add_executable(synth_measure synth_measure.cc)
target_link_libraries(synth_measure PRIVATE hair_retrieval hair_synth OpenVDB::openvdb)
target_compile_definitions(synth_measure PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")

# Measurements of the indexer: `index_measure DATABASE` prints them (RESULTS.md).
add_executable(index_measure index_measure.cc)
target_link_libraries(index_measure PRIVATE hair_retrieval hair_indexer TBB::tbb)

# Measurements of retrieval: `retrieval_measure INDEX` prints them (RESULTS.md).
add_executable(retrieval_measure retrieval_measure.cc)
target_link_libraries(retrieval_measure PRIVATE hair_retrieval hair_indexer)

# The paper's 3D-vs-2D retrieval ablation: `retrieval_ablation INDEX` or `--variants DB` (RESULTS.md).
add_executable(retrieval_ablation retrieval_ablation.cc)
target_link_libraries(retrieval_ablation PRIVATE hair_retrieval hair_indexer)

# Stage A of the reconstruction against a rendered scene's truth: `frontend_measure SCENE RUN` (RESULTS.md).
add_executable(frontend_measure frontend_measure.cc)
target_link_libraries(frontend_measure PRIVATE hair_measures nlohmann_json::nlohmann_json)

# dlib's landmarks against the truth by the face's yaw: `landmark_measure SCENE ...` (RESULTS.md).
add_executable(landmark_measure landmark_measure.cc)
target_link_libraries(landmark_measure PRIVATE hair_measures)

# Hair segmentation on the real labelled photos: `hair_segmentation_measure [DATA]` (RESULTS.md).
add_executable(hair_segmentation_measure hair_segmentation_measure.cc)
target_link_libraries(hair_segmentation_measure PRIVATE hair_recon opencv_imgproc opencv_imgcodecs)

# Part C's head against a rendered scene's truth: `head_measure SCENE RUN ...` (RESULTS.md).
add_executable(head_measure head_measure.cc)
target_link_libraries(head_measure PRIVATE hair_measures)

# Stage B against a rendered scene's truth: `hair_measure SCENE RUN` (RESULTS.md).
add_executable(hair_measure hair_measure.cc)
target_link_libraries(hair_measure PRIVATE hair_measures nlohmann_json::nlohmann_json)

# The focal length's refit on COLMAP's best-fitting points against the truth:
# `focal_refit_measure MODEL TRUE_FOCAL ...` (RESULTS.md, "The focal length on the points that fit best").
add_executable(focal_refit_measure focal_refit_measure.cc)
target_link_libraries(focal_refit_measure PRIVATE hair_recon)
