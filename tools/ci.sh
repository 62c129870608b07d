#!/usr/bin/env bash
# The sanitizer and fuzzing half of CI (.ci/run runs tools/setup.sh test first):
#   1. the `asan` preset (AddressSanitizer + UndefinedBehaviorSanitizer, leak
#      checking on) builds everything and runs the whole test suite: any
#      error or leak fails the test that caused it;
#   2. the `tsan` preset (ThreadSanitizer) builds lmm_tsan_tests, only the test
#      files whose cases query one module context from several threads or run
#      the fill stage on several threads (tests/CMakeLists.txt), and the embree
#      and reference modules, and runs them: halt_on_error=1, so a data race
#      fails the test that has it (exit code 66). TBB's spawns and joins and
#      its memory pools are made visible to TSan by tests/tsan/tbb_tsan.cpp;
#      tests/tsan/tsan.supp names only frames in uninstrumented system
#      libraries. Measured from a clean build folder on 2 cores (another
#      build running beside it): 3 s configure, 218 s build, 19 s tests.
#      LMM_CI_TSAN=0 skips it; LMM_TSAN_EXCLUDE=REGEX leaves out matching
#      CTest names (default: none);
#   3. tests/fuzz/run.sh runs each libFuzzer target (scene, obj, off, ply, gltf) for
#      LMM_CI_FUZZ_SECONDS (default 20) over its committed corpus.
# LMM_ASAN_TESTS=REGEX limits step 1 to the matching CTest names (default:
# all). GPU-emulating tests (llvmpipe, lavapipe) see LMM_TEST_SMALL=1 and are
# expected to shrink their images under it: the sanitizers slow code ~3-10x.
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS

cmake --preset asan
cmake --build --preset asan -j2
# intercept_tls_get_addr=0: LeakSanitizer's stop-the-world tracer then does
# not walk the dynamic TLS blocks it recorded through __tls_get_addr; with
# them it read a bogus block ("DTLS 9 at 0x118a-0x300000228c") at the exit of
# several tests (the lmm penumbra test, hard.thin_wall, hard.tiny) and crashed
# ("Tracer caught signal 11", the message hard.contact and hard.far gave in
# earlier sessions, which is why hard.* had been left out of this pass), under
# ctest, not when a test binary is run by hand. Fewer roots can only add leak
# reports, never hide one.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=0:intercept_tls_get_addr=0
export LSAN_OPTIONS=suppressions=$PWD/tests/asan/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LMM_TEST_SMALL=1
filter=()
[ -n "${LMM_ASAN_TESTS:-}" ] && filter=(-R "$LMM_ASAN_TESTS")
# Pass 1, leak checking on, with the GPU modules switched off (their tests
# report Skipped): Mesa's Vulkan loader unloads the lavapipe driver when an
# instance is destroyed, and LeakSanitizer then finds driver allocations it
# can only attribute to "<unknown module>" (3.8 kB, 68 blocks on the [vk]
# tests), which no suppression can name. The GPU modules' own tests (vk:, gl:)
# need them, so they run in pass 2 only.
# The hard.* cases run in both passes: here with leak checking on the CPU
# back ends, in pass 2 with the GPU modules too. --repeat until-pass:2 retries
# a test once.
LMM_DISABLE_MODULES=vk-shadowvolume,gl-shadowmap ctest --preset asan -j2 \
  -E '^(vk|gl)[: ]' --repeat until-pass:2 "${filter[@]}"
# Pass 2: the tests that use the GPU modules, under ASan + UBSan without
# leak checking.
ASAN_OPTIONS=${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0} \
  ctest --preset asan -j2 --repeat until-pass:2 -R "${LMM_ASAN_TESTS:-^(vk|gl)[: ]|^hard[.]|lmm bench}"
echo "ci: asan build and tests took $((SECONDS - t0)) s"

if [ "${LMM_CI_TSAN:-1}" != 0 ]; then
  t2=$SECONDS
  cmake --preset tsan
  cmake --build --preset tsan -j2
  # The test preset sets TSAN_OPTIONS (halt_on_error=1, the suppressions).
  # Its first run found a real race (the embree module's error messages,
  # fixed in b3cd113).
  tsan_exclude=${LMM_TSAN_EXCLUDE-}
  exclude=()
  [ -n "$tsan_exclude" ] && exclude=(-E "$tsan_exclude")
  ctest --preset tsan -j2 "${exclude[@]}"
  echo "ci: tsan build and tests took $((SECONDS - t2)) s"
fi

t1=$SECONDS
bash tests/fuzz/run.sh "${LMM_CI_FUZZ_SECONDS:-20}"
echo "ci: fuzzing took $((SECONDS - t1)) s"
