#!/usr/bin/env bash
# Fresh Debian 12 machine to a first result: installs what is missing (as root), builds Release,
# and runs the default case: a reduced Device II run of 400 clumps (a few minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
./build/release/apps/shapestudy --shape clump --device II --particles 400 --out runs/quickstart.h5 "$@"
