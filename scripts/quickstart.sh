#!/usr/bin/env bash
# Fresh Debian 12 machine to a first result and its picture: installs what is missing (as root, or
# through sudo), builds Release, runs the default case (a reduced Device II run of 400 clumps, a
# few minutes on 2 cores) and draws the pile. The last lines name the result and the picture.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
app=./build/release/apps/shapestudy
"$app" --shape clump --device II --particles 400 --out runs/quickstart.h5 "$@"
"$app" plot runs/quickstart.h5 --out runs/quickstart.png >/dev/null
echo "result      runs/quickstart.h5"
echo "picture     runs/quickstart.png"
