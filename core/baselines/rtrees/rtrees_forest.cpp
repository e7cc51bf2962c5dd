// dc3dcd-forest.so: the random forest of baselines/random_forest.h on OpenCV's cv::ml::RTrees
// (Breiman's random forest: bootstrap samples, a random subset of the features at every split,
// majority vote). The serialised forest is OpenCV's own YAML (StatModel::write), deflated with
// zlib: a forest of 100 trees on 50 k points is ~10 MB of YAML and ~1 MB deflated.
// RTrees draws its bootstrap samples and feature subsets from OpenCV's per-thread generator
// (cv::theRNG()), which train() seeds with the caller's seed first: same data, parameters and
// seed, same forest.
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <thread>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/ml.hpp>

#include "baselines/forest_backend.h"

namespace dc3dcd::forest {
namespace {

class RTreesForest final : public Forest {
 public:
  RTreesForest(cv::Ptr<cv::ml::RTrees> rf, int classes, int dims) : rf_(std::move(rf)), classes_(classes), dims_(dims) {}
  int classes() const override { return classes_; }
  int dims() const override { return dims_; }

  bool voteShares(const float* x, std::size_t n, int threads, float* shares, std::string* error) const override {
    try {
      // getVotes walks its rows one after the other: row ranges on threads of our own.
      const std::size_t workers = std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(std::max(threads, 1)), (n + 4095) / 4096));
      std::vector<std::thread> pool;
      std::vector<std::string> errors(workers);
      for (std::size_t w = 0; w < workers; ++w)
        pool.emplace_back([&, w] {
          try {
            const std::size_t begin = n * w / workers, end = n * (w + 1) / workers;
            if (end > begin) votesOf(x + begin * std::size_t(dims_), end - begin, shares + begin * std::size_t(classes_));
          } catch (const std::exception& e) {
            errors[w] = e.what();
          }
        });
      for (std::thread& t : pool) t.join();
      for (const std::string& e : errors)
        if (!e.empty()) throw std::runtime_error(e);
      return true;
    } catch (const std::exception& e) {
      *error = std::string("random forest prediction: ") + e.what();
      return false;
    }
  }

  bool serialise(std::vector<std::uint8_t>* bytes, std::string* error) const override {
    try {
      cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
      fs << "forest" << "{";
      rf_->write(fs);
      fs << "}";
      const std::string yml = fs.releaseAndGetString();
      uLongf size = compressBound(uLong(yml.size()));
      bytes->assign(8 + size, 0);
      const std::uint64_t raw = yml.size();
      std::memcpy(bytes->data(), &raw, 8);
      if (compress2(bytes->data() + 8, &size, reinterpret_cast<const Bytef*>(yml.data()), uLong(yml.size()), 6) != Z_OK)
        throw std::runtime_error("zlib could not deflate the forest");
      bytes->resize(8 + size);
      return true;
    } catch (const std::exception& e) {
      *error = std::string("random forest serialisation: ") + e.what();
      return false;
    }
  }

 private:
  void votesOf(const float* x, std::size_t n, float* shares) const {
    const cv::Mat samples(int(n), dims_, CV_32F, const_cast<float*>(x));
    cv::Mat votes;
    rf_->getVotes(samples, votes, 0);
    // Row 0: the class of each column (the responses seen in training); rows 1..n: vote counts.
    std::vector<int> classOfColumn(std::size_t(votes.cols));
    for (int c = 0; c < votes.cols; ++c) classOfColumn[std::size_t(c)] = votes.at<int>(0, c);
    std::fill(shares, shares + n * std::size_t(classes_), 0.0f);
    for (std::size_t r = 0; r < n; ++r) {
      const int* v = votes.ptr<int>(int(r) + 1);
      int total = 0;
      for (int c = 0; c < votes.cols; ++c) total += v[c];
      if (total <= 0) continue;
      float* row = shares + r * std::size_t(classes_);
      for (int c = 0; c < votes.cols; ++c)
        if (classOfColumn[std::size_t(c)] >= 0 && classOfColumn[std::size_t(c)] < classes_)
          row[classOfColumn[std::size_t(c)]] = float(v[c]) / float(total);
    }
  }

  cv::Ptr<cv::ml::RTrees> rf_;
  int classes_, dims_;
};

class RTreesBackend final : public ForestBackend {
 public:
  int version() const override { return kBackendVersion; }
  std::string library() const override { return std::string("OpenCV ") + CV_VERSION + " cv::ml::RTrees"; }

  Forest* train(const float* x, const std::int32_t* y, std::size_t n, int dims, int classes, const ForestParams& p,
                std::string* error) const override {
    try {
      cv::setNumThreads(std::max(p.threads, 1));
      cv::theRNG().state = p.seed ? p.seed : 1;  // a state of 0 would be replaced by OpenCV's default
      cv::Ptr<cv::ml::RTrees> rf = cv::ml::RTrees::create();
      rf->setMaxDepth(p.maxDepth);
      rf->setMinSampleCount(p.minSamplesLeaf);
      rf->setRegressionAccuracy(0);
      rf->setUseSurrogates(false);
      rf->setMaxCategories(std::max(2, classes));
      rf->setCalculateVarImportance(false);
      rf->setActiveVarCount(p.featuresPerSplit);  // 0: √(features)
      rf->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, p.trees, 0));
      const cv::Mat samples(int(n), dims, CV_32F, const_cast<float*>(x));
      const cv::Mat responses(int(n), 1, CV_32S, const_cast<std::int32_t*>(y));
      cv::Mat varType(dims + 1, 1, CV_8U, cv::Scalar(cv::ml::VAR_ORDERED));
      varType.at<std::uint8_t>(dims) = cv::ml::VAR_CATEGORICAL;  // the response: a class
      const cv::Ptr<cv::ml::TrainData> data =
          cv::ml::TrainData::create(samples, cv::ml::ROW_SAMPLE, responses, cv::noArray(), cv::noArray(), cv::noArray(), varType);
      if (!rf->train(data)) throw std::runtime_error("RTrees::train failed");
      return new RTreesForest(rf, classes, dims);
    } catch (const std::exception& e) {
      *error = std::string("random forest training: ") + e.what();
      return nullptr;
    }
  }

  Forest* load(const std::vector<std::uint8_t>& bytes, int classes, int dims, std::string* error) const override {
    try {
      std::uint64_t raw = 0;
      if (bytes.size() < 8) throw std::runtime_error("no forest in the file");
      std::memcpy(&raw, bytes.data(), 8);
      if (raw > (std::uint64_t(1) << 34)) throw std::runtime_error("the forest's size is not plausible");
      std::string yml(raw, '\0');
      uLongf size = uLongf(raw);
      if (uncompress(reinterpret_cast<Bytef*>(yml.data()), &size, bytes.data() + 8, uLong(bytes.size() - 8)) != Z_OK ||
          size != raw)
        throw std::runtime_error("the forest does not inflate (corrupt or truncated)");
      cv::Ptr<cv::ml::RTrees> rf = cv::Algorithm::loadFromString<cv::ml::RTrees>(yml, "forest");
      if (!rf || !rf->isTrained() || rf->getVarCount() != dims) throw std::runtime_error("not a trained forest of " + std::to_string(dims) + " features");
      return new RTreesForest(rf, classes, dims);
    } catch (const std::exception& e) {
      *error = e.what();
      return nullptr;
    }
  }
};

}  // namespace
}  // namespace dc3dcd::forest

extern "C" __attribute__((visibility("default"))) const dc3dcd::forest::ForestBackend* dc3dcd_forest_backend() {
  static const dc3dcd::forest::RTreesBackend backend;
  return &backend;
}
