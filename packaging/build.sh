#!/usr/bin/env bash
# Installs what is missing (packaging/install-deps.sh), then configures and builds into build/.
#   packaging/build.sh [--engine-only] [--bench] [extra cmake -D options...]
# --engine-only builds core + CLI without Qt/VTK/PCL (servers, GPU machines; Torch_DIR may point
# to any LibTorch, e.g. the one in a pip wheel: python3 -c 'import torch;print(torch.utils.cmake_prefix_path)').
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
deps=() cmake_args=()
for a in "$@"; do
  case "$a" in
    --engine-only) deps+=(--engine-only); cmake_args+=(-DDC3DCD_BUILD_UI=OFF) ;;
    --bench) deps+=(--bench); cmake_args+=(-DDC3DCD_BUILD_BENCH=ON) ;;
    *) cmake_args+=("$a") ;;
  esac
done
bash "$root/packaging/install-deps.sh" "${deps[@]}"
build=${DC3DCD_BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${cmake_args[@]}" >/dev/null
ninja -C "$build" ${DC3DCD_NINJA_FLAGS:-}
