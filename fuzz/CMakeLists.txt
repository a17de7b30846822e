# libFuzzer targets (preset fuzz: clang, address + undefined sanitizers). Run them with
# scripts/fuzz.sh, which builds the seed corpora from the project's own files.
foreach(t case mesh checkpoint result)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE ss_scene)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
