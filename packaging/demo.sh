#!/usr/bin/env bash
# The main job on the embedded default data: installs what is missing, builds, then runs
# `dc3dcd demo` (simulate a labelled bi-temporal city, k-means and DC3DCD at K = 1000 side by side,
# the change map; about 5 minutes on 2 cores)
# into demo/ (or the folder given as $1).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/packaging/build.sh"
"${DC3DCD_BUILD_DIR:-$root/build}/app/dc3dcd" demo -o "${1:-$root/demo}"
