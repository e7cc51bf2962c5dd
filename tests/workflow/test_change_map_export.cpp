// The change-map export (the studio's Ctrl+E and apply-mapping): read the LAS back and check every
// point's change_class, cluster_id and classification, that every original attribute, the VLRs,
// the scale and the offset are kept, the report and the mapping JSON; unnamed clusters block or
// become 255; errors leave no file behind.
#include <filesystem>
#include <fstream>
#include <cmath>
#include <map>
#include <set>

#include "common/error.h"
#include "common/log.h"
#include "io/las.h"
#include "review/cluster_statistics.h"
#include "sim/city_simulator.h"
#include "testing.h"
#include "workflow/change_map_export.h"
#include "workflow/epoch_files.h"
#include "workflow/run_record.h"

using namespace dc3dcd;
namespace fs = std::filesystem;

namespace {

struct Fixture {
  PointCloud epoch2;                   // as read from a LAS file
  std::vector<std::int32_t> clusters;  // label_ch * 10 + i % 3
  std::vector<std::int32_t> truth;
  ChangeMapping mapping;               // every cluster → its true class, except cluster 61
};

const Fixture& fixture() {
  static const Fixture f = [] {
    setLogLevel(LogLevel::Error);
    CitySimOptions o;
    o.size = 60;
    o.seed = 3;
    SimulatedPair sim = simulateCityPair(o);
    Vlr vlr;
    vlr.userId = "review-test";
    vlr.recordId = 42;
    vlr.description = "kept through the export";
    vlr.data = {1, 2, 3, 4, 5};
    sim.epoch2.header().vlrs.push_back(vlr);
    const std::string path = test::tempDir() + "/epoch2.las";
    WriteOptions w;
    w.lasScale = std::array<double, 3>{0.01, 0.01, 0.005};
    writeLas(sim.epoch2, path, w);
    Fixture x;
    x.epoch2 = readLas(path);
    x.truth = integerValues(x.epoch2, attr::ChangeLabel);
    x.mapping.schema = ClassSchema::urb3dcd();
    for (std::size_t i = 0; i < x.truth.size(); ++i) {
      const std::int32_t c = x.truth[i] * 10 + std::int32_t(i % 3);
      x.clusters.push_back(c);
      if (c != 61) x.mapping.classOfCluster[c] = x.truth[i];
    }
    return x;
  }();
  return f;
}

std::string out(const std::string& name) { return test::tempDir() + "/" + name; }

}  // namespace

TEST_CASE("unnamed clusters block the export with a count, and nothing is written") {
  const Fixture& f = fixture();
  REQUIRE(std::count(f.truth.begin(), f.truth.end(), 6) > 0);  // the simulator made mobile objects
  ChangeMapExportOptions o;
  o.lasPath = out("blocked.las");
  o.reportPath = out("blocked.json");
  o.mappingName = "map.json";
  const std::size_t present = std::set<std::int32_t>(f.clusters.begin(), f.clusters.end()).size();
  CHECK_THROWS_WITH(exportChangeMap(f.epoch2, f.clusters, f.mapping, o),
                    "map.json: 1 of " + std::to_string(present) +
                        " clusters are unnamed (61): name them, or export them as unassigned (255)");
  CHECK(!fs::exists(o.lasPath));
  CHECK(!fs::exists(o.reportPath));
}

