#include "workflow/epoch_files.h"

#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "io/cloud_io.h"
#include "io/crs.h"
#include "registration/rigid_icp.h"

namespace dc3dcd {

namespace {
// Epoch 2 is read beside epoch 1 (a reader is one thread; two files, two cores: 10 M + 9 M points
// in about 1 s instead of 1.9). Its reports would race with epoch 1's on a progress that need not be
// thread-safe, so it only passes cancellation on, and stops when epoch 1 failed.
class BesideProgress : public Progress {
 public:
  explicit BesideProgress(const Progress& parent) : parent_(parent) {}
  void report(double, const std::string&) override {}
  bool cancelRequested() const override { return stop.load() || parent_.cancelRequested(); }
  std::atomic<bool> stop{false};

 private:
  const Progress& parent_;
};

PointCloud readFiniteCloud(const std::string& path, Progress& progress) {
  PointCloud c = readCloud(path, progress);
  c.checkFinite(path);
  return c;
}
}  // namespace

EpochPair loadEpochPair(const std::string& path1, const std::string& path2, Progress& progress,
                        bool reprojectEpoch2) {
  BesideProgress beside(progress);
  auto second = std::async(std::launch::async, [&] { return readFiniteCloud(path2, beside); });
  PointCloud e1;
  try {
    e1 = readFiniteCloud(path1, progress);
  } catch (...) {
    beside.stop = true;  // epoch 1's error is the one to report; epoch 2's read is abandoned
    try {
      second.get();
    } catch (...) {
    }
    throw;
  }
  PointCloud e2 = second.get();
  reconcileEpochCrs(e1, e2, path1, path2, reprojectEpoch2);
  return EpochPair(std::move(e1), std::move(e2), path1, path2);
}

namespace {

std::size_t removeOutliers(PointCloud& cloud, const PairPreparation& p) {
  const std::vector<std::uint8_t> outlier =
      statisticalOutlierFlags(cloud.positions(), cloud.size(), p.outlierMeanK, p.outlierStdMul);
  std::vector<std::uint32_t> kept;
  for (std::size_t i = 0; i < outlier.size(); ++i)
    if (!outlier[i]) kept.push_back(std::uint32_t(i));
  const std::size_t removed = cloud.size() - kept.size();
  if (removed) cloud = cloud.subset(kept);
  return removed;
}

std::string metres(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%+.3f m", v);
  return s;
}

}  // namespace

std::string registrationSummary(const RegistrationResult& r) {
  const Eigen::Vector3d t = r.translation(), a = r.rotationDegrees();
  return std::string("registration (") + registrationMethodName(r.method) + "): translation " + metres(t.x()) + ", " +
         metres(t.y()) + ", " + metres(t.z()) + "; rotation about z " + std::to_string(a.z()) + " deg; median ground dz " +
         metres(r.groundDzBefore.median) + " -> " + metres(r.groundDzAfter.median);
}

nlohmann::json preparePair(EpochPair& pair, const PairPreparation& p, Progress& progress,
                           std::optional<RegistrationResult>* registration) {
  nlohmann::json record = nlohmann::json::object();
  if (p.removeOutliers) {
    PointCloud e1 = std::move(pair.epoch1()), e2 = std::move(pair.epoch2());
    const std::size_t r1 = removeOutliers(e1, p), r2 = removeOutliers(e2, p);
    pair = EpochPair(std::move(e1), std::move(e2), pair.name1(), pair.name2());
    logInfo("outliers removed: " + std::to_string(r1) + " in " + pair.name1() + ", " + std::to_string(r2) + " in " + pair.name2());
    record["outliers"] = {{"mean_k", p.outlierMeanK}, {"std_mul", p.outlierStdMul}, {"removed", {r1, r2}}};
  }
  if (p.registerEpochs) {
    const RegistrationResult r = estimateRegistration(pair, p.registration, progress);
    applyRegistration(pair, r);
    logInfo(registrationSummary(r));
    record["registration"] = toJson(r);
    if (registration) *registration = r;
  } else if (p.offsetWarning > 0) {
    record["ground_dz_median_m"] = checkGroundOffset(pair, p, progress);
  }
  return record;
}

nlohmann::json checkGroundOffset(const EpochPair& pair, const PairPreparation& p, Progress& progress,
                                 const std::string& where) {
  // Advice only: a pair with too little ground to compare (a sliver tile at a campaign's edge,
  // a crop of roofs) is trained and predicted all the same; asked-for registration still fails.
  try {
    const ResidualStats dz = groundOffset(pair, p.registration, progress);
    if (std::abs(dz.median) > p.offsetWarning)
      logWarning("the median ground dz between the epochs is " + metres(dz.median) + " (" + pair.name2() + " − " +
                 pair.name1() + where + "): a datum or registration shift that distances read as change; consider --register");
    return dz.median;
  } catch (const Cancelled&) {
    throw;
  } catch (const Error& e) {
    return groundOffsetUnchecked(pair.name2(), e.what());
  }
}

nlohmann::json groundOffsetUnchecked(const std::string& epoch2, const std::string& why) {
  logWarning(epoch2 + ": the ground dz between the epochs is not checked: " + why);
  return nullptr;
}

PreparedPair loadPreparedPair(const std::string& path1, const std::string& path2, const PairPreparation& p,
                              Progress& progress) {
  SubProgress load(progress, 0.0, 0.4), prepare(progress, 0.4, 1.0);
  PreparedPair out{loadEpochPair(path1, path2, load, p.reprojectEpoch2), {}, {}};
  out.record = preparePair(out.pair, p, prepare, &out.registration);
  return out;
}

namespace {

std::vector<std::int32_t> readTextColumn(const std::string& path) {
  std::ifstream in(path);
  if (!in) throwFileError(path, "cannot open");
  std::vector<std::int32_t> values;
  std::string line;
  for (std::size_t lineNo = 1; std::getline(in, line); ++lineNo) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    std::int32_t v = 0;
    const char* b = line.data() + first;
    const char* e = line.data() + last + 1;
    auto [ptr, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || ptr != e)
      throwFileError(path, "line " + std::to_string(lineNo) + ": expected one integer, found '" +
                               line.substr(first, last - first + 1) + "'");
    values.push_back(v);
  }
  return values;
}

}  // namespace

