# The base every layer uses: errors that say where and what, atomic file writes, checksums,
# progress callbacks (and the CLI's bar), the stopwatch, JSON files, command-line tables.
add_library(hair_base STATIC
  allocator_tuning.cc allocator_tuning.h
  checksum.h
  cli_parse.h
  command_table.cc command_table.h
  errors.cc errors.h
  file_io.cc file_io.h
  json_file.cc json_file.h
  progress.h
  progress_bar.cc progress_bar.h
  timer.h)
target_include_directories(hair_base PUBLIC ${HAIR_SOURCE_ROOT})
target_link_libraries(hair_base PUBLIC nlohmann_json::nlohmann_json)
