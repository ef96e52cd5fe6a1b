#!/usr/bin/env bash
# One command: install what is missing, build, and run the main job — the viewer on a bundled
# defective model; with no display, `surfmend-cli inspect` on it instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build --target surfmend surfmend-cli
MODEL=${1:-assets/octagonal_pocket.stl}
if [ -n "${DISPLAY:-}" ] && command -v xdpyinfo >/dev/null && xdpyinfo >/dev/null 2>&1; then
  exec ./build/app/viewer/surfmend "$MODEL"
fi
echo "run: no display found; running the command-line diagnosis instead:"
echo "     ./build/app/cli/surfmend-cli inspect $MODEL"
./build/app/cli/surfmend-cli inspect "$MODEL" || status=$?
# exit 1 from inspect means "the model has defects", which is the point of the bundled model
[ "${status:-0}" -le 1 ]
