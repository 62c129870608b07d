# libFuzzer targets (configure with the `fuzz` preset: clang-14, LMM_FUZZ=ON).
# Each target feeds one loader arbitrary bytes; a clean InputError is the only
# acceptable failure, anything else (a crash, a sanitizer report, another
# exception, a hang) is a bug. tests/fuzz/run.sh builds and runs them.
foreach(target scene obj off ply gltf)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE lmm_core)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
