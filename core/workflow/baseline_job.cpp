#include "workflow/baseline_job.h"

#include <chrono>
#include <cmath>

#include "common/error.h"
#include "common/stopwatch.h"
#include "geometry/grid_subsampling.h"

namespace dc3dcd {

namespace {


// Rows of f0..f9 (physical values) of a cloud that carries them.
std::vector<float> featureMatrix(const PointCloud& cloud) {
  return featuresFromChannels(cloud).values;
}

void standardizeColumns(std::vector<float>& rows, std::size_t n, int d) {
  for (int f = 0; f < d; ++f) {
    double sum = 0, sq = 0;
    for (std::size_t i = 0; i < n; ++i) sum += rows[i * d + f];
    const double mean = sum / double(n);
    for (std::size_t i = 0; i < n; ++i) sq += (rows[i * d + f] - mean) * (rows[i * d + f] - mean);
    const double sd = std::sqrt(sq / double(std::max<std::size_t>(n - 1, 1)));
    const double scale = sd > 1e-12 ? 1.0 / sd : 0.0;  // a constant feature carries no information
    for (std::size_t i = 0; i < n; ++i) rows[i * d + f] = float((rows[i * d + f] - mean) * scale);
  }
}

}  // namespace

bool ensureFeatureChannels(EpochPair& pair, const FeatureOptions& options, Progress& progress) {
  bool computed = false;
  PointCloud* epochs[2] = {&pair.epoch1(), &pair.epoch2()};
  for (int e = 0; e < 2; ++e) {
    if (hasFeatureChannels(*epochs[e])) continue;
    SubProgress step(progress, 0.5 * e, 0.5 * (e + 1));
    const FeatureSet f = computeHandCraftedFeatures(pair, e == 0 ? WhichEpoch::Epoch1 : WhichEpoch::Epoch2,
                                                    options, step);
    addFeatureChannels(*epochs[e], f);
    computed = true;
  }
  return computed;
}

nlohmann::json toJson(const BaselineOptions& o) {
  return {{"k", o.k},
          {"dl0_m", o.dl0},
          {"standardize", o.standardize},
          {"iterations", o.kmeans.iterations},
          {"init", o.kmeans.init == KMeansInit::Random ? "random" : "kmeans++"},
          {"seed", o.seed},
          {"features", {{"knn", o.features.knn}, {"radius_m", o.features.radius}}}};
}

void addClusterChannel(PointCloud& cloud, const std::vector<std::int32_t>& clusters) {
  if (clusters.size() != cloud.size()) throw Error("cluster ids do not match the number of points");
  AttributeInfo info{attr::ClusterId, ScalarType::UInt16, "DC3DCD pseudo-cluster id", 1.0, 0.0, 65535.0};
  std::uint16_t* out = cloud.addAttribute(info).data<std::uint16_t>();
  for (std::size_t i = 0; i < clusters.size(); ++i)
    out[i] = clusters[i] < 0 ? 65535 : std::uint16_t(clusters[i]);
}

BaselineResult runKMeansBaseline(EpochPair& pair, const BaselineOptions& options, Progress& progress) {
  if (options.k < 1 || options.k > 65534) throw UsageError("--k must be in 1..65534");
  BaselineResult result;
  result.config = toJson(options);
  auto t0 = std::chrono::steady_clock::now();
  SubProgress featureStep(progress, 0.0, 0.6);
  ensureFeatureChannels(pair, options.features, featureStep);
  result.featureSeconds = secondsSince(t0);

  PointCloud& e2 = pair.epoch2();
  std::vector<std::uint32_t> voxelOf;
  std::vector<float> rows;
  if (options.dl0 > 0) {
    GridSubsampling sub = gridSubsample(e2, options.dl0);
    rows = featureMatrix(sub.cloud);
    voxelOf = std::move(sub.voxelOf);
  } else {
    rows = featureMatrix(e2);
  }
  const std::size_t n = rows.size() / kHandCraftedFeatures;
  if (n < std::size_t(options.k))
    throw Error(pair.name2() + ": " + std::to_string(n) + " points to cluster, fewer than K = " +
                std::to_string(options.k));
  if (options.standardize) standardizeColumns(rows, n, kHandCraftedFeatures);
  result.clusteredPoints = n;

  t0 = std::chrono::steady_clock::now();
  KMeansOptions km = options.kmeans;
  km.k = options.k;
  km.seed = options.seed;
  SubProgress clusterStep(progress, 0.6, 1.0);
  const KMeansResult clusters = kmeans(rows.data(), std::int64_t(n), kHandCraftedFeatures, km, clusterStep);
  result.clusterSeconds = secondsSince(t0);

  result.clusterOfPoint.resize(e2.size());
  for (std::size_t i = 0; i < e2.size(); ++i)
    result.clusterOfPoint[i] = clusters.assignments[voxelOf.empty() ? i : voxelOf[i]];
  result.clusterSizes.assign(std::size_t(options.k), 0);
  for (std::int32_t c : result.clusterOfPoint) ++result.clusterSizes[std::size_t(c)];
  addClusterChannel(e2, result.clusterOfPoint);
  return result;
}

}  // namespace dc3dcd
