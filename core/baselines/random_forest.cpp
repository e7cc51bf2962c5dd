#include "baselines/random_forest.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>

#include "baselines/forest_backend.h"
#include "common/atomic_file.h"
#include "common/engine_module.h"
#include "common/error.h"
#include "compute/compute_threads.h"

namespace dc3dcd {

namespace {

constexpr char kMagic[8] = {'D', 'C', '3', 'D', 'C', 'D', 'R', 'F'};
constexpr std::uint32_t kFileVersion = 1;

using Loaded = LoadedBackend<forest::ForestBackend>;

// The module, loaded once: <exe>/../lib/dc3dcd/dc3dcd-forest.so (the build tree and an install).
const Loaded& module() {
  static const Loaded loaded = loadBackend<forest::ForestBackend>(
      forest::kModuleFile, forest::kEntry, forest::kBackendVersion,
      "this dc3dcd was built without OpenCV's machine-learning module (install libopencv-ml-dev and rebuild; "
      "packaging/install-deps.sh does)");
  return loaded;
}

const forest::ForestBackend& backend() {
  const Loaded& l = module();
  if (!l.backend) throw Error("random forest: " + l.why);
  return *l.backend;
}

template <class T>
void put(std::ostream& out, T v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}

template <class T>
bool get(std::istream& in, T& v) {
  return bool(in.read(reinterpret_cast<char*>(&v), sizeof v));
}

}  // namespace

nlohmann::json ForestOptions::toJson() const {
  return {{"trees", trees},           {"max_depth", maxDepth}, {"min_samples_leaf", minSamplesLeaf},
          {"features_per_split", featuresPerSplit}, {"max_samples", maxSamples}, {"seed", seed},
          {"vote_radius_m", voteRadius}, {"prior_weight", priorWeight},
          {"inputs", changeContext ? "hand-crafted+change" : "hand-crafted"}, {"context_radius_m", contextRadius},
          {"context_own_top_m", changeContext ? contextOwnTop : 0.0f}};
}

RandomForest::RandomForest() = default;
RandomForest::~RandomForest() = default;
RandomForest::RandomForest(RandomForest&&) noexcept = default;
RandomForest& RandomForest::operator=(RandomForest&&) noexcept = default;

bool RandomForest::available(std::string* why) {
  const Loaded& l = module();
  if (why) *why = l.why;
  return l.backend != nullptr;
}

std::string RandomForest::library() { return backend().library(); }

int RandomForest::classes() const { return forest_ ? forest_->classes() : 0; }
int RandomForest::dims() const { return forest_ ? forest_->dims() : 0; }

std::vector<std::size_t> balancedTrainingRows(const std::vector<std::int32_t>& label, int classes,
                                              std::int64_t maxSamples, std::uint64_t seed) {
  std::vector<std::vector<std::size_t>> rows(std::size_t(std::max(classes, 0)));
  for (std::size_t i = 0; i < label.size(); ++i)
    if (label[i] >= 0 && label[i] < classes) rows[std::size_t(label[i])].push_back(i);
  // Water-filling: the rarest classes first, each taking what it has up to an equal share of what
  // is left.
  std::vector<std::size_t> order(rows.size());
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return rows[a].size() < rows[b].size(); });
  std::vector<std::size_t> out;
  std::int64_t budget = std::max<std::int64_t>(maxSamples, 0);
  std::size_t present = 0;
  for (const auto& r : rows) present += !r.empty();
  for (std::size_t c : order) {
    if (rows[c].empty()) continue;
    const std::int64_t share = budget / std::int64_t(std::max<std::size_t>(present--, 1));
    std::vector<std::size_t>& r = rows[c];
    const std::size_t take = std::min<std::size_t>(r.size(), std::size_t(std::max<std::int64_t>(share, 0)));
    Rng rng(deriveSeed(seed, c));
    for (std::size_t k = 0; k < take; ++k) std::swap(r[k], r[k + std::size_t(uniformIndex(rng, r.size() - k))]);
    out.insert(out.end(), r.begin(), r.begin() + std::ptrdiff_t(take));
    budget -= std::int64_t(take);
  }
  std::sort(out.begin(), out.end());
  return out;
}

RandomForest RandomForest::train(const std::vector<float>& features, int dims, const std::vector<std::int32_t>& label,
                                 int classes, const ForestOptions& o, Progress& progress) {
  if (dims < 1 || features.size() != label.size() * std::size_t(dims))
    throw Error("random forest: " + std::to_string(features.size()) + " feature values for " + std::to_string(label.size()) +
                " rows of " + std::to_string(dims));
  if (o.trees < 1 || o.maxDepth < 1 || o.minSamplesLeaf < 1 || o.maxSamples < 1)
    throw UsageError("random forest: trees, depth, leaf size and samples must be >= 1");
  const forest::ForestBackend& b = backend();
  const std::vector<std::size_t> rows = balancedTrainingRows(label, classes, o.maxSamples, o.seed);
  if (rows.empty()) throw Error("random forest: no labelled point to train on");
  std::vector<float> x(rows.size() * std::size_t(dims));
  std::vector<std::int32_t> y(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    std::copy_n(features.data() + rows[k] * std::size_t(dims), dims, x.data() + k * std::size_t(dims));
    y[k] = label[rows[k]];
  }
  progress.report(0.0, "random forest: " + std::to_string(o.trees) + " trees on " + std::to_string(rows.size()) +
                           " labelled points");
  forest::ForestParams p;
  p.trees = o.trees;
  p.maxDepth = o.maxDepth;
  p.minSamplesLeaf = o.minSamplesLeaf;
  p.featuresPerSplit = o.featuresPerSplit;
  p.seed = o.seed;
  p.threads = computeThreads();
  std::string error;
  RandomForest f;
  f.forest_.reset(b.train(x.data(), y.data(), rows.size(), dims, classes, p, &error));
  if (!f.forest_) throw Error(error);
  f.trainingRows_ = std::int64_t(rows.size());
  progress.report(1.0, "random forest trained");
  return f;
}

