#include "workflow/training_labels.h"

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "io/cloud_io.h"
#include "io/file_kind.h"
#include "review/cluster_statistics.h"
#include "review/review_session.h"
#include "workflow/epoch_files.h"

namespace dc3dcd {

namespace fs = std::filesystem;

namespace {

// Class ids → class indices; 255 and -1 are "no label".
std::vector<std::int32_t> classIndices(const std::vector<std::int32_t>& ids, const ClassSchema& schema,
                                       const std::string& source) {
  std::vector<std::int32_t> out(ids.size(), -1);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == -1 || ids[i] == kUnassignedChangeClass) continue;
    out[i] = schema.indexOf(ids[i]);
    if (out[i] < 0)
      throwFileError(source, "point " + std::to_string(i) + " has class id " + std::to_string(ids[i]) +
                                 ", not a class of schema '" + schema.name + "' (ids " + schema.idList() +
                                 "; 255 or -1: no label)");
  }
  return out;
}

void checkCount(std::size_t values, const EpochPair& pair, const std::string& source, const std::string& epoch2) {
  if (values != pair.epoch2().size())
    throwFileError(source, std::to_string(values) + " labels for " + std::to_string(pair.epoch2().size()) +
                               " epoch-2 points of " + epoch2);
}

// Cluster ids (and cluster_margin when the file has it) of a clusters file: a cloud with
// `attribute`, or a column of ids.
PointLabels readClusters(const std::string& path, const std::string& attribute) {
  PointLabels p;
  if (isValueColumnFile(path)) {
    p.cluster = readPerPointValues(path);
    return p;
  }
  const PointCloud cloud = readCloud(path);
  p.cluster = clusterIdsIn(cloud, path, attribute);
  if (const AttributeChannel* m = cloud.find("cluster_margin")) {
    p.margin.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) p.margin[i] = float(m->value(i));
  }
  return p;
}

void nameByMapping(PointLabels& p, const ChangeMapping& mapping) {
  p.classIndex.assign(p.cluster.size(), -1);
  for (std::size_t i = 0; i < p.cluster.size(); ++i) {
    const int code = p.cluster[i] < 0 ? kUnassigned : mapping.classOf(p.cluster[i]);
    if (code != kUnassigned) p.classIndex[i] = mapping.schema.indexOf(code);
  }
}

std::string countText(std::int64_t n, const char* what) { return std::to_string(n) + " " + what; }

}  // namespace

std::int64_t TrainingLabels::labelledPoints() const {
  std::int64_t n = 0;
  for (const PointLabels& t : tiles)
    for (std::int32_t c : t.classIndex) n += c >= 0;
  return n;
}

std::vector<std::int64_t> TrainingLabels::pointsPerClass() const {
  std::vector<std::int64_t> n(std::size_t(schema.size()), 0);
  for (const PointLabels& t : tiles)
    for (std::int32_t c : t.classIndex)
      if (c >= 0) ++n[std::size_t(c)];
  return n;
}

bool isValueColumnFile(const std::string& path) {
  if (sniffFormat(path) != FileFormat::Xyz) return false;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#')) {
  }
  std::istringstream tokens(line);
  std::string a, b;
  tokens >> a >> b;
  return b.empty();
}

std::vector<std::int32_t> clusterIdsIn(const PointCloud& cloud, const std::string& path, const std::string& attribute) {
  if (attribute == attr::ClusterId) return clusterIdsOf(cloud, path);
  if (!cloud.has(attribute)) throwFileError(path, "no per-point attribute '" + attribute + "'");
  return integerValues(cloud, attribute);
}