TEST_CASE("export: every point's change_class, cluster_id and classification; originals kept") {
  const Fixture& f = fixture();
  ChangeMapExportOptions o;
  o.lasPath = out("final.las");
  o.reportPath = out("report.json");
  o.mappingPath = out("mapping.json");
  o.allowUnassigned = true;
  o.rewriteClassification = true;
  o.truth = f.truth;
  const ChangeMapExportResult r = exportChangeMap(f.epoch2, f.clusters, f.mapping, o);
  const PointCloud back = readLas(o.lasPath);
  REQUIRE(back.size() == f.epoch2.size());
  const ClassSchema& schema = f.mapping.schema;

  const auto changeClass = integerValues(back, attr::ChangeClass);
  const auto clusterId = clusterIdsOf(back);
  const auto classification = integerValues(back, attr::Classification);
  const auto originalClass = integerValues(f.epoch2, attr::Classification);
  std::int64_t wrong = 0, unassigned = 0;
  for (std::size_t i = 0; i < back.size(); ++i) {
    const bool named = f.clusters[i] != 61;
    unassigned += !named;
    wrong += clusterId[i] != f.clusters[i];
    wrong += changeClass[i] != (named ? f.truth[i] : 255);
    wrong += classification[i] != (named ? schema.lasCode(f.truth[i]) : originalClass[i]);
  }
  CHECK_EQ(wrong, std::int64_t(0));
  CHECK(unassigned > 0);
  CHECK_EQ(r.unassignedPoints, unassigned);
  CHECK(r.unnamedClusters == std::vector<std::int32_t>({61}));
  CHECK(back.attribute(attr::ChangeClass).type() == ScalarType::UInt8);
  CHECK(back.attribute(attr::ChangeClass).info().noData == 255.0);

  // Codes 65..70 do not fit the 5-bit classes of the source's PF: LAS 1.4, PF 6+.
  CHECK_EQ(f.epoch2.header().versionMinor, 2);
  CHECK(back.header().pointFormat >= 6);
  CHECK_EQ(back.header().versionMinor, 4);
  // Scale, offset, VLRs and every other attribute as they were.
  for (int d = 0; d < 3; ++d) {
    CHECK_EQ(back.header().scale[d], f.epoch2.header().scale[d]);
    CHECK_EQ(back.header().offset[d], f.epoch2.header().offset[d]);
  }
  bool vlrKept = false;
  for (const Vlr& v : back.header().vlrs)
    vlrKept = vlrKept || (v.userId == "review-test" && v.recordId == 42 && v.data == std::vector<std::uint8_t>{1, 2, 3, 4, 5});
  CHECK(vlrKept);
  CHECK_EQ(back.header().crs, f.epoch2.header().crs);
  for (const AttributeChannel& a : f.epoch2.attributes()) {
    if (a.name() == attr::Classification) continue;
    const AttributeChannel* b = back.find(a.name());
    if (!b) {
      test::recordFailure(__FILE__, __LINE__, "attribute lost: " + a.name());
      continue;
    }
    // PF 0-5 store the scan angle in whole degrees, PF 6+ in 0.006 degree steps.
    const bool angle = a.name() == attr::ScanAngle && back.header().pointFormat >= 6;
    std::size_t diff = 0;
    for (std::size_t i = 0; i < a.size(); ++i)
      diff += angle ? std::fabs(a.value(i) - 0.006 * b->value(i)) > 0.003 : a.value(i) != b->value(i);
    if (diff) test::recordFailure(__FILE__, __LINE__, a.name() + ": " + std::to_string(diff) + " values changed");
  }
  double maxMove = 0;
  for (std::size_t i = 0; i < back.size(); ++i) maxMove = std::max(maxMove, (back.position(i) - f.epoch2.position(i)).norm());
  CHECK(maxMove < 1e-6);  // same integer coordinates on the same scale and offset
  // The run record travels in the LAS.
  CHECK_EQ(runRecordOf(back)["command"].get<std::string>(), std::string("apply-mapping"));

  // The report: per-class counts add up, areas are positive, the analyst's mapping scores 100 %.
  const nlohmann::json rep = nlohmann::json::parse(std::ifstream(o.reportPath));
  std::int64_t total = rep["unassigned_points"].get<std::int64_t>();
  for (const auto& c : rep["classes"]) {
    total += c["points"].get<std::int64_t>();
    if (c["points"].get<std::int64_t>() > 0) CHECK(c["plan_area_m2"].get<double>() > 0);
  }
  CHECK_EQ(total, std::int64_t(back.size()));
  CHECK_EQ(rep["classes"][1]["points"].get<std::int64_t>(), r.pointsPerClass[1]);
  CHECK_EQ(rep["classes"][1]["las_code"].get<int>(), 65);
  CHECK_EQ(rep["named_clusters"].get<std::size_t>(), std::set<std::int32_t>(f.clusters.begin(), f.clusters.end()).size() - 1);
  CHECK_NEAR(rep["evaluation"]["OA"].get<double>(), 1.0, 1e-12);
  CHECK_EQ(rep["evaluation"]["evaluated_points"].get<std::int64_t>(), std::int64_t(back.size()) - unassigned);
  CHECK_EQ(rep["evaluation"]["unassigned_points_by_truth_class"][6].get<std::int64_t>(), unassigned);
  CHECK_EQ(rep["run"]["command"].get<std::string>(), std::string("apply-mapping"));
  // The mapping JSON reads back as the same mapping.
  CHECK(readChangeMapping(o.mappingPath).classOfCluster == f.mapping.classOfCluster);
}

