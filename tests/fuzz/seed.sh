#!/usr/bin/env bash
# Seed corpora for the fuzz targets: small real files from shared/data/io (never committed) and a
# few hand-written JSON documents, plus the committed regressions, one folder per target.
#   tests/fuzz/seed.sh CORPUS_ROOT [SHARED_DIR]    -> CORPUS_ROOT/fuzz_las/..., CORPUS_ROOT/fuzz_ply/...
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
out=${1:?usage: seed.sh CORPUS_ROOT [SHARED_DIR]}
shared=${2:-${DC3DCD_SHARED_DIR:-$root/../shared}}
io=$shared/data/io
max=65536  # larger seeds only slow each run down
copy_small() {  # copy_small TARGET FILE...
  local target=$1; shift
  mkdir -p "$out/$target"
  for f in "$@"; do
    [ -f "$f" ] && [ "$(stat -c %s "$f")" -le $max ] && cp "$f" "$out/$target/$(basename "$f")"
  done
  return 0
}
shopt -s nullglob
copy_small fuzz_las "$io"/*.las "$io"/laz/*.las
copy_small fuzz_laz "$io"/laz/*.laz
# fuzz_las reads its inputs as .las: a compressed one goes on to the LAZ reader, so it starts from
# the LAZ files and fuzz_laz's regressions as well.
copy_small fuzz_las "$io"/laz/*.laz "$here"/regressions/fuzz_laz/*
copy_small fuzz_ply "$io"/*.ply "$root"/resources/kernels/*.ply
copy_small fuzz_xyz "$root"/resources/kernels/*.txt
mkdir -p "$out/fuzz_xyz"
printf 'X Y Z Intensity ReturnNumber NumberOfReturns Classification\n1.5 2.25 3 17 1 2 5\n-4 5e3 6.125 87 2 2 2\n' > "$out/fuzz_xyz/header.txt"
printf '1,2,3\n4,5,6\n7,8,9\n' > "$out/fuzz_xyz/comma.txt"
printf '# comment\n1\t2\t3\t0.5\n4\t5\t6\t0.25\n' > "$out/fuzz_xyz/tabs.txt"
if [ -f "$shared/data/real/toronto-ttp/ttp_2015.txt" ]; then
  head -n 40 "$shared/data/real/toronto-ttp/ttp_2015.txt" > "$out/fuzz_xyz/toronto_head.txt"
fi
copy_small fuzz_class_schema "$root"/resources/schemas/*.json
copy_small fuzz_json_preset "$root"/resources/presets/*.json
mkdir -p "$out/fuzz_mapping" "$out/fuzz_session"
printf '{"schema": "urb3dcd", "mapping": {"0": 1, "3": 6, "17": 0}}\n' > "$out/fuzz_mapping/builtin.json"
printf '{"schema": "ahn", "mapping": {}}\n' > "$out/fuzz_mapping/empty.json"
if [ -f "$root/resources/schemas/ahn.json" ]; then
  printf '{"schema": %s, "mapping": {"2": 1}}\n' "$(cat "$root/resources/schemas/ahn.json")" > "$out/fuzz_mapping/inline.json"
fi
printf '{"format": "dc3dcd-session", "version": 1, "schema": "urb3dcd", "mapping": {"0": 1}}\n' > "$out/fuzz_session/minimal.json"
for d in "$here"/regressions/*/; do
  [ -d "$d" ] || continue
  t=$(basename "$d")
  mkdir -p "$out/$t"
  cp "$d"* "$out/$t/" 2>/dev/null || true
done
for d in "$out"/*/; do echo "$(basename "$d"): $(ls "$d" | wc -l) seeds"; done
