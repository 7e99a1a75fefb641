#!/usr/bin/env bash
# kiln's renderer against the plain scalar C reference caster of
# ../shared/bench/peers/bench/ref_render.c, on the same machine in the same
# script, at the scene's opacity and at 1/20 of it. Prints nominal M
# samples/s/core for kiln (float32 and 1-byte cells) and the reference, and
# the ratio kiln float32 / reference. When the peers' Python environment of
# ../shared/bench/peers/setup.sh exists ($KILN_PEERS_WORK/venv), yt and VTK
# are run too (peers/run_all.sh).
# Usage: bench/compare_peers.sh [BUILD_DIR] [star|ml]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build} volume=${2:-star}
peers=../shared/bench/peers
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
kiln_json=$("$build/bench/bench_render" --scene ../shared/bench/scene.json --volume "$volume" --write-raw "$work/$volume.raw")
echo "$kiln_json"
pick() {  # cells alpha_scale threads field
  echo "$kiln_json" | python3 -c "import json,sys
for d in map(json.loads, sys.stdin):
    if d['cells'] == '$1' and d['alpha_scale'] == $2 and d['threads'] == $3: print(d['$4'])"
}
cc -O3 -march=native -fopenmp -o "$work/ref_render" "$peers/bench/ref_render.c" -lm
printf '\n| volume | opacity | threads | kiln float32 | kiln uint8 | C reference (ERT on) | kiln float32 / reference |\n|---|---|---|---:|---:|---:|---:|\n'
for scale in 1 0.05; do
  for threads in 1 "$(nproc)"; do
    out=$(OMP_NUM_THREADS=$threads "$work/ref_render" "$work/$volume.raw" 256 "$work/ref.ppm" 1 3 "$scale")
    ref_s=$(echo "$out" | awk '/^run /{print $3}' | sort -g | head -1)
    samples=$(pick float32 "$scale" "$threads" samples)
    kf=$(pick float32 "$scale" "$threads" msamples_per_s_per_core)
    kb=$(pick uint8 "$scale" "$threads" msamples_per_s_per_core)
    ref=$(python3 -c "print(round($samples / $ref_s / $threads * 1e-6, 1))")
    printf '| %s | x%s | %s | %s | %s | %s | %.2f |\n' "$volume" "$scale" "$threads" "$kf" "$kb" "$ref" "$(python3 -c "print($kf / $ref)")"
  done
done
venv=${KILN_PEERS_WORK:-/tmp/kiln-peers}/venv
if [ -x "$venv/bin/python" ] && [ -x "$peers/run_all.sh" ]; then
  echo; echo "peers (yt, VTK) from $venv:"; bash "$peers/run_all.sh"
else
  echo; echo "(yt and VTK not installed: run $peers/setup.sh to include them)"
fi
