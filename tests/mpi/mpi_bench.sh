#!/usr/bin/env bash
# CTest: `mpirun -np 2 lmm bench` against one process (docs/mpi.md).
#   usage: mpi_bench.sh CASE LMM MPIEXEC HAVE_MPI SCENES_DIR WORK_DIR
# CASE bench-same: a small matrix (gazebo and park at 32² and 64², rt,
#   lmm+embree, lmm+gl-shadowmap, lmm+embree:light, area:4, area:16 and the
#   equal-time runs,
#   2 repetitions, area:16 references not cached) with one process and with
#   2 ranks. Tolerance 0: bench.csv without its timing columns (the *_s,
#   *_ratio and peak_rss_bytes columns; an equal-time row's sample count
#   comes from the times, so of those rows only scene, size, h, r/h, module,
#   repeats and equal_time_of are compared) must have 0 differing lines, the
#   pictures under images/ 0 differing files, the cached references 0
#   differing files; and both ranks must have rendered cells.
# CASE bench-fail-module, bench-fail-mismatch, bench-fail-options,
#   bench-fail-dies: rank 1 cannot run gl-shadowmap, loads a different
#   park.json, is given other options, or is killed (SIGKILL) after its first
#   cell: the job must exit != 0, name rank 1, and leave no report, no
#   --out folder and no cache entry.
# Exit 77 (CTest: skipped, with the reason) when mpirun or MPI is absent.
set -uo pipefail
case_=$1 lmm=$2 mpiexec=$3 have_mpi=$4 scenes=$5 work=$6
source "$(dirname "$0")/common.sh"
"$lmm" modules | grep -q '^gl-shadowmap .* yes' || { echo "SKIP: gl-shadowmap is not usable here"; exit 77; }

args=(--scenes gazebo,park --sizes 32,64 --h 2 --r-over-h 2.1
      --methods rt,lmm+embree,lmm+gl-shadowmap,lmm+embree:light,area:4,area:16 --reference area:16
      --repeat 2 --node-samples 8 --thumb 32 --threads 1)

# bench.csv without the columns that are times (see above).
strip() {
  awk 'BEGIN { FS = OFS = "," }
    NR == 1 { for (i = 1; i <= NF; i++) { name[i] = $i; if ($i == "equal_time_of") n = i } }
    { eq = NR > 1 && $n != ""; line = ""
      for (i = 1; i <= NF; i++) { c = name[i]
        if (c ~ /_s$/ || c ~ /_ratio$/ || c == "peak_rss_bytes") continue
        if (eq && c !~ /^(scene|size|h|r_over_h|module|repeats|equal_time_of)$/) continue
        line = line (line == "" ? "" : ",") $i }
      print line }' "$1"
}

fails() {  # fails EXPECTED-MESSAGE RANK1-PREFIX...: rank 0 normal, rank 1 run through the prefix
  local expect=$1; shift
  "${mpi[@]}" -np 1 "$lmm" bench --scenes-dir "$scenes" "${args[@]}" --cache-dir cache --out out : \
    -np 1 "$@" "$lmm" bench --scenes-dir "${rank1_scenes:-$scenes}" "${args[@]}" ${rank1_args:-} \
    --cache-dir cache --out out >log.txt 2>&1 &
  local job=$!
  if [ -n "${kill_after_first_cell:-}" ]; then  # rank 1 wrote its pid; kill it after its first cell
    for _ in $(seq 600); do grep -q "^bench: rank 1/2:" log.txt && break; sleep 0.1; done
    grep -q "^bench: rank 1/2:" log.txt || { echo "FAIL: rank 1 rendered no cell"; exit 1; }
    kill -KILL "$(cat rank1.pid)"
    echo "killed rank 1 (pid $(cat rank1.pid)) after its first cell"
  fi
  wait "$job"
  local rc=$?
  tail -n 20 log.txt
  expect_failed_job "$rc" "rank 1" "$expect" scenes1 rank1.pid
}

case $case_ in
  bench-same)
    "$lmm" bench --scenes-dir "$scenes" "${args[@]}" --cache-dir cache1 --out one 2>one.log ||
      { tail one.log; echo "FAIL: one process failed"; exit 1; }
    "${mpi[@]}" -np 2 "$lmm" bench --scenes-dir "$scenes" "${args[@]}" --cache-dir cache2 --out two \
      2>two.log || { tail -n 30 two.log; echo "FAIL: mpirun -np 2 failed"; exit 1; }
    strip one/bench.csv >one.txt && strip two/bench.csv >two.txt
    rows=$(($(wc -l <one.txt) - 1))
    d=$(diff one.txt two.txt | grep -c '^[<>]')
    echo "bench.csv rows: $rows (one process), $(($(wc -l <two.txt) - 1)) (2 ranks)"
    echo "differing lines of bench.csv without timings: $d (tolerance 0)"
    [ "$rows" -ge 20 ] || { echo "FAIL: expected at least 20 rows"; exit 1; }
    [ "$d" -eq 0 ] || { diff one.txt two.txt | head -n 20; echo "FAIL: reports differ"; exit 1; }
    p=$(diff -rq one/images two/images | wc -l)
    echo "differing or missing pictures: $p of $(ls one/images | wc -l) (tolerance 0)"
    [ "$p" -eq 0 ] || { diff -rq one/images two/images | head; echo "FAIL: pictures differ"; exit 1; }
    c=$(diff -rq cache1 cache2 | wc -l)
    echo "differing or missing cached references: $c of $(ls cache1/references | wc -l) (tolerance 0)"
    [ "$c" -eq 0 ] || { diff -rq cache1 cache2; echo "FAIL: references differ"; exit 1; }
    for r in 0 1; do
      n=$(grep -c "^bench: rank $r/2:" two.log)
      echo "cells rendered by rank $r: $n (expected > 0)"
      [ "$n" -gt 0 ] || { echo "FAIL: rank $r rendered nothing"; exit 1; }
    done
    for f in bench.csv results.md index.html; do
      [ -s "two/$f" ] || { echo "FAIL: two/$f missing"; exit 1; }
    done ;;
  bench-fail-module) fails "gl-shadowmap" env LMM_DISABLE_MODULES=gl-shadowmap ;;
  bench-fail-mismatch)
    mkdir scenes1 && cp "$scenes/gazebo.json" scenes1/ && ln -s "$scenes/generated" scenes1/generated
    sed 's/"max_depth": *\([0-9]*\)/"max_depth": \1 /' "$scenes/park.json" >scenes1/park.json
    cmp -s scenes1/park.json "$scenes/park.json" && printf '\n' >>scenes1/park.json
    rank1_scenes=$PWD/scenes1 fails "differs from rank 0" env ;;
  bench-fail-options)  # rank 1 given other options rendered other cells into the report
    for opt in "--aa 2" "--no-rt-beside" "--sizes 32"; do
      echo "rank 1 with $opt"
      rank1_args=$opt fails "differ from rank 0's" env
      rm -f log.txt
    done ;;
  bench-fail-dies)  # mpirun's own message: "process rank 1 ... exited on signal 9"
    kill_after_first_cell=1 fails "signal 9" sh -c 'echo $$ >rank1.pid; exec "$@"' sh ;;
  *) echo "unknown case $case_"; exit 2 ;;
esac
echo PASS
