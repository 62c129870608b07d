#!/usr/bin/env bash
# CTest: `mpirun -np 2 lmm render` against one process (docs/mpi.md).
#   usage: mpi_render.sh CASE LMM MPIEXEC HAVE_MPI SCENES_DIR WORK_DIR
# CASE same-rt, same-lmm-embree, same-lmm-gl, same-aa, same-aa-light: the 2-rank image must
#   equal the 1-process image bit for bit (tolerance: 0 differing bytes of
#   the .pfm files, i.e. 0 differing pixels);
# CASE fail-missing, fail-module, fail-mismatch: one rank cannot start (a
#   scene file missing on it, its module switched off, its scene file
#   different): the job must exit != 0, print that rank's message and leave
#   no output file.
# Exit 77 (CTest: skipped, with the reason) when mpirun or MPI is absent.
set -uo pipefail
case_=$1 lmm=$2 mpiexec=$3 have_mpi=$4 scenes=$5 work=$6
source "$(dirname "$0")/common.sh"

same() {  # same ARGS...: one process and two ranks, compared
  "$lmm" render "$@" -o one.pfm -q --threads 1 || { echo "FAIL: one process failed"; exit 1; }
  "${mpi[@]}" -np 2 "$lmm" render "$@" -o two.pfm -q --threads 1 --stats-json two.json ||
    { echo "FAIL: mpirun -np 2 failed"; exit 1; }
  local d
  d=$(cmp -l one.pfm two.pfm | wc -l)
  echo "differing bytes (one process vs 2 ranks): $d (tolerance 0)"
  grep -q '"ranks": 2' two.json || { echo "FAIL: the statistics hold no 2-rank section"; exit 1; }
  [ "$d" -eq 0 ] || { "$lmm" compare one.pfm two.pfm; echo "FAIL: images differ"; exit 1; }
}

fails() {  # fails EXPECTED-MESSAGE RANK1-COMMAND...: rank 0 normal, rank 1 as given
  local expect=$1; shift
  "${mpi[@]}" -np 1 "$lmm" render "$scenes/default.json" -o out.png -q --threads 1 : -np 1 "$@" \
    >log.txt 2>&1
  local rc=$?
  cat log.txt
  expect_failed_job "$rc" "rank 1 of 2" "$expect" bad.json default
}

case $case_ in
  same-rt) same "$scenes/garden.json" --method rt --size 256x256 ;;
  same-lmm-embree) same "$scenes/garden.json" --method lmm --h 2 --visibility embree --size 256x256 ;;
  same-lmm-gl)
    "$lmm" modules | grep -q '^gl-shadowmap .* yes' || { echo "SKIP: gl-shadowmap is not usable here"; exit 77; }
    same "$scenes/default.json" --method lmm --visibility gl-shadowmap ;;
  same-aa) same "$scenes/default.json" --method lmm --aa 4 ;;
  # The light's sub-samples share blocker searches within a chunk of pixels:
  # the chunks must not depend on which pixels a rank owns (they differed,
  # 67 dB, when chunks ran along the rank's rows).
  same-aa-light) same "$scenes/default.json" --method lmm --penumbra light --aa 3 --size 128x96 ;;
  fail-missing) fails "no-such-scene.json" "$lmm" render "$work/no-such-scene.json" -o out.png -q ;;
  fail-module)
    fails "embree" env LMM_DISABLE_MODULES=embree "$lmm" render "$scenes/default.json" -o out.png -q ;;
  fail-mismatch)
    ln -s "$scenes/default" default  # its meshes, named relative to the scene file
    sed 's/"max_depth": *\([0-9]*\)/"max_depth": \1 /' "$scenes/default.json" > bad.json
    cmp -s bad.json "$scenes/default.json" && printf '\n' >> bad.json
    fails "differs from rank 0" "$lmm" render bad.json -o out.png -q ;;
  fail-options)
    # Ranks given other options crashed (--h), hung (--aa, --method) or wrote
    # a mixed image with exit 0 (--size); a command line that does not parse
    # left the other rank waiting.
    for opt in "--h 0.5" "--aa 2" "--method rt" "--size 48x48"; do
      echo "rank 1 with $opt"
      # shellcheck disable=SC2086
      fails "differ from rank 0's" timeout 60 "$lmm" render "$scenes/default.json" -o out.png -q \
        --threads 1 $opt
    done
    fails "" timeout 60 "$lmm" render "$scenes/default.json" -o out.png -q --threads 1 --bogus ;;
  *) echo "unknown case $case_"; exit 2 ;;
esac
echo PASS
