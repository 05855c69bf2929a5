# End-to-end tests of the command-line tools: they run the real binaries on small procedural data.
add_executable(hair_cli_tests cli_test.cc)
target_link_libraries(hair_cli_tests PRIVATE hair_formats nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(hair_cli_tests PRIVATE
  HAIRINDEX_BINARY="$<TARGET_FILE:hairindex>"
  HAIRRECON_BINARY="$<TARGET_FILE:hairrecon>")
add_dependencies(hair_cli_tests hairindex hairrecon)
gtest_discover_tests(hair_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# Stage A of `hairrecon run` on a rendered scene (COLMAP included: about two minutes).
add_executable(hair_frontend_tests frontend_e2e_test.cc)
target_link_libraries(hair_frontend_tests PRIVATE hair_measures nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(hair_frontend_tests PRIVATE
  HAIRINDEX_BINARY="$<TARGET_FILE:hairindex>"
  HAIRRECON_BINARY="$<TARGET_FILE:hairrecon>")
add_dependencies(hair_frontend_tests hairindex hairrecon)
gtest_discover_tests(hair_frontend_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# The hair network's training program (scripts/train-hair-network.py) on a few drawn photos.
add_executable(hair_training_tests train_hair_network_test.cc)
target_link_libraries(hair_training_tests PRIVATE hair_recon nlohmann_json::nlohmann_json GTest::gtest_main opencv_imgcodecs opencv_imgproc opencv_dnn)
target_compile_definitions(hair_training_tests PRIVATE HAIR_TRAIN_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/train-hair-network.py")
gtest_discover_tests(hair_training_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
