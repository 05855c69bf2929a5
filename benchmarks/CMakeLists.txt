# Google Benchmark programs; results and commands are recorded in benchmarks/RESULTS.md.
add_executable(formats_benchmark formats_benchmark.cc)
target_link_libraries(formats_benchmark PRIVATE hair_formats benchmark::benchmark)

# Measurements of the procedural head and database: `synth_measure` prints them (RESULTS.md).
add_executable(synth_measure synth_measure.cc)
target_link_libraries(synth_measure PRIVATE hair_retrieval hair_indexer OpenVDB::openvdb)
target_compile_definitions(synth_measure PRIVATE HAIR_SHARED_DATA_DIR="${HAIR_SHARED_DATA_DIR}")

# Measurements of the indexer: `index_measure DATABASE` prints them (RESULTS.md).
add_executable(index_measure index_measure.cc)
target_link_libraries(index_measure PRIVATE hair_retrieval TBB::tbb)

# Measurements of retrieval: `retrieval_measure INDEX` prints them (RESULTS.md).
add_executable(retrieval_measure retrieval_measure.cc)
target_link_libraries(retrieval_measure PRIVATE hair_retrieval)

# The paper's 3D-vs-2D retrieval ablation: `retrieval_ablation INDEX` or `--variants DB` (RESULTS.md).
add_executable(retrieval_ablation retrieval_ablation.cc)
target_link_libraries(retrieval_ablation PRIVATE hair_retrieval)

# Stage A of the reconstruction against a rendered scene's truth: `frontend_measure SCENE RUN` (RESULTS.md).
add_executable(frontend_measure frontend_measure.cc)
target_link_libraries(frontend_measure PRIVATE hair_recon nlohmann_json::nlohmann_json)

# Hair segmentation on the real labelled photos: `hair_segmentation_measure [DATA]` (RESULTS.md).
add_executable(hair_segmentation_measure hair_segmentation_measure.cc)
target_link_libraries(hair_segmentation_measure PRIVATE hair_recon opencv_imgproc opencv_imgcodecs)

# Stage B against a rendered scene's truth: `hair_measure SCENE RUN` (RESULTS.md).
add_executable(hair_measure hair_measure.cc)
target_link_libraries(hair_measure PRIVATE hair_recon nlohmann_json::nlohmann_json)
