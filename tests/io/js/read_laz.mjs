// Independent view of a LAZ file through laz-perf's WASM decoder (hobuinc/laz-perf, the LAZ
// engine of PDAL's web tools), for tests/io/e2e_laz_lazperf.cpp, tests/io/e2e_laz_differential.cpp
// and tests/bench/bench_io_laz.cpp: prints one JSON object (count, point format and record length
// as laz-perf sees them, the bounds of the raw X/Y/Z integers, and the decode time), and with OUT
// writes every decoded point record to OUT, in file order.
// Usage: node read_laz.mjs FILE.laz [OUT.records|-] [REPEAT=1]
//        node read_laz.mjs --list LIST   (each line "FILE.laz<TAB>OUT.records": one JSON line each,
//                                         {"error": ...} for a file laz-perf refuses; one process
//                                         for thousands of files)
import { readFileSync, writeFileSync } from 'node:fs';
import lazperf from 'laz-perf';

const LazPerf = await lazperf.createLazPerf();

function decode(file, out, repeat) {
  const bytes = readFileSync(file);
  const src = LazPerf._malloc(bytes.length);
  LazPerf.HEAPU8.set(bytes, src);
  let count = 0, pointFormat = 0, length = 0, records = null, best = Infinity;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  try {
    for (let rep = 0; rep < repeat; ++rep) {
      const laszip = new LazPerf.LASZip();
      try {
        laszip.open(src, bytes.length);
        count = laszip.getCount();
        pointFormat = laszip.getPointFormat();
        length = laszip.getPointLength();
        const dst = LazPerf._malloc(Math.max(1, length));
        if (!records) records = new Uint8Array(count * length);
        const t0 = process.hrtime.bigint();
        for (let i = 0; i < count; ++i) {
          laszip.getPoint(dst);
          records.set(LazPerf.HEAPU8.subarray(dst, dst + length), i * length);  // HEAPU8 may move
        }
        best = Math.min(best, Number(process.hrtime.bigint() - t0) / 1e9);
        LazPerf._free(dst);
      } finally {
        laszip.delete();
      }
    }
  } finally {
    LazPerf._free(src);
  }
  const view = new DataView(records.buffer);
  for (let i = 0; i < count; ++i)
    for (let d = 0; d < 3; ++d) {
      const v = view.getInt32(i * length + 4 * d, true);
      lo[d] = Math.min(lo[d], v);
      hi[d] = Math.max(hi[d], v);
    }
  if (out && out !== '-') writeFileSync(out, records);
  return { count, pointFormat, pointLength: length, min: lo, max: hi, seconds: best };
}

const args = process.argv.slice(2);
if (args[0] === '--list') {
  for (const line of readFileSync(args[1], 'utf8').split('\n')) {
    if (!line) continue;
    const [file, out] = line.split('\t');
    let result;
    try {
      result = decode(file, out, 1);
    } catch (e) {
      result = { error: String(typeof e === 'number' ? LazPerf.getExceptionMessage?.(e) ?? e : e) };
    }
    console.log(JSON.stringify({ file, ...result }));
  }
} else {
  const [file, out, repeatArg] = args;
  console.log(JSON.stringify(decode(file, out, Number(repeatArg ?? 1))));
}
