# Sourced by mpi_render.sh and mpi_bench.sh (after they set case_, lmm,
# mpiexec, have_mpi, scenes and work): the skips (exit 77, CTest's "skipped",
# with the reason), the mpirun prefix `mpi`, a fresh folder for the case, and
# the check of a job that must fail.
if [ "$have_mpi" = "SANITIZE" ]; then echo "SKIP: MPI tests do not run in the sanitizer build (OpenMPI's allocations; the release build runs them)"; exit 77; fi
if [ "$have_mpi" != "ON" ]; then echo "SKIP: lmm was built without MPI (install libopenmpi-dev)"; exit 77; fi
if [ -z "$mpiexec" ] || ! command -v "$mpiexec" >/dev/null; then echo "SKIP: no mpirun found"; exit 77; fi
# Root in a container: OpenMPI refuses root without --allow-run-as-root;
# --oversubscribe: 2 ranks on any number of cores; shared memory (vader)
# between the ranks.
mpi=("$mpiexec" --oversubscribe --mca btl self,vader)
[ "$(id -u)" -eq 0 ] && mpi+=(--allow-run-as-root)
rm -rf "${work:?}/$case_" && mkdir -p "$work/$case_" && cd "$work/$case_" || exit 1

# expect_failed_job RC RANK EXPECTED-MESSAGE KEEP...: the job (its output in
# log.txt) exited != 0, its log says RANK (the failing rank as the program or
# mpirun names it) and EXPECTED-MESSAGE, and nothing is left beside the log
# but the inputs named KEEP.
expect_failed_job() {
  local rc=$1 rank=$2 expect=$3 keep=(-e '^log.txt$') left f
  shift 3
  for f in "$@"; do keep+=(-e "^$f\$"); done
  echo "exit status $rc (expected != 0)"
  [ "$rc" -ne 0 ] || { echo "FAIL: the job succeeded"; exit 1; }
  grep -q -- "$rank" log.txt || { echo "FAIL: no message naming '$rank'"; exit 1; }
  grep -q -- "$expect" log.txt || { echo "FAIL: the message does not say '$expect'"; exit 1; }
  left=$(ls -A | grep -v "${keep[@]}" | wc -l)
  echo "files left beside the log: $left (expected 0)"
  [ "$left" -eq 0 ] || { ls -AR | head -n 30; echo "FAIL: output left behind"; exit 1; }
}
