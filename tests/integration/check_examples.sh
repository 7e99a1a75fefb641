#!/usr/bin/env bash
# The example solvers under mpirun: the C solver at 1 and 4 ranks (teams of
# 2) and the Fortran solver at 4 ranks (teams of 3: a short last team) write
# dumps that `kiln finish` turns into the images `kiln demo` makes of one
# brick, within 1/255 per channel. Usage: check_examples.sh KILN C_SOLVER FORTRAN_SOLVER|none MPIEXEC
set -euo pipefail
kiln=$1 csolver=$2 fsolver=$3 mpiexec=$4
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=(--grid 32 --image 96x80 --dumps 2)

"$kiln" demo --out "$work/demo" --bricks 1x1x1 --format png "${args[@]}" >/dev/null 2>&1
"$mpiexec" -np 1 "$csolver" "$work/c1" "${args[@]}"
"$mpiexec" -np 4 "$csolver" "$work/c4" "${args[@]}" --team 2
runs=(c1 c4)
if [ "$fsolver" != none ]; then
  "$mpiexec" -np 4 "$fsolver" "$work/f4" 32 96 80 2 3
  runs+=(f4)
fi

files=$(ls "$work/c4/dump.000000" | wc -l)
[ "$files" -eq 2 ] || { echo "c4: expected 2 team files per dump, found $files"; exit 1; }
for run in "${runs[@]}"; do
  "$kiln" dump verify "$work/$run"/dump.*/*.kiln >/dev/null
  "$kiln" finish "$work/$run" --out "$work/$run-images" 2>/dev/null
  for image in "$work"/demo/images/*.png; do
    "$kiln" compare "$image" "$work/$run-images/$(basename "$image")" --tolerance 0.0039216
  done
done
echo "examples match the demo: ${runs[*]}"
