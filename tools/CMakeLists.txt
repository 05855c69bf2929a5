# The two command-line tools: one table of subcommands each, whose Run* functions parse the
# options and call the libraries (cli_test.cc runs the binaries).
add_library(hairindex_cli STATIC hairindex_commands.cc hairindex_commands.h)
target_link_libraries(hairindex_cli PUBLIC hair_base PRIVATE hair_indexer hair_synth CLI11::CLI11 nlohmann_json::nlohmann_json)
add_executable(hairindex hairindex_main.cc)
target_link_libraries(hairindex PRIVATE hairindex_cli)

add_library(hairrecon_cli STATIC hairrecon_commands.cc hairrecon_commands.h)
target_link_libraries(hairrecon_cli PUBLIC hair_base PRIVATE hair_recon hair_scenes hair_retrieval CLI11::CLI11 nlohmann_json::nlohmann_json opencv_imgcodecs)
add_executable(hairrecon hairrecon_main.cc)
target_link_libraries(hairrecon PRIVATE hairrecon_cli)
install(TARGETS hairindex hairrecon RUNTIME DESTINATION bin)
