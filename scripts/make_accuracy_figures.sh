#!/usr/bin/env bash
# The README's accuracy table and plot: runs `kiln bench accuracy` on the
# reference scene (../shared/bench/scene.json) and plots error against time
# with the Pareto front (matplotlib, installed from PyPI into a venv in the
# build folder), then rewrites the README tables from it (readme_accuracy.py).
# Usage: scripts/make_accuracy_figures.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
"$build/bin/kiln" bench accuracy --out docs/accuracy
venv="$build/plot-venv"
if ! "$venv/bin/python" -c "import matplotlib" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q matplotlib
fi
"$venv/bin/python" scripts/plot_accuracy.py docs/accuracy/accuracy.csv docs/images/accuracy.png
python3 scripts/readme_accuracy.py README.md docs/accuracy
