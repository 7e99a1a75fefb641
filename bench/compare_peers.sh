#!/usr/bin/env bash
# kiln's renderer against the plain scalar C reference caster of
# ../shared/bench/peers/bench/ref_render.c, on the same machine in the same
# script, at the scene's opacity and at 1/20 of it. Prints nominal M
# samples/s/core and the ratio kiln / reference.
# Usage: bench/compare_peers.sh [BUILD_DIR] [star|ml]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build} volume=${2:-star}
peers=../shared/bench/peers/bench
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
kiln_json=$("$build/bench/bench_render" --scene ../shared/bench/scene.json --volume "$volume" --write-raw "$work/$volume.raw")
echo "$kiln_json"
cc -O3 -march=native -fopenmp -o "$work/ref_render" "$peers/ref_render.c" -lm
printf '\n| opacity | threads | kiln M samples/s/core | C reference (ERT on) | ratio |\n|---|---|---:|---:|---:|\n'
for scale in 1 0.05; do
  for threads in 1 "$(nproc)"; do
    out=$(OMP_NUM_THREADS=$threads "$work/ref_render" "$work/$volume.raw" 256 "$work/ref.ppm" 1 3 "$scale")
    ref_s=$(echo "$out" | awk '/^run /{print $3}' | sort -g | head -1)
    samples=$(echo "$kiln_json" | python3 -c "import json,sys; [print(d['samples']) for d in map(json.loads, sys.stdin) if d['alpha_scale']==$scale and d['threads']==$threads]")
    kiln=$(echo "$kiln_json" | python3 -c "import json,sys; [print(d['msamples_per_s_per_core']) for d in map(json.loads, sys.stdin) if d['alpha_scale']==$scale and d['threads']==$threads]")
    ref=$(python3 -c "print(round($samples / $ref_s / $threads * 1e-6, 1))")
    printf '| x%s | %s | %s | %s | %.2f |\n' "$scale" "$threads" "$kiln" "$ref" "$(python3 -c "print($kiln / $ref)")"
  done
done
