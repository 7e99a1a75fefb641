#!/usr/bin/env bash
# Regenerates the pictures in README.md: the demo star at two dump steps (it
# evolves) and from above, and the synthetic WRF storm through kiln render.
# Usage: scripts/make_readme_images.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
kiln="$build/bin/kiln"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p docs/images
"$kiln" demo --out "$work/demo" --grid 128 --image 320x320 --dumps 4 --bricks 3x2x2 --format png --no-movie
cp "$work/demo/images/star.000000.png" docs/images/star-dump0.png
cp "$work/demo/images/star.000003.png" docs/images/star-dump3.png
cp "$work/demo/images/star-top.000003.png" docs/images/star-top-dump3.png
# Every view kind.
"$kiln" demo --out "$work/gallery" --gallery --grid 96 --image 200x200 --dumps 1 --format png --no-movie
for v in star-cut star-left star-right star-lonlat star-north star-south; do
  cp "$work/gallery/images/$v.000000.png" "docs/images/view-$v.png"
done
cp "$work/gallery/images/star-sphere.000000.png" docs/images/view-star-sphere.png
# The browser explorer over the gallery's eight shells (needs chromium).
if command -v chromium >/dev/null; then
  "$kiln" demo --out "$work/shells" --gallery --grid 96 --image 200x200 --dumps 3 --format png --no-movie
  "$kiln" explore build "$work/shells/dumps" --view star-shells --variable fuel -o "$work/fuel.h5"
  "$kiln" explore serve "$work/fuel.h5" --port 8912 & server=$!
  sleep 1
  chromium --headless=new --no-sandbox --disable-gpu --hide-scrollbars --window-size=860,330 \
    --virtual-time-budget=4000 --screenshot="$PWD/docs/images/explorer.png" "http://127.0.0.1:8912/?dump=2&inner=2&outer=5"
  kill "$server"
fi
# The README's WRF example, end to end.
"$kiln" example wrf "$work/wrfout.nc"
"$kiln" render "$work/wrfout.nc" --var QCLOUD+QRAIN --time 2 --views examples/views/storm.toml \
  --colormap white --opacity 0.3 --range 0:0.001 --out "$work/storm-dumps"
"$kiln" finish "$work/storm-dumps" --out "$work/storm-images"
cp "$work/storm-images/storm.000002.png" docs/images/wrf-storm.png
cp "$work/storm-images/storm-top.000002.png" docs/images/wrf-storm-top.png
ls -l docs/images
