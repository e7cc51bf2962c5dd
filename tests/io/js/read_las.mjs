// Independent view of a LAS file through copc.js (PDAL authors' JS LAS reader), for
// tests/io/e2e_las_copc.cpp: prints one JSON object with the header, VLRs, extra-bytes
// descriptors and the first N points (X Y Z scaled, Classification, Intensity, extra bytes).
// Usage: node read_las.mjs FILE.las [N=5]
import { readFileSync } from 'node:fs';
import copc from 'copc';

const { Las } = copc;
const [file, nArg] = process.argv.slice(2);
const count = Number(nArg ?? 5);
const bytes = new Uint8Array(readFileSync(file));
const header = Las.Header.parse(bytes.slice(0, 375));
const getter = async (begin, end) => bytes.slice(begin, end);
const vlrs = await Las.Vlr.walk(getter, header);
const ebVlr = Las.Vlr.find(vlrs, 'LASF_Spec', 4);
const ebBytes = ebVlr ? await Las.Vlr.fetch(getter, ebVlr) : new Uint8Array(0);
const eb = ebVlr ? Las.ExtraBytes.parse(ebBytes) : [];
// copc 0.0.8 reads the descriptors' scale (byte 112) and offset (byte 136) big-endian; LAS is
// little-endian throughout, so they are read again here. Everything else is copc's own reading.
eb.forEach((e, k) => {
  const dv = new DataView(ebBytes.buffer, ebBytes.byteOffset + 192 * k, 192);
  const options = dv.getUint8(3);
  if (options & 8) e.scale = dv.getFloat64(112, true);
  if (options & 16) e.offset = dv.getFloat64(136, true);
});
const n = Number(header.pointCount);
const begin = header.pointDataOffset;
const view = Las.View.create(bytes.slice(begin, begin + n * header.pointDataRecordLength), header, eb);
const names = ['X', 'Y', 'Z', 'Classification', 'Intensity', ...eb.map((e) => e.name)];
const points = [];
for (let i = 0; i < Math.min(count, n); ++i) {
  const p = {};
  for (const name of names) p[name] = view.getter(name)(i);
  points.push(p);
}
const out = {
  version: `${header.majorVersion}.${header.minorVersion}`,
  pointFormat: header.pointDataRecordFormat,
  pointCount: n,
  scale: header.scale,
  offset: header.offset,
  min: header.min,
  max: header.max,
  globalEncoding: header.globalEncoding,
  vlrs: vlrs.map((v) => `${v.userId}:${v.recordId}`),
  extraBytes: eb.map((e) => ({ name: e.name, type: e.type, length: e.length, scale: e.scale ?? 1, offset: e.offset ?? 0 })),
  points,
};
console.log(JSON.stringify(out, (k, v) => (typeof v === 'bigint' ? Number(v) : v)));
