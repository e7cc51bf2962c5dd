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
# ccache (CMakeLists picks it up when installed) hits across clones in other folders: paths are
# taken relative to the clone, the build folder is not hashed, and the Torch PCH is accepted.
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root}
export CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-true}
export CCACHE_SLOPPINESS=${CCACHE_SLOPPINESS:-pch_defines,time_macros,include_file_mtime,include_file_ctime}
build=${DC3DCD_BUILD_DIR:-$root/build}
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${cmake_args[@]}" >/dev/null
ninja -C "$build" ${DC3DCD_NINJA_FLAGS:-}