TrainingLabels readTrainingLabels(const LabelOptions& o, const std::vector<PairFiles>& files,
                                  const std::vector<const EpochPair*>& pairs) {
  if (o.labels.empty()) throw UsageError("no labels given");
  if (files.size() != pairs.size() || pairs.empty()) throw Error("labels: one name per pair expected");
  TrainingLabels out;
  const bool json = fs::is_regular_file(o.labels) && fs::path(o.labels).extension() == ".json";
  if (json) {
    if (pairs.size() != 1)
      throw UsageError(o.labels + ": a session or a mapping names the clusters of one pair; for a directory of "
                       "pairs give per-tile label files or an attribute");
    PointLabels p;
    if (isSessionFile(o.labels)) {
      const ReviewSession session = ReviewSession::load(o.labels);
      const std::string clusters = locateSessionInput(o.labels, session.inputs().clusters);
      if (clusters.empty()) throwFileError(o.labels, "inputs.clusters: the session names no clusters file");
      p = readClusters(clusters, session.inputs().clustersAttribute);
      checkCount(p.cluster.size(), *pairs[0], clusters, files[0].epoch2);
      p.cluster = session.refinedClusterIds(*pairs[0], std::move(p.cluster));
      out.mapping = session.changeMapping();
      out.kind = "session";
      out.record["clusters"] = clusters;
    } else {
      out.mapping = readChangeMapping(o.labels, std::nullopt, ClassSchema::load(o.schema));
      if (o.clusters.empty())
        throw UsageError(o.labels + " is a mapping: give its clusters file (--clusters CLUSTERS, the file the "
                         "cluster ids belong to)");
      p = readClusters(o.clusters, o.clustersAttribute);
      checkCount(p.cluster.size(), *pairs[0], o.clusters, files[0].epoch2);
      out.kind = "mapping";
      out.record["clusters"] = o.clusters;
    }
    out.schema = out.mapping->schema;
    nameByMapping(p, *out.mapping);
    out.tiles.push_back(std::move(p));
    out.source = o.labels + " (" + countText(std::int64_t(out.mapping->classOfCluster.size()), "named clusters") + ")";
  } else {
    out.schema = ClassSchema::load(o.schema);
    std::vector<std::vector<std::int32_t>> ids;
    std::vector<std::string> sources;
    if (fs::is_regular_file(o.labels)) {
      if (pairs.size() != 1)
        throw UsageError(o.labels + ": a labels file is for one pair; with a directory of pairs give an attribute "
                         "name (e.g. label_ch) or a directory of per-tile labels (<tile>.txt)");
      ids.push_back(readPerPointValues(o.labels));
      checkCount(ids[0].size(), *pairs[0], o.labels, files[0].epoch2);
      sources.push_back(o.labels);
      out.kind = "labels-file";
    } else if (fs::is_directory(o.labels)) {
      std::vector<std::string> names;
      std::vector<std::size_t> counts;
      for (std::size_t t = 0; t < pairs.size(); ++t) {
        names.push_back(files[t].name);
        counts.push_back(pairs[t]->epoch2().size());
      }
      const std::vector<TileFile> tileFiles = filesForTiles(names, truthFilesByTile(o.labels), o.labels, "labels");
      ids = readTileValues(tileFiles, "", counts);
      for (const TileFile& f : tileFiles) sources.push_back(f.path);
      out.kind = "labels-dir";
    } else {
      for (std::size_t t = 0; t < pairs.size(); ++t) {
        if (!pairs[t]->epoch2().find(o.labels))
          throwFileError(files[t].epoch2, "labels '" + o.labels +
                                              "': no such file or directory, and no such attribute in epoch 2");
        ids.push_back(integerValues(pairs[t]->epoch2(), o.labels));
        sources.push_back(files[t].epoch2 + " (attribute " + o.labels + ")");
      }
      out.kind = "attribute";
    }
    for (std::size_t t = 0; t < ids.size(); ++t) out.tiles.push_back({classIndices(ids[t], out.schema, sources[t]), {}, {}});
    out.source = o.labels;
  }
  const std::int64_t labelled = out.labelledPoints();
  if (labelled == 0)
    throwFileError(o.labels, out.mapping ? "no point belongs to a named cluster (name some clusters first)"
                                         : "no point has a class label");
  out.source += ": " + countText(labelled, "labelled epoch-2 points");
  out.record["kind"] = out.kind;
  out.record["labels"] = o.labels;
  out.record["schema"] = out.schema.name;
  out.record["labelled_points"] = labelled;
  out.record["points_per_class"] = out.pointsPerClass();
  return out;
}

}  // namespace dc3dcd