TEST_CASE("export without --classification keeps classification and the point format") {
  const Fixture& f = fixture();
  ChangeMapping all = f.mapping;
  all.classOfCluster[61] = 6;
  ChangeMapExportOptions o;
  o.lasPath = out("plain.las");
  exportChangeMap(f.epoch2, f.clusters, all, o);
  const PointCloud back = readLas(o.lasPath);
  CHECK_EQ(back.header().pointFormat, f.epoch2.header().pointFormat);
  CHECK_EQ(back.header().versionMinor, f.epoch2.header().versionMinor);
  CHECK(integerValues(back, attr::Classification) == integerValues(f.epoch2, attr::Classification));
  CHECK(integerValues(back, attr::ChangeClass) == f.truth);
}

TEST_CASE("export errors: lengths, truth labels, codes that do not fit change_class") {
  const Fixture& f = fixture();
  ChangeMapExportOptions o;
  o.lasPath = out("never.las");
  o.allowUnassigned = true;
  std::vector<std::int32_t> shorter(f.clusters.begin(), f.clusters.end() - 1);
  CHECK_THROWS_WITH(exportChangeMap(f.epoch2, shorter, f.mapping, o), "cluster ids for");
  o.truth = std::vector<std::int32_t>(f.clusters.size(), 9);
  o.truthName = "truth.txt";
  CHECK_THROWS_WITH(exportChangeMap(f.epoch2, f.clusters, f.mapping, o), "truth.txt: ground truth: label 9 at point 0");
  o.truth.pop_back();
  CHECK_THROWS_WITH(exportChangeMap(f.epoch2, f.clusters, f.mapping, o), "truth.txt: ");
  o.truth.clear();
  ChangeMapping big;
  big.schema = ClassSchema::fromJson(nlohmann::json::parse(R"({"classes": [{"id": 0, "name": "a"}, {"id": 300, "name": "b"}]})"));
  big.classOfCluster = {{0, 300}};
  CHECK_THROWS_WITH(exportChangeMap(f.epoch2, f.clusters, big, o), "class 300 (b) does not fit change_class");
  CHECK(!fs::exists(o.lasPath));
  // An output that cannot be written: the error names it, and no report claims it was.
  o.lasPath = out("missing-dir/final.las");
  o.reportPath = out("orphan-report.json");
  CHECK_THROWS_WITH(exportChangeMap(f.epoch2, f.clusters, f.mapping, o), "missing-dir/final.las: cannot open for writing");
  CHECK(!fs::exists(o.reportPath));
}

TEST_CASE("class map: each point its own class, confidence, no cluster_id unless given; scores as given") {
  const Fixture& f = fixture();
  const ClassSchema schema = ClassSchema::urb3dcd();
  // The truth, except every 7th point called "Unchanged", and every 11th unassigned.
  std::vector<int> code(f.truth.begin(), f.truth.end());
  std::vector<float> confidence(code.size());
  for (std::size_t i = 0; i < code.size(); ++i) {
    if (i % 7 == 0) code[i] = 0;
    if (i % 11 == 0) code[i] = kUnassigned;
    confidence[i] = float(i % 100) / 100.0f;
  }
  const std::string path = test::tempDir() + "/classmap.las";
  ChangeMapExportOptions o;
  o.lasPath = path;
  o.reportPath = test::tempDir() + "/classmap.json";
  o.truth = f.truth;
  o.command = "predict";
  const ChangeMapExportResult r = exportClassMap(f.epoch2, code, schema, {{}, confidence}, o, {{"extra", 5}});
  const PointCloud back = readLas(path);
  REQUIRE(back.size() == code.size());
  CHECK(!back.has(attr::ClusterId));
  const std::vector<std::int32_t> written = integerValues(back, attr::ChangeClass);
  std::int64_t unassigned = 0;
  for (std::size_t i = 0; i < code.size(); ++i) {
    CHECK_EQ(written[i], code[i] == kUnassigned ? 255 : code[i]);
    CHECK_NEAR(back.find("change_confidence")->value(i), confidence[i], 1e-6);
    unassigned += code[i] == kUnassigned;
  }
  CHECK_EQ(r.unassignedPoints, unassigned);
  CHECK_EQ(r.report["extra"].get<int>(), 5);
  CHECK(fs::exists(o.reportPath));
  // The scores are those of the codes on the assigned points: recall of "Unchanged" is 1.
  const nlohmann::json& e = r.report["evaluation"];
  CHECK_EQ(e["evaluated_points"].get<std::int64_t>(), std::int64_t(code.size()) - unassigned);
  double unchangedRecall = -1;
  for (const nlohmann::json& c : e["classes"])
    if (c["name"] == "Unchanged") unchangedRecall = c["recall"].get<double>();
  CHECK_NEAR(unchangedRecall, 1.0, 1e-12);
  CHECK(e["mIoU_ch"].get<double>() < 1.0);
  // With cluster ids, they are written too; a code outside the schema is refused, nothing written.
  std::vector<std::int32_t> clusters(code.size(), 4);
  o.truth.clear();
  o.reportPath.clear();
  exportClassMap(f.epoch2, code, schema, {clusters, {}}, o);
  CHECK(readLas(path).has(attr::ClusterId));
  code[3] = 9;
  o.lasPath = test::tempDir() + "/refused.las";
  CHECK_THROWS_WITH(exportClassMap(f.epoch2, code, schema, {}, o), "class 9");
  CHECK(!fs::exists(o.lasPath));
}

