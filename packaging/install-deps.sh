#!/usr/bin/env bash
# The one dependency installer for Debian 12 (bookworm). Idempotent: installs only what is missing
# and says nothing when everything is present.
#   --engine-only  core + CLI only (no Qt, VTK, PCL): for servers and GPU machines
#   --bench        also the yardsticks the benchmarks compare against (faiss, CloudCompare)
set -euo pipefail

# libopencv-ml-dev: the random forest's trees (the dc3dcd-forest module), libgdal-dev: GeoTIFF output (the
# dc3dcd-gdal module), libopenmpi-dev + openmpi-bin: mpirun -np N dc3dcd (the dc3dcd-mpi module, never in
# the .deb); all optional at build time.
engine=(g++ cmake ninja-build ccache pkg-config libeigen3-dev libnanoflann-dev nlohmann-json3-dev libproj-dev
        libcli11-dev libtorch-dev libopenblas-dev libopencv-ml-dev libgdal-dev libopenmpi-dev openmpi-bin)
ui=(qtbase5-dev libvtk9-qt-dev libpcl-dev xvfb xauth imagemagick)
bench=(libfaiss-dev python3-faiss python3-numpy cloudcompare)

want=("${engine[@]}")
with_ui=1
for arg in "$@"; do
  case "$arg" in
    --engine-only) with_ui=0 ;;
    --bench) want+=("${bench[@]}") ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "install-deps: unknown option '$arg'" >&2; exit 2 ;;
  esac
done
[ "$with_ui" = 1 ] && want+=("${ui[@]}")
# Node.js runs the independent LAS reader (npm package copc) that the tests check our writer with;
# machines that already have a node keep theirs.
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || want+=(nodejs npm)

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${missing[*]}" >&2
sudo=""; [ "$(id -u)" = 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
