// LAZ decode and encode throughput (points/s), single-threaded, ours against laz-perf's WASM
// decoder under node (tests/io/js/read_laz.mjs) on the same files in one run. No npm laz-perf
// build exposes an encoder (0.0.5-0.0.7 bind only LASZip and ChunkDecoder), so encoding is ours
// alone, with its compressed size against the source's (files written by LASzip, PDAL, laz-perf).
// One JSON line per file:
//   {"bench":"laz","file":..,"points":..,"point_format":..,"decode_points_per_s":..,
//    "lazperf_decode_points_per_s":..,"decode_ratio_to_lazperf":..,"encode_points_per_s":..,
//    "bytes_ours":..,"bytes_source":..}
// Best of 3 runs each; decode = compressed chunks -> point records (what both sides do).
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "copc_reader.h"
#include "io/las.h"
#include "io/laz_write.h"
#include "../io/test_laz_util.h"  // the LAZ test set and the record decoder

using namespace dc3dcd;
using namespace laztest;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <class F>
double bestOf3(F f) {
  double best = 1e30;
  for (int i = 0; i < 3; ++i) {
    const double t = now();
    f();
    best = std::min(best, now() - t);
  }
  return best;
}

double lazperfSeconds(const std::string& file) {
  int rc = 0;
  const std::string text = test::commandOutput("node '" + test::copcJsDir() + "/read_laz.mjs' '" + file + "' - 3", rc);
  return rc == 0 ? nlohmann::json::parse(text)["seconds"].get<double>() : -1;
}

}  // namespace

TEST_CASE("LAZ decode/encode throughput vs laz-perf (single-threaded)") {
  omp_set_num_threads(1);
  const bool node = test::haveCopc();
  for (const std::string& file : {ttpLaz(), lazDir() + "lazperf__autzen_trim.laz",
                                  lazDir() + "pdal__lone-star.copc.laz",
                                  lazDir() + "pdal__las_with_several_extra_byte_bloc.laz"}) {
    const CloudInfo info = inspectLas(file);
    std::vector<std::uint8_t> records;
    const double decode = bestOf3([&] { records = lazRecords(file); });
    // Encode the same records into 50,000-point chunks in memory.
    const laz::LaszipVlr vlr = laz::writerVlr(info.pointFormat, info.pointRecordLength);
    auto enc = laz::makeEncoder(vlr, info.pointRecordLength);
    const std::size_t stride = std::size_t(info.pointRecordLength), n = records.size() / stride;
    std::size_t bytes = 0;
    const double encode = bestOf3([&] {
      std::vector<std::uint8_t> out;
      for (std::size_t first = 0; first < n; first += vlr.chunkSize)
        enc->encode(records.data() + first * stride, std::min<std::size_t>(vlr.chunkSize, n - first), out);
      bytes = out.size();
    });
    nlohmann::json j = {{"bench", "laz"},
                        {"file", std::filesystem::path(file).filename().string()},
                        {"points", n},
                        {"point_format", info.pointFormat},
                        {"decode_points_per_s", double(n) / decode},
                        {"encode_points_per_s", double(n) / encode},
                        {"bytes_ours", bytes},
                        {"bytes_source", std::filesystem::file_size(file)}};
    if (node) {
      const double theirs = lazperfSeconds(file);
      if (theirs > 0) {
        j["lazperf_decode_points_per_s"] = double(n) / theirs;
        j["decode_ratio_to_lazperf"] = theirs / decode;
      }
    }
    std::printf("%s\n", j.dump().c_str());
    std::fflush(stdout);
  }
}