// A tile's change map written cell by cell (predict DIR of a supervised model): the same cloud and
// report as the whole map exported at once, and a code outside the schema refused.
TEST_CASE("class map in parts: the whole map's cloud and report, one part held at a time") {
  const Fixture& f = fixture();
  const ClassSchema schema = ClassSchema::urb3dcd();
  std::vector<int> code(f.truth.begin(), f.truth.end());
  std::vector<float> confidence(code.size());
  for (std::size_t i = 0; i < code.size(); ++i) {
    if (i % 11 == 0) code[i] = kUnassigned;
    confidence[i] = float(i % 100) / 100.0f;
  }
  ChangeMapExportOptions o;
  o.lasPath = out("whole-map.las");
  o.reportPath = out("whole-map.json");
  o.command = "predict";
  const ChangeMapExportResult whole = exportClassMap(f.epoch2, code, schema, {{}, confidence}, o, {{"extra", 5}});
  // Parts: strips of 7 m in x, written from the east.
  std::map<int, std::vector<std::uint32_t>> strips;
  for (std::uint32_t i = 0; i < f.epoch2.size(); ++i) strips[int(std::floor(f.epoch2.offsetAt(i).x() / 7.0))].push_back(i);
  REQUIRE(strips.size() >= 5);
  o.lasPath = out("parts-map.las");
  o.reportPath = out("parts-map.json");
  LasContent planned;
  for (const auto& [x, at] : strips) planned.merge(LasContent::of(f.epoch2.subset(at)));
  ClassMapParts parts(schema, o, planned);
  for (auto s = strips.rbegin(); s != strips.rend(); ++s) {
    std::vector<int> mine;
    std::vector<float> sure;
    for (std::uint32_t i : s->second) mine.push_back(code[i]), sure.push_back(confidence[i]);
    parts.add(f.epoch2.subset(s->second), mine, {{}, sure}, s->second);
  }
  const ChangeMapExportResult split = parts.commit({{"extra", 5}});
  nlohmann::json a = whole.report, b = split.report;
  for (nlohmann::json* r : {&a, &b}) r->erase("run"), r->erase("change_map");
  CHECK(a == b);
  CHECK(split.pointsPerClass == whole.pointsPerClass);
  CHECK(split.planAreaPerClass == whole.planAreaPerClass);
  const PointCloud x = readLas(out("whole-map.las")), y = readLas(out("parts-map.las"));
  REQUIRE(x.size() == y.size());
  REQUIRE(x.attributes().size() == y.attributes().size());
  for (std::size_t i = 0; i < x.size(); ++i) REQUIRE(x.offsetAt(i) == y.offsetAt(i));
  for (std::size_t k = 0; k < x.attributes().size(); ++k) {
    std::size_t differ = 0;
    for (std::size_t i = 0; i < x.size(); ++i) differ += x.attributes()[k].raw(i) != y.attributes()[k].raw(i);
    CHECK_EQ(differ, std::size_t(0));
  }
  ClassMapParts refused(schema, o, planned);
  std::vector<int> bad(f.epoch2.size(), 9);
  std::vector<std::uint32_t> all(f.epoch2.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  CHECK_THROWS_WITH(refused.add(f.epoch2, bad, {}, all), "class 9");
}
