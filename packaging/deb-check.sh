#!/usr/bin/env bash
# The .deb as a user gets it: `cpack` in the build folder, `apt-get install ./dc3dcd_*.deb` on this
# Debian 12 machine (root or sudo), then from an empty folder elsewhere: `dc3dcd --help`, a short
# `dc3dcd demo`, `xvfb-run dc3dcd-studio --version`; the resources are found relative to the
# installed binaries (/usr/share/dc3dcd). The package is removed again on exit unless
# DC3DCD_KEEP_DEB=1 (a developer's machine is left as it was).
#   bash packaging/deb-check.sh [BUILD_DIR]      (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
sudo=""; [ "$(id -u)" = 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive

rm -f "$build"/dc3dcd_*.deb
(cd "$build" && cpack -G DEB >/dev/null)
deb=$(ls "$build"/dc3dcd_*.deb)
echo "deb-check: $(basename "$deb"), $(du -h "$deb" | cut -f1)"
# Runtime packages only: a -dev dependency would drag a compiler onto an analyst's desktop.
depends=$(dpkg-deb -f "$deb" Depends)
if grep -q -- '-dev' <<<"$depends"; then
  echo "deb-check: $deb depends on a -dev package: $depends" >&2
  exit 1
fi

was_installed=0
dpkg-query -W -f='${Status}' dc3dcd 2>/dev/null | grep -q "install ok installed" && was_installed=1
cleanup() {
  [ "${DC3DCD_KEEP_DEB:-0}" = 1 ] || [ "$was_installed" = 1 ] || $sudo apt-get remove -y -qq dc3dcd >/dev/null
  rm -rf "$work"
}
work=$(mktemp -d)
trap cleanup EXIT
$sudo apt-get install -y -qq --no-install-recommends "$deb" >/dev/null

cd "$work"  # no source tree, no build folder in sight
export PATH=/usr/bin:/bin
unset DC3DCD_RESOURCES_DIR
/usr/bin/dc3dcd --help | grep -q "demo"
/usr/bin/dc3dcd demo -o d --k 20 --epochs 1 >demo.log 2>&1 || { cat demo.log >&2; exit 1; }
test -s d/change_map.las || { echo "deb-check: the demo wrote no change_map.las" >&2; ls -R d >&2; exit 1; }
if [ -x /usr/bin/dc3dcd-studio ]; then
  xvfb-run -a /usr/bin/dc3dcd-studio --version | grep -q "dc3dcd-studio"
  test -f /usr/share/applications/dc3dcd-studio.desktop
fi
echo "deb-check: installed; dc3dcd --help, dc3dcd demo and dc3dcd-studio --version work from $work"