std::vector<float> RandomForest::voteShares(const std::vector<float>& features, Progress& progress) const {
  if (!forest_) throw Error("random forest: predict on an empty forest");
  const std::size_t d = std::size_t(dims()), c = std::size_t(classes());
  if (features.size() % d) throw Error("random forest: feature rows are not of " + std::to_string(d) + " values");
  const std::size_t n = features.size() / d;
  std::vector<float> shares(n * c, 0.0f);
  // In slices, for progress and cancel.
  constexpr std::size_t kSlice = 1 << 18;
  for (std::size_t begin = 0; begin < n; begin += kSlice) {
    progress.checkCancel();
    const std::size_t rows = std::min(kSlice, n - begin);
    std::string error;
    if (!forest_->voteShares(features.data() + begin * d, rows, computeThreads(), shares.data() + begin * c, &error))
      throw Error(error);
    progress.report(double(begin + rows) / double(n), "random forest: " + std::to_string(begin + rows) + " points");
  }
  return shares;
}

void winningClasses(const std::vector<float>& shares, int classes, std::vector<std::int32_t>& cls,
                    std::vector<float>& share) {
  const std::size_t c = std::size_t(std::max(classes, 1)), n = shares.size() / c;
  cls.assign(n, -1);
  share.assign(n, 0.0f);
  for (std::size_t i = 0; i < n; ++i) {
    const float* row = shares.data() + i * c;
    const std::size_t best = std::size_t(std::max_element(row, row + c) - row);  // the first of equals
    cls[i] = std::int32_t(best);
    share[i] = row[best];
  }
}

void RandomForest::save(const std::string& path, const nlohmann::json& headerIn) const {
  if (!forest_) throw Error("random forest: nothing to save");
  std::vector<std::uint8_t> bytes;
  std::string error;
  if (!forest_->serialise(&bytes, &error)) throw Error(error);
  nlohmann::json header = headerIn;
  header["classes"] = classes();
  header["dims"] = dims();
  header["library"] = library();
  header["training_rows"] = trainingRows_;
  const std::string text = header.dump();
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out.write(kMagic, sizeof kMagic);
  put(out, kFileVersion);
  put(out, std::uint64_t(text.size()));
  out.write(text.data(), std::streamsize(text.size()));
  put(out, std::uint64_t(bytes.size()));
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  file.commit();
}

bool RandomForest::isForestFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[sizeof kMagic];
  return in.read(magic, sizeof magic) && std::memcmp(magic, kMagic, sizeof kMagic) == 0;
}

RandomForest RandomForest::load(const std::string& path, nlohmann::json* headerOut) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throwFileError(path, "cannot open the forest file");
  char magic[sizeof kMagic];
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throwFileError(path, "not a dc3dcd random-forest file");
  std::uint32_t version = 0;
  std::uint64_t headerBytes = 0, forestBytes = 0;
  const auto size = std::filesystem::file_size(path);
  if (!get(in, version) || version != kFileVersion)
    throwFileError(path, "random-forest file version " + std::to_string(version) + " is not supported (expected " +
                             std::to_string(kFileVersion) + ")");
  if (!get(in, headerBytes) || headerBytes > size) throwFileError(path, "truncated random-forest file (header)");
  std::string text(headerBytes, '\0');
  if (!in.read(text.data(), std::streamsize(headerBytes))) throwFileError(path, "truncated random-forest file (header)");
  nlohmann::json header = nlohmann::json::parse(text, nullptr, false);
  if (!header.is_object() || !header.contains("classes") || !header["classes"].is_number_integer() ||
      !header.contains("dims") || !header["dims"].is_number_integer())
    throwFileError(path, "corrupt random-forest header (classes, dims)");
  if (!get(in, forestBytes) || forestBytes > size) throwFileError(path, "truncated random-forest file (forest)");
  std::vector<std::uint8_t> bytes(forestBytes);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(forestBytes)))
    throwFileError(path, "truncated random-forest file (forest)");
  std::string error;
  RandomForest f;
  f.forest_.reset(backend().load(bytes, header["classes"].get<int>(), header["dims"].get<int>(), &error));
  if (!f.forest_) throwFileError(path, "corrupt random forest: " + error);
  f.trainingRows_ = header.value("training_rows", std::int64_t(0));
  if (headerOut) *headerOut = std::move(header);
  return f;
}

}  // namespace dc3dcd
