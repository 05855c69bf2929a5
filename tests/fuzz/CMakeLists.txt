# One libFuzzer target per reader (clang only; configure with -DHAIR_BUILD_FUZZERS=ON). Run them
# with scripts/fuzz.sh, which seeds each from the real files in ../shared/data and from files
# the toolkit writes.
# name : what the target calls (MODEL_READER: a reader returning a HairModel; FUNCTION: a
# helper in fuzz_reader.cc) : the function.
set(HAIR_FUZZ_TARGETS
  "usc_data:MODEL_READER:ReadUscData"
  "cem_yuksel_hair:MODEL_READER:ReadCemYukselHair"
  "ply_strands:MODEL_READER:ReadPlyStrands"
  "obj_strands:MODEL_READER:ReadObjStrands"
  "tressfx:MODEL_READER:ReadTressFx"
  "ct2hair_bin:MODEL_READER:ReadCt2HairBin"
  "usda_curves:MODEL_READER:ReadUsdaCurves"
  "numpy_strands:MODEL_READER:ReadNumpyStrands"
  "detect_and_read:FUNCTION:FuzzDetectAndRead"
  "cameras_json:FUNCTION:FuzzCamerasJson"
  "photo:FUNCTION:FuzzDecodePhoto")
foreach(entry IN LISTS HAIR_FUZZ_TARGETS)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 kind)
  list(GET parts 2 function)
  add_executable(fuzz_${name} fuzz_reader.cc)
  target_compile_definitions(fuzz_${name} PRIVATE HAIR_FUZZ_${kind}=${function})
  target_link_libraries(fuzz_${name} PRIVATE hair_formats)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
