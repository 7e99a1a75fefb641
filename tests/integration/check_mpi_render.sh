#!/usr/bin/env bash
# kiln render under mpirun: each rank reads only its own hyperslab (plus
# ghosts) of a WRF-layout file and writes its own dump; the finished image at
# 3 and 4 ranks equals the one-process image within 1/255. Without --range the
# value range comes from percentiles of every rank's sample together: the
# image equals that of one process rendering the same bricks.
# Usage: check_mpi_render.sh KILN MPIEXEC
set -euo pipefail
kiln=$1 mpiexec=$2
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$kiln" example wrf "$work/wrfout.nc" >/dev/null
common=(--var QCLOUD+QRAIN --time 1 --size 200x150 --range 0:0.001)
"$kiln" render "$work/wrfout.nc" "${common[@]}" --bricks 1x1x1 --image "$work/one.png" >/dev/null 2>&1
for ranks in 3 4; do
  "$mpiexec" -np "$ranks" "$kiln" render "$work/wrfout.nc" "${common[@]}" --out "$work/d$ranks" --image "$work/r$ranks.png" >/dev/null 2>&1
  files=$(ls "$work/d$ranks/dump.000001" | wc -l)
  [ "$files" -eq "$ranks" ] || { echo "$ranks ranks wrote $files dump files"; exit 1; }
  "$kiln" compare "$work/one.png" "$work/r$ranks.png" --tolerance 0.0039216
done
# Automatic (percentile) ranges are global: 3 ranks split x in 3, as --bricks 3x1x1.
auto=(--var QCLOUD+QRAIN --time 1 --size 200x150)
"$kiln" render "$work/wrfout.nc" "${auto[@]}" --bricks 3x1x1 --image "$work/auto-one.png" > "$work/auto-one.log" 2>&1
"$mpiexec" -np 3 "$kiln" render "$work/wrfout.nc" "${auto[@]}" --out "$work/auto" --image "$work/auto-mpi.png" > "$work/auto-mpi.log" 2>&1
"$kiln" compare "$work/auto-one.png" "$work/auto-mpi.png" --tolerance 0 ||
  { echo "the automatic range under mpirun is not the global one:"; grep range "$work/auto-one.log" "$work/auto-mpi.log"; exit 1; }
echo "kiln render under mpirun matches one process, automatic ranges included"
