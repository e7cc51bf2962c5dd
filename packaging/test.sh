#!/usr/bin/env bash
# The whole test suite (all but the benchmarks): installs what is missing, builds, runs ctest.
# Tests that render (label ui) run under xvfb-run; everything else runs with no display at all.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/packaging/build.sh"
if [ -f "$root/tests/io/js/package.json" ] && [ ! -d "$root/tests/io/js/node_modules" ]; then
  (cd "$root/tests/io/js" && npm ci --no-audit --no-fund --loglevel=error)
fi
build=${DC3DCD_BUILD_DIR:-$root/build}
jobs=$(nproc)
# One CTest entry per test case (tests/CMakeLists.txt); JUnit XML for CI in the build folder.
env -u DISPLAY ctest --test-dir "$build" --output-on-failure -j "$jobs" -LE 'bench|ui' \
  --output-junit "$build/junit.xml"
if ctest --test-dir "$build" -N -L ui | grep -q 'Total Tests: [1-9]'; then
  xvfb-run -a ctest --test-dir "$build" --output-on-failure -L ui --output-junit "$build/junit-ui.xml"
fi
