// End-to-end: `dc3dcd info` and `convert` on files written by other software and on corrupted
// copies of them. Every bad file must give exit code 1 and ONE line on stderr naming the file.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>

#include "cli_runner.h"

using namespace dc3dcd::test;
namespace fs = std::filesystem;

namespace {

std::string realLas() { return sharedDir() + "/data/real/toronto-ttp/ttp_2015.las"; }
std::string plyFile() { return sharedDir() + "/data/io/trimesh__points_bin.ply"; }

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

template <class T>
void patch(std::string& bytes, std::size_t offset, T value) {
  std::memcpy(&bytes[offset], &value, sizeof(T));
}

struct Corruption {
  std::string name;
  std::string source;
  std::function<void(std::string&)> apply;
  std::string expect;  // a word the message must contain (besides the path)
  // `info` reads headers only and shows a LAZ header with a warning: reading the points (convert)
  // is what must fail for a compressed file.
  bool readPoints = false;
};

std::vector<Corruption> corruptions() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {
      {"empty.las", realLas(), [](std::string& b) { b.clear(); }, ""},
      {"truncated_header.las", realLas(), [](std::string& b) { b.resize(100); }, ""},
      {"truncated_vlrs.las", realLas(), [](std::string& b) { b.resize(260); }, ""},
      {"truncated_points.las", realLas(), [](std::string& b) { b.resize(b.size() / 2); }, ""},
      // (+ a torn record: a count above whole records that fill the file is read with a warning)
      {"count_lies.las", realLas(), [](std::string& b) { patch<std::uint32_t>(b, 107, 4000000000u); b += 'x'; }, ""},
      {"offset_lies.las", realLas(), [](std::string& b) { patch<std::uint32_t>(b, 96, 0x7fffffffu); }, ""},
      {"record_too_short.las", realLas(), [](std::string& b) { patch<std::uint16_t>(b, 105, 12); }, ""},
      {"header_size_lies.las", realLas(), [](std::string& b) { patch<std::uint16_t>(b, 94, 100); }, ""},
      {"vlr_count_lies.las", realLas(), [](std::string& b) { patch<std::uint32_t>(b, 100, 100000); }, ""},
      {"vlr_length_lies.las", realLas(), [](std::string& b) { patch<std::uint16_t>(b, 227 + 20, 60000); }, ""},
      {"zero_scale.las", realLas(), [](std::string& b) { patch<double>(b, 131, 0.0); }, "scale"},
      {"nan_scale.las", realLas(), [nan](std::string& b) { patch<double>(b, 139, nan); }, "scale"},
      {"nan_offset.las", realLas(), [nan](std::string& b) { patch<double>(b, 171, nan); }, "offset"},
      {"unknown_format.las", realLas(), [](std::string& b) { patch<std::uint8_t>(b, 104, 42); }, "format"},
      {"compressed.las", realLas(), [](std::string& b) { b[104] = char(std::uint8_t(b[104]) | 0x80); }, "LAZ", true},
      {"bad_version.las", realLas(), [](std::string& b) { b[25] = 9; }, "version"},
      {"garbage.las", realLas(), [](std::string& b) { b = std::string(4096, '\x5a'); }, ""},
      {"truncated_body.ply", plyFile(), [](std::string& b) { b.resize(b.size() - 7); }, ""},
      {"vertex_count_lies.ply", plyFile(),
       [](std::string& b) {
         const auto p = b.find("element vertex ");
         const auto e = b.find('\n', p);
         b.replace(p, e - p, "element vertex 999999999");
       },
       ""},
      {"no_end_header.ply", plyFile(),
       [](std::string& b) { b.replace(b.find("end_header"), 10, "end_headex"); }, ""},
      {"nan.xyz", "",
       [](std::string& b) { b = "1 2 3\n4 5 6\n7 nan 9\n"; }, ""},
      {"words.xyz", "", [](std::string& b) { b = "1 2 3\n4 five 6\n"; }, "line 2"},
  };
}

}  // namespace