std::vector<std::int32_t> integerValues(const PointCloud& cloud, const std::string& name) {
  const AttributeChannel& a = cloud.attribute(name);
  std::vector<std::int32_t> values(cloud.size());
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::int32_t(a.value(i));
  return values;
}

std::vector<std::int32_t> readPerPointValues(const std::string& path, const std::string& attribute) {
  const FileFormat format = sniffFormat(path);
  if (format == FileFormat::Xyz) {
    // A single integer column is a label file; anything with more columns is a cloud.
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line) && (line.empty() || line[0] == '#')) {
    }
    std::istringstream tokens(line);
    std::string a, b;
    tokens >> a >> b;
    if (b.empty()) return readTextColumn(path);
  }
  const PointCloud cloud = readCloud(path);
  std::vector<std::string> candidates;
  if (!attribute.empty()) candidates = {attribute};
  else candidates = {"label_ch", "cluster_id", "change_class", "classification"};
  for (const auto& name : candidates) {
    if (cloud.has(name)) return integerValues(cloud, name);
  }
  throwFileError(path, "no per-point attribute '" + candidates.front() + "'" +
                           (attribute.empty() ? " (nor cluster_id, change_class, classification)" : ""));
}

namespace {
template <class T>
void writeColumn(const std::string& path, const std::vector<T>& values) {
  AtomicFile file(path);
  // A block of lines at a time: a tile of tens of millions of points is not held as text.
  constexpr std::size_t kBlock = std::size_t(1) << 16;
  std::string buffer;
  buffer.reserve(kBlock * 8);
  char tmp[32];
  for (std::size_t i = 0; i < values.size(); ++i) {
    auto [ptr, ec] = std::to_chars(tmp, tmp + sizeof tmp, values[i]);
    buffer.append(tmp, ptr);
    buffer.push_back('\n');
    if ((i + 1) % kBlock == 0 || i + 1 == values.size()) {
      file.stream().write(buffer.data(), std::streamsize(buffer.size()));
      buffer.clear();
    }
  }
  file.commit();
}
}  // namespace

void writePerPointValues(const std::string& path, const std::vector<std::int32_t>& values) {
  writeColumn(path, values);
}

void writePerPointValues(const std::string& path, const std::vector<float>& values) {
  writeColumn(path, values);
}

void writeEpochResult(const PointCloud& epoch2WithResult, const std::vector<std::int32_t>& column,
                      const ResultOutputs& outputs, Progress& progress) {
  if (!outputs.cloudPath.empty()) writeCloud(epoch2WithResult, outputs.cloudPath, {}, progress);
  if (!outputs.textPath.empty()) writePerPointValues(outputs.textPath, column);
}

std::string outputPath(const std::string& dir, const std::string& name) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throwFileError(dir, "cannot create the output folder: " + ec.message());
  return (std::filesystem::path(dir) / name).string();
}

}  // namespace dc3dcd
