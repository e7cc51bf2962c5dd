#include "workflow/change_map_export.h"

#include <algorithm>
#include <functional>
#include <unordered_map>

#include "common/error.h"
#include "common/log.h"
#include "eval/binary_change.h"
#include "eval/eval_report.h"
#include "io/cloud_io.h"
#include "review/cluster_statistics.h"
#include "workflow/baseline_job.h"
#include "workflow/run_record.h"

namespace dc3dcd {

namespace {

constexpr int kMaxChangeClass = 254;  // 255 is "unassigned"

// Class code of each point's cluster (kUnassigned for unnamed clusters and unclustered points).
std::vector<int> codeOfPoints(const std::vector<std::int32_t>& clusterOf, const ChangeMapping& mapping) {
  std::vector<int> code(clusterOf.size(), kUnassigned);
  std::int32_t maxId = -1;
  for (std::int32_t c : clusterOf) maxId = std::max(maxId, c);
  if (maxId < 0) return code;
  // A dense table for the usual cluster ids, a hash map for huge sparse ones.
  if (maxId <= (1 << 24)) {
    std::vector<int> table(std::size_t(maxId) + 1, kUnassigned);
    for (const auto& [cluster, cls] : mapping.classOfCluster)
      if (cluster <= maxId) table[std::size_t(cluster)] = cls;
    for (std::size_t i = 0; i < clusterOf.size(); ++i)
      if (clusterOf[i] >= 0) code[i] = table[std::size_t(clusterOf[i])];
  } else {
    const std::unordered_map<std::int32_t, int> table(mapping.classOfCluster.begin(), mapping.classOfCluster.end());
    for (std::size_t i = 0; i < clusterOf.size(); ++i) {
      auto it = clusterOf[i] >= 0 ? table.find(clusterOf[i]) : table.end();
      if (it != table.end()) code[i] = it->second;
    }
  }
  return code;
}

std::vector<std::int32_t> presentClusters(const std::vector<std::int32_t>& clusterOf) {
  std::vector<std::int32_t> ids;
  for (std::int32_t c : clusterOf)
    if (c >= 0) ids.push_back(c);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

std::string idSample(const std::vector<std::int32_t>& ids) {
  std::string s;
  for (std::size_t k = 0; k < ids.size() && k < 10; ++k) s += (k ? ", " : "") + std::to_string(ids[k]);
  return ids.size() > 10 ? s + ", ..." : s;
}

void checkCodes(const ChangeMapping& mapping, const std::string& source) {
  for (const auto& [cluster, code] : mapping.classOfCluster) {
    if (mapping.schema.indexOf(code) < 0)
      throw Error(source + ": cluster " + std::to_string(cluster) + " has class " + std::to_string(code) +
                  ", not a class of schema '" + mapping.schema.name + "' (codes " + mapping.schema.idList() + ")");
    if (code > kMaxChangeClass)
      throw Error(source + ": class " + std::to_string(code) + " (" + mapping.schema.nameOf(code) +
                  ") does not fit change_class (uint8, codes 0..254; 255 means unassigned)");
  }
}

// The cluster_id the file already has is kept (its type and no-data value) when it says the same.
void ensureClusterChannel(PointCloud& cloud, const std::vector<std::int32_t>& clusterOf) {
  if (cloud.has(attr::ClusterId) && clusterIdsOf(cloud) == clusterOf) return;
  std::int32_t maxId = -1;
  for (std::int32_t c : clusterOf) maxId = std::max(maxId, c);
  if (maxId <= 65534) {
    addClusterChannel(cloud, clusterOf);
    return;
  }
  AttributeInfo info{attr::ClusterId, ScalarType::Int32, "DC3DCD pseudo-cluster id", 1.0, 0.0, -1.0};
  std::copy(clusterOf.begin(), clusterOf.end(), cloud.addAttribute(info).data<std::int32_t>());
}

void rewriteClassification(PointCloud& cloud, const std::vector<int>& code, const ClassSchema& schema) {
  if (!cloud.has(attr::Classification)) cloud.add<std::uint8_t>(attr::Classification);
  AttributeChannel& cls = cloud.attribute(attr::Classification);
  for (std::size_t i = 0; i < code.size(); ++i)
    if (code[i] != kUnassigned) cls.setRaw(i, double(schema.lasCode(schema.indexOf(code[i]))));
}

// Scores of the named points against the truth, with the analyst's mapping (not a majority vote).
nlohmann::json evaluate(const std::vector<std::int32_t>& clusterOf, const std::vector<int>& code,
                        const ChangeMapExportOptions& o, const ClassSchema& schema) {
  if (o.truth.size() != clusterOf.size())
    throw Error(o.truthName + ": " + std::to_string(o.truth.size()) + " labels for " +
                std::to_string(clusterOf.size()) + " points of the change map");
  // Named clusters renumbered 0..M-1, so that huge cluster ids need no huge mapping table.
  std::unordered_map<std::int32_t, std::int32_t> dense;
  std::vector<int> mapping;
  std::vector<std::int32_t> clusters, truth;
  std::vector<std::int64_t> unassignedByTruth(std::size_t(schema.size()), 0);
  try {
    const std::vector<std::int32_t> truthIndex = toClassIndices(o.truth, schema, "ground truth");
    for (std::size_t i = 0; i < clusterOf.size(); ++i) {
      if (code[i] == kUnassigned) {
        ++unassignedByTruth[std::size_t(truthIndex[i])];
        continue;
      }
      auto [it, added] = dense.emplace(clusterOf[i], std::int32_t(mapping.size()));
      if (added) mapping.push_back(code[i]);
      clusters.push_back(it->second);
      truth.push_back(o.truth[i]);
    }
  } catch (const Error& e) {
    throw Error(o.truthName + ": " + e.what());
  }
  nlohmann::json j = nlohmann::json::object();
  if (!clusters.empty()) {
    EvalOptions eo;
    eo.clusters = int(mapping.size());
    eo.mapping = mapping;
    j = evaluateClustering(clusters, truth, schema, eo).toJson();
    if (o.binary) {
      eo.mapping = binaryIds(mapping, schema, "change map");
      j["binary"] = binaryScores(evaluateClustering(clusters, binaryIds(truth, schema, "ground truth"), binarySchema(), eo));
    }
  }
  j["truth"] = o.truthName;
  j["evaluated_points"] = clusters.size();
  j["unassigned_points_by_truth_class"] = unassignedByTruth;
  return j;
}

nlohmann::json classTable(const ClassSchema& schema, const ChangeMapExportResult& r,
                          const ChangeMapping& mapping, const std::vector<std::int32_t>& present) {
  nlohmann::json classes = nlohmann::json::array();
  for (int c = 0; c < schema.size(); ++c) {
    int clusters = 0;
    for (std::int32_t id : present) clusters += mapping.classOf(id) == schema.ids[std::size_t(c)];
    classes.push_back({{"id", schema.ids[std::size_t(c)]},
                       {"name", schema.names[std::size_t(c)]},
                       {"las_code", schema.lasCode(c)},
                       {"colour", schema.colour(c)},
                       {"clusters", clusters},
                       {"points", r.pointsPerClass[std::size_t(c)]},
                       {"plan_area_m2", r.planAreaPerClass[std::size_t(c)]}});
  }
  return classes;
}

}  // namespace

namespace {

// Each point's class index in the schema (-1: unassigned), tallied into r's per-class points.
std::vector<std::int32_t> tallyClasses(const std::vector<int>& code, const ClassSchema& schema, ChangeMapExportResult& r) {
  std::vector<std::int32_t> classIndex(code.size(), -1);
  if (r.pointsPerClass.empty()) r.pointsPerClass.assign(std::size_t(schema.size()), 0);
  for (std::size_t i = 0; i < code.size(); ++i) {
    if (code[i] == kUnassigned) {
      ++r.unassignedPoints;
      continue;
    }
    classIndex[i] = schema.indexOf(code[i]);
    ++r.pointsPerClass[std::size_t(classIndex[i])];
  }
  return classIndex;
}

// The map's columns on `epoch2`: change_class, the optional ones, classification on request.
void addMapChannels(PointCloud& epoch2, const std::vector<int>& code, const ClassSchema& schema,
                    const ClassMapColumns& columns, const ChangeMapExportOptions& o) {
  AttributeInfo info{attr::ChangeClass, ScalarType::UInt8, "change class (255: unassigned)", 1.0, 0.0,
                     double(kUnassignedChangeClass)};
  std::uint8_t* changeClass = epoch2.addAttribute(info).data<std::uint8_t>();
  for (std::size_t i = 0; i < code.size(); ++i) changeClass[i] = code[i] == kUnassigned ? kUnassignedChangeClass : std::uint8_t(code[i]);
  if (!columns.confidence.empty())
    epoch2.add("change_confidence", columns.confidence, "probability of the change class (mean over the votes)");
  if (!columns.clusters.empty()) ensureClusterChannel(epoch2, columns.clusters);
  if (o.rewriteClassification) rewriteClassification(epoch2, code, schema);
}

nlohmann::json mapRecord(nlohmann::json config, const ClassSchema& schema, const ChangeMapExportOptions& o) {
  config["schema"] = schema.name;
  config["rewrite_classification"] = o.rewriteClassification;
  config["allow_unassigned"] = o.allowUnassigned;
  return makeRunRecord(o.command, 0, config);
}

// The report: `report`'s keys and the map's (its run, points, classes, the evaluation).
nlohmann::json mapReport(nlohmann::json report, const nlohmann::json& record, std::size_t points, const ClassSchema& schema,
                         const ChangeMapExportResult& r, const nlohmann::json& classes, const nlohmann::json& evaluation,
                         const ChangeMapExportOptions& o) {
  report.update({{"run", record},
                 {"change_map", o.lasPath},
                 {"schema", schema.toJson()},
                 {"points", points},
                 {"unassigned_points", r.unassignedPoints},
                 {"cell_size_m", o.cellSize},
                 {"classes", classes}});
  if (!evaluation.is_null()) report["evaluation"] = evaluation;
  return report;
}

// What exportChangeMap and exportClassMap share once every point has its class code: the
// change_class column (and the optional ones), the tallies, the report, the files.
ChangeMapExportResult writeMap(PointCloud epoch2, const std::vector<int>& code, const ClassSchema& schema,
                               const ClassMapColumns& columns, const nlohmann::json& evaluation,
                               ChangeMapExportResult r, const std::function<nlohmann::json(const ChangeMapExportResult&)>& classes,
                               nlohmann::json config, nlohmann::json report, const ChangeMapExportOptions& o,
                               Progress& progress) {
  r.planAreaPerClass = planAreaByGroup(epoch2, tallyClasses(code, schema, r), schema.size(), o.cellSize);
  addMapChannels(epoch2, code, schema, columns, o);
  const nlohmann::json record = mapRecord(std::move(config), schema, o);
  attachRunRecord(epoch2, record);
  r.report = mapReport(std::move(report), record, epoch2.size(), schema, r, classes(r), evaluation, o);

  SubProgress writing(progress, 0.0, 0.95);
  if (!o.lasPath.empty()) writeCloud(epoch2, o.lasPath, {}, writing);
  if (!o.reportPath.empty()) writeJsonFile(o.reportPath, r.report);
  progress.report(1.0, "change map written");
  return r;
}

// The per-class table of a classifier's map (no clusters to count).
nlohmann::json classifierTable(const ClassSchema& schema, const ChangeMapExportResult& done) {
  nlohmann::json table = nlohmann::json::array();
  for (int c = 0; c < schema.size(); ++c)
    table.push_back({{"id", schema.ids[std::size_t(c)]},
                     {"name", schema.names[std::size_t(c)]},
                     {"las_code", schema.lasCode(c)},
                     {"colour", schema.colour(c)},
                     {"points", done.pointsPerClass[std::size_t(c)]},
                     {"plan_area_m2", done.planAreaPerClass[std::size_t(c)]}});
  return table;
}

// Each point's class index, or Error naming the first code outside the schema or change_class.
std::vector<std::int32_t> checkedClassIndex(const std::vector<int>& codeOfPoint, const ClassSchema& schema) {
  std::vector<std::int32_t> classIndex(codeOfPoint.size(), -1);
  for (std::size_t i = 0; i < codeOfPoint.size(); ++i) {
    if (codeOfPoint[i] == kUnassigned) continue;
    classIndex[i] = schema.indexOf(codeOfPoint[i]);
    if (classIndex[i] < 0 || codeOfPoint[i] > kMaxChangeClass)
      throw Error("export: point " + std::to_string(i) + " has class " + std::to_string(codeOfPoint[i]) +
                  ", not a class of schema '" + schema.name + "' that fits change_class (codes " + schema.idList() + ")");
  }
  return classIndex;
}

}  // namespace

ChangeMapExportResult exportChangeMap(PointCloud epoch2, const std::vector<std::int32_t>& clusterOfPoint,
                                      const ChangeMapping& mapping, const ChangeMapExportOptions& o,
                                      Progress& progress) {
  if (o.lasPath.empty()) throw UsageError("export: no output file for the change map");
  if (clusterOfPoint.size() != epoch2.size())
    throw Error("export: " + std::to_string(clusterOfPoint.size()) + " cluster ids for " +
                std::to_string(epoch2.size()) + " points of epoch 2");
  const ClassSchema& schema = mapping.schema;
  checkCodes(mapping, o.mappingName);
  ChangeMapExportResult r;
  const std::vector<std::int32_t> present = presentClusters(clusterOfPoint);
  for (std::int32_t id : present)
    if (mapping.classOf(id) == kUnassigned) r.unnamedClusters.push_back(id);
  if (!r.unnamedClusters.empty() && !o.allowUnassigned)
    throw Error(o.mappingName + ": " + std::to_string(r.unnamedClusters.size()) + " of " + std::to_string(present.size()) +
                " clusters are unnamed (" + idSample(r.unnamedClusters) +
                "): name them, or export them as unassigned (255) with --allow-unassigned");
  std::size_t absent = 0;
  for (const auto& [id, code] : mapping.classOfCluster) absent += !std::binary_search(present.begin(), present.end(), id);
  if (absent) logWarning(o.mappingName + ": names " + std::to_string(absent) + " clusters that have no point here");

  const std::vector<int> code = codeOfPoints(clusterOfPoint, mapping);
  nlohmann::json evaluation;
  if (!o.truth.empty()) evaluation = evaluate(clusterOfPoint, code, o, schema);  // before any file is written
  progress.checkCancel();

  nlohmann::json config = o.config;
  config["named_clusters"] = mapping.classOfCluster.size();
  const nlohmann::json report{{"clusters", present.size()},
                              {"named_clusters", present.size() - r.unnamedClusters.size()},
                              {"unnamed_clusters", r.unnamedClusters}};
  ClassMapColumns columns;
  columns.clusters = clusterOfPoint;
  r = writeMap(std::move(epoch2), code, schema, columns, evaluation, std::move(r),
               [&](const ChangeMapExportResult& done) { return classTable(schema, done, mapping, present); }, config,
               report, o, progress);
  if (!o.mappingPath.empty()) {
    nlohmann::json m = mapping.toJson();
    m["run"] = r.report["run"];
    writeJsonFile(o.mappingPath, m);
  }
  return r;
}

ChangeMapExportResult exportClassMap(PointCloud epoch2, const std::vector<int>& codeOfPoint, const ClassSchema& schema,
                                     const ClassMapColumns& columns, const ChangeMapExportOptions& o,
                                     const nlohmann::json& report, Progress& progress) {
  const std::size_t n = epoch2.size();
  if (codeOfPoint.size() != n || (!columns.confidence.empty() && columns.confidence.size() != n) ||
      (!columns.clusters.empty() && columns.clusters.size() != n))
    throw Error("export: per-point columns of another length than epoch 2's " + std::to_string(n) + " points");
  // Each class is a "cluster" named by its own code: the scores are those of the classes as given.
  const std::vector<std::int32_t> classIndex = checkedClassIndex(codeOfPoint, schema);
  const nlohmann::json evaluation = o.truth.empty() ? nlohmann::json() : evaluate(classIndex, codeOfPoint, o, schema);
  progress.checkCancel();
  return writeMap(std::move(epoch2), codeOfPoint, schema, columns, evaluation, ChangeMapExportResult(),
                  [&](const ChangeMapExportResult& done) { return classifierTable(schema, done); }, o.config, report, o,
                  progress);
}

ClassMapParts::ClassMapParts(const ClassSchema& schema, const ChangeMapExportOptions& options, const LasContent& planned)
    : schema_(schema), options_(options), planned_(planned), cells_(options.cellSize),
      record_(mapRecord(options.config, schema, options)) {
  if (!options.truth.empty()) throw Error("export: a change map written in parts takes no truth (internal)");
}

ClassMapParts::~ClassMapParts() = default;

void ClassMapParts::add(PointCloud part, const std::vector<int>& codeOfPoint, const ClassMapColumns& columns,
                        const std::vector<std::uint32_t>& at) {
  const std::size_t n = part.size();
  if (codeOfPoint.size() != n || at.size() != n || (!columns.confidence.empty() && columns.confidence.size() != n) ||
      (!columns.clusters.empty() && columns.clusters.size() != n))
    throw Error("export: per-point columns of another length than the part's " + std::to_string(n) + " points");
  checkedClassIndex(codeOfPoint, schema_);
  cells_.add(part, tallyClasses(codeOfPoint, schema_, result_), schema_.size());
  points_ += n;
  if (options_.lasPath.empty()) return;
  addMapChannels(part, codeOfPoint, schema_, columns, options_);
  attachRunRecord(part, record_);
  if (!cloud_) cloud_ = std::make_unique<LasPartsWriter>(part, planned_, options_.lasPath);
  cloud_->write(part, at);
}

ChangeMapExportResult ClassMapParts::commit(const nlohmann::json& report, Progress& progress) {
  ChangeMapExportResult& r = result_;
  if (r.pointsPerClass.empty()) r.pointsPerClass.assign(std::size_t(schema_.size()), 0);
  r.planAreaPerClass.assign(std::size_t(schema_.size()), 0.0);
  for (int c = 0; c < schema_.size(); ++c) r.planAreaPerClass[std::size_t(c)] = cells_.area(c);
  r.report = mapReport(report, record_, points_, schema_, r, classifierTable(schema_, r), nlohmann::json(), options_);
  SubProgress writing(progress, 0.0, 0.95);
  if (cloud_) cloud_->commit(writing);
  if (!options_.reportPath.empty()) writeJsonFile(options_.reportPath, r.report);
  progress.report(1.0, "change map written");
  return r;
}

}  // namespace dc3dcd
