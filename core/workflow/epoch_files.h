// The file-level steps every command shares: reading an epoch pair, reading per-point labels or
// cluster ids (from a text column or a cloud attribute), and writing a per-point result on epoch 2
// as an extra dimension of a copy of epoch 2 and/or as one value per line (cli.md conventions).
// The studio calls the same functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cloud/epoch_pair.h"
#include "common/progress.h"
#include "registration/epoch_registration.h"

namespace dc3dcd {

// Reads both files, checks that every coordinate is finite, that the epochs share one CRS (or,
// with `reprojectEpoch2`, transforms epoch 2 into epoch 1's: io/crs.h reconcileEpochCrs) and
// that they overlap.
EpochPair loadEpochPair(const std::string& path1, const std::string& path2,
                        Progress& progress = noProgress(), bool reprojectEpoch2 = false);

// The optional clean-up and alignment of a pair before a step (train, baseline, distance,
// register, and the studio's loading share it): statistical outlier removal on both epochs
// (PCL), then registration of epoch 2 onto epoch 1; without registration, a warning when the
// median ground dz between the epochs exceeds `offsetWarning` (a datum shift reads as change).
struct PairPreparation {
  bool removeOutliers = false;
  int outlierMeanK = 8;         // neighbours of the mean distance (PCL's setMeanK)
  double outlierStdMul = 3.0;   // standard deviations above the mean distance (setStddevMulThresh)
  bool registerEpochs = false;
  RegistrationOptions registration;
  double offsetWarning = 0.15;  // m; 0 = no check
  bool reprojectEpoch2 = false; // loadEpochPair's CRS reconciliation
};
struct PreparedPair {
  EpochPair pair;
  nlohmann::json record;        // what was done: outliers removed, the registration (for run records)
  std::optional<RegistrationResult> registration;  // when registered
};
// loadEpochPair, then the preparation. Removed outliers are gone from both epochs: per-point
// outputs then follow the cleaned epoch 2.
PreparedPair loadPreparedPair(const std::string& path1, const std::string& path2,
                              const PairPreparation& preparation, Progress& progress = noProgress());
// One line: method, translation, rotation about z, median ground dz before -> after (the log's, the studio's).
std::string registrationSummary(const RegistrationResult& result);
// The same on a pair already in memory.
nlohmann::json preparePair(EpochPair& pair, const PairPreparation& preparation, Progress& progress = noProgress(),
                           std::optional<RegistrationResult>* registration = nullptr);

// The offset check of preparePair without registration: the median ground dz of the pair
// (null where there is too little ground to compare, said), and a warning when it exceeds
// `preparation.offsetWarning`; `where` ends the warning's parenthesis (", on a 400 m square at the
// centre" where the pair is a sample of the file's).
nlohmann::json checkGroundOffset(const EpochPair& pair, const PairPreparation& preparation,
                                 Progress& progress = noProgress(), const std::string& where = "");
// Says why the check was not made (a sample with too little ground, or none at all); returns its null.
nlohmann::json groundOffsetUnchecked(const std::string& epoch2, const std::string& why);

// Per-point integer values from `path`: a text file with one integer per line (blank lines and
// '#' comments skipped), or any point cloud file, taking its attribute `attribute` (default
// "label_ch", then "cluster_id", "change_class", "classification" in that order).
std::vector<std::int32_t> readPerPointValues(const std::string& path, const std::string& attribute = "");

// The integer values of a cloud's attribute `name` (physical values), one per point; throws Error
// when the cloud has no such attribute.
std::vector<std::int32_t> integerValues(const PointCloud& cloud, const std::string& name);

// One value per line, atomically.
void writePerPointValues(const std::string& path, const std::vector<std::int32_t>& values);
// Real values, one per line (shortest round-trip form; NaN written as "nan": no data).
void writePerPointValues(const std::string& path, const std::vector<float>& values);

// Where the outputs of a per-point result go: a copy of epoch 2 with extra dimensions (`cloudPath`,
// format by extension; empty: none) and/or a text column (`textPath`; empty: none).
struct ResultOutputs {
  std::string cloudPath;
  std::string textPath;
};
void writeEpochResult(const PointCloud& epoch2WithResult, const std::vector<std::int32_t>& column,
                      const ResultOutputs& outputs, Progress& progress = noProgress());

// Writes `<dir>/<name>` after creating `dir`; returns the path.
std::string outputPath(const std::string& dir, const std::string& name);

}  // namespace dc3dcd
