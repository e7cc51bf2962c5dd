#include "train/epoch_record.h"

#include <cstdio>
#include <functional>
#include <sstream>
#include <utility>

namespace dc3dcd {

namespace {

// One table of the fields, for JSON in both directions and for CSV: a field added here is
// logged everywhere. NaN is written as JSON null and as an empty CSV cell.
template <class Record>
void forEachField(Record& r, const std::function<void(const char*, double&)>& real,
                  const std::function<void(const char*, std::int64_t&)>& integer,
                  const std::function<void(const char*, bool&)>& flag) {
  std::int64_t epoch = r.epoch, steps = r.steps, empty = r.emptyClusters;
  integer("epoch", epoch);
  real("learning_rate", r.learningRate);
  real("loss", r.loss);
  real("nll", r.nll);
  real("contrastive", r.contrastive);
  integer("steps", steps);
  real("nmi_previous", r.nmiPrevious);
  real("size_entropy", r.sizeEntropy);
  real("size_entropy_ratio", r.sizeEntropyRatio);
  integer("empty_clusters", empty);
  integer("largest_cluster", r.largestCluster);
  integer("feature_rows", r.featureRows);
  integer("kmeans_init_rows", r.kmeansInitRows);
  integer("kmeans_fit_rows", r.kmeansFitRows);
  integer("unvoted_points", r.unvotedPoints);
  integer("cluster_cylinders", r.clusterCylinders);
  integer("unlabelled_points", r.unlabelledPoints);
  flag("second_pass", r.secondPass);
  real("feature_seconds", r.featureSeconds);
  real("kmeans_seconds", r.kmeansSeconds);
  real("assign_seconds", r.assignSeconds);
  real("train_seconds", r.trainSeconds);
  real("total_seconds", r.totalSeconds);
  real("miou_ch", r.miouChange);
  real("macc", r.meanAccuracy);
  real("oa", r.overallAccuracy);
  real("nmi_truth", r.nmiTruth);
  real("train_accuracy", r.trainAccuracy);
  r.epoch = int(epoch);
  r.steps = int(steps);
  r.emptyClusters = int(empty);
}

}  // namespace

nlohmann::json EpochRecord::toJson() const {
  nlohmann::json j = nlohmann::json::object();
  EpochRecord copy = *this;
  forEachField(
      copy, [&](const char* k, double& v) { j[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); },
      [&](const char* k, std::int64_t& v) { j[k] = v; }, [&](const char* k, bool& v) { j[k] = v; });
  return j;
}

EpochRecord EpochRecord::fromJson(const nlohmann::json& j) {
  EpochRecord r;
  forEachField(
      r,
      [&](const char* k, double& v) {
        v = j.contains(k) && j[k].is_number() ? j[k].get<double>() : kNone;
      },
      [&](const char* k, std::int64_t& v) { v = j.value(k, std::int64_t(0)); },
      [&](const char* k, bool& v) { v = j.value(k, false); });
  return r;
}

std::string EpochRecord::csvHeader() {
  std::string line;
  EpochRecord r;
  auto name = [&](const char* k) { line += (line.empty() ? "" : ",") + std::string(k); };
  forEachField(
      r, [&](const char* k, double&) { name(k); }, [&](const char* k, std::int64_t&) { name(k); },
      [&](const char* k, bool&) { name(k); });
  return line;
}

std::string EpochRecord::csvLine() const {
  std::string line;
  bool first = true;
  auto cell = [&](const std::string& s) {
    line += (first ? "" : ",") + s;
    first = false;
  };
  EpochRecord copy = *this;
  forEachField(
      copy,
      [&](const char*, double& v) {
        char buf[32] = "";
        if (std::isfinite(v)) std::snprintf(buf, sizeof buf, "%.6g", v);
        cell(buf);
      },
      [&](const char*, std::int64_t& v) { cell(std::to_string(v)); }, [&](const char*, bool& v) { cell(v ? "1" : "0"); });
  return line;
}

std::string epochLogCsv(const std::vector<EpochRecord>& records) {
  std::string out = EpochRecord::csvHeader() + "\n";
  for (const EpochRecord& r : records) out += r.csvLine() + "\n";
  return out;
}

std::string epochLogJsonLines(const std::vector<EpochRecord>& records) {
  std::string out;
  for (const EpochRecord& r : records) out += r.toJson().dump() + "\n";
  return out;
}

}  // namespace dc3dcd
