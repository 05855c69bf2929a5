add_library(hair_indexer STATIC
  convert.cc convert.h
  hairindex_commands.cc hairindex_commands.h)
target_link_libraries(hair_indexer PUBLIC hair_formats PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(hairindex hairindex_main.cc)
target_link_libraries(hairindex PRIVATE hair_indexer)
install(TARGETS hairindex RUNTIME DESTINATION bin)
