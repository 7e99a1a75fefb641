#!/usr/bin/env bash
# Regenerates the pictures in README.md from the demo: the star at two dump
# steps (it evolves) and the orthographic view from above, 320x320.
# Usage: scripts/make_readme_images.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/jobs/kiln" demo --out "$work" --grid 128 --image 320x320 --dumps 4 --bricks 3x2x2 --format png
mkdir -p docs/images
cp "$work/images/star.000000.png" docs/images/star-dump0.png
cp "$work/images/star.000003.png" docs/images/star-dump3.png
cp "$work/images/star-top.000003.png" docs/images/star-top-dump3.png
ls -l docs/images
