# One libFuzzer target per reader (clang only; configure with -DHAIR_BUILD_FUZZERS=ON). Run them
# with scripts/fuzz.sh, which seeds each from the real files in ../shared/data and from files
# the toolkit writes.
set(HAIR_FUZZ_READERS
  "usc_data:ReadUscData"
  "cem_yuksel_hair:ReadCemYukselHair"
  "ply_strands:ReadPlyStrands"
  "obj_strands:ReadObjStrands"
  "tressfx:ReadTressFx"
  "ct2hair_bin:ReadCt2HairBin"
  "usda_curves:ReadUsdaCurves"
  "numpy_strands:ReadNumpyStrands")
foreach(entry IN LISTS HAIR_FUZZ_READERS)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 function)
  add_executable(fuzz_${name} fuzz_reader.cc)
  target_compile_definitions(fuzz_${name} PRIVATE HAIR_FUZZ_MODEL_READER=${function})
  target_link_libraries(fuzz_${name} PRIVATE hair_formats)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()

foreach(entry IN ITEMS "detect_and_read:FuzzDetectAndRead" "cameras_json:FuzzCamerasJson")
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 function)
  add_executable(fuzz_${name} fuzz_reader.cc)
  target_compile_definitions(fuzz_${name} PRIVATE HAIR_FUZZ_FUNCTION=${function})
  target_link_libraries(fuzz_${name} PRIVATE hair_formats)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
