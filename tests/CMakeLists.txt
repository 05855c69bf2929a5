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
# It keeps its run folder for the Blender and Chromium tests below (the fixture "e2e_run").
set(HAIR_E2E_RUN_COPY ${CMAKE_CURRENT_BINARY_DIR}/e2e-run)
target_compile_definitions(hair_frontend_tests PRIVATE
  HAIRINDEX_BINARY="$<TARGET_FILE:hairindex>"
  HAIRRECON_BINARY="$<TARGET_FILE:hairrecon>"
  HAIR_E2E_RUN_COPY="${HAIR_E2E_RUN_COPY}")
add_dependencies(hair_frontend_tests hairindex hairrecon)
gtest_discover_tests(hair_frontend_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" FIXTURES_SETUP e2e_run)

# What users open, on that run (exit 77: skipped, Blender, Chromium or playwright-core absent;
# scripts/install-deps.sh --tests installs them): the Blender add-on, installed from its zip,
# imports the hair, head and cameras headless and renders a small Cycles picture; report.html in
# headless Chromium loads with no console error, its 3D canvas draws, its warnings show.
add_test(NAME blender_import_of_the_e2e_run
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/blender/blender_import_test.sh $<TARGET_FILE:hairindex> ${HAIR_E2E_RUN_COPY} ${CMAKE_CURRENT_BINARY_DIR}/blender-picture.png)
set_tests_properties(blender_import_of_the_e2e_run PROPERTIES FIXTURES_REQUIRED e2e_run SKIP_RETURN_CODE 77 TIMEOUT 600)
find_program(HAIR_NODE node)
if(HAIR_NODE)
  add_test(NAME report_in_chromium
           COMMAND ${HAIR_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/report_browser_test.js ${HAIR_E2E_RUN_COPY} ${CMAKE_CURRENT_BINARY_DIR}/report-screenshot.png)
  set_tests_properties(report_in_chromium PROPERTIES FIXTURES_REQUIRED e2e_run SKIP_RETURN_CODE 77 TIMEOUT 300
                       ENVIRONMENT "NODE_PATH=${PROJECT_SOURCE_DIR}/.web/node_modules")
endif()
# The add-on's strand readers outside Blender (Debian's Python with NumPy).
add_test(NAME blender_addon_strand_readers COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/blender/strand_files_test.py $<TARGET_FILE:hairindex>)
set_tests_properties(blender_addon_strand_readers PROPERTIES SKIP_RETURN_CODE 77)

# The hair network's training program (scripts/train-hair-network.py) on a few drawn photos.
add_executable(hair_training_tests train_hair_network_test.cc)
target_link_libraries(hair_training_tests PRIVATE hair_recon nlohmann_json::nlohmann_json GTest::gtest_main opencv_imgcodecs opencv_imgproc opencv_dnn)
target_compile_definitions(hair_training_tests PRIVATE HAIR_TRAIN_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/train-hair-network.py")
gtest_discover_tests(hair_training_tests DISCOVERY_TIMEOUT 60 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