TEST_CASE("each corrupted file: exit 1, one line naming the file") {
  const std::string dir = tempDir() + "/corrupt";
  fs::create_directories(dir);
  for (const auto& c : corruptions()) {
    std::string bytes = c.source.empty() ? std::string() : slurp(c.source);
    c.apply(bytes);
    const std::string path = dir + "/" + c.name;
    writeBytes(path, bytes);
    const CliResult r = c.readPoints ? runCli("convert " + path + " " + path + ".ply") : runCli("info " + path);
    if (r.code != 1 || r.errLines() != 1 || r.err.find(path) == std::string::npos ||
        r.err.find(c.expect) == std::string::npos)
      recordFailure(__FILE__, __LINE__, c.name + ": exit " + std::to_string(r.code) + ", stderr: " + r.err);
    CHECK(r.out.empty());
  }
}

TEST_CASE("info on the real epochs and on every shared test file succeeds") {
  const CliResult r = runCli("info " + realLas());
  CHECK_EQ(r.code, 0);
  CHECK(r.out.find("89815") != std::string::npos || r.out.find("89,815") != std::string::npos);
  CHECK(r.out.find("26917") != std::string::npos);  // the CRS, from the GeoTIFF keys
  const CliResult j = runCli("info --json " + realLas());
  CHECK_EQ(j.code, 0);
  CHECK(j.out.find("\"point_count\"") != std::string::npos);
  int files = 0;
  for (const auto& e : fs::directory_iterator(sharedDir() + "/data/io")) {
    if (e.path().extension() != ".las" && e.path().extension() != ".ply") continue;
    const CliResult f = runCli("info --json " + e.path().string());
    if (f.code != 0) recordFailure(__FILE__, __LINE__, e.path().string() + ": " + f.err);
    ++files;
  }
  CHECK(files > 60);
}

TEST_CASE("the LAZ epoch: info shows its header, convert decodes it to LAS and back to LAZ") {
  const std::string laz = sharedDir() + "/data/real/toronto-ttp/fmt/TTP_2019.laz";
  const CliResult i = runCli("info " + laz);
  CHECK_EQ(i.code, 0);
  CHECK(i.out.find("367068") != std::string::npos);
  CHECK(i.out.find("LAZ") != std::string::npos);
  const CliResult r = runCli("convert " + laz + " " + tempDir() + "/laz.las");
  CHECK_EQ(r.code, 0);
  CHECK(runCli("info " + tempDir() + "/laz.las").out.find("367068") != std::string::npos);
  const CliResult back = runCli("convert " + tempDir() + "/laz.las " + tempDir() + "/back.laz");
  CHECK_EQ(back.code, 0);
  const CliResult j = runCli("info " + tempDir() + "/back.laz");
  CHECK(j.out.find("367068") != std::string::npos);
  CHECK(j.out.find("LAZ") != std::string::npos);
}

TEST_CASE("usage errors exit 2") {
  CHECK_EQ(runCli("").code, 2);
  CHECK_EQ(runCli("no-such-subcommand").code, 2);
  CHECK_EQ(runCli("info").code, 2);
  CHECK_EQ(runCli("info /no/such/file.las").code, 2);
  CHECK_EQ(runCli("convert " + realLas() + " " + tempDir() + "/x.las --point-format 5").code, 2);
  CHECK_EQ(runCli("--help").code, 0);
  CHECK_EQ(runCli("info --help").code, 0);
  const CliResult v = runCli("--version");
  CHECK_EQ(v.code, 0);
  CHECK(v.out.find("dc3dcd") != std::string::npos);
}

TEST_CASE("convert LAS -> PLY -> XYZ -> LAS keeps points and attributes") {
  const std::string d = tempDir();
  REQUIRE(runCli("convert " + realLas() + " " + d + "/a.ply").code == 0);
  REQUIRE(runCli("convert " + d + "/a.ply " + d + "/a.xyz").code == 0);
  REQUIRE(runCli("convert " + d + "/a.xyz " + d + "/b.las").code == 0);
  const CliResult a = runCli("info --json " + realLas());
  const CliResult b = runCli("info --json " + d + "/b.las");
  REQUIRE(b.code == 0);
  CHECK(b.out.find("\"point_count\": 89815") != std::string::npos ||
        b.out.find("\"point_count\":89815") != std::string::npos);
  for (const char* attr : {"intensity", "classification", "gps_time", "return_number"})
    CHECK(b.out.find(attr) != std::string::npos);
  CHECK(a.code == 0);
  // No temporary file is left beside the outputs (atomic writes).
  for (const auto& e : fs::directory_iterator(d)) CHECK(e.path().string().find(".tmp-") == std::string::npos);
}
