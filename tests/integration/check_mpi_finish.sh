#!/usr/bin/env bash
# kiln finish under mpirun: the (dump, view) items are split across ranks by
# cost, each rank writes its own images, and together they equal the images
# of one process exactly; a corrupt dump fails its items (exit status 1)
# while every other image is still written.
# Usage: check_mpi_finish.sh KILN MPIEXEC
set -euo pipefail
kiln=$1 mpiexec=$2
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 OMP_NUM_THREADS=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$kiln" demo --out "$work/demo" --gallery --no-movie --dumps 3 --grid 24 --image 64x48 --bricks 2x2x1 >/dev/null 2>&1
"$kiln" finish "$work/demo/dumps" --out "$work/one" -q >/dev/null
for ranks in 2 3; do
  "$mpiexec" -np "$ranks" "$kiln" finish "$work/demo/dumps" --out "$work/mpi$ranks" -q > "$work/log$ranks"
  diff <(cd "$work/one" && ls) <(cd "$work/mpi$ranks" && ls) || { echo "$ranks ranks wrote other files"; exit 1; }
  for f in "$work/one"/*.png; do "$kiln" compare "$f" "$work/mpi$ranks/$(basename "$f")" --tolerance 0 >/dev/null; done
  # Each image was written by one rank only: the job's count is the file count.
  images=$(find "$work/one" -type f | wc -l)
  grep -q " $images images written" "$work/log$ranks" || { echo "$ranks ranks did not split the work:"; cat "$work/log$ranks"; exit 1; }
done
ls "$work/one" | grep -q "sphere.000002.png" || { echo "no assembled sphere image"; exit 1; }
# A flipped byte in one rank file of dump 1: its items fail, the rest is written.
printf '\x7f' | dd of="$work/demo/dumps/dump.000001/rank.000002.kiln" bs=1 seek=400 conv=notrunc 2>/dev/null
set +e
"$mpiexec" -np 2 "$kiln" finish "$work/demo/dumps" --out "$work/bad" -q > "$work/badlog" 2> "$work/baderr"
status=$?
set -e
[ "$status" -ne 0 ] || { echo "a corrupt dump did not fail the job"; exit 1; }
grep -q "rank.000002.kiln" "$work/baderr" || { echo "the error does not name the file:"; cat "$work/baderr"; exit 1; }
[ -f "$work/bad/star.000002.png" ] || { echo "the other dumps were not finished"; exit 1; }
# Fault injection: every item of rank 1 runs out of memory. The job ends (no
# rank waits forever in the reduction), fails, and names the rank; rank 0's
# items are written.
set +e
KILN_FAULT=finish-alloc@1 timeout 120 "$mpiexec" -np 2 -x KILN_FAULT "$kiln" finish "$work/demo/dumps" --out "$work/fault" -q \
  > "$work/faultlog" 2> "$work/faulterr"
status=$?
set -e
[ "$status" -ne 124 ] || { echo "kiln finish hung after a rank ran out of memory"; exit 1; }
[ "$status" -ne 0 ] || { echo "an out-of-memory rank did not fail the job"; exit 1; }
grep -q "rank 1: dump .*out of memory" "$work/faulterr" || { echo "the failure does not name the rank:"; cat "$work/faulterr"; exit 1; }
[ -n "$(find "$work/fault" -name '*.png')" ] || { echo "rank 0 wrote nothing"; exit 1; }
echo "kiln finish under mpirun matches one process; a corrupt dump fails only its items; a failing rank is named, no hang"
