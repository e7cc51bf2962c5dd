// The seam between the random-forest baseline (baselines/random_forest.h) and the library that
// grows the trees, OpenCV's cv::ml::RTrees, which lives in the module dc3dcd-forest.so
// (baselines/rtrees/) so that only the commands that use a forest load OpenCV. The module
// exports one C function returning a ForestBackend; nothing else crosses, no exception either
// (each call reports its failure in `error`), and the module needs no symbol of the engine.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dc3dcd::forest {

inline constexpr int kBackendVersion = 2;
inline constexpr const char* kModuleFile = "dc3dcd-forest.so";
inline constexpr const char* kEntry = "dc3dcd_forest_backend";

struct ForestParams {
  int trees = 100;
  int maxDepth = 20;
  int minSamplesLeaf = 10;   // OpenCV's min sample count: a node with fewer is not split
  int featuresPerSplit = 0;  // 0: √(features)
  std::uint64_t seed = 1;
  int threads = 1;           // OpenCV's worker threads
};

// A trained forest, owned by the caller (delete it).
class Forest {
 public:
  virtual ~Forest() = default;
  virtual int classes() const = 0;
  virtual int dims() const = 0;
  // Per row of x (n × dims): each class's share of the trees' votes, `shares` n × classes (class
  // index order; a class unseen in training gets 0), on `threads` threads. False with `error`
  // set on failure.
  virtual bool voteShares(const float* x, std::size_t n, int threads, float* shares, std::string* error) const = 0;
  // The forest as bytes (the library's own serialisation, compressed) and back (ForestBackend::load).
  virtual bool serialise(std::vector<std::uint8_t>* bytes, std::string* error) const = 0;
};

class ForestBackend {
 public:
  virtual ~ForestBackend() = default;
  virtual int version() const = 0;
  virtual std::string library() const = 0;  // e.g. "OpenCV 4.6.0 cv::ml::RTrees"
  // Rows x (n × dims), class indices y in [0, classes); nullptr with `error` on failure.
  virtual Forest* train(const float* x, const std::int32_t* y, std::size_t n, int dims, int classes,
                        const ForestParams& params, std::string* error) const = 0;
  virtual Forest* load(const std::vector<std::uint8_t>& bytes, int classes, int dims, std::string* error) const = 0;
};

}  // namespace dc3dcd::forest

// The module's entry point: a backend that lives as long as the process.
extern "C" const dc3dcd::forest::ForestBackend* dc3dcd_forest_backend();
