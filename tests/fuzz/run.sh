#!/usr/bin/env bash
# Builds the libFuzzer targets (preset `fuzz`: clang-14, ASan + UBSan) and runs
# each for a bounded time over its committed seed corpus. Fails (exit 1) on any
# crash, sanitizer report, escaped exception, timeout or memory blow-up; the
# input that did it is left in build/fuzz/artifacts/ (add it as a regression
# test in tests/test_hard_fuzz_regressions.cpp, and copy it to
# tests/fuzz/regressions/<target>/, which seeds every later run).
#   tests/fuzz/run.sh [SECONDS_PER_TARGET] [TARGET...]   (default 30 s; scene obj off ply gltf)
# LMM_FUZZ_JOBS=N runs N targets side by side (default 1: CI machines are small).
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-30}
shift || true
targets=("$@")
((${#targets[@]})) || targets=(scene obj off ply gltf)

# Leaks inside system libraries that are theirs to fix (tests/asan/lsan.supp
# says which and why); tools/ci.sh sets the same.
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/tests/asan/lsan.supp:print_suppressions=0}
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j2
out=build/fuzz
mkdir -p "$out/artifacts"
fail=0
run_one() {
  local t=$1 work=$out/work/$1
  mkdir -p "$work" "tests/fuzz/regressions/$t"
  local dict=()
  [ -f "tests/fuzz/$t.dict" ] && dict=(-dict="tests/fuzz/$t.dict")
  # New inputs go to the work folder (first), the committed seeds stay as they are.
  # -timeout: one input taking longer than 10 s is a hang; -rss_limit_mb: a blow-up.
  # Seeds: the committed corpus and every input that once crashed a loader.
  if "$out/tests/fuzz/fuzz_$t" "$work" "tests/fuzz/corpus/$t" "tests/fuzz/regressions/$t" "${dict[@]}" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
      -artifact_prefix="$out/artifacts/$t-" -print_final_stats=1 >"$out/$t.log" 2>&1; then
    echo "fuzz $t: ok ($(grep -m1 -o 'stat::number_of_executed_units: *[0-9]*' "$out/$t.log" | grep -o '[0-9]*$') runs in ${seconds} s)"
  else
    echo "fuzz $t: FAILED, see $out/$t.log and $out/artifacts/"
    grep -E "ERROR|SUMMARY|what\(\)|terminate called|runtime error|Test unit written|#1[0-9] " \
      "$out/$t.log" | head -n 30
    return 1
  fi
}
jobs=${LMM_FUZZ_JOBS:-1}
pids=()
for t in "${targets[@]}"; do
  if ((jobs > 1)); then
    run_one "$t" & pids+=($!)
    if ((${#pids[@]} >= jobs)); then wait "${pids[0]}" || fail=1; pids=("${pids[@]:1}"); fi
  else
    run_one "$t" || fail=1
  fi
done
for p in "${pids[@]}"; do wait "$p" || fail=1; done
exit $fail
